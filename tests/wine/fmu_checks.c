/*
 * FMU-state functions and hostile calls on the win64 DLLs, for the wine tests
 * (tests/python/test_win64_wine.py); built with mingw-w64.
 *
 *   fmu_checks.exe PLANT_DIR CONTROLLER_DIR
 *
 * Prints one line per check, "ok NAME: detail" or "FAIL NAME: detail", and exits with the
 * number of failures.
 */
#include "loop.h"

static int failures;

static void report(int ok, const char *name, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("%s %s: ", ok ? "ok" : "FAIL", name);
    vprintf(fmt, ap);
    putchar('\n');
    va_end(ap);
    failures += !ok;
}

/* Run the loop from step k0 for n steps; the recorded values go to `rec` (n * N_REC). */
static void run(Loop *l, long k0, long n, double h, double *rec)
{
    for (long k = k0; k < k0 + n; k++) {
        double t = (double)k * h;
        loop_step(l, t, (double)(k + 1) * h - t);
        loop_exchange(l, rec + (k - k0) * N_REC);
    }
}

/* Save both FMUs' states at t = 0.5 s, run to 1 s, and continue from the saved states three
 * ways: fmi2SetFMUstate, a serialised-then-deserialised copy, and that copy in a second pair
 * of instances. Each must repeat the first run bit for bit. */
static void state_checks(Fmu *pf, const char *pd, Fmu *cf, const char *cd)
{
    const double h = 1e-3;
    const long k0 = 500, n = 500;
    double *a = calloc(n * N_REC, sizeof *a), *b = calloc(n * N_REC, sizeof *b);
    double rec[N_REC];
    Loop l, l2;
    loop_init(&l, pf, pd, cf, cd, &SCENARIOS[3], 1.0);
    loop_exchange(&l, rec);
    run(&l, 0, k0, h, a);

    fmi2FMUstate ps = NULL, cs = NULL;
    CHECK(pf->getFMUstate(l.plant, &ps));
    CHECK(cf->getFMUstate(l.ctrl, &cs));
    size_t pn = 0, cn = 0;
    CHECK(pf->serializedFMUstateSize(l.plant, ps, &pn));
    CHECK(cf->serializedFMUstateSize(l.ctrl, cs, &cn));
    fmi2Byte *pbytes = malloc(pn), *cbytes = malloc(cn);
    CHECK(pf->serializeFMUstate(l.plant, ps, pbytes, pn));
    CHECK(cf->serializeFMUstate(l.ctrl, cs, cbytes, cn));
    report(pn > 0 && cn > 0, "serialize", "plant state %zu bytes, controller state %zu bytes",
           pn, cn);

    run(&l, k0, n, h, a);

    CHECK(pf->setFMUstate(l.plant, ps));
    CHECK(cf->setFMUstate(l.ctrl, cs));
    run(&l, k0, n, h, b);
    report(!memcmp(a, b, n * N_REC * sizeof *a), "set-state",
           "%ld steps after fmi2SetFMUstate repeat the first run bit for bit (%ld values)", n,
           n * N_REC);

    fmi2FMUstate ps2 = NULL, cs2 = NULL;
    CHECK(pf->deSerializeFMUstate(l.plant, pbytes, pn, &ps2));
    CHECK(cf->deSerializeFMUstate(l.ctrl, cbytes, cn, &cs2));
    CHECK(pf->setFMUstate(l.plant, ps2));
    CHECK(cf->setFMUstate(l.ctrl, cs2));
    memset(b, 0, n * N_REC * sizeof *b);
    run(&l, k0, n, h, b);
    report(!memcmp(a, b, n * N_REC * sizeof *a), "deserialize",
           "%ld steps after fmi2DeSerializeFMUstate + fmi2SetFMUstate repeat it bit for bit", n);

    /* The serialised states in a second pair of instances of the same DLLs. */
    loop_init(&l2, pf, pd, cf, cd, NULL, 1.0);
    fmi2FMUstate ps3 = NULL, cs3 = NULL;
    CHECK(pf->deSerializeFMUstate(l2.plant, pbytes, pn, &ps3));
    CHECK(cf->deSerializeFMUstate(l2.ctrl, cbytes, cn, &cs3));
    CHECK(pf->setFMUstate(l2.plant, ps3));
    CHECK(cf->setFMUstate(l2.ctrl, cs3));
    memset(b, 0, n * N_REC * sizeof *b);
    run(&l2, k0, n, h, b);
    report(!memcmp(a, b, n * N_REC * sizeof *a), "deserialize-other-instance",
           "a second pair of instances continues the first run bit for bit from the bytes");

    /* A corrupted serialised state is refused with a reason. */
    fmi2FMUstate bad = NULL;
    pbytes[pn / 2] ^= 0x5a;
    int before = log_count;
    fmi2Status s = pf->deSerializeFMUstate(l.plant, pbytes, pn / 2, &bad);
    report(s == fmi2Error && log_count > before && last_log_status() == fmi2Error,
           "deserialize-truncated", "status %d, logged: %s", (int)s, last_log());

    CHECK(pf->freeFMUstate(l.plant, &ps));
    CHECK(cf->freeFMUstate(l.ctrl, &cs));
    CHECK(pf->freeFMUstate(l.plant, &ps2));
    CHECK(cf->freeFMUstate(l.ctrl, &cs2));
    CHECK(pf->freeFMUstate(l2.plant, &ps3));
    CHECK(cf->freeFMUstate(l2.ctrl, &cs3));
    report(ps == NULL && cs3 == NULL, "free-state", "fmi2FreeFMUstate sets the pointers to NULL");
    loop_free(&l);
    loop_free(&l2);
    free(a);
    free(b);
    free(pbytes);
    free(cbytes);
}

