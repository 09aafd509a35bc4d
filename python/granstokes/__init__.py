"""granstokes: the granular Stokes' first problem (Trewhela, J. Fluid Mech. 2024).

A layer of grains sheared by a plate that suddenly moves, in which the grains
segregate by size while the layer flows: the velocity ``u(z, t)`` with the
regularised mu(I) rheology, the small-grain concentration ``phi(z, t)`` with
an advection-diffusion segregation equation, solved with SUNDIALS. The model
is docs/model.md of the repository; this package is the same program as the
``granstokes`` command line, without files.

A case is a built-in name (:func:`cases`), a path to a TOML case file, or a
dict of sections as the TOML file has them (:func:`case` returns one).
Overrides are a dict of dotted keys, as the command line's ``--set``::

    import granstokes as g
    r = g.run("fig3-rd2", {"grid.cells": 100, "mixture.chi_mu": 0.01})
    r.phi.shape          # (output times, cells)
    g.steady("fig3-rd2", {"grid.cells": 100}).phi

Bad input raises :class:`InputError` (naming the key), a solver failure
:class:`SolverError` (with the run up to the failure in ``.partial``), and
Ctrl-C during a solve stops it and raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = [
    "cases",
    "case",
    "run",
    "run_many",
    "steady",
    "scales",
    "Run",
    "Steady",
    "InputError",
    "SolverError",
]

__version__ = _native.__version__

CaseLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


class InputError(ValueError):
    """Bad input: ``key`` is the case key (or argument) and ``reason`` why."""

    def __init__(self, key: str, reason: str, message: Optional[str] = None):
        super().__init__(message or f"invalid input: `{key}`: {reason}")
        self.key = key
        self.reason = reason

    def __reduce__(self):
        # Picklable (a process pool sends it back to the caller).
        return (InputError, (self.key, self.reason, str(self)))


class SolverError(RuntimeError):
    """The integrator stopped: ``flag`` (SUNDIALS' flag name), ``t_hat``
    (the time reached), and ``partial``, the :class:`Run` up to the failure
    (its initial state and every output time reached)."""

    def __init__(self, message: str, flag: Optional[str], t_hat: float, partial: Optional["Run"], results: Optional[List[Any]] = None):
        super().__init__(message)
        self.flag = flag
        self.t_hat = t_hat
        self.partial = partial
        #: With :func:`run_many`: every item's outcome, in order (a :class:`Run`, or the error of an item that failed).
        self.results = results

    def __reduce__(self):
        return (SolverError, (str(self), self.flag, self.t_hat, self.partial, self.results))


@dataclass
class Run:
    """A time integration: the profiles at the initial state and at each
    output time reached. ``u_hat`` and ``phi`` have the shape
    ``(len(t_hat), cells)``; ``t`` (s) and ``z`` (m) are ``t_hat`` and
    ``z_hat`` in SI units."""

    t_hat: np.ndarray
    z_hat: np.ndarray
    u_hat: np.ndarray
    phi: np.ndarray
    t: np.ndarray
    z: np.ndarray
    status: str
    stats: Dict[str, Any]
    case: Dict[str, Any]
    error: Optional[Dict[str, Any]] = field(default=None, repr=False)


@dataclass
class Steady:
    """The exact steady state (docs/model.md §4) at the case's cell centres:
    ``u_hat`` with the exact friction factor, ``u_hat_paper34`` with the
    paper's empirical (3.4), and ``wall_friction`` (mubar p / p_w at the plate)."""

    z_hat: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    u_hat: np.ndarray
    u_hat_paper34: np.ndarray
    wall_friction: float
    case: Dict[str, Any]


def _spec(case: CaseLike, set: Optional[Mapping[str, Any]], times: Optional[Sequence[float]] = None) -> Tuple[Optional[str], Optional[str], str]:
    overrides: Dict[str, Any] = dict(set or {})
    if times is not None:
        overrides["output.times"] = [float(t) for t in times]
    for k, v in list(overrides.items()):
        if isinstance(v, np.generic):
            overrides[k] = v.item()
        elif isinstance(v, np.ndarray):
            overrides[k] = v.tolist()
    try:
        sets = json.dumps(overrides, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise InputError("set", f"values must be numbers, strings, booleans or lists of them: {e}") from None
    if isinstance(case, Mapping):
        try:
            return None, json.dumps(case, allow_nan=False), sets
        except (TypeError, ValueError) as e:
            raise InputError("case", f"a case dict holds numbers, strings, booleans, lists and dicts: {e}") from None
    if isinstance(case, (str, os.PathLike)):
        return os.fspath(case), None, sets
    raise InputError("case", f"expected a built-in name, a path or a dict, got {type(case).__name__}")


def _raise_input(d: Mapping[str, Any]) -> None:
    e = d.get("error")
    if e is not None and e["kind"] == "input":
        raise InputError(e["key"], e["reason"], e["message"])


def _array(b: bytes) -> np.ndarray:
    return np.frombuffer(b, dtype="<f8").copy()


def _run_of(d: Mapping[str, Any]) -> Run:
    _raise_input(d)
    err = d.get("error")
    if "t_hat" not in d:
        raise SolverError(err["message"], err.get("flag"), err.get("t_hat", 0.0), None)
    n = d["cells"]
    t_hat, z_hat = _array(d["t_hat"]), _array(d["z_hat"])
    u, phi = _array(d["u_hat"]).reshape(len(t_hat), n), _array(d["phi"]).reshape(len(t_hat), n)
    r = Run(
        t_hat=t_hat,
        z_hat=z_hat,
        u_hat=u,
        phi=phi,
        t=t_hat * d["depth"] / d["u_w"],
        z=z_hat * d["depth"],
        status=d["status"],
        stats=json.loads(d["stats"]),
        case=json.loads(d["case"]),
        error=err,
    )
    for w in r.stats.get("warnings", []):
        warnings.warn(w, RuntimeWarning, stacklevel=3)
    if err is not None:
        if err["kind"] == "interrupted":
            raise KeyboardInterrupt(f"granstokes: the solve stopped at t_hat = {err['t_hat']:e}")
        raise SolverError(err["message"], err.get("flag"), err["t_hat"], r)
    return r


def cases() -> List[str]:
    """The names of the built-in cases (the paper's figures)."""
    return list(_native.cases())


def case(name_or_path: CaseLike, **overrides: Any) -> Dict[str, Any]:
    """The resolved case as nested dicts (the TOML file's sections and
    keys). Keyword overrides name a section and a key with a double
    underscore (``grid__cells=100``) or are dicts of a section's keys
    (``grid={"cells": 100}``)."""
    sets: Dict[str, Any] = {}
    for k, v in overrides.items():
        if isinstance(v, Mapping):
            for kk, vv in v.items():
                sets[f"{k}.{kk}"] = vv
        else:
            sets[k.replace("__", ".")] = v
    spec, table, s = _spec(name_or_path, sets)
    out = _native.case(spec, table, s)
    if isinstance(out, dict):
        _raise_input(out)
    return json.loads(out)


def run(case: CaseLike, set: Optional[Mapping[str, Any]] = None, *, times: Optional[Sequence[float]] = None) -> Run:
    """Integrates ``case`` in time from rest (with the GIL released).
    ``set`` overrides dotted keys; ``times`` replaces ``output.times``."""
    return _run_of(_native.run(*_spec(case, set, times)))


def run_many(
    cases: Sequence[Union[CaseLike, Tuple[CaseLike, Optional[Mapping[str, Any]]]]],
    jobs: Optional[int] = None,
    *,
    errors: str = "raise",
) -> List[Any]:
    """Runs each item — a case, or a ``(case, set)`` pair — in parallel on
    ``jobs`` threads (default: all cores, at most one per item), and returns
    the runs in the order given. Every case is checked before any solve
    starts: a bad one raises :class:`InputError` (its ``reason`` names the
    item). A run that fails does not lose the others: with ``errors="raise"``
    (the default) the first failure raises its :class:`SolverError`, whose
    ``results`` holds every item's outcome in order; with
    ``errors="return"`` the list holds the :class:`SolverError` in the
    failed item's place."""
    if errors not in ("raise", "return"):
        raise InputError("errors", f"must be \"raise\" or \"return\", got {errors!r}")
    items = []
    for c in cases:
        if isinstance(c, tuple):
            items.append(_spec(c[0], c[1]))
        else:
            items.append(_spec(c, None))
    dicts = _native.run_many(items, jobs)
    if len(dicts) == 1 and len(items) != 1:
        _raise_input(dicts[0])
    results: List[Any] = []
    for d in dicts:
        _raise_input(d)
        try:
            results.append(_run_of(d))
        except SolverError as e:
            results.append(e)
    if errors == "raise":
        for r in results:
            if isinstance(r, SolverError):
                r.results = results
                raise r
    return results


def steady(case: CaseLike, set: Optional[Mapping[str, Any]] = None) -> Steady:
    """The exact steady state of ``case`` at its cell centres (no time stepping)."""
    d = _native.steady(*_spec(case, set))
    _raise_input(d)
    if "error" in d:
        e = d["error"]
        raise SolverError(e["message"], e.get("flag"), e.get("t_hat", 0.0), None)
    return Steady(
        z_hat=_array(d["z_hat"]),
        z=_array(d["z"]),
        phi=_array(d["phi"]),
        u_hat=_array(d["u_hat"]),
        u_hat_paper34=_array(d["u_hat_paper34"]),
        wall_friction=d["wall_friction"],
        case=json.loads(d["case"]),
    )


def scales(case: CaseLike, set: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """The time scales and numbers of docs/model.md §5 (h, A_reg, t_gamma, t_nu, t_f, t_D, Sc, Pe_sr)."""
    out = _native.scales(*_spec(case, set))
    if isinstance(out, dict):
        _raise_input(out)
    return json.loads(out)
