/*
 * A tiny FMI 2.0 Co-Simulation FMU in C, built by the loader tests with `cc -shared`.
 *
 * It exists so the loading layer can be tested against a binary we did not write in
 * Rust: it checks its GUID and its resource URI (it reads resources/data.txt through the
 * URI it is given), logs through the C-variadic logger with printf arguments, keeps a
 * small state machine so illegal calls get fmi2Error, and can be made to return fmi2Fatal.
 * Building it with -DfmiXxx=hidden_fmiXxx removes one symbol for the missing-symbol test.
 *
 * Variables: Real vr 0 `x` (output, x' = k), Real vr 1 `k` (parameter), Real vr 2
 * `fatal_trigger` (set to 666 to make the next fmi2DoStep return fmi2Fatal), Real vr 3
 * `end_time` (parameter), Integer vr 0 `n` (steps taken), Integer vr 1 `end_mode`
 * (parameter), Boolean vr 0 `flag`, String vr 0 `label` (parameter), String vr 1 `note`
 * (output: `step n, "x" = x`, with a comma and quotes for the CSV's quoting).
 *
 * Real vr 4 `crash_time`, Integer vr 2 `crash_mode` (parameters): the first fmi2DoStep from
 * t >= crash_time crashes the process as crash_mode says: 1 a segmentation fault (a write
 * through a NULL pointer), 2 abort(), 3 exit(0), 4 exit(3); 0 (default) never; it logs a
 * warning `about to crash (mode N) at t = T` first. crash_mode 5: the first fmi2GetReal of x
 * once the FMU's time is >= crash_time segfaults (a crash after a step that succeeded, in
 * the gets that follow it), with the same warning first. Real vr 5
 * `step_sleep` (parameter, s): each step sleeps this long, to make a run long enough to be
 * interrupted. With loggingOn, fmi2Terminate logs `fmi2Terminate at t=...`.
 *
 * The step that reaches `end_time` ends the simulation the way `end_mode` says:
 * 0: the FMU ends it itself, as the Reference FMU Stair does: it integrates up to
 *    end_time, returns fmi2Discard, and fmi2GetBooleanStatus(fmi2Terminated) is true,
 *    fmi2GetRealStatus(fmi2LastSuccessfulTime) = end_time;
 * 1: a plain fmi2Discard (the step is refused, fmi2Terminated stays false);
 * 2: fmi2Pending, as an asynchronous FMU would.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f000}"

enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED };

typedef struct {
    double x, k, fatal_trigger, time, end_time, crash_time, step_sleep;
    int n, flag, end_mode, ended, pending, crash_mode;
    char label[64];
    char note[96];
} Values;

static void set_defaults(Values *v) {
    memset(v, 0, sizeof *v);
    v->k = 1.0;
    v->end_time = 1e300;
    v->crash_time = 1e300;
}

/* Read through a volatile pointer, so the compiler cannot see that it is NULL. */
static int *volatile nowhere = NULL;

static void write_note(Values *v) {
    snprintf(v->note, sizeof v->note, "step %d, \"x\" = %.17g", v->n, v->x);
}

typedef struct {
    const fmi2CallbackFunctions *cb;
    char *name;
    int logging_on;
    int state;
    Values v;
    char resource_text[64];
} Model;

#define LOG(m, status, category, ...) \
    (m)->cb->logger((m)->cb->componentEnvironment, (m)->name, status, category, __VA_ARGS__)

static fmi2Status refuse(Model *m, const char *fn, const char *why) {
    LOG(m, fmi2Error, "logStatusError", "%s: %s", fn, why);
    return fmi2Error;
}

