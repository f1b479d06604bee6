/*
 * A tiny FMI 2.0 Co-Simulation FMU in C that crashes on request, for the `--isolate`
 * tests (tests/isolate.rs), built with `cc -shared`.
 *
 * Variables: Real vr 0 `x` (output, x = time), Real vr 1 `crash_time` (parameter),
 * Integer vr 0 `crash_mode` (parameter): the fmi2DoStep that starts at or after
 * crash_time dies the way crash_mode says: 0 never, 1 a segfault (a write through a NULL
 * pointer), 2 abort(), 3 exit(0). Before it dies it logs a warning, so a test can see that
 * messages logged just before a crash reach the master. crash_mode 4: the first fmi2GetReal
 * of x once x >= crash_time segfaults (a crash after a step that succeeded, in the gets
 * that follow it).
 */
#include <signal.h>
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
typedef int fmi2StatusKind;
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

typedef struct {
    fmi2CallbackFunctions cb;
    double x, crash_time, start_time;
    int crash_mode;
} Model;

static volatile int *null_target;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

static void defaults(Model *m) {
    m->x = 0.0;
    m->crash_time = 1e300;
    m->crash_mode = 0;
    m->start_time = 0.0;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    (void)name; (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, "{5d1c0c6e-crash-fmu-0001}") != 0)
        return NULL;
    Model *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->cb = *cb;
    defaults(m);
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    Model *m = c;
    m->start_time = start;
    m->x = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { defaults(c); return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0 && m->crash_mode == 4 && m->x >= m->crash_time) {
            m->cb.logger(m->cb.componentEnvironment, "crash", fmi2Warning, "logStatusWarning",
                         "about to crash (mode 4) in fmi2GetReal at x = %g", m->x);
            *null_target = 1;
        }
        if (vr[i] == 0) v[i] = m->x;
        else if (vr[i] == 1) v[i] = m->crash_time;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) m->crash_time = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = m->crash_mode;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) m->crash_mode = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

#define UNSUPPORTED_VALUES(name, type, qual)                                                     \
    EXPORT fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                           qual type v[]) {                                                     \
        (void)c; (void)vr; (void)v;                                                              \
        return n == 0 ? fmi2OK : fmi2Error;                                                      \
    }
UNSUPPORTED_VALUES(fmi2GetBoolean, fmi2Boolean, )
UNSUPPORTED_VALUES(fmi2SetBoolean, fmi2Boolean, const)
UNSUPPORTED_VALUES(fmi2GetString, fmi2String, )
UNSUPPORTED_VALUES(fmi2SetString, fmi2String, const)

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    Model *m = c;
    if (m->crash_mode >= 1 && m->crash_mode <= 3 && t >= m->crash_time) {
        m->cb.logger(m->cb.componentEnvironment, "crash", fmi2Warning, "logStatusWarning",
                     "about to crash (mode %d) at t = %g", m->crash_mode, t);
        switch (m->crash_mode) {
        case 1: *null_target = 1; break;
        case 2: abort();
        case 3: exit(0);
        default: break;
        }
    }
    m->x = t + h;
    return fmi2OK;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n; return fmi2Error;
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n; return fmi2Error;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                          fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s; return fmi2Error;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference k[], size_t nk,
                                               const fmi2Real dk[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du; return fmi2Error;
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)c; (void)k; (void)v; return fmi2Discard;
}
