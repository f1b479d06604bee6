"""rise_fmu.sweep: many runs of one system, on local threads or on a Dask cluster."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, List, Mapping, Optional, Sequence, Tuple, Union

from . import _native
from ._native import SpecError

if TYPE_CHECKING:  # pragma: no cover
    import pandas

__all__ = ["SpecError", "sweep"]

#: Chunks per worker thread when a Dask client runs the sweep and no chunk_size is given:
#: enough for the scheduler to balance uneven runs and to lose little when a worker dies,
#: few enough that each task's start-up (loading the system, a few ms) is negligible.
CHUNKS_PER_THREAD = 4

#: Retries of a chunk whose task raised (Dask's ``retries``); a worker that dies is handled
#: by the scheduler, which reschedules its tasks (``distributed.scheduler.allowed-failures``).
RETRIES = 3

_BUNDLED = "bundled"


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError(
            "rise_fmu.sweep returns a pandas DataFrame: install the extra, "
            "pip install 'rise_fmu[dask]' (pandas, dask, distributed)"
        ) from None
    return pandas


def _spec_source(spec: Union[str, "os.PathLike[str]", Mapping[str, Any]]) -> Tuple[str, str]:
    """(TOML text, absolute file name) of a spec given as a path or a dict."""
    if isinstance(spec, Mapping):
        from . import ssp_path

        d = dict(spec)
        if "system" not in d:
            d["system"] = ssp_path()
        text = _native.spec_toml(d)
        return text, str(Path.cwd() / "<dict>")
    path = Path(os.fspath(spec)).absolute()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        err = SpecError(f"cannot read {path}: {e.strerror or e}")
        err.exit_code = 3
        raise err from None
    return text, str(path)


def _shard_text(shard: Union[str, Sequence[int], None]) -> Optional[str]:
    if shard is None or isinstance(shard, str):
        return shard
    k, n = shard
    return f"{int(k)}/{int(n)}"


def _frame(columns: List[Tuple[str, str, list]]) -> "pandas.DataFrame":
    """The columns sweep_run returns as a DataFrame with fixed dtypes (int64, float64, bool,
    str), so that frames of chunks concatenate to the frame of the whole sweep."""
    import numpy as np

    pd = _pandas()
    data = {}
    for name, kind, values in columns:
        if kind == "int":
            data[name] = np.array(values, dtype=np.int64)
        elif kind == "float":
            data[name] = np.array(values, dtype=np.float64)
        elif kind == "bool":
            data[name] = np.array(values, dtype=bool)
        else:
            data[name] = pd.Series(values, dtype=_str_dtype(pd))
    return pd.DataFrame(data)


def _str_dtype(pd: Any) -> Any:
    # pandas >= 3 has a default string dtype ("str"); older pandas keeps text as object.
    try:
        return pd.StringDtype(na_value=float("nan"))
    except TypeError:  # pragma: no cover - pandas < 2.1
        return object


def _run_chunk(
    text: str,
    file: str,
    system: Optional[str],
    ids: List[int],
    jobs: int,
    interfaces: Sequence[str] = (),
    tolerance: Optional[float] = None,
):
    """One Dask task: runs `ids` in this (worker) process with the engine and returns their
    frame. ``system == "bundled"`` means this process's own bundled ClosedLoop.ssp."""
    if system == _BUNDLED:
        from . import ssp_path

        system = ssp_path()
    return _frame(_native.sweep_run(text, file, ids, jobs, system, list(interfaces), tolerance))


