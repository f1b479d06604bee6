"""rise_fmu: the RISE pendulum FMUs and their co-simulation engine, for Python.

The package carries the FMUs (``PendulumPlant``, ``RiseController`` for three joints,
``RiseController_n2`` and ``RiseController_n6`` for two and six, ``PendulumChain_n2``, ``_n3``,
``_n6``, ``TwoLinkArm``, ``Dahlquist``), the closed loops as SSP 1.0 systems
(``ClosedLoop.ssp``, the paper's; ``ArmLoop.ssp``, the arm under RISE; ``Chain6Loop.ssp``, six
pendulums under RISE) and the engine of the
``rise-cosim`` command line, compiled in (Rust, through pyo3). Every number it returns is
the command line's, bit for bit:

- :func:`fmu_path`, :func:`ssp_path`: the bundled archives, for fmpy or any FMI tool;
- :func:`simulate`: one run, as ``rise-cosim simulate`` (a dict of numpy arrays);
- :func:`report`: the five figures of a run, as ``rise-cosim report --json``;
- :func:`sweep`: many runs, as ``rise-cosim sweep`` (a pandas DataFrame), on local threads
  or on a Dask cluster (``pip install rise_fmu[dask]`` for pandas, dask and distributed);
- :func:`scenarios`: the paper's four scenarios and ``arm-tracking``, ``chain6-rise``.

Errors are :class:`Error` subclasses (:class:`LoadError`, :class:`SettingError`,
:class:`SpecError`, :class:`SimulationError`) whose messages are the command line's. The
GIL is released while Rust runs, so Python threads run simulations and sweeps at the same
time; Ctrl-C stops a long run or sweep with ``KeyboardInterrupt``.
"""

from __future__ import annotations

import os
import warnings as _warnings
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import Error, LoadError, SettingError, SimulationError


def _version() -> str:
    # The installed distribution's version, which maturin takes from the Rust crate's
    # (the workspace's `version` in Cargo.toml): the same as `rise-cosim --version`.
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rise_fmu")
    except PackageNotFoundError:  # imported from a source tree that was never installed
        return "0+unknown"


__version__: str = _version()

__all__ = [
    "__version__",
    "Error",
    "FmuWarning",
    "LoadError",
    "SettingError",
    "SimulationError",
    "SpecError",
    "fmu_path",
    "report",
    "scenarios",
    "simulate",
    "ssp_path",
    "sweep",
]

_DATA = Path(__file__).resolve().parent / "data"

PathLike = Union[str, "os.PathLike[str]"]
Settings = Union[Mapping[str, Any], Iterable[str], str, None]


class FmuWarning(UserWarning):
    """A warning an FMU logged (status fmi2Warning), e.g. the controller's "no stability
    guarantee for these gains", or a note of the master (an FMU that ended the run before
    the stop time). ``rise-cosim simulate`` prints the same lines on stderr."""


def fmu_path(name: str, fmi_version: int = 2) -> str:
    """The path of a bundled FMU archive, ``<name>.fmu``.

    ``name`` is a modelIdentifier: ``"PendulumPlant"``, ``"RiseController"`` (three joints),
    ``"RiseController_n2"``, ``"RiseController_n6"``, ``"PendulumChain_n2"``,
    ``"PendulumChain_n3"``, ``"PendulumChain_n6"``, ``"TwoLinkArm"`` (and the example model
    ``"Dahlquist"``); in FMI 3 the chain is ``"PendulumChain"`` with structural parameter
    ``n``, and the controllers for 2 and 6 joints are FMI 2 only. ``fmi_version`` 2 (default) gives the FMI 2.0 archive
    (linux64 and win64 binaries), 3 the FMI 3.0 one (x86_64-linux, x86_64-windows,
    aarch64-linux); each declares Model Exchange and Co-Simulation, so fmpy and other FMI
    tools open it directly in either interface, e.g.
    ``fmpy.simulate_fmu(rise_fmu.fmu_path("PendulumPlant", fmi_version=3), stop_time=1.0)``.

    Raises :class:`LoadError` for a name that is not bundled, listing those that are, and
    for a version other than 2 or 3.
    """
    if fmi_version not in (2, 3):
        raise LoadError(f"fmi_version = {fmi_version!r}: the bundled FMUs are FMI 2 and FMI 3")
    folder = _DATA if fmi_version == 2 else _DATA / "fmi3"
    path = folder / f"{name}.fmu"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.fmu"))
        raise LoadError(
            f"no bundled FMI {fmi_version} FMU named `{name}`; the bundled FMUs are: {', '.join(known)}"
        )
    return str(path)


