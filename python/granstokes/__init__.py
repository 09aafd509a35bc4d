"""granstokes: the granular Stokes' first problem (Trewhela, J. Fluid Mech. 2024).

A layer of grains sheared by a plate that suddenly moves, in which the grains
segregate by size while the layer flows: the velocity ``u(z, t)`` with the
regularised mu(I) rheology, the small-grain concentration ``phi(z, t)`` with
an advection-diffusion segregation equation, solved with SUNDIALS. The model
is docs/model.md of the repository; this package is the same program as the
``granstokes`` command line, without files: its native half (``_native``)
resolves, runs and checks cases with the same code.

A case is a built-in name (:func:`cases`), a path to a TOML case file, or a
dict of sections as the TOML file has them (:func:`case` returns one).
Overrides are a dict of dotted keys, as the command line's ``--set``::

    import granstokes as g
    r = g.run("fig3-rd2", {"grid.cells": 100, "mixture.chi_mu": 0.01})
    r.phi.shape          # (output times, cells)
    g.steady("fig3-rd2", {"grid.cells": 100}).phi

:func:`map` runs a parameter map, in-process or on a Dask cluster or any
``concurrent.futures`` executor, into an ``xarray.Dataset`` (the optional
extra ``dask``). :func:`sensitivity` gives the derivatives of the profiles with respect to
case keys (forward sensitivities, as ``granstokes sensitivity``) and
:func:`fit` finds case keys from measured profiles (as ``granstokes fit``)::

    s = g.sensitivity("fig3-rd2", ["mixture.chi_mu"], {"grid.cells": 50})
    s["d_phi"].shape     # (output times, parameters, cells)

Bad input raises :class:`InputError` (naming the key), a solver failure
:class:`SolverError` (with the run up to the failure in ``.partial``), and
Ctrl-C during a solve stops it and raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Union
import os

from . import _native
from ._native import InputError, Run, SolverError, Steady, cases, run, run_many, scales, sensitivity, steady
from ._map import map

__all__ = [
    "cases",
    "case",
    "run",
    "run_many",
    "steady",
    "scales",
    "sensitivity",
    "fit",
    "map",
    "Run",
    "Steady",
    "InputError",
    "SolverError",
]

__version__ = _native.__version__

CaseLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def case(name_or_path: CaseLike, **overrides: Any) -> Dict[str, Any]:
    """The resolved case as nested dicts (the TOML file's sections and
    keys). Keyword overrides name a section and a key with a double
    underscore (``grid__cells=100``) or are dicts of a section's keys
    (``grid={"cells": 100}``, merged into the section as on the command line)."""
    dotted = {k.replace("__", "."): v for k, v in overrides.items()}
    return _native.case(name_or_path, dotted)


def fit(
    case: CaseLike,
    data: Any,
    params: Sequence[str],
    overrides: Optional[Mapping[str, Any]] = None,
    *,
    max_iterations: int = 30,
) -> Dict[str, Any]:
    """Fits the case keys ``params`` to measured profiles, as ``granstokes
    fit``: ``data`` is a dict of arrays or a pandas DataFrame with columns
    ``t_hat``, ``z_hat`` and ``phi_s`` and/or ``u_hat``. Returns a dict with
    ``values`` and ``standard_errors`` (dicts by key), ``correlations``,
    ``ssr``, ``rms``, ``iterations``, ``runs``, ``status``, ``reason``,
    ``model`` and ``residual`` per measurement, and ``profiles``: the
    :class:`Run` of the case at the fitted values and the data's times."""
    if hasattr(data, "columns") and not isinstance(data, Mapping):
        columns = {str(c): data[c].to_numpy() for c in data.columns}
    else:
        columns = dict(data)
    r = _native.fit(case, columns, list(params), overrides, max_iterations=max_iterations)
    keys = list(r["parameters"])
    r["values"] = dict(zip(keys, r["values"]))
    r["standard_errors"] = dict(zip(keys, r["standard_errors"]))
    r["initial"] = dict(zip(keys, r["initial"]))
    times = sorted(set(float(t) for t in columns["t_hat"]))
    fitted = dict(overrides or {})
    fitted.update(r["values"])
    r["profiles"] = run(case, fitted, times=times)
    return r

