/*
 * The closed loop of the two win64 FMU DLLs, for the wine tests
 * (tests/python/test_win64_wine.py); built with mingw-w64.
 *
 *   closed_loop.exe scenarios
 *       prints the scenario table (name reference law K_rho), which the test checks against
 *       the FMU's modelDescription.xml and src/scenarios.rs
 *   closed_loop.exe smoke FMU_DIR MODEL_IDENTIFIER
 *       loads any of the FMUs, runs 10 steps with its defaults (e.g. Dahlquist)
 *   closed_loop.exe simulate PLANT_DIR CONTROLLER_DIR SCENARIO OUT.csv [STOP STEP]
 *       runs SCENARIO (default 20 s, 1 ms) with the Gauss-Seidel data flow of loop.h and
 *       writes a CSV with rise-cosim's column names, round-trip precision
 *
 * PLANT_DIR and CONTROLLER_DIR are the extracted archives (Windows paths).
 */
#include "loop.h"

int main(int argc, char **argv)
{
    if (argc == 2 && !strcmp(argv[1], "scenarios")) {
        for (size_t i = 0; i < N_SCENARIOS; i++)
            printf("%s %d %d %.17g\n", SCENARIOS[i].name, SCENARIOS[i].reference,
                   SCENARIOS[i].law, SCENARIOS[i].k_rho);
        return 0;
    }
    if (argc == 4 && !strcmp(argv[1], "smoke")) {
        /* Load any of our FMUs, run it 10 steps of 10 ms with its defaults, free it. */
        static Fmu fmu;
        load_fmu(&fmu, argv[2], argv[3]);
        fmi2Component c = instantiate(&fmu, "smoke", argv[2], 0);
        CHECK(fmu.setupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
        CHECK(fmu.enterInitializationMode(c));
        CHECK(fmu.exitInitializationMode(c));
        for (int k = 0; k < 10; k++)
            CHECK(fmu.doStep(c, k * 0.01, 0.01, 1));
        CHECK(fmu.terminate(c));
        fmu.freeInstance(c);
        printf("%s: 10 steps ok\n", argv[3]);
        return 0;
    }
    if ((argc != 6 && argc != 8) || strcmp(argv[1], "simulate"))
        die("usage: closed_loop.exe scenarios | closed_loop.exe simulate PLANT_DIR CONTROLLER_DIR "
            "SCENARIO OUT.csv [STOP STEP]");
    const Scenario *sc = NULL;
    for (size_t i = 0; i < N_SCENARIOS; i++)
        if (!strcmp(SCENARIOS[i].name, argv[4]))
            sc = &SCENARIOS[i];
    if (!sc)
        die("unknown scenario %s", argv[4]);
    double stop = argc == 8 ? strtod(argv[6], NULL) : 20.0;
    double h = argc == 8 ? strtod(argv[7], NULL) : 1e-3;
    long n = lround(stop / h);

    static Fmu plant_fmu, ctrl_fmu;
    load_fmu(&plant_fmu, argv[2], "PendulumPlant");
    load_fmu(&ctrl_fmu, argv[3], "RiseController");
    Loop l;
    loop_init(&l, &plant_fmu, argv[2], &ctrl_fmu, argv[3], sc, n * h);

    FILE *out = fopen(argv[5], "w");
    if (!out)
        die("cannot write %s", argv[5]);
    fputs("time", out);
    for (int j = 0; j < N_REC; j++)
        fprintf(out, ",%s", REC_NAMES[j]);
    fputc('\n', out);
    double rec[N_REC];
    for (long k = 0;; k++) {
        double t = (double)k * h;
        loop_exchange(&l, rec);
        fprintf(out, "%.17g", t);
        for (int j = 0; j < N_REC; j++)
            fprintf(out, ",%.17g", rec[j]);
        fputc('\n', out);
        if (k == n)
            break;
        loop_step(&l, t, (double)(k + 1) * h - t);
    }
    if (fclose(out))
        die("cannot write %s", argv[5]);
    loop_free(&l);
    printf("%s: %ld steps of %g s\n", sc->name, n, h);
    return 0;
}
