"""Fixtures of the tests of the installed rise_fmu wheel (scripts/test-wheel.sh).

These tests import rise_fmu from the fresh venv the wheel was installed into, never from the
source tree, and compare it with the rise-cosim command line: RISE_COSIM names the binary
(default: <target>/release/rise-cosim, target = CARGO_TARGET_DIR or ./target).
"""

from __future__ import annotations

import csv
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


def _cli_path() -> pathlib.Path:
    if "RISE_COSIM" in os.environ:
        return pathlib.Path(os.environ["RISE_COSIM"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "rise-cosim"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    path = _cli_path()
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: build it with cargo build --release -p rise-cosim "
            "(scripts/test-wheel.sh does)",
            pytrace=False,
        )
    return path


def run_cli(cli: pathlib.Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"rise-cosim {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def cli_error(p: subprocess.CompletedProcess) -> str:
    """The message of `rise-cosim: error: MESSAGE` on stderr (first line)."""
    for line in p.stderr.splitlines():
        if line.startswith("rise-cosim: error: "):
            return line[len("rise-cosim: error: ") :]
    raise AssertionError(f"no error line in stderr:\n{p.stderr}")


def read_csv_columns(path: pathlib.Path) -> dict[str, list[str]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[j] for r in body] for j, name in enumerate(header)}


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def assert_frame_is_cli_table(df, table: pathlib.Path) -> None:
    """Every cell of the DataFrame equals the command line's table: same columns in the same
    order, same rows in the same order, floats bit for bit (an empty cell is NaN)."""
    cells = read_csv_columns(table)
    assert list(df.columns) == list(cells), (list(df.columns), list(cells))
    assert len(df) == len(next(iter(cells.values())))
    for name, texts in cells.items():
        col = df[name]
        kind = col.dtype.kind
        if kind == "f":
            want = np.array([float(t) if t != "" else np.nan for t in texts])
            assert np.array_equal(bits(col.to_numpy()), bits(want)), name
        elif kind in "iu":
            assert col.tolist() == [int(t) for t in texts], name
        elif kind == "b":
            assert col.tolist() == [t == "true" for t in texts], name
        else:
            assert [str(x) for x in col.tolist()] == texts, name


def assert_frames_identical(a, b) -> None:
    assert list(a.columns) == list(b.columns)
    assert list(a.dtypes) == list(b.dtypes)
    assert len(a) == len(b)
    assert list(a.index) == list(b.index)
    for name in a.columns:
        if a[name].dtype.kind == "f":
            assert np.array_equal(bits(a[name].to_numpy()), bits(b[name].to_numpy())), name
        else:
            assert a[name].tolist() == b[name].tolist(), name


@pytest.fixture(scope="session")
def dask_client():
    import distributed
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()
