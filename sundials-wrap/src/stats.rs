//! Every counter SUNDIALS keeps for a CVODE or IDA run.

/// Reads `long` counters into a [`Stats`]: `read_counters!(mem, stats; GetFn => field, ...)`.
/// A getter that fails (for instance, a linear-solver counter with none
/// attached) leaves its field at zero. Must be used in an `unsafe` block with
/// a live solver memory.
macro_rules! read_counters {
    ($m:expr, $s:expr; $($f:ident => $field:ident),* $(,)?) => {{
        let mut v: std::os::raw::c_long = 0;
        $(
            if crate::ffi::$f($m, &mut v) >= 0 {
                $s.$field = v as i64;
            }
        )*
    }};
}

/// Reads the last order, the last step and the current time.
macro_rules! read_step_info {
    ($m:expr, $s:expr; $order:ident, $step:ident, $time:ident) => {{
        let mut q: std::os::raw::c_int = 0;
        if crate::ffi::$order($m, &mut q) >= 0 {
            $s.last_order = q;
        }
        let mut h = 0.0;
        if crate::ffi::$step($m, &mut h) >= 0 {
            $s.last_step = h;
        }
        if crate::ffi::$time($m, &mut h) >= 0 {
            $s.current_time = h;
        }
    }};
}
pub(crate) use {read_counters, read_step_info};

/// Integrator statistics. For IDA, "rhs" means residual evaluations.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Internal steps taken.
    pub steps: i64,
    /// Right-hand side (residual) evaluations by the integrator itself.
    pub rhs_evals: i64,
    /// Evaluations spent by the linear solver on difference-quotient
    /// Jacobians or Jacobian-vector products (CVodeGetNumLinRhsEvals).
    pub rhs_evals_jac: i64,
    /// Evaluations spent by the band preconditioner's difference quotients.
    pub rhs_evals_precond: i64,
    /// Jacobian evaluations (user or difference quotient).
    pub jac_evals: i64,
    /// Linear-solver setups (matrix factorisations for direct solvers).
    pub lin_setups: i64,
    /// Linear iterations (iterative solvers).
    pub lin_iters: i64,
    /// Linear convergence failures (iterative solvers).
    pub lin_conv_fails: i64,
    /// Preconditioner evaluations and solves.
    pub prec_evals: i64,
    pub prec_solves: i64,
    /// Nonlinear iterations and convergence failures.
    pub nonlin_iters: i64,
    pub nonlin_conv_fails: i64,
    /// Local error test failures.
    pub err_test_fails: i64,
    /// IDACalcIC line-search backtracks (IDA only).
    pub backtracks: i64,
    /// Size and order of the last step taken.
    pub last_step: f64,
    pub last_order: i32,
    /// Time the integrator reached internally.
    pub current_time: f64,
    /// A multirate method's inner (fast) steps; 0 otherwise.
    pub fast_steps: i64,
    /// Forward sensitivities (CVODES, IDAS; 0 without): evaluations of
    /// the sensitivity right-hand side (residual) for all parameters,
    /// their error-test failures, their nonlinear iterations and
    /// convergence failures, and the linear-solver setups they caused.
    pub sens_rhs_evals: i64,
    pub sens_err_test_fails: i64,
    pub sens_nonlin_iters: i64,
    pub sens_nonlin_conv_fails: i64,
    pub sens_lin_setups: i64,
}

impl Stats {
    /// Adds the counters of a later segment of the same run (after a
    /// reinitialisation, which resets SUNDIALS' counters); the last step,
    /// order and time are the later segment's.
    pub fn accumulate(&mut self, later: &Stats) {
        self.add_counts(later);
        self.last_step = later.last_step;
        self.last_order = later.last_order;
        self.current_time = later.current_time;
    }

    /// Adds every counter of `other` (the steps, evaluations, setups,
    /// iterations and failures).
    pub fn add_counts(&mut self, other: &Stats) {
        self.steps += other.steps;
        self.fast_steps += other.fast_steps;
        self.rhs_evals += other.rhs_evals;
        self.rhs_evals_jac += other.rhs_evals_jac;
        self.rhs_evals_precond += other.rhs_evals_precond;
        self.jac_evals += other.jac_evals;
        self.lin_setups += other.lin_setups;
        self.lin_iters += other.lin_iters;
        self.lin_conv_fails += other.lin_conv_fails;
        self.prec_evals += other.prec_evals;
        self.prec_solves += other.prec_solves;
        self.nonlin_iters += other.nonlin_iters;
        self.nonlin_conv_fails += other.nonlin_conv_fails;
        self.err_test_fails += other.err_test_fails;
        self.backtracks += other.backtracks;
        self.sens_rhs_evals += other.sens_rhs_evals;
        self.sens_err_test_fails += other.sens_err_test_fails;
        self.sens_nonlin_iters += other.sens_nonlin_iters;
        self.sens_nonlin_conv_fails += other.sens_nonlin_conv_fails;
        self.sens_lin_setups += other.sens_lin_setups;
    }

    /// All right-hand side (residual) evaluations, including those spent
    /// on difference-quotient Jacobians and preconditioners.
    pub fn total_rhs_evals(&self) -> i64 {
        self.rhs_evals + self.rhs_evals_jac + self.rhs_evals_precond
    }
}