static int hex(int c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* file:///a%20b/resources -> /a b/resources; returns 0 on a malformed URI. */
static int uri_to_path(const char *uri, char *out, size_t size) {
    size_t j = 0;
    if (strncmp(uri, "file://", 7) != 0) return 0;
    uri += 7;
    if (*uri != '/') return 0; /* we only pass the empty authority */
    while (*uri && j + 1 < size) {
        if (*uri == '%') {
            int hi = hex(uri[1]), lo = hi < 0 ? -1 : hex(uri[2]);
            if (lo < 0) return 0;
            out[j++] = (char)(hi * 16 + lo);
            uri += 3;
        } else {
            out[j++] = *uri++;
        }
    }
    out[j] = 0;
    return *uri == 0;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging_on) {
    char path[4096];
    FILE *f;
    Model *m;
    (void)visible;
    if (!cb || !cb->logger || !cb->allocateMemory || !cb->freeMemory) return NULL;
    if (!name || !guid || !resources) return NULL;
    if (type != fmi2CoSimulation) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "fmuType %d is not Co-Simulation", (int)type);
        return NULL;
    }
    if (strcmp(guid, GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "GUID %s does not match %s", guid, GUID);
        return NULL;
    }
    if (!uri_to_path(resources, path, sizeof path - 16)) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "bad resource URI %s", resources);
        return NULL;
    }
    strcat(path, "/data.txt");
    m = cb->allocateMemory(1, sizeof *m);
    if (!m) return NULL;
    m->name = cb->allocateMemory(strlen(name) + 1, 1);
    if (!m->name) {
        cb->freeMemory(m);
        return NULL;
    }
    strcpy(m->name, name);
    m->cb = cb;
    m->logging_on = logging_on;
    m->state = INSTANTIATED;
    set_defaults(&m->v);
    write_note(&m->v);
    f = fopen(path, "r");
    if (!f) {
        LOG(m, fmi2Error, "logStatusError", "cannot open resource %s", path);
        cb->freeMemory(m->name);
        cb->freeMemory(m);
        return NULL;
    }
    if (!fgets(m->resource_text, sizeof m->resource_text, f)) m->resource_text[0] = 0;
    fclose(f);
    m->resource_text[strcspn(m->resource_text, "\n")] = 0;
    strcpy(m->v.label, m->resource_text);
    LOG(m, fmi2OK, "logAll", "instantiated %s: resource says '%s', %d%% ready", name,
        m->resource_text, 100);
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Model *m = c;
    const fmi2CallbackFunctions *cb;
    if (!m) return;
    cb = m->cb;
    LOG(m, fmi2OK, "logAll", "freeing %s after %d steps", m->name, m->v.n);
    cb->freeMemory(m->name);
    cb->freeMemory(m);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
    Model *m = c;
    size_t i;
    if (!m) return fmi2Error;
    if (n > 0 && !categories) return refuse(m, "fmi2SetDebugLogging", "categories is NULL");
    for (i = 0; i < n; i++)
        if (!categories[i] || strcmp(categories[i], "logAll") != 0)
            return refuse(m, "fmi2SetDebugLogging", "unknown category");
    m->logging_on = on;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    Model *m = c;
    (void)tol_defined;
    (void)tol;
    if (!m) return fmi2Error;
    if (m->state != INSTANTIATED) return refuse(m, "fmi2SetupExperiment", "wrong state");
    if (stop_defined && stop < start) return refuse(m, "fmi2SetupExperiment", "stop < start");
    m->v.time = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (m->state != INSTANTIATED) return refuse(m, "fmi2EnterInitializationMode", "wrong state");
    m->state = INITIALIZATION;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (m->state != INITIALIZATION) return refuse(m, "fmi2ExitInitializationMode", "wrong state");
    m->state = STEPPING;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (m->state != STEPPING) return refuse(m, "fmi2Terminate", "wrong state");
    m->state = TERMINATED;
    if (m->logging_on) LOG(m, fmi2OK, "logAll", "fmi2Terminate at t=%.17g", m->v.time);
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = c;
    if (!m) return fmi2Error;
    set_defaults(&m->v);
    write_note(&m->v);
    strcpy(m->v.label, m->resource_text);
    m->state = INSTANTIATED;
    /* Longer than logger.c's stack buffer: exercises its heap path. */
    LOG(m, fmi2OK, "logAll", "reset: %0*d", 1500, 7);
    return fmi2OK;
}

static double *real_ref(Model *m, fmi2ValueReference vr) {
    switch (vr) {
    case 0: return &m->v.x;
    case 1: return &m->v.k;
    case 2: return &m->v.fatal_trigger;
    case 3: return &m->v.end_time;
    case 4: return &m->v.crash_time;
    case 5: return &m->v.step_sleep;
    default: return NULL;
    }
}

