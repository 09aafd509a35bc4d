# The native half of the package (python/src/lib.rs): cases in as names,
# paths or dicts with dicts of dotted overrides; results as classes whose
# profiles are numpy arrays; errors as this module's exceptions.
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union
import os

import numpy as np

__version__: str

CaseLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]

class InputError(ValueError):
    key: str
    reason: str

class SolverError(RuntimeError):
    flag: Optional[str]
    t_hat: float
    partial: Optional["Run"]
    results: Optional[List[Any]]

class Run:
    t_hat: np.ndarray
    z_hat: np.ndarray
    u_hat: np.ndarray
    phi: np.ndarray
    t: np.ndarray
    z: np.ndarray
    status: str
    stats: Dict[str, Any]
    case: Dict[str, Any]
    error: Optional[Dict[str, Any]]

class Steady:
    z_hat: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    u_hat: np.ndarray
    u_hat_paper34: np.ndarray
    wall_friction: float
    case: Dict[str, Any]

def cases() -> List[str]: ...
def case(case: CaseLike, overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]: ...
def run(case: CaseLike, overrides: Optional[Mapping[str, Any]] = None, *, times: Optional[Sequence[float]] = None, method: Optional[str] = None) -> Run: ...
def run_many(
    items: Sequence[Union[CaseLike, Tuple[CaseLike, Optional[Mapping[str, Any]]]]], jobs: Optional[int] = None, *, errors: str = "raise"
) -> List[Any]: ...
def steady(case: CaseLike, overrides: Optional[Mapping[str, Any]] = None) -> Steady: ...
def scales(case: CaseLike, overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]: ...
def sensitivity(
    case: CaseLike, params: Sequence[str], overrides: Optional[Mapping[str, Any]] = None, *, times: Optional[Sequence[float]] = None, error_control: bool = True
) -> Dict[str, Any]: ...
def fit(
    case: CaseLike, data: Mapping[str, Sequence[float]], params: Sequence[str], overrides: Optional[Mapping[str, Any]] = None, *, max_iterations: int = 30
) -> Dict[str, Any]: ...
