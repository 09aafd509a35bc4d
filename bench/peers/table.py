"""Prints the peer comparison of `make bench-peers` from OUT_DIR/{granstokes,scipy,diffsol,sundae}.json.

For each solver and variant: the loosest tolerance of the ladder at which the
error against the common reference (max over the output times of the
max-norm error in u_hat and in phi) reaches the target, its median wall time
and RHS evaluations, and the ratio to granstokes' fastest variant at its own
such tolerance. Since where a quarter-decade ladder lands is partly luck (the
achieved error scatters by a factor of 1.5-4 from rung to rung, and rounding
moves it), it also gives the time at the target itself from a least-squares
line through (ln error, ln time) of the rungs within a factor FIT_SPAN of the
target on both sides (the walk goes `extra_rungs` past it), and the ratio of
those. Variants that never reach the target, or fail, are listed
with how and where.

    python table.py OUT_DIR
    python table.py --summary OUT_DIR...   (one line per case: each peer's fastest variant)
"""

import json
import math
import os
import platform
import sys


def load(out, name):
    path = os.path.join(out, name + ".json")
    if not os.path.exists(path):
        return []
    return json.load(open(path))


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def fitted(mine, target):
    """Wall time at error = target from a least-squares line through (ln error, ln time)
    of the variant's successful rungs with errors within a factor FIT_SPAN of the target,
    if they lie on both sides of it (at least three)."""
    pts = []
    for r in mine:
        if not r["ok"] or r["error_u_hat"] is None or r["error_phi"] is None:
            continue  # a failed run has no error (NaN, written as null)
        e = max(r["error_u_hat"], r["error_phi"])
        if r["ok"] and e > 0 and target / FIT_SPAN <= e <= target * FIT_SPAN:
            pts.append((math.log(e), math.log(r["wall_seconds"])))
    if len(pts) < 3 or not any(x <= math.log(target) for x, _ in pts) or not any(x > math.log(target) for x, _ in pts):
        return None
    n = len(pts)
    mx, my = sum(x for x, _ in pts) / n, sum(y for _, y in pts) / n
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    slope = sum((x - mx) * (y - my) for x, y in pts) / sxx
    return math.exp(my + slope * (math.log(target) - mx))


