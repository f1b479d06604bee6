"""The closed loop PendulumPlant <-> RiseController with fmpy's FMU2Slave, on the FMUs that
the rise_fmu wheel carries (the README's example; tests/python_pkg/test_fmpy.py runs it and
finds rise_fmu.simulate's numbers, bit for bit).

At every communication point t_k = k*h: plant q, qdot -> controller q, qdot; controller u
-> plant u (the controller's u has direct feedthrough, the plant's q has none); record;
both fmi2DoStep(t_k, t_{k+1} - t_k).
"""

import shutil

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import rise_fmu


def open_slave(name, instance):
    path = rise_fmu.fmu_path(name)
    md = read_model_description(path)
    unzipdir = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
    fmu.instantiate()
    return fmu, {v.name: v for v in md.modelVariables}, unzipdir


def closed_loop(stop_time=20.0, step=1e-3, scenario_settings=None):
    plant, pv, pdir = open_slave("PendulumPlant", "plant")
    ctrl, cv, cdir = open_slave("RiseController", "controller")
    t = np.arange(int(round(stop_time / step)) + 1) * step
    try:
        for fmu in (plant, ctrl):
            fmu.setupExperiment(startTime=0.0, stopTime=float(t[-1]))
        for name, value in (scenario_settings or {}).items():
            v = cv[name]
            if v.type == "Enumeration":  # by item name, e.g. law = "SlidingMode"
                value = next(int(i.value) for i in v.declaredType.items if i.name == value)
                ctrl.setInteger([v.valueReference], [value])
            else:
                ctrl.setReal([v.valueReference], [float(value)])
        for fmu in (plant, ctrl):
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()

        meas = [pv[f"{n}[{i}]"].valueReference for n in ("q", "qdot") for i in (1, 2, 3)]
        c_in = [cv[f"{n}[{i}]"].valueReference for n in ("q", "qdot") for i in (1, 2, 3)]
        c_u = [cv[f"u[{i}]"].valueReference for i in (1, 2, 3)]
        p_u = [pv[f"u[{i}]"].valueReference for i in (1, 2, 3)]
        q = np.empty((len(t), 3))
        u = np.empty((len(t), 3))

        def exchange(k):
            y = plant.getReal(meas)
            ctrl.setReal(c_in, y)
            uk = ctrl.getReal(c_u)
            plant.setReal(p_u, uk)
            q[k], u[k] = y[:3], uk

        exchange(0)
        for k in range(len(t) - 1):
            h = float(t[k + 1]) - float(t[k])
            plant.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=h)
            ctrl.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=h)
            exchange(k + 1)
    finally:
        for fmu in (plant, ctrl):
            fmu.terminate()
            fmu.freeInstance()
        shutil.rmtree(pdir, ignore_errors=True)
        shutil.rmtree(cdir, ignore_errors=True)
    out = {"time": t}
    for i in (1, 2, 3):
        out[f"plant.q[{i}]"] = q[:, i - 1]
        out[f"controller.u[{i}]"] = u[:, i - 1]
    return out


if __name__ == "__main__":
    r = closed_loop(scenario_settings={"reference": "sinusoid", "law": "RISE"})
    print("q(20 s) =", [r[f"plant.q[{i}]"][-1] for i in (1, 2, 3)])
