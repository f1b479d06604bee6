"""The GIL is released while Rust runs; Ctrl-C stops a long run or sweep."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import rise_fmu

SPEC = {"scenario": "fig2-rise", "stop_time": 20.0, "samples": 80,
        "sample": {"plant.m[1]": {"uniform": [0.09, 0.11]}}}


def test_python_runs_while_a_sweep_runs():
    """While a sweep runs in one thread, the main thread keeps executing bytecode: the
    longest pause between its iterations is a small part of the sweep's time (with the GIL
    held, the main thread would wait for the whole sweep). Holds on one core too."""
    done = threading.Event()
    elapsed = {}

    def work():
        t0 = time.perf_counter()
        rise_fmu.sweep(SPEC, jobs=1)
        elapsed["sweep"] = time.perf_counter() - t0
        done.set()

    t = threading.Thread(target=work)
    t.start()
    gaps, last, ticks = [], time.perf_counter(), 0
    while not done.is_set():
        now = time.perf_counter()
        gaps.append(now - last)
        last, ticks = now, ticks + 1
        time.sleep(0.001)
    t.join()
    assert elapsed["sweep"] > 0.3, elapsed
    assert ticks > 20
    assert max(gaps) < 0.25 * elapsed["sweep"], (max(gaps), elapsed["sweep"])


def test_two_threads_run_two_sweeps_at_once():
    """Two threads run the same sweep at once while the main thread ticks; d is the time
    of the two sweeps one after the other, W their wall time in two threads.

    On any machine: neither sweep holds the GIL, so the main thread's longest pause stays a
    small part of one sweep's time (with the GIL held it would wait out a whole sweep).

    W / d is about 0.5 on two free cores and 1.0 if the GIL serialised them; a machine
    shared with other work moves it towards 1. So it is asserted (< 0.85) when the
    concurrent phase had two cores (the process's CPU time >= 1.6 W), and printed always.
    """
    def one():
        rise_fmu.sweep(SPEC, jobs=1)

    t0 = time.perf_counter()
    one()
    one()
    serial = time.perf_counter() - t0

    threads = [threading.Thread(target=one) for _ in range(2)]
    start, cpu0 = time.perf_counter(), time.process_time()
    for t in threads:
        t.start()
    gaps, last = [], time.perf_counter()
    while any(t.is_alive() for t in threads):
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
        time.sleep(0.001)
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu0
    print(f"two sweeps: one after the other {serial:.2f} s; in two threads {wall:.2f} s "
          f"(ratio {wall / serial:.2f}; CPU {cpu / wall:.2f} x wall; longest pause of the "
          f"main thread {max(gaps) * 1e3:.0f} ms)")
    assert max(gaps) < 0.25 * serial / 2, (max(gaps), serial)
    if cpu >= 1.6 * wall:
        assert wall / serial < 0.85, (wall, serial)


CHILD = """
import sys, time, rise_fmu
what = sys.argv[1]
print("started", flush=True)
t0 = time.perf_counter()
try:
    if what == "simulate":
        rise_fmu.simulate(stop_time=4000.0, columns=["plant.q[1]"])
    else:
        rise_fmu.sweep({{"stop_time": 20.0, "samples": 2000}}, jobs=2)
except KeyboardInterrupt:
    print(f"interrupted after {{time.perf_counter() - t0:.3f}}", flush=True)
    sys.exit(7)
print("finished", flush=True)
"""


@pytest.mark.parametrize("what", ["simulate", "sweep"])
def test_ctrl_c_stops_a_long_run(what):
    """SIGINT, as Ctrl-C sends it, ends a run of 4e6 steps (or a sweep of 2000 runs,
    minutes of work in all) with KeyboardInterrupt, well before its end."""
    p = subprocess.Popen([sys.executable, "-c", CHILD.format(), what], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    waited = time.perf_counter() - sent
    # Exit code 7 is the KeyboardInterrupt handler: the run was stopped, not finished (it
    # would take minutes). How fast it stopped is shown, not asserted to the second: the
    # bound below only says "well before the end", whatever the machine's load.
    assert p.returncode == 7, (out, err)
    assert "interrupted after" in out
    print(f"stopped {waited:.3f} s after SIGINT")
    assert waited < 30.0, waited