FIT_SPAN = 10.0


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "bench/out"
    problem = json.load(open(os.path.join(out, "problem.json")))
    target = problem["target_error"]
    rows = load(out, "granstokes") + load(out, "diffsol") + load(out, "scipy") + load(out, "sundae")
    variants = []
    for r in rows:
        key = (r["peer"], r["variant"])
        if key not in variants:
            variants.append(key)
    # The baseline: granstokes' fastest variant at the target (what a granstokes user would pick).
    mine = [r for r in rows if r["peer"] == "granstokes" and r.get("timed")]
    base = min(mine, key=lambda r: r["wall_seconds"]) if mine else None
    # The baseline of the fit: granstokes' fastest variant by its fitted time.
    fits = [f for f in (fitted([r for r in rows if r["peer"] == "granstokes" and r["variant"] == v], target)
                        for p, v in variants if p == "granstokes") if f is not None]
    base_fit = min(fits) if fits else None
    print("granstokes peer comparison: %s, N = %d (%d unknowns), target error %.0e in u_hat and phi" % (
        problem["case"], problem["cells"], problem["unknowns"], target))
    print("reference: %s at rtol %.0e, checked against %s: differ by %.1e (u_hat), %.1e (phi)" % (
        problem["reference"]["method"], problem["reference"]["rtol"], problem["reference"]["check_method"],
        problem["reference"]["difference_u_hat"], problem["reference"]["difference_phi"]))
    print("machine: %s, %d cores; %s" % (cpu(), os.cpu_count(), platform.platform()))
    paths = problem.get("paths", {})
    print("granstokes' fast paths: AVX2/FMA face loops %s; sundials-wrap kernels %s" % (
        "ran" if paths.get("avx2_fma_face_loops") else "not available (scalar loops)", paths.get("kernels", "?")))
    print()
    head = "%-13s %-24s %9s %10s %10s %11s %9s %9s %9s %11s %9s" % (
        "solver", "variant", "rtol", "err u_hat", "err phi", "median (s)", "RHS", "x time", "x RHS", "fit (s)", "x fit")
    print(head)
    print("-" * len(head))
    notes = []
    for peer, variant in variants:
        mine = [r for r in rows if r["peer"] == peer and r["variant"] == variant]
        timed = next((r for r in mine if r.get("timed")), None)
        if timed is not None:
            rt = timed["wall_seconds"] / base["wall_seconds"] if base else float("nan")
            rr = timed["rhs_evals"] / base["rhs_evals"] if base else float("nan")
            it = fitted(mine, target)
            its = "%11.4f" % it if it is not None else "%11s" % "-"
            itr = "%9.1f" % (it / base_fit) if it is not None and base_fit else "%9s" % "-"
            print("%-13s %-24s %9.1e %10.2e %10.2e %11.4f %9d %9.1f %9.2f %s %s" % (
                peer, variant, timed["rtol"], timed["error_u_hat"], timed["error_phi"], timed["wall_seconds"], timed["rhs_evals"], rt, rr, its, itr))
        else:
            last = mine[-1]
            if last["ok"]:
                why = "never reached %.0e: best error %.2e at rtol %.1e" % (target, min(max(r["error_u_hat"], r["error_phi"]) for r in mine if r["ok"]), last["rtol"])
            else:
                where = last.get("t_reached")
                why = "failed at rtol %.1e%s: %s" % (last["rtol"], "" if where is None or (isinstance(where, float) and math.isnan(where)) else " (t_hat %.3g)" % where, last["flag"])
            print("%-13s %-24s %9s %10s %10s %11s %9s %9s %9s %11s %9s" % (peer, variant, "-", "-", "-", "-", "-", "-", "-", "-", "-"))
            notes.append("%s %s: %s" % (peer, variant, why))
    print()
    print("x time, x RHS: ratio to granstokes %s, its fastest variant at the target (median wall time of the whole solve;" % (base["variant"] if base else "-"))
    print("RHS evaluations including those for Jacobians). Each variant runs at the loosest tolerance of the quarter-decade ladder")
    print("at which its error (max over the output times, u_hat and phi) is at most the target. fit, x fit: the wall time at")
    print("the target error from a least-squares line through (ln error, ln time) of the rungs with errors within a factor")
    print("%g of it (the timed rung's median, one run of each other; %d rungs past the target are run for it), and its ratio" % (
        FIT_SPAN, problem.get("extra_rungs", 0)))
    print("to granstokes' fastest variant by that fit.")
    for n in notes:
        print("not in the table: " + n)
    # Each peer's fastest variant against granstokes' fastest: the ratios that matter.
    if base:
        print()
        print("each peer's fastest variant at the target (median wall time), as a multiple of granstokes %s (%.4f s):" % (base["variant"], base["wall_seconds"]))
        for peer, best in fastest(rows).items():
            if peer == "granstokes":
                continue
            if best:
                print("  %-10s %-28s %9.4f s  %6.1fx" % (peer, best["variant"], best["wall_seconds"], best["wall_seconds"] / base["wall_seconds"]))
            else:
                print("  %-10s no variant reached the target" % peer)
    one_step(rows, target)


# granstokes' ARKODE methods and their counterparts: (granstokes method word and table, peer, peer variant,
# how alike). Each DIRK runs under both step controls: `dirk-band:T` (the filtered control) and
# `dirk-band-arkode:T` (ARKODE's own).
ONE_STEP = [
    ("dirk-band", "ARKODE_TRBDF2_3_3_2", "diffsol", "tr_bdf2-sparse-analytic-jv", "same table (ARKODE's TRBDF2_3_3_2)"),
    ("dirk-band", "JKT_ESDIRK_4_4_3", "diffsol", "esdirk34-sparse-analytic-jv", "same table (diffsol's, a user table in ARKODE)"),
    ("dirk-band", "ARKODE_ESDIRK324L2SA_4_2_3", "scipy", "Radau-analytic", "nearest: Radau IIA order 5"),
    ("dirk-band", "ARKODE_ESDIRK325L2SA_5_2_3", "scipy", "Radau-analytic", "nearest: Radau IIA order 5"),
    ("dirk-band", "ARKODE_ESDIRK436L2SA_6_3_4", "scipy", "Radau-analytic", "nearest: Radau IIA order 5 (dirk's default table)"),
    ("dirk-band", "ARKODE_ESDIRK43I6L2SA_6_3_4", "scipy", "Radau-analytic", "nearest: Radau IIA order 5"),
    ("dirk-band", "ARKODE_QESDIRK436L2SA_6_3_4", "scipy", "Radau-analytic", "nearest: Radau IIA order 5"),
    ("dirk-band", "ARKODE_ESDIRK437L2SA_7_3_4", "scipy", "Radau-analytic", "nearest: Radau IIA order 5"),
    ("dirk-band", "ARKODE_ESDIRK547L2SA_7_4_5", "scipy", "Radau-analytic", "nearest: Radau IIA order 5, both order 5"),
    ("mri-band", None, "granstokes", "bdf-band", "granstokes' default"),
    ("erk", "TSITOURAS_7_4_5", "diffsol", "tsit45", "same table (diffsol's, a user table in ARKODE)"),
    ("erk", None, "scipy", "RK45", "same table (Dormand-Prince 5(4))"),
    ("erk", None, "scipy", "DOP853", "nearest: DOP853 is order 8, erk's DOPRI order 5"),
]


