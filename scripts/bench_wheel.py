"""Benchmark of the rise_fmu wheel (issue 13, item 6), each figure measured in one run:

1. per-run overhead of rise_fmu.simulate against one `rise-cosim simulate` process (a full
   fig4-tracking run, and a 1-step run that is nearly all fixed cost);
2. a sweep of N runs (fig4-tracking, 20 s at 1 ms, plant.m[1] drawn) on a 2-worker Dask
   LocalCluster (processes, one thread each) against the local sweep on 2 threads, on the
   same cores, interleaved;
3. the same sweep's runs as fmpy FMU2Slave loops on the same cluster, the way fmpy's
   parameter-variation example does it (one task per chunk of samples, each worker
   extracting the FMUs once and instantiating per run).

Run with the venv of scripts/test-wheel.sh:
    .venv-wheel/bin/python scripts/bench_wheel.py [--runs 1000] [--fmpy-runs 1000]
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings


def timed(f, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return out


def spec(runs):
    return {
        "scenario": "fig4-tracking",
        "samples": runs,
        "seed": 1,
        "sample": {"plant.m[1]": {"uniform": [0.09, 0.11]}},
    }


def fmpy_chunk(masses):
    """fmpy's way: FMU2Slave, the FMUs extracted once per task, one instance pair per run;
    the closed loop of tests/python/cosim_loop.py with ctypes arrays. Returns q[1](20 s)."""
    import rise_fmu
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def load(name):
        path = rise_fmu.fmu_path(name)
        md = read_model_description(path)
        return md, extract(path)

    (pmd, pdir), (cmd, cdir) = load("PendulumPlant"), load("RiseController")
    pv = {v.name: v.valueReference for v in pmd.modelVariables}
    cv = {v.name: v.valueReference for v in cmd.modelVariables}
    arr = lambda refs: (ctypes.c_uint32 * len(refs))(*refs)  # noqa: E731
    p_meas = arr([pv[f"{n}[{i}]"] for n in ("q", "qdot") for i in (1, 2, 3)])
    c_meas = arr([cv[f"{n}[{i}]"] for n in ("q", "qdot") for i in (1, 2, 3)])
    c_u = arr([cv[f"u[{i}]"] for i in (1, 2, 3)])
    p_u = arr([pv[f"u[{i}]"] for i in (1, 2, 3)])
    meas, u = (ctypes.c_double * 6)(), (ctypes.c_double * 3)()
    n, h = 20000, 1e-3
    out = []
    try:
        for m1 in masses:
            plant = FMU2Slave(guid=pmd.guid, unzipDirectory=pdir,
                              modelIdentifier="PendulumPlant", instanceName="plant")
            ctrl = FMU2Slave(guid=cmd.guid, unzipDirectory=cdir,
                             modelIdentifier="RiseController", instanceName="controller")
            plant.instantiate()
            ctrl.instantiate()
            for f in (plant, ctrl):
                f.setupExperiment(startTime=0.0, stopTime=20.0)
            plant.setReal([pv["m[1]"]], [m1])
            for f in (plant, ctrl):
                f.enterInitializationMode()
                f.exitInitializationMode()
            pc, cc = plant.component, ctrl.component
            for k in range(n + 1):
                plant.fmi2GetReal(pc, p_meas, 6, meas)
                ctrl.fmi2SetReal(cc, c_meas, 6, meas)
                ctrl.fmi2GetReal(cc, c_u, 3, u)
                plant.fmi2SetReal(pc, p_u, 3, u)
                if k < n:
                    t = k * h
                    plant.fmi2DoStep(pc, t, (k + 1) * h - t, 1)
                    ctrl.fmi2DoStep(cc, t, (k + 1) * h - t, 1)
            out.append(meas[0])
            for f in (plant, ctrl):
                f.terminate()
                f.freeInstance()
    finally:
        shutil.rmtree(pdir, ignore_errors=True)
        shutil.rmtree(cdir, ignore_errors=True)
    return out


def cpu_chunk(text, file, system, ids, jobs):
    """rise_fmu's Dask task, with the worker process's CPU time it took."""
    from rise_fmu import _sweep

    c0 = time.process_time()
    df = _sweep._run_chunk(text, file, system, ids, jobs)
    return df, time.process_time() - c0


def fmpy_cpu_chunk(masses):
    c0 = time.process_time()
    q = fmpy_chunk(masses)
    return q, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--fmpy-runs", type=int, default=1000)
    ap.add_argument("--cli", default=os.environ.get("RISE_COSIM", "target/release/rise-cosim"))
    a = ap.parse_args()

    import rise_fmu
    from dask.distributed import Client, LocalCluster

    warnings.simplefilter("ignore", rise_fmu.FmuWarning)
    load_before = os.getloadavg()
    rows = []
    tmp = tempfile.mkdtemp()
    csv = os.path.join(tmp, "r.csv")
    ssp = rise_fmu.ssp_path()

    # 1. Per-run overhead.
    def cli(*extra):
        subprocess.run([a.cli, "simulate", ssp, "--scenario", "fig4-tracking", "-o", csv, "-q",
                        *extra], check=True)

    for label, extra, kwargs, repeat in [
        ("fig4-tracking, 20 000 steps, every column", (), {}, 7),
        ("1 step (fixed cost)", ("--stop-time", "0.001"), {"stop_time": 0.001}, 15),
    ]:
        cli(*extra)
        rise_fmu.simulate(scenario="fig4-tracking", **kwargs)
        c, p = [], []
        for _ in range(repeat):  # interleaved
            c += timed(lambda: cli(*extra), 1)
            p += timed(lambda: rise_fmu.simulate(scenario="fig4-tracking", **kwargs), 1)
        rows.append((f"{label}: `rise-cosim simulate` process (CSV)", min(c), statistics.median(c), None))
        rows.append((f"{label}: `rise_fmu.simulate` (numpy arrays)", min(p), statistics.median(p), None))

    # 2. Dask against local, same cores.
    s = spec(a.runs)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        rise_fmu.sweep(spec(8), client=client)  # the workers import rise_fmu
        local, dask, local_cpu, dask_cpu = [], [], [], []
        ref = None
        from rise_fmu import _native, _sweep

        text, file = _sweep._spec_source(s)
        _, _, ids, _ = _native.sweep_describe(text, file, None)
        chunk = max(1, -(-len(ids) // (_sweep.CHUNKS_PER_THREAD * 2)))
        for _ in range(2):
            c0 = time.process_time()
            local.append(timed(lambda: rise_fmu.sweep(s, jobs=2), 1)[0])
            local_cpu.append(time.process_time() - c0)
            t0 = time.perf_counter()
            df = rise_fmu.sweep(s, client=client)
            dask.append(time.perf_counter() - t0)
            ref = df if ref is None else ref
            # The same chunks once more, as tasks that report their worker's CPU time.
            futs = [client.submit(cpu_chunk, text, file, "bundled", ids[i : i + chunk], 1,
                                  pure=False) for i in range(0, len(ids), chunk)]
            dask_cpu.append(sum(c for _, c in client.gather(futs)))
        assert ref.equals(rise_fmu.sweep(spec(a.runs), jobs=2))
        rows.append((f"sweep of {a.runs} runs, local, 2 threads", min(local),
                     statistics.median(local), min(local_cpu)))
        rows.append((f"sweep of {a.runs} runs, Dask LocalCluster 2 workers x 1 thread",
                     min(dask), statistics.median(dask), min(dask_cpu)))

        # 3. fmpy FMU2Slave loops on the same cluster.
        masses = ref["plant.m[1]"].tolist()[: a.fmpy_runs]
        chunk = max(1, len(masses) // 8)
        parts = [masses[i : i + chunk] for i in range(0, len(masses), chunk)]
        client.submit(fmpy_chunk, masses[:1], pure=False).result()  # warm-up
        t0 = time.perf_counter()
        got = client.gather([client.submit(fmpy_cpu_chunk, p, pure=False) for p in parts])
        fm = time.perf_counter() - t0
        q1 = sum((q for q, _ in got), [])
        rows.append((f"{len(masses)} runs as fmpy FMU2Slave loops, same Dask cluster", fm, fm,
                     sum(c for _, c in got)))
        ours = ref["plant.m[1]"].tolist()[: len(masses)]
        check = rise_fmu.simulate(scenario="fig4-tracking", set={"plant.m[1]": ours[0]},
                                  columns=["plant.q[1]"])["plant.q[1]"][-1]
        same = check == q1[0]

    shutil.rmtree(tmp, ignore_errors=True)
    print(f"python {sys.version.split()[0]}, rise_fmu from {os.path.dirname(rise_fmu.__file__)}, "
          f"{os.cpu_count()} CPUs, load average (1, 5, 15 min) before {load_before}, after "
          f"{os.getloadavg()}")
    print()
    print("| what | min wall s | median wall s | CPU s (min) |")
    print("|---|---:|---:|---:|")
    for label, lo, med, cpu in rows:
        print(f"| {label} | {lo:.3f} | {med:.3f} | {'' if cpu is None else f'{cpu:.1f}'} |")
    print()
    print(f"Dask / local (min wall): {min(dask) / min(local):.2f}, CPU: "
          f"{min(dask_cpu) / min(local_cpu):.2f}; fmpy on Dask per run: "
          f"{fm / len(masses) * 1e3:.1f} ms against rise_fmu on Dask {min(dask) / a.runs * 1e3:.2f} ms "
          f"({fm / len(masses) / (min(dask) / a.runs):.0f}x); fmpy q[1](20 s) of run 0 = "
          f"rise_fmu.simulate's bit for bit: {same}")


if __name__ == "__main__":
    main()
