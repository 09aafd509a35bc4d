"""SciPy peer of granstokes for `make bench-peers` (docs/performance.md).

The same finite-volume discretisation as src/fv.rs (docs/model.md §3), written a
second time in NumPy: face stresses with the partially regularised mu(I)
(smooth joint, docs/model.md §2 / src/rheology.rs), Peclet-blended segregation
fluxes, zero flux on the walls, a moving plate. Supports the velocity wall
and constant or lithostatic pressure, which covers the benchmark cases.

Reads problem.json (written by `cargo run --release --example peers`),
checks its right-hand side and Jacobian-vector product against granstokes'
at the check state, then runs solve_ivp with BDF and Radau, each with the
analytic sparse Jacobian and with finite differences of the sparsity pattern,
LSODA with finite differences of the band (`--variants all` adds LSODA
with the analytic Jacobian as a dense matrix), and the explicit RK45 and
DOP853 (each run capped at `--explicit-timeout` seconds), walking the tolerance ladder from loose
to tight until the error against the reference reaches the target; the
chosen tolerance is timed `repeats` times (at most 3; median), and
problem.json's `extra_rungs` tighter rungs are run once each (for the fit of
time against error in table.py). Writes scipy.json.

    python scipy_peer.py OUT_DIR [--variants V1,V2,...|all] [--timeout SECONDS] [--explicit-timeout SECONDS]
"""

import argparse
import json
import math
import sys
import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.integrate import solve_ivp