def one_step(rows, target):
    """Each ARKODE method of granstokes, under both step controls, against its counterpart and
    against bdf-band at the target error (median wall times, steps)."""
    def timed(peer, variant):
        return next((r for r in rows if r["peer"] == peer and r["variant"] == variant and r.get("timed")), None)

    def status(peer, variant):
        mine = [r for r in rows if r["peer"] == peer and r["variant"] == variant]
        if not mine:
            return "not run"
        t = timed(peer, variant)
        if t:
            return "%.4f s %d st" % (t["wall_seconds"], t["steps"]) if t.get("steps") is not None else "%.4f s" % t["wall_seconds"]
        last = mine[-1]
        return "no target" if last["ok"] else "failed %s" % (last["flag"] or "?")[:22]

    def name(word, table, arkode):
        w = word + ("-arkode" if arkode and word != "erk" else "")
        return w + (":" + table if table else "")

    bdf = timed("granstokes", "bdf-band")
    print()
    print("one-step methods at error %.0e, under the filtered control and ARKODE's own (arkode), against their counterpart:" % target)
    print("median time and steps; x peer: the counterpart's time over granstokes'; x bdf: granstokes' time over bdf-band's")
    head = "%-46s %-22s %-22s %-10s %-26s %-22s %8s %8s %8s  %s" % (
        "granstokes", "filtered", "arkode", "peer", "variant", "peer", "x peer", "x bdf", "steps/", "how alike")
    print(head)
    print("-" * len(head))
    for word, table, peer, variant, alike in ONE_STEP:
        f, a = name(word, table, False), name(word, table, True)
        tf, tp = timed("granstokes", f), timed(peer, variant)
        ratio = "%8.3g" % (tp["wall_seconds"] / tf["wall_seconds"]) if tf and tp else "%8s" % "-"
        xbdf = "%8.3g" % (tf["wall_seconds"] / bdf["wall_seconds"]) if tf and bdf else "%8s" % "-"
        steps = "%8.2f" % (tf["steps"] / tp["steps"]) if tf and tp and tp.get("steps") else "%8s" % "-"
        arkode = status("granstokes", a) if a != f else "-"
        print("%-46s %-22s %-22s %-10s %-26s %-22s %s %s %s  %s" % (
            f, status("granstokes", f), arkode, peer, variant, status(peer, variant), ratio, xbdf, steps, alike))
    print("steps/: granstokes' steps (filtered) over the counterpart's.")


def fastest(rows):
    """Each peer's fastest timed variant at the target (None when none reached it), in the order of the rows."""
    out = {}
    for peer in dict.fromkeys(r["peer"] for r in rows):
        timed = [r for r in rows if r["peer"] == peer and r.get("timed")]
        out[peer] = min(timed, key=lambda r: r["wall_seconds"]) if timed else None
    return out


def summary(dirs):
    """One line per case: granstokes' fastest variant and each other peer's fastest as a multiple of it."""
    print("each peer's fastest variant at the target error, as a multiple of granstokes' fastest (median wall times)")
    print("machine: %s, %d cores" % (cpu(), os.cpu_count()))
    lines = []
    for d in dirs:
        problem = json.load(open(os.path.join(d, "problem.json")))
        best = fastest(load(d, "granstokes") + load(d, "diffsol") + load(d, "scipy") + load(d, "sundae"))
        base = best.get("granstokes")
        cells = ["%-18s N = %-5d target %.0e" % (problem["case"], problem["cells"], problem["target_error"])]
        cells.append("granstokes %s %.4f s" % (base["variant"], base["wall_seconds"]) if base else "granstokes -")
        for peer, r in best.items():
            if peer == "granstokes":
                continue
            cells.append("%s %s %.1fx" % (peer, r["variant"], r["wall_seconds"] / base["wall_seconds"]) if r and base else "%s -" % peer)
        lines.append(" | ".join(cells))
    for line in lines:
        print(line)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--summary":
        summary(sys.argv[2:])
    else:
        main()
