"""Runs per second of the anchor users have: fmpy's FMU2Slave loop (bench_python.py's tight
loop, the Rust floor's FMI calls) of fig4-tracking, 20 s at 1 ms, under
concurrent.futures.ProcessPoolExecutor with N workers (each worker extracts the FMUs once).

Prints `RESULT|fmpy-pool|N|runs|wall_s|runs_per_s` per N.

Usage: .venv/bin/python scripts/bench_sweep_fmpy.py [--runs R] [--jobs 1,2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

_DIRS: dict = {}
_FMUS: tuple = ()


def _init(plant_fmu: str, ctrl_fmu: str) -> None:
    import fmpy

    global _DIRS, _FMUS
    tmp = tempfile.mkdtemp(prefix="bench-sweep-fmpy-")
    _DIRS = {
        "plant": fmpy.extract(plant_fmu, unzipdir=os.path.join(tmp, "plant")),
        "controller": fmpy.extract(ctrl_fmu, unzipdir=os.path.join(tmp, "controller")),
    }
    _FMUS = (plant_fmu, ctrl_fmu)


def _run(_: int) -> float:
    from bench_python import fmpy_tight

    return fmpy_tight(_FMUS[0], _FMUS[1], 20_000, 20.0, _DIRS)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--jobs", default="1,2")
    ap.add_argument("--fmu-dir", default=str(ROOT / "target" / "fmu"))
    a = ap.parse_args()
    fmu_dir = pathlib.Path(a.fmu_dir)
    plant, ctrl = str(fmu_dir / "PendulumPlant.fmu"), str(fmu_dir / "RiseController.fmu")
    for jobs in [int(j) for j in a.jobs.split(",")]:
        started = time.perf_counter()
        with concurrent.futures.ProcessPoolExecutor(
            max_workers=jobs, initializer=_init, initargs=(plant, ctrl)
        ) as pool:
            for _ in pool.map(_run, range(a.runs)):
                pass
        wall = time.perf_counter() - started
        print(f"RESULT|fmpy-pool|{jobs}|{a.runs}|{wall:.3f}|{a.runs / wall:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
