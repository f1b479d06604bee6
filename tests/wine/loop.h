/*
 * The closed loop PendulumPlant <-> RiseController with the contract's Gauss-Seidel data flow,
 * exactly as tests/python/cosim_loop.py runs it (design.md section 3):
 *
 *   exchange(k): plant q, qdot -> controller q, qdot; controller u -> plant u; record
 *   for k = 0 .. N-1: plant doStep(t_k, h_k); controller doStep(t_k, h_k); exchange(k+1)
 *
 * with t_k = k * h and h_k = t_{k+1} - t_k.
 */
#ifndef LOOP_H
#define LOOP_H

#include "fmi2_win.h"

/* The four scenarios of src/scenarios.rs (design.md section 4): controller settings. The
 * enumeration values are the items' values in RiseController's modelDescription.xml
 * (reference: zero = 1, sinusoid = 2; law: RISE = 1, SlidingMode = 2); the test checks them
 * against the FMU (`closed_loop.exe scenarios`). */
typedef struct {
    const char *name;
    int reference;
    int law;
    double k_rho;
} Scenario;

static const Scenario SCENARIOS[] = {
    {"fig2-rise", 1, 1, 50.0},
    {"fig2-pid", 1, 1, 0.0},
    {"fig3-smc", 1, 2, 50.0},
    {"fig4-tracking", 2, 1, 120.0},
};
#define N_SCENARIOS (sizeof SCENARIOS / sizeof SCENARIOS[0])

/* What is recorded at each communication point, in cosim_loop.py's order. */
#define N_REC 21
static const char *const REC_NAMES[N_REC] = {
    "plant.q[1]",       "plant.q[2]",       "plant.q[3]",       "plant.qdot[1]",
    "plant.qdot[2]",    "plant.qdot[3]",    "plant.d[1]",       "plant.d[2]",
    "plant.d[3]",       "controller.u[1]",  "controller.u[2]",  "controller.u[3]",
    "controller.e[1]",  "controller.e[2]",  "controller.e[3]",  "controller.s[1]",
    "controller.s[2]",  "controller.s[3]",  "controller.z[1]",  "controller.z[2]",
    "controller.z[3]",
};

typedef struct {
    Fmu *plant_fmu, *ctrl_fmu;
    fmi2Component plant, ctrl;
    fmi2ValueReference p_meas[6], p_d[3], p_u[3], c_meas[6], c_out[12];
} Loop;

static void loop_refs(Loop *l)
{
    char name[32];
    for (int i = 0; i < 3; i++) {
        snprintf(name, sizeof name, "q[%d]", i + 1);
        l->p_meas[i] = vr_of(l->plant_fmu, name);
        l->c_meas[i] = vr_of(l->ctrl_fmu, name);
        snprintf(name, sizeof name, "qdot[%d]", i + 1);
        l->p_meas[3 + i] = vr_of(l->plant_fmu, name);
        l->c_meas[3 + i] = vr_of(l->ctrl_fmu, name);
        snprintf(name, sizeof name, "d[%d]", i + 1);
        l->p_d[i] = vr_of(l->plant_fmu, name);
        snprintf(name, sizeof name, "u[%d]", i + 1);
        l->p_u[i] = vr_of(l->plant_fmu, name);
        const char *outs[4] = {"u", "e", "s", "z"};
        for (int j = 0; j < 4; j++) {
            snprintf(name, sizeof name, "%s[%d]", outs[j], i + 1);
            l->c_out[3 * j + i] = vr_of(l->ctrl_fmu, name);
        }
    }
}

/* Instantiate both, apply the scenario's settings (NULL: the FMUs' defaults) and initialise. */
static void loop_init(Loop *l, Fmu *plant_fmu, const char *plant_dir, Fmu *ctrl_fmu,
                      const char *ctrl_dir, const Scenario *sc, double stop)
{
    l->plant_fmu = plant_fmu;
    l->ctrl_fmu = ctrl_fmu;
    loop_refs(l);
    l->plant = instantiate(plant_fmu, "plant", plant_dir, 0);
    l->ctrl = instantiate(ctrl_fmu, "controller", ctrl_dir, 0);
    CHECK(plant_fmu->setupExperiment(l->plant, 0, 0.0, 0.0, 1, stop));
    CHECK(ctrl_fmu->setupExperiment(l->ctrl, 0, 0.0, 0.0, 1, stop));
    if (sc) {
        fmi2ValueReference vr[3];
        fmi2Real k_rho[3] = {sc->k_rho, sc->k_rho, sc->k_rho};
        fmi2Integer ref = sc->reference, law = sc->law;
        vr[0] = vr_of(ctrl_fmu, "reference");
        CHECK(ctrl_fmu->setInteger(l->ctrl, vr, 1, &ref));
        vr[0] = vr_of(ctrl_fmu, "law");
        CHECK(ctrl_fmu->setInteger(l->ctrl, vr, 1, &law));
        vr[0] = vr_of(ctrl_fmu, "K_rho[1]");
        vr[1] = vr_of(ctrl_fmu, "K_rho[2]");
        vr[2] = vr_of(ctrl_fmu, "K_rho[3]");
        CHECK(ctrl_fmu->setReal(l->ctrl, vr, 3, k_rho));
    }
    CHECK(plant_fmu->enterInitializationMode(l->plant));
    CHECK(plant_fmu->exitInitializationMode(l->plant));
    CHECK(ctrl_fmu->enterInitializationMode(l->ctrl));
    CHECK(ctrl_fmu->exitInitializationMode(l->ctrl));
}

/* The exchange at a communication point; `rec` gets the N_REC recorded values. */
static void loop_exchange(Loop *l, double *rec)
{
    double meas[6], dist[3], outs[12];
    CHECK(l->plant_fmu->getReal(l->plant, l->p_meas, 6, meas));
    CHECK(l->ctrl_fmu->setReal(l->ctrl, l->c_meas, 6, meas));
    CHECK(l->ctrl_fmu->getReal(l->ctrl, l->c_out, 12, outs));
    CHECK(l->plant_fmu->setReal(l->plant, l->p_u, 3, outs)); /* outs[0..3] = u[1..3] */
    CHECK(l->plant_fmu->getReal(l->plant, l->p_d, 3, dist));
    memcpy(rec, meas, sizeof meas);
    memcpy(rec + 6, dist, sizeof dist);
    memcpy(rec + 9, outs, sizeof outs);
}

static void loop_step(Loop *l, double t, double h)
{
    CHECK(l->plant_fmu->doStep(l->plant, t, h, 1));
    CHECK(l->ctrl_fmu->doStep(l->ctrl, t, h, 1));
}

static void loop_free(Loop *l)
{
    l->plant_fmu->terminate(l->plant);
    l->ctrl_fmu->terminate(l->ctrl);
    l->plant_fmu->freeInstance(l->plant);
    l->ctrl_fmu->freeInstance(l->ctrl);
}

#endif