#define CHECK_ARRAYS(fn)                                                   \
    if (!m) return fmi2Error;                                              \
    if (nvr > 0 && (!vr || !value)) return refuse(m, fn, "NULL argument");

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                              fmi2Real value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2GetReal")
    for (i = 0; i < nvr; i++) {
        double *p = real_ref(m, vr[i]);
        if (!p) {
            LOG(m, fmi2Error, "logStatusError", "fmi2GetReal: unknown value reference %u", vr[i]);
            return fmi2Error;
        }
        if (vr[i] == 0 && m->v.crash_mode == 5 && m->v.time >= m->v.crash_time) {
            LOG(m, fmi2Warning, "logStatusWarning",
                "about to crash (mode 5) in fmi2GetReal at t = %g", m->v.time);
            *nowhere = 1;
        }
        value[i] = *p;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                              const fmi2Real value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2SetReal")
    for (i = 0; i < nvr; i++) {
        double *p = real_ref(m, vr[i]);
        if (!p || vr[i] == 0) {
            LOG(m, fmi2Error, "logStatusError", "fmi2SetReal: cannot set value reference %u",
                vr[i]);
            return fmi2Error;
        }
        *p = value[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Integer value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2GetInteger")
    for (i = 0; i < nvr; i++) {
        if (vr[i] > 2) return refuse(m, "fmi2GetInteger", "unknown value reference");
        value[i] = vr[i] == 0 ? m->v.n : vr[i] == 1 ? m->v.end_mode : m->v.crash_mode;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Integer value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2SetInteger")
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 1 && vr[i] != 2) return refuse(m, "fmi2SetInteger", "n is an output");
        if (m->state != INSTANTIATED && m->state != INITIALIZATION)
            return refuse(m, "fmi2SetInteger", "end_mode and crash_mode are fixed");
        if (vr[i] == 1)
            m->v.end_mode = value[i];
        else
            m->v.crash_mode = value[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Boolean value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2GetBoolean")
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return refuse(m, "fmi2GetBoolean", "unknown value reference");
        value[i] = m->v.flag;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Boolean value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2SetBoolean")
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) return refuse(m, "fmi2SetBoolean", "unknown value reference");
        m->v.flag = value[i] != 0;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                fmi2String value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2GetString")
    for (i = 0; i < nvr; i++) {
        if (vr[i] > 1) return refuse(m, "fmi2GetString", "unknown value reference");
        value[i] = vr[i] == 0 ? m->v.label : m->v.note;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[]) {
    Model *m = c;
    size_t i;
    CHECK_ARRAYS("fmi2SetString")
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0 || !value[i]) return refuse(m, "fmi2SetString", "bad argument");
        if (strlen(value[i]) >= sizeof m->v.label)
            return refuse(m, "fmi2SetString", "label too long");
        strcpy(m->v.label, value[i]);
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!state) return refuse(m, "fmi2GetFMUstate", "NULL argument");
    if (!*state) *state = m->cb->allocateMemory(1, sizeof(Values));
    if (!*state) return refuse(m, "fmi2GetFMUstate", "out of memory");
    memcpy(*state, &m->v, sizeof(Values));
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!state) return refuse(m, "fmi2SetFMUstate", "NULL state");
    memcpy(&m->v, state, sizeof(Values));
    return fmi2OK;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!state) return refuse(m, "fmi2FreeFMUstate", "NULL argument");
    m->cb->freeMemory(*state);
    *state = NULL;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!state || !size) return refuse(m, "fmi2SerializedFMUstateSize", "NULL argument");
    *size = sizeof(Values);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                        size_t size) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!state || !bytes) return refuse(m, "fmi2SerializeFMUstate", "NULL argument");
    if (size != sizeof(Values)) return refuse(m, "fmi2SerializeFMUstate", "wrong size");
    memcpy(bytes, state, size);
    return fmi2OK;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                          fmi2FMUstate *state) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (!bytes || !state) return refuse(m, "fmi2DeSerializeFMUstate", "NULL argument");
    if (size != sizeof(Values)) {
        LOG(m, fmi2Error, "logStatusError",
            "fmi2DeSerializeFMUstate: %zu bytes, expected %zu", size, sizeof(Values));
        return fmi2Error;
    }
    if (!*state) *state = m->cb->allocateMemory(1, sizeof(Values));
    if (!*state) return refuse(m, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(*state, bytes, size);
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference k[], size_t nk,
                                               const fmi2Real dk[], fmi2Real du[]) {
    Model *m = c;
    (void)u, (void)nu, (void)k, (void)nk, (void)dk, (void)du;
    if (!m) return fmi2Error;
    return refuse(m, "fmi2GetDirectionalDerivative", "not provided");
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t nvr, const fmi2Integer order[],
                                              const fmi2Real value[]) {
    Model *m = c;
    (void)vr, (void)nvr, (void)order, (void)value;
    if (!m) return fmi2Error;
    return refuse(m, "fmi2SetRealInputDerivatives", "cannot interpolate inputs");
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t nvr, const fmi2Integer order[],
                                               fmi2Real value[]) {
    Model *m = c;
    (void)vr, (void)nvr, (void)order, (void)value;
    if (!m) return fmi2Error;
    return refuse(m, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Model *m = c;
    (void)no_prior;
    if (!m) return fmi2Error;
    if (m->state != STEPPING) {
        LOG(m, fmi2Error, "logStatusError", "fmi2DoStep called in state %d", m->state);
        return fmi2Error;
    }
    if (m->v.fatal_trigger == 666.0) {
        LOG(m, fmi2Fatal, "logStatusFatal", "the fatal trigger was pulled at t=%g", t);
        return fmi2Fatal;
    }
    if (!(h > 0)) {
        LOG(m, fmi2Error, "logStatusError", "invalid step size %g", h);
        return fmi2Error;
    }
    if (m->v.crash_mode >= 1 && m->v.crash_mode <= 4 && t >= m->v.crash_time) {
        LOG(m, fmi2Warning, "logStatusWarning", "about to crash (mode %d) at t = %g",
            m->v.crash_mode, t);
        switch (m->v.crash_mode) {
        case 1: *nowhere = 1; break;
        case 2: abort();
        case 3: exit(0);
        case 4: exit(3);
        default: break;
        }
    }
    if (m->v.step_sleep > 0) {
        struct timespec ts;
        ts.tv_sec = (time_t)m->v.step_sleep;
        ts.tv_nsec = (long)((m->v.step_sleep - (double)ts.tv_sec) * 1e9);
        nanosleep(&ts, NULL);
    }
    if (m->v.ended) {
        LOG(m, fmi2Error, "logStatusError", "fmi2DoStep after the simulation ended at t=%g",
            m->v.time);
        return fmi2Error;
    }
    if (t + h >= m->v.end_time) {
        if (m->v.end_mode == 1) {
            LOG(m, fmi2Discard, "logStatusDiscard", "cannot step past end_time = %g", m->v.end_time);
            return fmi2Discard;
        }
        if (m->v.end_mode == 2) {
            m->v.pending = 1;
            return fmi2Pending;
        }
        if (m->v.end_time > t) {
            m->v.x += m->v.k * (m->v.end_time - t);
            m->v.n += 1;
            m->v.time = m->v.end_time;
        }
        m->v.ended = 1;
        write_note(&m->v);
        if (m->logging_on) LOG(m, fmi2OK, "logAll", "the simulation ends at t=%g", m->v.time);
        return fmi2Discard;
    }
    m->v.x += m->v.k * h;
    m->v.n += 1;
    m->v.time = t + h;
    write_note(&m->v);
    if (m->logging_on) LOG(m, fmi2OK, "logAll", "step %d to t=%.3f", m->v.n, m->v.time);
    return fmi2OK;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    Model *m = c;
    if (!m) return fmi2Error;
    if (m->v.pending) {
        m->v.pending = 0;
        return fmi2OK;
    }
    return refuse(m, "fmi2CancelStep", "no asynchronous step is running");
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Model *m = c;
    (void)s, (void)value;
    if (!m) return fmi2Error;
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Model *m = c;
    if (!m || !value) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = m->v.time;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                       fmi2Integer *value) {
    Model *m = c;
    (void)s, (void)value;
    if (!m) return fmi2Error;
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                       fmi2Boolean *value) {
    Model *m = c;
    if (!m || !value) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = m->state == TERMINATED || m->v.ended;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                      fmi2String *value) {
    Model *m = c;
    if (!m || !value) return fmi2Error;
    if (s != fmi2PendingStatus) return fmi2Discard;
    *value = "nothing pending";
    return fmi2OK;
}