def ssp_path(name: str = "ClosedLoop") -> str:
    """The path of a bundled SSP 1.0 system, ``<name>.ssp``; by default ``ClosedLoop.ssp``,
    the closed loop of the paper: components ``plant`` (PendulumPlant) and ``controller``
    (RiseController), plant ``q``, ``qdot`` to controller ``q``, ``qdot`` and controller
    ``u`` to plant ``u``, default experiment 0..20 s. It is the system :func:`simulate` and
    :func:`sweep` run when none is given (and no scenario names another).

    ``"ArmLoop"``: TwoLinkArm and RiseController_n2, ``"Chain6Loop"``: PendulumChain_n6 and
    RiseController_n6, with the same components and connections per joint (the systems of
    the scenarios ``arm-tracking`` and ``chain6-rise``).

    Raises :class:`LoadError` for a name that is not bundled, listing those that are."""
    path = _DATA / f"{name}.ssp"
    if not path.is_file():
        known = sorted(p.stem for p in _DATA.glob("*.ssp"))
        raise LoadError(
            f"no bundled system named `{name}` in {_DATA}; the bundled systems are: {', '.join(known)}"
        )
    return str(path)


def scenarios() -> Dict[str, Dict[str, Any]]:
    """The scenarios (the paper's four of design contract §4, and ``arm-tracking``,
    ``chain6-rise`` of §10), as ``rise-cosim scenarios`` lists them: name ->
    ``{"description", "settings", "start_time", "stop_time", "step", "system"}``; the
    settings are ``instance.variable=value`` texts applied after the SSP bindings and
    before ``set``; ``system`` is the file name of the system the scenario is written for
    (``"ClosedLoop.ssp"``, ``"ArmLoop.ssp"``, ``"Chain6Loop.ssp"``: :func:`ssp_path` of its
    stem)."""
    return {
        name: {
            "description": description,
            "settings": list(settings),
            "start_time": start,
            "stop_time": stop,
            "step": step,
            "system": system,
        }
        for name, description, settings, start, stop, step, system in _native.scenario_table()
    }


