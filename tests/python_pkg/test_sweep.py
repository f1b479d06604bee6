"""rise_fmu.sweep against `rise-cosim sweep`: locally, sharded, and on a Dask LocalCluster
of two worker processes, one of which is killed mid-sweep."""

from __future__ import annotations

import os
import signal
import threading
import time

import pandas as pd
import pytest

import rise_fmu
from conftest import assert_frame_is_cli_table, assert_frames_identical, run_cli

# 2 laws x 5 samples; a normal draw of m[2] with a large spread makes some runs refused
# (a negative mass), and the runs last past 10 s so that every one of the five figures is
# there. 2 ms steps keep it short.
SPEC = """\
system = "{ssp}"
scenario = "fig2-rise"
stop_time = 10.5
step = 2e-3
samples = 5
seed = 18

[set]
"controller.K_rho[3]" = 60

[grid]
"controller.law" = ["RISE", "SlidingMode"]

[sample]
"plant.m[1]" = {{ uniform = [0.09, 0.11] }}
"plant.m[2]" = {{ normal = [0.1, 0.08] }}
"plant.k_L" = {{ scale = [0.9, 1.1] }}
"""

SPEC_DICT = {
    "scenario": "fig2-rise",
    "stop_time": 10.5,
    "step": 2e-3,
    "samples": 5,
    "seed": 18,
    "set": {"controller.K_rho[3]": 60},
    "grid": {"controller.law": ["RISE", "SlidingMode"]},
    "sample": {
        "plant.m[1]": {"uniform": [0.09, 0.11]},
        "plant.m[2]": {"normal": [0.1, 0.08]},
        "plant.k_L": {"scale": [0.9, 1.1]},
    },
}


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.toml"
    path.write_text(SPEC.format(ssp=rise_fmu.ssp_path()))
    return path


@pytest.fixture(scope="module")
def cli_table(cli, spec):
    out = spec.parent / "runs.csv"
    run_cli(cli, "sweep", spec, "-o", out, "--jobs", "2", "-q")
    return out


@pytest.fixture(scope="module")
def local(spec):
    return rise_fmu.sweep(spec, jobs=2)


def test_local_sweep_equals_the_cli(local, cli_table):
    assert_frame_is_cli_table(local, cli_table)
    assert list(local.columns) == [
        "run", "grid", "sample", "status", "error", "controller.law", "controller.K_rho[3]",
        "plant.m[1]", "plant.m[2]", "plant.k_L", "max_abs_e_last5s", "rms_e", "rms_e_last5s",
        "max_abs_u_plus_d_last5s", "tv_u_per_s",
    ]
    statuses = set(local["status"])
    assert statuses == {"ok", "refused"}, statuses
    refused = local[local["status"] == "refused"]
    assert (refused["plant.m[2]"] <= 0).all()
    assert refused["error"].str.contains("m\\[2\\]").all()
    assert local.loc[local["status"] == "refused", "rms_e"].isna().all()
    assert local.loc[local["status"] == "ok", "tv_u_per_s"].notna().all()
    assert local["run"].tolist() == list(range(10))


def test_jobs_and_a_dict_spec_give_the_same_table(local):
    assert_frames_identical(rise_fmu.sweep(SPEC_DICT, jobs=1), local)


def test_shards_are_the_clis_and_concatenate_to_the_sweep(cli, spec, local):
    parts = []
    for k in (1, 2, 3):
        out = spec.parent / f"shard{k}.csv"
        run_cli(cli, "sweep", spec, "-o", out, "--shard", f"{k}/3", "-q")
        part = rise_fmu.sweep(spec, shard=f"{k}/3" if k != 2 else (2, 3))
        assert_frame_is_cli_table(part, out)
        parts.append(part)
    merged = pd.concat(parts).sort_values("run").reset_index(drop=True)
    assert_frames_identical(merged, local)


def test_a_spec_with_the_tuners_table_is_swept_as_by_the_cli(cli, spec, local):
    """`rise-cosim tune`'s `[tune]` table (examples/tune-*.toml) is ignored by both sweeps,
    so one spec file serves the tuner, the CLI's sweep and rise_fmu.sweep."""
    tuned = spec.parent / "with-tune.toml"
    tuned.write_text(
        spec.read_text() + "\n[tune]\nbudget = 12\n\n[tune.bounds]\nalpha = [1, 50]\n"
    )
    out = spec.parent / "with-tune.csv"
    run_cli(cli, "sweep", tuned, "-o", out, "--jobs", "2", "-q")
    df = rise_fmu.sweep(tuned, jobs=2)
    assert_frame_is_cli_table(df, out)
    assert_frames_identical(df, local)


@pytest.mark.parametrize("chunk_size", [None, 3])
def test_dask_sweep_equals_the_local_one(dask_client, spec, local, cli_table, chunk_size):
    df = rise_fmu.sweep(spec, client=dask_client, chunk_size=chunk_size)
    assert_frames_identical(df, local)
    assert_frame_is_cli_table(df, cli_table)


def test_dask_sweep_of_a_dict_spec_and_a_shard(dask_client, local):
    df = rise_fmu.sweep(SPEC_DICT, client=dask_client, shard="2/2", chunk_size=2)
    assert_frames_identical(df, local[local["run"] % 2 == 1].reset_index(drop=True))


