/*
 * A minimal FMI 2.0 Co-Simulation importer for Windows, for the wine tests
 * (tests/python/test_win64_wine.py): the fmi2 types and function pointers, LoadLibrary and
 * GetProcAddress of an extracted FMU's binaries/win64/<id>.dll, value references looked up
 * by name in its modelDescription.xml, and a C-variadic logger that keeps the messages.
 */
#ifndef FMI2_WIN_H
#define FMI2_WIN_H

#include <windows.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    HMODULE dll;
    char guid[128];
    char *xml;
    fmi2Component (*instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*freeInstance)(fmi2Component);
    fmi2Status (*setupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*enterInitializationMode)(fmi2Component);
    fmi2Status (*exitInitializationMode)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*getReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*setReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*setInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                             const fmi2Integer *);
    fmi2Status (*getFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*setFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*freeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*serializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    fmi2Status (*deSerializeFMUstate)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    fmi2Status (*doStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} Fmu;

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("error: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(2);
}

/* ---- the logger: C-variadic, as fmi2CallbackLogger is; messages are printf formats ---- */

#define LOG_KEEP 64
static char log_text[LOG_KEEP][1024];
static fmi2Status log_status[LOG_KEEP];
static int log_count; /* messages received so far (the last LOG_KEEP are kept) */
static int log_quiet;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list ap;
    va_start(ap, message);
    int slot = log_count++ % LOG_KEEP;
    vsnprintf(log_text[slot], sizeof log_text[slot], message, ap);
    va_end(ap);
    log_status[slot] = status;
    if (!log_quiet)
        fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", (int)status,
                category ? category : "?", log_text[slot]);
}

/* The last message logged, or "". */
static inline const char *last_log(void)
{
    return log_count ? log_text[(log_count - 1) % LOG_KEEP] : "";
}

static inline fmi2Status last_log_status(void)
{
    return log_count ? log_status[(log_count - 1) % LOG_KEEP] : fmi2OK;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* ---- loading ---- */

static char *read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        die("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (!s || fread(s, 1, (size_t)n, f) != (size_t)n)
        die("cannot read %s", path);
    s[n] = 0;
    fclose(f);
    return s;
}

static FARPROC symbol(HMODULE dll, const char *name)
{
    FARPROC p = GetProcAddress(dll, name);
    if (!p)
        die("the DLL exports no %s", name);
    return p;
}

/* Load the FMU extracted in `dir` (a Windows path) whose modelIdentifier is `id`. */
static void load_fmu(Fmu *fmu, const char *dir, const char *id)
{
    char path[MAX_PATH * 2];
    snprintf(path, sizeof path, "%s\\modelDescription.xml", dir);
    fmu->xml = read_file(path);
    const char *g = strstr(fmu->xml, "guid=\"");
    if (!g)
        die("%s has no guid", path);
    g += 6;
    size_t n = strcspn(g, "\"");
    if (n >= sizeof fmu->guid)
        die("guid too long");
    memcpy(fmu->guid, g, n);
    fmu->guid[n] = 0;

    snprintf(path, sizeof path, "%s\\binaries\\win64\\%s.dll", dir, id);
    fmu->dll = LoadLibraryA(path);
    if (!fmu->dll)
        die("LoadLibrary(%s) failed with error %lu", path, (unsigned long)GetLastError());
#define SYM(field, name)                                                                       \
    do {                                                                                       \
        FARPROC p_ = symbol(fmu->dll, name);                                                   \
        memcpy(&fmu->field, &p_, sizeof p_);                                                   \
    } while (0)
    SYM(instantiate, "fmi2Instantiate");
    SYM(freeInstance, "fmi2FreeInstance");
    SYM(setupExperiment, "fmi2SetupExperiment");
    SYM(enterInitializationMode, "fmi2EnterInitializationMode");
    SYM(exitInitializationMode, "fmi2ExitInitializationMode");
    SYM(terminate, "fmi2Terminate");
    SYM(getReal, "fmi2GetReal");
    SYM(setReal, "fmi2SetReal");
    SYM(setInteger, "fmi2SetInteger");
    SYM(getFMUstate, "fmi2GetFMUstate");
    SYM(setFMUstate, "fmi2SetFMUstate");
    SYM(freeFMUstate, "fmi2FreeFMUstate");
    SYM(serializedFMUstateSize, "fmi2SerializedFMUstateSize");
    SYM(serializeFMUstate, "fmi2SerializeFMUstate");
    SYM(deSerializeFMUstate, "fmi2DeSerializeFMUstate");
    SYM(doStep, "fmi2DoStep");
#undef SYM
}

/* The value reference of variable `name`, from modelDescription.xml. */
static fmi2ValueReference vr_of(const Fmu *fmu, const char *name)
{
    char key[256];
    snprintf(key, sizeof key, "name=\"%s\"", name);
    const char *at = strstr(fmu->xml, key);
    if (!at)
        die("no variable %s", name);
    const char *end = strchr(at, '>');
    const char *v = strstr(at, "valueReference=\"");
    if (!v || v > end) {
        /* valueReference before name in the same element */
        const char *start = at;
        while (start > fmu->xml && *start != '<')
            start--;
        v = strstr(start, "valueReference=\"");
        if (!v || v > end)
            die("%s has no valueReference", name);
    }
    return (fmi2ValueReference)strtoul(v + 16, NULL, 10);
}

/* file:///C:/... URI of the folder `dir` + "\resources", percent-encoded (RFC 8089). */
static void resource_uri(const char *dir, char *out, size_t size)
{
    char path[MAX_PATH * 2];
    snprintf(path, sizeof path, "%s\\resources", dir);
    size_t k = (size_t)snprintf(out, size, "file:///");
    for (const unsigned char *p = (const unsigned char *)path; *p && k + 4 < size; p++) {
        unsigned char c = *p;
        if (c == '\\')
            out[k++] = '/';
        else if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                 strchr("-._~/:", c))
            out[k++] = (char)c;
        else
            k += (size_t)snprintf(out + k, size - k, "%%%02X", c);
    }
    out[k] = 0;
}

static fmi2Component instantiate(const Fmu *fmu, const char *name, const char *dir,
                                 fmi2Boolean logging_on)
{
    char uri[MAX_PATH * 6];
    resource_uri(dir, uri, sizeof uri);
    fmi2Component c =
        fmu->instantiate(name, fmi2CoSimulation, fmu->guid, uri, &callbacks, 0, logging_on);
    if (!c)
        die("fmi2Instantiate(%s) returned NULL: %s", name, last_log());
    return c;
}

#define CHECK(call)                                                                            \
    do {                                                                                       \
        fmi2Status s_ = (call);                                                                \
        if (s_ > fmi2Warning)                                                                  \
            die("%s returned %d: %s", #call, (int)s_, last_log());                             \
    } while (0)

#endif