class Model:
    def __init__(self, pj):
        p = pj["params"]
        r = p["rheology"]
        if p["wall"] != "velocity":
            raise SystemExit("scipy peer: only the velocity wall is written (got %s)" % p["wall"])
        if r["law"] != "regularised" or r["joint"] != "smooth":
            raise SystemExit("scipy peer: only the regularised law with the smooth joint is written")
        self.n = n = pj["cells"]
        self.dz = pj["dz"]
        self.rho, self.d_l, self.chi_d, self.chi_mu = p["rho"], p["d_l"], p["chi_d"], p["chi_mu"]
        self.a, self.b, self.e, self.r_d, self.g = p["a"], p["b"], p["e"], p["r_d"], p["g"]
        self.mu1, self.mu2, self.i0, self.mu_inf = r["mu1"], r["mu2"], r["i0"], r["mu_inf"]
        self.alpha, self.i1, self.a_reg, self.i_min = r["alpha"], r["i1"], r["a_reg"], r["i_min"]
        depth, u_w = p["depth"], p["u_w"]
        self.cu = n / (p["rho"] * p["phi_solid"] * u_w * u_w)
        self.cphi = n / u_w
        self.gs = u_w * n / depth
        self.p_face = np.array(pj["p_face"])
        self.sq = np.sqrt(self.p_face / self.rho)
        self.c1 = self.b * self.rho * self.g * (self.r_d - 1.0) / self.p_face[1:-1]
        self.eps = self.e * (self.r_d - 1.0)
        self.nfev = 0
        self.njev = 0
        self._pattern()

    # mu(I) with the smooth joint: mu = (I/s) mu_law(s), s = hypot(I, I_min).
    def mu_law(self, s):
        low = s <= self.i1
        out = np.empty_like(s)
        sl = s[low]
        out[low] = np.sqrt(self.alpha / np.log(self.a_reg / sl))
        su = s[~low]
        out[~low] = (self.mu1 * self.i0 + self.mu2 * su + self.mu_inf * su * su) / (su + self.i0)
        return out

    def dmu_law(self, s):
        low = s <= self.i1
        out = np.empty_like(s)
        sl = s[low]
        lg = np.log(self.a_reg / sl)
        out[low] = np.sqrt(self.alpha / lg) / (2.0 * lg * sl)
        su = s[~low]
        d = su + self.i0
        out[~low] = ((self.mu2 + 2.0 * self.mu_inf * su) * d - (self.mu1 * self.i0 + self.mu2 * su + self.mu_inf * su * su)) / (d * d)
        return out

    def mu(self, i):
        s = np.hypot(i, self.i_min)
        return i / s * self.mu_law(s)

    def dmu(self, i):
        s = np.hypot(i, self.i_min)
        r = i / s
        return (1.0 - r * r) / s * self.mu_law(s) + r * r * self.dmu_law(s)

    def faces(self, y):
        """Face quantities of src/fv.rs::face, for all N+1 faces at once."""
        n, gs = self.n, self.gs
        u, phi = y[0::2], y[1::2]
        g = np.empty(n + 1)
        g[0] = 2.0 * gs * (u[0] - 1.0)
        g[n] = -2.0 * gs * u[n - 1]
        g[1:n] = gs * (u[1:] - u[:-1])
        phif = np.empty(n + 1)
        phif[0], phif[n] = phi[0], phi[n - 1]
        phif[1:n] = 0.5 * (phi[1:] + phi[:-1])
        return u, phi, g, phif

    def stress(self, g, phif):
        d = (1.0 - self.chi_d * phif) * self.d_l
        i = np.abs(g) * d / self.sq
        m = self.mu(i)
        c = 1.0 - self.chi_mu * phif
        return np.sign(g) * self.p_face * c * m, i, d, m, c

    def seg(self, ag, l, r):
        phif = 0.5 * (l + r)
        d = (1.0 - self.chi_d * phif) * self.d_l
        br = 1.0 + self.eps * (1.0 - phif)
        pe = self.c1 * br * self.dz / self.a
        sq = np.sqrt(4.0 + pe * pe)
        theta = 1.0 - 2.0 / sq
        wc = phif * (1.0 - phif)
        wu = l * (1.0 - r)
        w = (1.0 - theta) * wc + theta * wu
        bb = self.c1 * br * w - self.a * (r - l) / self.dz
        return ag * d * d * bb

    def rhs(self, t, y):
        self.nfev += 1
        n = self.n
        u, phi, g, phif = self.faces(y)
        sigma = self.stress(g, phif)[0]
        flux = np.zeros(n + 1)
        flux[1:n] = self.seg(np.abs(g[1:n]), phi[:-1], phi[1:])
        out = np.empty(2 * n)
        out[0::2] = self.cu * (sigma[1:] - sigma[:-1])
        out[1::2] = -self.cphi * (flux[1:] - flux[:-1])
        return out

    def _pattern(self):
        """The (row, col) pattern of the face contributions (with repeats), as in src/fv.rs::jacobian."""
        n = self.n
        rows, cols, tags = [], [], []
        # For face f, the unknowns it depends on: u_{f-1}, u_f, phi_{f-1}, phi_f (those that exist).
        for f in range(n + 1):
            deps = []
            if f >= 1:
                deps += [(2 * (f - 1), "ul"), (2 * (f - 1) + 1, "pl")]
            if f < n:
                deps += [(2 * f, "ur"), (2 * f + 1, "pr")]
            for cell, sign in ((f - 1, 1.0), (f, -1.0)):
                if cell < 0 or cell >= n:
                    continue
                for col, tag in deps:
                    rows.append(2 * cell); cols.append(col); tags.append(("s", tag, f, sign))
                    if 0 < f < n:
                        rows.append(2 * cell + 1); cols.append(col); tags.append(("f", tag, f, sign))
        self.rows = np.array(rows)
        self.cols = np.array(cols)
        kinds = np.array([t[0] == "s" for t in tags])
        self.tag_s = kinds
        self.tag_w = np.array([["ul", "ur", "pl", "pr"].index(t[1]) for t in tags])
        self.tag_f = np.array([t[2] for t in tags])
        self.tag_sign = np.array([t[3] for t in tags])
        sparsity = sp.coo_matrix((np.ones(len(rows)), (self.rows, self.cols)), shape=(2 * n, 2 * n)).tocsc()
        sparsity.data[:] = 1.0
        self.sparsity = sparsity

    def face_derivatives(self, y):
        """d(sigma_f)/d(ul, ur, pl, pr) and d(F_f)/d(...) for every face: arrays (N+1, 4)."""
        n, gs = self.n, self.gs
        u, phi, g, phif = self.faces(y)
        dgl = np.full(n + 1, -gs)
        dgr = np.full(n + 1, gs)
        dgl[0], dgr[0] = 0.0, 2.0 * gs
        dgl[n], dgr[n] = -2.0 * gs, 0.0
        wl = np.full(n + 1, 0.5)
        wr = np.full(n + 1, 0.5)
        wl[0], wr[0] = 0.0, 1.0
        wl[n], wr[n] = 1.0, 0.0
        _, i, d, m, c = self.stress(g, phif)
        dm = self.dmu(i)
        s = np.sign(g)
        dd = -self.chi_d * self.d_l
        dsg = self.p_face * c * dm * d / self.sq
        dsp = s * self.p_face * (-self.chi_mu * m + c * dm * np.abs(g) * dd / self.sq)
        ds = np.stack([dsg * dgl, dsg * dgr, dsp * wl, dsp * wr], axis=1)
        dfl = np.zeros((n + 1, 4))
        l, r = phi[:-1], phi[1:]
        ag = np.abs(g[1:n])
        ph = 0.5 * (l + r)
        dsb = (1.0 - self.chi_d * ph) * self.d_l
        c1 = self.c1
        br = 1.0 + self.eps * (1.0 - ph)
        dbr = -self.eps
        pe = c1 * br * self.dz / self.a
        dpe = c1 * dbr * self.dz / self.a
        sq = np.sqrt(4.0 + pe * pe)
        theta = 1.0 - 2.0 / sq
        dtheta = 2.0 * pe / (sq * sq * sq) * dpe
        wc = ph * (1.0 - ph)
        dwc = 1.0 - 2.0 * ph
        wu = l * (1.0 - r)
        w = (1.0 - theta) * wc + theta * wu
        dw_f = -dtheta * wc + (1.0 - theta) * dwc + dtheta * wu
        dw_l = 0.5 * dw_f + theta * (1.0 - r)
        dw_r = 0.5 * dw_f - theta * l
        bb = c1 * br * w - self.a * (r - l) / self.dz
        db_l = c1 * (0.5 * dbr * w + br * dw_l) + self.a / self.dz
        db_r = c1 * (0.5 * dbr * w + br * dw_r) - self.a / self.dz
        d2 = dsb * dsb
        dfg = d2 * bb
        sgn = s[1:n]
        dfl[1:n, 0] = dfg * sgn * dgl[1:n]
        dfl[1:n, 1] = dfg * sgn * dgr[1:n]
        dfl[1:n, 2] = ag * (dsb * dd * bb + d2 * db_l)
        dfl[1:n, 3] = ag * (dsb * dd * bb + d2 * db_r)
        return ds, dfl

    def jac(self, t, y):
        self.njev += 1
        ds, dfl = self.face_derivatives(y)
        vs = ds[self.tag_f, self.tag_w] * self.tag_sign * self.cu
        vf = -dfl[self.tag_f, self.tag_w] * self.tag_sign * self.cphi
        vals = np.where(self.tag_s, vs, vf)
        return sp.coo_matrix((vals, (self.rows, self.cols)), shape=(2 * self.n, 2 * self.n)).tocsc()


