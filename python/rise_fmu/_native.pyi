"""Type stubs of rise_fmu._native, the Rust half of rise_fmu (use the rise_fmu package)."""

from os import PathLike
from typing import Dict, List, Optional, Sequence, Tuple, Union

_Raw = Tuple[List[str], bytearray, int, Dict[str, List[str]]]

class Error(Exception):
    exit_code: int

class LoadError(Error): ...
class SettingError(LoadError): ...
class SpecError(LoadError):
    spec_toml: str

class SimulationError(Error):
    raw: Optional[_Raw]
    warnings: List[str]

def simulate(
    system: Union[str, PathLike[str]],
    scenario: Optional[str],
    start_time: Optional[float],
    stop_time: Optional[float],
    step: Optional[float],
    set: Sequence[str],
    algorithm: str,
    columns: Optional[Sequence[str]],
    interface: Sequence[str] = ...,
    tolerance: Optional[float] = None,
    input: Optional[Union[str, PathLike[str]]] = None,
) -> Tuple[_Raw, List[str]]: ...
def report_values(
    names: Sequence[str], data: bytes, rows: int, scenario: str
) -> List[Tuple[str, Optional[float]]]: ...
def scenario_table() -> List[Tuple[str, str, List[str], float, float, float, str]]: ...
def sweep_describe(
    text: str,
    file: Union[str, PathLike[str]],
    shard: Optional[str] = None,
    interface: Sequence[str] = ...,
    tolerance: Optional[float] = None,
) -> Tuple[str, int, List[int], List[Tuple[str, str]]]: ...
def sweep_run(
    text: str,
    file: Union[str, PathLike[str]],
    ids: Sequence[int],
    jobs: int,
    system: Optional[Union[str, PathLike[str]]] = None,
    interface: Sequence[str] = ...,
    tolerance: Optional[float] = None,
) -> List[Tuple[str, str, list]]: ...
def spec_toml(spec: dict) -> str: ...