/* A refused call: status fmi2Error and a logged error message containing `needle`. */
static void refused(const char *name, fmi2Status s, int before, const char *needle)
{
    int logged = log_count > before && last_log_status() == fmi2Error;
    report(s == fmi2Error && logged && strstr(last_log(), needle), name,
           "status %d, logged: %s", (int)s, logged ? last_log() : "(nothing)");
}

static void hostile_checks(Fmu *pf, const char *pd)
{
    int before;
    fmi2Component c = instantiate(pf, "hostile", pd, 0);
    double x = 0.0;
    fmi2ValueReference vr = 0;

    before = log_count;
    refused("dostep-before-init", pf->doStep(c, 0.0, 1e-3, 1), before, "fmi2DoStep");

    CHECK(pf->setupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(pf->enterInitializationMode(c));
    CHECK(pf->exitInitializationMode(c));

    vr = 999999;
    before = log_count;
    refused("getreal-unknown-vr", pf->getReal(c, &vr, 1, &x), before, "999999");

    vr = vr_of(pf, "u[1]");
    before = log_count;
    refused("setreal-null-values", pf->setReal(c, &vr, 1, NULL), before, "null");

    before = log_count;
    refused("dostep-negative-step", pf->doStep(c, 0.0, -1.0, 1), before, "fmi2DoStep");

    report(pf->getReal(NULL, &vr, 1, &x) == fmi2Error, "null-instance",
           "fmi2GetReal(NULL, ...) returns fmi2Error");

    /* A GUID with printf conversions: the message that names it reaches the variadic logger
     * with the '%' escaped, so it prints literally (and nothing reads missing arguments). */
    before = log_count;
    fmi2Component bad = pf->instantiate("badguid", fmi2CoSimulation, "{bad-%s-%n-%d}", "",
                                        &callbacks, 0, 0);
    report(bad == NULL && log_count > before && strstr(last_log(), "{bad-%s-%n-%d}"),
           "instantiate-bad-guid", "NULL, logged: %s", last_log());
    pf->terminate(c);
    pf->freeInstance(c);
}

/* fmuResourceLocation in the Windows forms, parsed by the DLL itself: with logging on, the
 * layer logs the folder it read. */
static void resource_checks(Fmu *pf)
{
    static const char *const cases[][2] = {
        {"file:///Z:/tmp/rise%20fmu/%C3%BC/resources", "Z:\\tmp\\rise fmu\\\xC3\xBC\\resources"},
        {"file:/C:/x/resources", "C:\\x\\resources"},
        {"file://localhost/D:/y", "D:\\y"},
        {"file://server/share/dir%20x/resources", "\\\\server\\share\\dir x\\resources"},
        {"file:////server/share/z", "\\\\server\\share\\z"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int before = log_count;
        log_quiet = 1;
        fmi2Component c =
            pf->instantiate("res", fmi2CoSimulation, pf->guid, cases[i][0], &callbacks, 0, 1);
        log_quiet = 0;
        int found = 0;
        for (int k = before; k < log_count && k < before + LOG_KEEP; k++) {
            const char *m = log_text[k % LOG_KEEP];
            if (strstr(m, "resources folder") && strstr(m, cases[i][1]))
                found = 1;
        }
        char name[32];
        snprintf(name, sizeof name, "resource-uri-%zu", i + 1);
        report(c != NULL && found, name, "%s -> %s", cases[i][0], found ? cases[i][1] : last_log());
        if (c)
            pf->freeInstance(c);
    }
}

int main(int argc, char **argv)
{
    if (argc != 3)
        die("usage: fmu_checks.exe PLANT_DIR CONTROLLER_DIR");
    static Fmu plant_fmu, ctrl_fmu;
    load_fmu(&plant_fmu, argv[1], "PendulumPlant");
    load_fmu(&ctrl_fmu, argv[2], "RiseController");
    state_checks(&plant_fmu, argv[1], &ctrl_fmu, argv[2]);
    hostile_checks(&plant_fmu, argv[1]);
    resource_checks(&plant_fmu);
    printf("%d failure(s)\n", failures);
    return failures;
}
