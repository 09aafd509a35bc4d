//! A safeguarded Newton iteration for monotone increasing scalar functions,
//! shared by the rheology's inverse (docs/model.md §2) and the steady-state
//! concentration's constant of integration (§4.1).

/// Finds `x` in `[lo, hi]` with `f(x) = 0`, for `f` increasing with
/// `f(lo) <= 0 <= f(hi)`; `f` returns the value and the derivative. Newton
/// steps are taken when they stay inside the shrinking bracket, bisection
/// otherwise; stops when a step is below `tol * (1 + |x|)` or at the
/// rounding of `x` (two ulps: a tolerance finer than that would otherwise
/// let the iteration circle the root in rounding until its cap).
pub fn newton_bracketed(f: impl Fn(f64) -> (f64, f64), mut lo: f64, mut hi: f64, x0: f64, tol: f64) -> f64 {
    let mut x = x0.clamp(lo, hi);
    for _ in 0..200 {
        let (fx, dfx) = f(x);
        if fx == 0.0 {
            break;
        }
        if fx < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let small = |step: f64| step < tol * (1.0 + x.abs()) || step <= 2.0 * f64::EPSILON * x.abs();
        let newton = x - fx / dfx;
        // A Newton correction below the tolerance is convergence, even where
        // it cannot move x off the end of the bracket it just set.
        if dfx > 0.0 && small((newton - x).abs()) {
            return newton;
        }
        let next = if dfx > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if small((next - x).abs()) {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_roots_of_monotone_functions() {
        let r = super::newton_bracketed(|x| (x * x * x - 2.0, 3.0 * x * x), 0.0, 2.0, 0.0, 1e-15);
        assert!((r - 2f64.cbrt()).abs() < 1e-14);
        // A function whose Newton steps overshoot: the bracket keeps them in.
        let r = super::newton_bracketed(|x| (x.atan(), 1.0 / (1.0 + x * x)), -10.0, 20.0, 15.0, 1e-15);
        assert!(r.abs() < 1e-14);
    }
}