def errors(model, states, ref):
    """Max over output times (after t = 0) of the max-norm errors in u_hat and phi."""
    eu = ep = 0.0
    for s, r in zip(states[1:], ref[1:]):
        eu = max(eu, float(np.max(np.abs(s[0::2] - r[0::2]))))
        ep = max(ep, float(np.max(np.abs(s[1::2] - r[1::2]))))
    return eu, ep


def run(model, pj, method, analytic, rtol, timeout):
    n2 = 2 * model.n
    af = pj["atol_factor"]
    atol = np.empty(n2)
    atol[0::2] = min(af * rtol, pj["velocity_atol_cap"])
    atol[1::2] = pj.get("phi_atol_factor", af) * rtol
    times = pj["times"]
    kw = {}
    if method in ("RK45", "DOP853"):
        pass  # explicit: no Jacobian
    elif method in ("BDF", "Radau"):
        if analytic:
            kw["jac"] = model.jac
        else:
            kw["jac_sparsity"] = model.sparsity
    else:  # LSODA: dense analytic Jacobian, or its banded finite differences
        if analytic:
            kw["jac"] = lambda t, y: model.jac(t, y).toarray()
        else:
            kw["lband"] = 3
            kw["uband"] = 3
    model.nfev = model.njev = 0
    deadline = time.perf_counter() + timeout

    def fun(t, y):
        if time.perf_counter() > deadline:
            raise TimeoutError
        return model.rhs(t, y)

    t0 = time.perf_counter()
    try:
        sol = solve_ivp(fun, (0.0, times[-1]), np.array(pj["y0"]), method=method, t_eval=times, rtol=rtol, atol=atol, **kw)
        wall = time.perf_counter() - t0
        ok, flag, t_reached = sol.success, (None if sol.success else sol.message), float(sol.t[-1]) if len(sol.t) else 0.0
        states = [np.array(pj["y0"])] + [sol.y[:, k] for k in range(sol.y.shape[1])]
    except TimeoutError:
        wall = time.perf_counter() - t0
        ok, flag, t_reached, states = False, "timeout after %.0f s" % timeout, float("nan"), [np.array(pj["y0"])]
    except Exception as e:  # a failure of the method is a result, not a crash
        wall = time.perf_counter() - t0
        ok, flag, t_reached, states = False, "%s: %s" % (type(e).__name__, e), float("nan"), [np.array(pj["y0"])]
    if ok and len(states) != len(pj["reference_states"]):
        ok, flag = False, "returned %d of %d output times" % (len(states) - 1, len(times))
    eu, ep = errors(model, states, pj["reference_states"]) if len(states) > 1 else (float("nan"), float("nan"))
    return {
        "peer": "scipy", "variant": method if method in EXPLICIT else "%s-%s" % (method, "analytic" if analytic else "fd"), "rtol": rtol, "ok": bool(ok),
        "flag": flag, "t_reached": t_reached, "error_u_hat": eu, "error_phi": ep, "wall_seconds": wall,
        "rhs_evals": model.nfev, "jac_evals": model.njev, "timed": False,
    }