def _value_text(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return str(value)


def _settings(set: Settings) -> List[str]:
    if set is None:
        return []
    if isinstance(set, str):
        return [set]
    if isinstance(set, Mapping):
        return [f"{name}={_value_text(value)}" for name, value in set.items()]
    items = list(set)
    for item in items:
        if not isinstance(item, str):
            raise TypeError(
                "set must be a mapping {'instance.variable': value} or a list of "
                f"'instance.variable=value' strings, not a list holding {item!r}"
            )
    return items


def _time(name: str, value: Optional[float]) -> Optional[float]:
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, not {value!r}") from None


def _interfaces(interface: Optional[Union[str, Mapping[str, str]]]) -> List[str]:
    """The command line's ``--interface`` values of an ``interface`` argument."""
    if interface is None:
        return []
    if isinstance(interface, str):
        return [interface]
    if isinstance(interface, Mapping):
        return [f"{k}={v}" for k, v in interface.items()]
    raise TypeError(f"interface must be a str or a dict, not {interface!r}")


def _arrays(raw: Any) -> Dict[str, np.ndarray]:
    columns, data, rows, text = raw
    values = np.frombuffer(data, dtype=np.float64)
    out: Dict[str, np.ndarray] = {}
    k = 0
    for name in columns:
        if name in text:
            out[name] = np.array(text[name], dtype=str)
        else:
            out[name] = values[k * rows : (k + 1) * rows]
            k += 1
    return out


def _warn(lines: Iterable[str]) -> None:
    for line in lines:
        _warnings.warn(line, FmuWarning, stacklevel=3)


def simulate(
    system: Optional[PathLike] = None,
    *,
    scenario: Optional[str] = None,
    start_time: Optional[float] = None,
    stop_time: Optional[float] = None,
    step: Optional[float] = None,
    set: Settings = None,
    algorithm: str = "gauss-seidel",
    columns: Optional[Union[Sequence[str], str]] = None,
    interface: Optional[Union[str, Mapping[str, str]]] = None,
    tolerance: Optional[float] = None,
    input: Any = None,
) -> Dict[str, np.ndarray]:
    """Co-simulate a system with a fixed communication step, as ``rise-cosim simulate``.

    Parameters
    ----------
    system:
        An SSP archive (``.ssp``), a system structure description (``.ssd``) or a single
        FMU (``.fmu``, a system of one component named by its modelName). Default: the
        bundled system of the scenario (``ArmLoop.ssp`` for ``"arm-tracking"``,
        ``Chain6Loop.ssp`` for ``"chain6-rise"``), else the bundled ClosedLoop.ssp
        (:func:`ssp_path`).
    scenario:
        One of the scenarios (the paper's ``"fig2-rise"``, ``"fig2-pid"``, ``"fig3-smc"``,
        ``"fig4-tracking"``, and ``"arm-tracking"``, ``"chain6-rise"``; see
        :func:`scenarios`): its settings and its experiment (0..20 s, 1 ms), which
        ``start_time``, ``stop_time`` and ``step`` override.
    start_time, stop_time, step:
        The experiment in s. Defaults: the scenario's, else the SSD's DefaultExperiment
        (else the first FMU's), else 0, 1 and 1e-3.
    set:
        Values set before initialisation, ``{"controller.K_rho[1]": 50,
        "controller.law": "SlidingMode"}`` or ``["plant.m[1]=0.11", ...]``: numbers,
        booleans, enumeration items by name. Later values win: SSP bindings, then the
        scenario, then ``set`` (the command line's ``--set``).
    algorithm:
        ``"gauss-seidel"`` (values flow in dependency order, so direct feedthrough sees
        the current values) or ``"jacobi"`` (all outputs read, then all inputs set).
    columns:
        Record only these ``instance.variable`` columns, in this order (a list, or one
        comma-separated string as on the command line). Default: every input and output of
        every component.
    interface:
        The FMI interface of FMUs that offer both, as the command line's ``--interface``:
        ``"cs"`` or ``"me"`` for every component, or ``{"plant": "me"}`` per instance.
        Default: Co-Simulation where offered, Model Exchange for an FMU that offers only
        that (integrated by the engine with adaptive Dormand-Prince 5(4), with its events).
    tolerance:
        Passed to every FMU's fmi2SetupExperiment, and the Model Exchange integrator's
        tolerance (``--tolerance``). Default: each FMU's DefaultExperiment tolerance.

    Returns
    -------
    dict[str, numpy.ndarray]
        ``"time"`` then one float64 array per column (``"plant.q[1]"``, ...), one value
        per communication point t_k = t_0 + k*h, t_0 included: bit for bit the numbers of
        the command line's CSV. String variables are arrays of str.

    Raises
    ------
    SettingError
        An unknown scenario, instance or variable (with suggestions), a bad value, a
        variable that cannot be set, bad times, an unknown algorithm.
    LoadError
        A file that cannot be used (missing, not an archive, bad XML, no binary...).
    SimulationError
        An FMU failed during initialisation or a step; its ``result`` attribute holds
        the rows recorded before, like a return value.
    KeyboardInterrupt
        Ctrl-C during the run (checked every 50 ms).

    The FMUs' warnings (e.g. the controller's certificate warning for gains that
    Proposition 1 does not cover) are issued as :class:`FmuWarning`. The GIL is released
    while the run goes on.

    Example
    -------
    >>> r = rise_fmu.simulate(scenario="fig4-tracking")
    >>> r["time"][-1], r["plant.q[1]"][-1]
    """
    if system is not None:
        path = os.fspath(system)
    else:
        known = scenarios() if isinstance(scenario, str) else {}
        wanted = known[scenario]["system"] if scenario in known else "ClosedLoop.ssp"
        path = ssp_path(wanted[: -len(".ssp")])
    if isinstance(columns, str):
        columns = [c for c in columns.split(",")]
    elif columns is not None:
        columns = [str(c) for c in columns]
    if not isinstance(algorithm, str):
        raise TypeError(f"algorithm must be a str, not {algorithm!r}")
    interfaces = _interfaces(interface)
    input_path, input_dir = _input_file(input)
    try:
        raw, lines = _native.simulate(
            path,
            scenario,
            _time("start_time", start_time),
            _time("stop_time", stop_time),
            _time("step", step),
            _settings(set),
            algorithm,
            columns,
            interfaces,
            None if tolerance is None else float(tolerance),
            input_path,
        )
    except Error as e:
        raw = getattr(e, "raw", None)
        e.result = _arrays(raw) if raw is not None else None
        _warn(getattr(e, "warnings", ()))
        raise
    finally:
        if input_dir is not None:
            input_dir.cleanup()
    _warn(lines)
    return _arrays(raw)


def _input_file(input: Any):
    """``(path, temporary folder or None)``: a path as it is; a structured array or a
    DataFrame written to a CSV file (shortest round-trip numbers, booleans as true/false)."""
    if input is None:
        return None, None
    if isinstance(input, (str, os.PathLike)):
        return os.fspath(input), None
    import tempfile

    if hasattr(input, "to_records"):  # a pandas DataFrame
        names = [str(c) for c in input.columns]
        columns = [input[c].to_numpy() for c in input.columns]
    elif isinstance(input, np.ndarray) and input.dtype.names:
        names = list(input.dtype.names)
        columns = [input[n] for n in names]
    else:
        raise TypeError(f"input must be a path, a numpy structured array or a pandas DataFrame, not {type(input)!r}")

    def cell(v) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "true" if v else "false"
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        return repr(float(v))

    folder = tempfile.TemporaryDirectory(prefix="rise_fmu-input-")
    path = os.path.join(folder.name, "input.csv")
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*columns):
            f.write(",".join(cell(v) for v in row) + "\n")
    return path, folder


