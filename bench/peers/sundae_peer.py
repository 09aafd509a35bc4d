"""scikit-sundae peer of `make bench-peers` (docs/performance.md): SUNDIALS 7's CVODE (BDF) from
Python, the front end a Python user would pick instead of granstokes' `bdf-band`.

It integrates the same discretisation as the SciPy peer (scipy_peer.Model, which must reproduce
granstokes' f(y) and J(y) v before anything is timed) with scikit-sundae's CVODE: BDF, a band
linear solver (half-bandwidths 3), the analytic Jacobian written into the band entries of the
matrix it hands over ("band-analytic") or CVODE's own difference quotients ("band-fd"), on the
same tolerance ladder and error measure as the other peers, and writes OUT_DIR/sundae.json.

    python sundae_peer.py OUT_DIR
"""

import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scipy_peer import Model, check, errors, walk  # noqa: E402

import sksundae  # noqa: E402
from sksundae.cvode import CVODE  # noqa: E402


def run(model, pj, analytic, rtol):
    n2 = 2 * model.n
    af = pj["atol_factor"]
    atol = np.empty(n2)
    atol[0::2] = min(af * rtol, pj["velocity_atol_cap"])
    atol[1::2] = pj.get("phi_atol_factor", af) * rtol
    times = np.array(pj["times"], dtype=float)
    model.nfev = model.njev = 0

    def rhsfn(t, y, yp):
        yp[:] = model.rhs(t, y)

    kw = {}
    if analytic:
        coo = model.jac(0.0, np.array(pj["y0"])).tocoo()
        rows, cols = coo.row, coo.col

        def jacfn(t, y, yp, JJ):
            # The pattern is fixed: every entry of it is written at each call.
            JJ[rows, cols] = model.jac(t, y).tocoo().data

        kw["jacfn"] = jacfn
    solver = CVODE(rhsfn, method="BDF", rtol=rtol, atol=atol, linsolver="band", lband=3, uband=3, max_num_steps=200_000, **kw)
    tspan = np.concatenate(([0.0], times))
    t0 = time.perf_counter()
    try:
        sol = solver.solve(tspan, np.array(pj["y0"], dtype=float))
        wall = time.perf_counter() - t0
        ok, flag = bool(sol.success), (None if sol.success else str(sol.message))
        states = [sol.y[k, :] for k in range(sol.y.shape[0])]
        t_reached = float(sol.t[-1]) if len(sol.t) else 0.0
        steps = int(getattr(sol, "nsteps", 0) or 0) if hasattr(sol, "nsteps") else None
        nfev = int(getattr(sol, "nfev", model.nfev))
    except Exception as e:  # a failure of the method is a result, not a crash
        wall = time.perf_counter() - t0
        ok, flag, states, t_reached, steps, nfev = False, "%s: %s" % (type(e).__name__, e), [np.array(pj["y0"])], float("nan"), None, model.nfev
    if ok and len(states) != len(pj["reference_states"]):
        ok, flag = False, "returned %d of %d output times" % (len(states) - 1, len(times))
    eu, ep = errors(model, states, pj["reference_states"]) if ok else (float("nan"), float("nan"))
    return {
        "peer": "scikit-sundae", "variant": "cvode-bdf-band-%s" % ("analytic" if analytic else "fd"), "rtol": rtol, "ok": ok,
        "flag": flag, "t_reached": t_reached, "error_u_hat": eu, "error_phi": ep, "wall_seconds": wall,
        "rhs_evals": nfev, "jac_evals": model.njev, "steps": steps, "timed": False,
    }


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "bench/out"
    pj = json.load(open("%s/problem.json" % out))
    model = Model(pj)
    check(model, pj, "scikit-sundae peer (scikit-sundae %s, SUNDIALS 7's CVODE)" % sksundae.__version__)
    rows = []
    for analytic in (True, False):
        rows += walk(pj, lambda rtol: run(model, pj, analytic, rtol), "scikit-sundae peer", pj["repeats"])
    json.dump(rows, open("%s/sundae.json" % out, "w"), indent=1)
    print("scikit-sundae peer: wrote %s/sundae.json" % out, file=sys.stderr)


if __name__ == "__main__":
    main()