# solve_ivp's explicit Runge-Kutta methods (Dormand-Prince 5(4) and 8(5,3)): on this stiff problem they
# run into the stability limit of the still bed, so each run is capped at --explicit-timeout seconds.
EXPLICIT = ("RK45", "DOP853")


def check(model, pj, who):
    """Refuses to time a model whose f(y) and J(y) v are not granstokes' at the check state."""
    chk = pj["check"]
    y = np.array(chk["y"])
    ef = np.max(np.abs(model.rhs(0.0, y) - np.array(chk["f"]))) / max(1.0, np.max(np.abs(chk["f"])))
    ej = np.max(np.abs(model.jac(0.0, y) @ np.array(chk["v"]) - np.array(chk["jv"]))) / max(1.0, np.max(np.abs(chk["jv"])))
    print("%s: RHS matches granstokes to %.1e, J v to %.1e (relative)" % (who, ef, ej), file=sys.stderr)
    if not (ef < 1e-10 and ej < 1e-8):
        raise SystemExit("%s: the discretisation does not match granstokes'; not timing it" % who)


def walk(pj, run_at, who, repeats):
    """One variant down the tolerance ladder (run_at(rtol) -> row) until its error reaches the target,
    then `extra_rungs` further; the rung that reached it is run `repeats` times in all and timed by
    the median. A failed run ends the walk (tighter tolerances fail at least as surely and cost more)."""
    target, rows, chosen, past = pj["target_error"], [], None, 0
    for rtol in pj["ladder"]:
        if chosen is not None:
            if past == pj.get("extra_rungs", 0):
                break
            past += 1
        row = run_at(rtol)
        rows.append(row)
        print("%s: %-26s rtol %.2e: %s, error u %.2e phi %.2e, %.3f s, %d RHS" % (
            who, row["variant"], rtol, "ok" if row["ok"] else "FAILED (%s)" % row["flag"], row["error_u_hat"], row["error_phi"],
            row["wall_seconds"], row["rhs_evals"]), file=sys.stderr)
        if not row["ok"]:
            break
        if chosen is None and max(row["error_u_hat"], row["error_phi"]) <= target:
            chosen = row
    if chosen is not None:
        walls = [chosen["wall_seconds"]] + [run_at(chosen["rtol"])["wall_seconds"] for _ in range(max(0, repeats - 1))]
        chosen["timed"] = True
        chosen["wall_all"] = walls
        chosen["wall_seconds"] = float(np.median(walls))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--variants", default="BDF-analytic,BDF-fd,Radau-analytic,Radau-fd,LSODA-fd,RK45,DOP853",
                    help="comma-separated METHOD-analytic / METHOD-fd, or 'all' (adds LSODA-analytic: solve_ivp gives LSODA "
                         "an analytic Jacobian only as a dense matrix, a 2N x 2N LU per Jacobian; 8-250 times slower "
                         "than LSODA-fd on the benchmark cases, docs/performance.md)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per run before it counts as failed")
    ap.add_argument("--explicit-timeout", type=float, default=60.0, help="the same for the explicit RK45 and DOP853")
    args = ap.parse_args()
    pj = json.load(open("%s/problem.json" % args.out))
    model = Model(pj)
    check(model, pj, "scipy peer (SciPy %s, NumPy %s)" % (scipy.__version__, np.__version__))
    rows = []
    every = ["%s-%s" % (m, j) for m in ("BDF", "Radau", "LSODA") for j in ("analytic", "fd")] + list(EXPLICIT)
    wanted = every if args.variants == "all" else args.variants.split(",")
    unknown = [v for v in wanted if v not in every]
    if unknown:
        raise SystemExit("scipy peer: --variants: unknown %s (known: %s)" % (", ".join(unknown), ", ".join(every)))
    for variant in [v for v in every if v in wanted]:
        method, _, jacobian = variant.partition("-")
        analytic = jacobian == "analytic"
        timeout = args.explicit_timeout if method in EXPLICIT else args.timeout
        rows += walk(pj, lambda rtol: run(model, pj, method, analytic, rtol, timeout), "scipy peer", min(pj["repeats"], 3))
        json.dump(rows, open("%s/scipy.json" % args.out, "w"), indent=1)
    print("scipy peer: wrote %s/scipy.json" % args.out, file=sys.stderr)


if __name__ == "__main__":
    main()