def test_the_workers_load_their_own_bundled_fmus(dask_client):
    """The task runs in the worker processes, on their own copy of the package."""
    pids = dask_client.run(os.getpid)
    assert os.getpid() not in pids.values() and len(pids) == 2
    paths = dask_client.run(rise_fmu.ssp_path)
    assert set(paths.values()) == {rise_fmu.ssp_path()}


def test_a_worker_killed_mid_sweep(dask_client, tmp_path):
    """16 chunks of one 20 s run each on two workers; one worker is killed (SIGKILL) while it
    runs a chunk. The nanny restarts it, Dask reruns the lost chunks, the table is whole and
    equal to the local sweep."""
    spec = tmp_path / "kill.toml"
    spec.write_text(
        f'system = "{rise_fmu.ssp_path()}"\nscenario = "fig4-tracking"\nstop_time = 20.0\n'
        'samples = 16\n[sample]\n"plant.m[1]" = { uniform = [0.09, 0.11] }\n'
    )
    before = dask_client.run(os.getpid)
    out: dict = {}

    def run():
        try:
            out["df"] = rise_fmu.sweep(spec, client=dask_client, chunk_size=1)
        except BaseException as e:  # reported below
            out["error"] = e

    t = threading.Thread(target=run)
    t.start()
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        busy = [w for w, tasks in dask_client.processing().items()
                if any(str(k).startswith("rise_fmu-sweep-chunk-") for k in tasks)]
        if busy and t.is_alive():
            victim = busy[0]
        else:
            time.sleep(0.05)
    assert victim is not None, "no chunk was seen running"
    os.kill(before[victim], signal.SIGKILL)
    killed_at = time.monotonic()
    t.join(timeout=300)
    assert not t.is_alive()
    assert "error" not in out, out.get("error")
    df = out["df"]
    assert df["run"].tolist() == list(range(16))
    assert (df["status"] == "ok").all()
    assert_frames_identical(df, rise_fmu.sweep(spec, jobs=2))
    # The victim really died: its process is gone, and a new worker took its place.
    deadline = killed_at + 60
    while len(dask_client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    after = dask_client.run(os.getpid)
    assert before[victim] not in after.values()


# The interface and the tolerance reach the engine as the command line's --interface and
# --tolerance: the bundled loop with its plant in Model Exchange (integrated by the engine),
# and an FMI 3.0 archive alone in Model Exchange. Short runs: 0.3 s in 10 ms steps, long
# enough for the integrator's tolerance to change its steps (the default, the FMUs' 1e-10,
# against 1e-5).
ME_SPEC = """\
system = "{system}"
{scenario}stop_time = 0.3
step = 0.01
samples = 2
seed = 3

[sample]
"{plant}.m[1]" = {{ uniform = [0.09, 0.11] }}

[metrics]
final_q1 = "final({plant}.q[1])"
final_qdot2 = "final({plant}.qdot[2])"
"""


@pytest.mark.parametrize(
    "case",
    ["loop-plant-me", "fmi3-plant-me"],
)
def test_interface_and_tolerance_are_the_clis(cli, tmp_path, dask_client, case):
    if case == "loop-plant-me":
        system, plant, scenario = rise_fmu.ssp_path(), "plant", 'scenario = "fig4-tracking"\n'
        interface, flag = {"plant": "me"}, "plant=me"
    else:
        system, plant, scenario = rise_fmu.fmu_path("PendulumPlant", fmi_version=3), "PendulumPlant", ""
        interface, flag = "me", "me"
    spec = tmp_path / "me.toml"
    spec.write_text(ME_SPEC.format(system=system, plant=plant, scenario=scenario))
    tables = {}
    for tol in (None, 1e-5):
        out = tmp_path / f"runs-{tol}.csv"
        args = ["sweep", spec, "-o", out, "-q", "--interface", flag]
        if tol is not None:
            args += ["--tolerance", repr(tol)]
        run_cli(cli, *args)
        df = rise_fmu.sweep(spec, jobs=2, interface=interface, tolerance=tol)
        assert (df["status"] == "ok").all(), df["error"].tolist()
        assert_frame_is_cli_table(df, out)
        tables[tol] = df
    # The tolerance is the Model Exchange integrator's: the runs differ (a little) with it.
    assert not tables[None]["final_qdot2"].equals(tables[1e-5]["final_qdot2"])
    assert (tables[None]["final_q1"] - tables[1e-5]["final_q1"]).abs().max() < 1e-6
    # On the cluster, each worker's masters get the same interface and tolerance.
    df = rise_fmu.sweep(spec, client=dask_client, chunk_size=1, interface=interface, tolerance=1e-5)
    assert_frames_identical(df, tables[1e-5])


def test_interface_and_tolerance_refusals():
    with pytest.raises(rise_fmu.SettingError, match="no component `plnat`; did you mean `plant`"):
        rise_fmu.sweep({"samples": 1}, interface={"plnat": "me"})
    with pytest.raises(rise_fmu.SettingError, match="tolerance must be a positive number"):
        rise_fmu.sweep({"samples": 1}, tolerance=-1.0)
    with pytest.raises(rise_fmu.SettingError, match="interface \"xe\""):
        rise_fmu.sweep({"samples": 1}, interface="xe")