def report(result: Mapping[str, Any], *, scenario: Optional[str] = None) -> Dict[str, Optional[float]]:
    """The five figures of one run, as ``rise-cosim report --json`` computes them (the same
    Rust function), worst joint (design contract §7):

    - ``max_abs_e_last5s``: max |q̃_i| over the last 5 s [rad];
    - ``rms_e``, ``rms_e_last5s``: RMS of q̃_i over the run and over the last 5 s [rad];
    - ``max_abs_u_plus_d_last5s``: max |u_i + d_i| over the last 5 s [N.m] (None without
      ``plant.d`` columns);
    - ``tv_u_per_s``: total variation of u_i per second over [10, 20] s [N.m/s] (None for
      a run that ends by 10 s).

    ``result`` is what :func:`simulate` returns (or any mapping of ``time`` and
    ``instance.variable`` arrays). q̃ is ``controller.e[i]``; without those columns it is
    ``plant.q[i]`` minus the reference of ``scenario`` (zero for fig2-*/fig3-*, the
    sinusoid for fig4-tracking). A figure that is not finite is None, as JSON's null.
    """
    names = [n for n in result if np.asarray(result[n]).dtype.kind in "fiub"]
    if "time" in names:
        names.remove("time")
        names.insert(0, "time")
    columns = [np.asarray(result[n], dtype=np.float64) for n in names]
    rows = len(columns[0]) if columns else 0
    for n, c in zip(names, columns):
        if c.ndim != 1 or len(c) != rows:
            raise Error(f"column `{n}` has shape {c.shape}, `{names[0]}` has {rows} rows")
    data = np.ascontiguousarray(np.stack(columns)).tobytes() if columns else b""
    values = _native.report_values(names, data, rows, scenario or "result")
    return dict(values)


from ._sweep import SpecError, sweep  # noqa: E402  (it imports the names above)
