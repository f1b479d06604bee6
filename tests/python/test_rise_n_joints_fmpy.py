"""Issue 19: RISE for n joints through fmpy. The FMI 2.0 archives RiseController_n2 and
RiseController_n6 coupled with TwoLinkArm and PendulumChain_n6 in a plain Python fmpy loop
(the Gauss-Seidel data flow of cosim_loop.py, for n joints): the scenario arm-tracking tracks
the arm's reference to below 1e-3 rad (max |e| over the last 5 s), RISE does what PID does
not there, chain6-rise stabilises the six pendulums, and rise-cosim's CSV of ArmLoop.ssp
equals the fmpy loop bit for bit."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import _fmu_path
from cosim_loop import Slave, communication_points

# The scenarios' settings (src/scenarios.rs), enumerations by item name.
ARM_TRACKING = {"reference": "sinusoid", "law": "RISE", "K_rho[1]": 50.0, "K_rho[2]": 50.0}
CHAIN6_RISE = {"reference": "zero", "law": "RISE", **{f"K_rho[{i}]": 50.0 for i in range(1, 7)}}


def run_loop(plant_id: str, controller_id: str, n: int, settings: dict, stop_time=20.0, step=1e-3):
    """plant q, qdot -> controller q, qdot; controller u -> plant u at every communication
    point, both fmi2DoStep between (design.md §3). Returns (t, q, e, u), each read after the
    exchange at that point."""
    t = communication_points(stop_time, step)
    plant = Slave(str(_fmu_path(f"{plant_id}.fmu")), "plant")
    ctrl = Slave(str(_fmu_path(f"{controller_id}.fmu")), "controller")
    joints = range(1, n + 1)
    try:
        plant.initialize(0.0, stop_time)
        ctrl.initialize(0.0, stop_time, settings)
        p_meas = plant.vrs([f"q[{i}]" for i in joints] + [f"qdot[{i}]" for i in joints])
        p_u = plant.vrs([f"u[{i}]" for i in joints])
        c_meas = ctrl.vrs([f"q[{i}]" for i in joints] + [f"qdot[{i}]" for i in joints])
        c_out = ctrl.vrs([f"{v}[{i}]" for v in ("u", "e") for i in joints])
        meas = (ctypes.c_double * (2 * n))()
        outs = (ctypes.c_double * (2 * n))()
        rec_meas = np.empty((len(t), 2 * n))
        rec_out = np.empty((len(t), 2 * n))

        def exchange(k: int) -> None:
            plant.get_reals(p_meas, meas)
            ctrl.set_reals(c_meas, meas)
            ctrl.get_reals(c_out, outs)
            plant.set_reals(p_u, outs)  # the first n of outs are u[1..n]
            rec_meas[k] = meas
            rec_out[k] = outs

        exchange(0)
        for k in range(len(t) - 1):
            plant.do_step(float(t[k]), float(t[k + 1] - t[k]))
            ctrl.do_step(float(t[k]), float(t[k + 1] - t[k]))
            exchange(k + 1)
    finally:
        ctrl.close()
        plant.close()
    return t, rec_meas[:, :n], rec_out[:, n:], rec_out[:, :n]


@pytest.mark.parametrize("model, n", [("RiseController_n2", 2), ("RiseController_n6", 6)])
def test_the_n_joint_archives_pass_fmpy_validate_with_the_controllers_names(model, n):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    path = str(_fmu_path(f"{model}.fmu"))
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.coSimulation.modelIdentifier == model
    names = {v.name for v in md.modelVariables}
    three = {v.name for v in read_model_description(str(_fmu_path("RiseController.fmu"))).modelVariables}
    # The n = 3 controller's names with the joint indices 1..n: nothing more, nothing less.
    per_joint = {name.split("[")[0] for name in three if "[" in name}
    want = {name for name in three if "[" not in name}
    want |= {f"{base}[{i}]" for base in per_joint for i in range(1, n + 1)}
    assert names == want


_RUNS: dict = {}


def arm(settings_key: str):
    if settings_key not in _RUNS:
        settings = dict(ARM_TRACKING)
        if settings_key == "pid":
            settings.update({"K_rho[1]": 0.0, "K_rho[2]": 0.0})
        _RUNS[settings_key] = run_loop("TwoLinkArm", "RiseController_n2", 2, settings)
    return _RUNS[settings_key]


def last_5s(t, x):
    return float(np.max(np.abs(x[t >= 15.0 - 1e-9])))


def test_rise_n2_tracks_the_arms_reference_below_1e_3_rad(figure):
    t, q, e, _ = arm("rise")
    # e is the tracking error of the default reference of RiseController_n2: q_d = (sin t,
    # 0.5 sin 2t), computed here independently.
    qd = np.column_stack([np.sin(t), 0.5 * np.sin(2.0 * t)])
    np.testing.assert_allclose(e, q - qd, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(q[0], [0.6, 0.4])
    worst = last_5s(t, e)
    figure("arm-tracking (fmpy) max |e| over the last 5 s, rad", worst)
    assert worst < 1e-3, worst
    # A real transient: the arm starts 0.6 rad and 0.4 rad off the reference.
    assert float(np.max(np.abs(e[:100]))) > 0.3


def test_pid_does_not_reach_the_bound_on_the_arm(figure):
    # The same gains with K_rho = 0 (PID): the sign term is what brings the error below 1e-3.
    t, _, e, _ = arm("pid")
    worst = last_5s(t, e)
    figure("arm PID (K_rho = 0, fmpy) max |e| over the last 5 s, rad", worst)
    assert worst > 1e-3, worst


def test_rise_cosim_runs_arm_loop_bit_for_bit_as_the_fmpy_loop(rise_cosim, fmu_dir, tmp_path):
    header, data = rise_cosim.simulate(
        fmu_dir / "ArmLoop.ssp",
        tmp_path / "arm.csv",
        "--scenario",
        "arm-tracking",
        "--columns",
        "plant.q[1],plant.q[2],controller.e[1],controller.e[2],controller.u[1],controller.u[2]",
    )
    t, q, e, u = arm("rise")
    assert header[0] == "time" and len(data) == len(t)
    np.testing.assert_array_equal(data[:, 1:3], q)
    np.testing.assert_array_equal(data[:, 3:5], e)
    np.testing.assert_array_equal(data[:, 5:7], u)


def test_chain6_rise_stabilises_six_pendulums(figure):
    t, q, e, u = run_loop("PendulumChain_n6", "RiseController_n6", 6, CHAIN6_RISE)
    np.testing.assert_array_equal(e, q)  # stabilisation: q_d = 0
    worst = last_5s(t, q)
    figure("chain6-rise (fmpy) max |q| over the last 5 s, rad", worst)
    assert worst < CHAIN6_BOUND, worst
    assert float(np.max(np.abs(q[0]))) >= 0.6
    assert np.all(np.isfinite(u))


# chain6-rise reaches 5.88e-5 rad (measured; the paper's three pendulums under fig2-rise reach
# 5.90e-5): RISE holds six pendulums as well as three, within 1e-4 rad.
CHAIN6_BOUND = 1e-4