def _cores() -> int:
    """The cores this process may run on (as the command line's default --jobs)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def sweep(
    spec: Union[str, "os.PathLike[str]", Mapping[str, Any]],
    *,
    jobs: Optional[int] = None,
    shard: Union[str, Sequence[int], None] = None,
    client: Any = None,
    chunk_size: Optional[int] = None,
    interface: Optional[Union[str, Mapping[str, str]]] = None,
    tolerance: Optional[float] = None,
) -> "pandas.DataFrame":
    """Run a sweep, as ``rise-cosim sweep``, and return its table as a pandas DataFrame.

    Parameters
    ----------
    spec:
        The path of a spec (TOML, design contract §7; paths in it are relative to its
        folder), or a dict of the same structure, e.g. ::

            {"scenario": "fig2-rise", "stop_time": 2.0, "samples": 20, "seed": 7,
             "grid": {"controller.law": ["RISE", "SlidingMode"]},
             "sample": {"plant.m[1]": {"uniform": [0.09, 0.11]}}}

        A dict without ``system`` runs the bundled ClosedLoop.ssp; its other paths are
        relative to the current folder. Grid axes vary in the dict's order, the last fastest.
    jobs:
        Local worker threads (default: the number of cores). With a client: threads per
        Dask task (default 1; each worker thread of the cluster runs one task at a time).
    shard:
        ``"K/N"`` or ``(K, N)``: only the runs r with r mod N = K - 1, as ``--shard K/N``.
    client:
        A ``dask.distributed.Client``: the runs are cut into chunks of ``chunk_size`` ids,
        each one Dask task that calls the engine in the worker's process (which loads its
        own bundled FMUs: only the spec and the ids travel; a spec's other files must be at
        the same path on every worker). A task that fails is retried (``retries=3``); a
        worker that dies mid-sweep has its chunks rescheduled by Dask. The frames come back
        in run order: the table equals the local one and the command line's.
    chunk_size:
        Runs per Dask task. Default: the runs spread over 4 chunks per worker thread.
    interface:
        The FMI interface of FMUs that offer both, as :func:`rise_fmu.simulate`'s and
        ``rise-cosim sweep --interface``: ``"cs"`` or ``"me"`` for every component, or
        ``{"plant": "me"}`` per instance. Default: Co-Simulation where offered. Checked
        against the system before the first run.
    tolerance:
        Passed to every FMU's fmi2SetupExperiment (fmi3EnterInitializationMode), and the
        Model Exchange integrator's tolerance, as ``rise-cosim sweep --tolerance``.
        Default: each FMU's DefaultExperiment tolerance.

    Returns
    -------
    pandas.DataFrame
        One row per run, in run order, with the command line's columns: ``run``,
        ``grid``, ``sample`` (int64), ``status`` (``ok``, ``refused``, ``failed``),
        ``error`` (the FMU's message, empty when ok), then every grid, set and sampled
        variable (the values set: float64 for Real, int64 for Integer, bool, enumeration
        items by name), then the metrics (float64, NaN where the table's cell is empty):
        by default the paper's five, as :func:`rise_fmu.report` computes them. A run that
        fails never stops the sweep.

    Raises
    ------
    SpecError
        A spec that cannot be used (naming its file and line, with suggestions).
    LoadError, SettingError
        A system that cannot be loaded, a bad shard, an interface the system's FMUs do not
        offer or naming no component, a tolerance that is not a positive number.
    KeyboardInterrupt
        Ctrl-C: the local sweep stops after the runs in flight; a Dask sweep cancels its
        tasks.

    pandas comes with the extra ``rise_fmu[dask]`` (pandas, dask, distributed).
    """
    pd = _pandas()
    text, file = _spec_source(spec)
    shard_text = _shard_text(shard)
    if jobs is not None and (not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be a positive int, not {jobs!r}")
    if chunk_size is not None and (not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size must be a positive int, not {chunk_size!r}")
    from . import _interfaces, _time

    interfaces = _interfaces(interface)
    tol = _time("tolerance", tolerance)
    try:
        system, _runs, ids, columns = _native.sweep_describe(text, file, shard_text, interfaces, tol)
    except SpecError as e:
        if isinstance(spec, Mapping):
            e.spec_toml = text
        raise
    if client is None:
        return _frame(_native.sweep_run(text, file, ids, jobs or _cores(), None, interfaces, tol))

    from . import ssp_path

    worker_system = _BUNDLED if _same_file(system, ssp_path()) else None
    if not ids:
        return _frame([(name, kind, []) for name, kind in columns])
    if chunk_size is None:
        threads = sum(client.nthreads().values()) or 1
        chunk_size = max(1, math.ceil(len(ids) / (CHUNKS_PER_THREAD * threads)))
    chunks = [ids[i : i + chunk_size] for i in range(0, len(ids), chunk_size)]
    futures = [
        client.submit(
            _run_chunk,
            text,
            file,
            worker_system,
            chunk,
            jobs or 1,
            interfaces,
            tol,
            retries=RETRIES,
            pure=False,
            key=f"rise_fmu-sweep-chunk-{i}-{os.urandom(6).hex()}",
        )
        for i, chunk in enumerate(chunks)
    ]
    try:
        frames = client.gather(futures)
    except BaseException:
        client.cancel(futures)
        raise
    return pd.concat(frames, ignore_index=True)
