//! Every key of a case, once: its name, default, admissible values and
//! meaning, and for a number its range and how to read and set it on the
//! typed [`Case`]. From this one table come the range checks of
//! `Case::validate` (on the typed values, no serialisation), the list of
//! known keys, which keys take whole numbers (a map's axis rounds them),
//! the typed setting of a map's point or a sweep's tolerance, and the table
//! of docs/cases.md (`granstokes cases --keys`; a test holds the document
//! to it). The solver's numbers are checked by `SolverOptions::validate`,
//! which owns the solver's rules; their rows here say the same.

use super::schema::{show, Case, Number, Range};
use crate::integration::{InputError, Perturbation, SOLVER_FIELDS};
use crate::physics::{InitialKind, Law, Model, WallCondition};

/// A number a key holds, typed: its range (where this table checks it),
/// whether it is whole, and how to read it from and write it into a case.
pub struct Numeric {
    pub range: Option<Range>,
    pub integer: bool,
    pub get: fn(&Case) -> Option<Number>,
    pub set: fn(&mut Case, Number),
}

/// One key of a case.
pub struct Key {
    pub name: &'static str,
    pub default: &'static str,
    pub admissible: &'static str,
    pub meaning: &'static str,
    /// `None` for a choice, a text, a path or a list.
    pub numeric: Option<Numeric>,
}

impl Key {
    /// Whether the key takes a whole number.
    pub fn integer(&self) -> bool {
        self.numeric.as_ref().is_some_and(|n| n.integer)
    }
}

/// A numeric key: its range, whether whole, and the typed field's reader
/// and writer.
macro_rules! numeric {
    ($name:literal, $default:literal, $range:expr, $integer:expr, $get:expr, $set:expr, $adm:literal, $meaning:literal) => {
        Key {
            name: $name,
            default: $default,
            admissible: $adm,
            meaning: $meaning,
            numeric: Some(Numeric { range: $range, integer: $integer, get: $get, set: $set }),
        }
    };
}
macro_rules! float {
    ($name:literal, $($f:ident).+, $default:literal, $range:expr, $adm:literal, $meaning:literal) => {
        numeric!($name, $default, $range, false, |c| Some(Number::Float(c.$($f).+)), |c, v| c.$($f).+ = v.value(), $adm, $meaning)
    };
}
macro_rules! float_opt {
    ($name:literal, $($f:ident).+, $default:literal, $range:expr, $adm:literal, $meaning:literal) => {
        numeric!($name, $default, $range, false, |c| c.$($f).+.map(Number::Float), |c, v| c.$($f).+ = Some(v.value()), $adm, $meaning)
    };
}
macro_rules! int {
    ($name:literal, $($f:ident).+, $t:ty, $default:literal, $range:expr, $adm:literal, $meaning:literal) => {
        numeric!($name, $default, $range, true, |c| Some(Number::Int(c.$($f).+ as i64)), |c, v| c.$($f).+ = v.whole() as $t, $adm, $meaning)
    };
}
macro_rules! int_opt {
    ($name:literal, $($f:ident).+, $default:literal, $range:expr, $adm:literal, $meaning:literal) => {
        numeric!($name, $default, $range, true, |c| c.$($f).+.map(Number::Int), |c, v| c.$($f).+ = Some(v.whole()), $adm, $meaning)
    };
}
macro_rules! other {
    ($name:literal, $default:literal, $adm:literal, $meaning:literal) => {
        Key { name: $name, default: $default, admissible: $adm, meaning: $meaning, numeric: None }
    };
}

use Range::{Above, Integer, UnitOpen, Within};

/// The largest grid (`grid.cells`).
pub const MAX_CELLS: i64 = 1_000_000;

/// Every key of a case, in the order of docs/cases.md.
pub static KEYS: &[Key] = &[
    other!("name", "the file's name, each character it cannot hold as `_` (`my case.toml`: `my_case`)", "a plain file name of at most 100 characters: letters and digits (of any script), `-`, `_`, `.`; not `.` or `..`", "the case's name; it names the directory `out/<name>`"),
    other!("description", "empty", "any text", "what the case is"),
    other!("model", "`auto`", "`auto`, `coupled`, `momentum`, `segregation`, `quasi-static` (needs `solver.integrator = \"ida\"`)", "the equations solved (docs/model.md §3); `auto` is `momentum` where phi can never change"),
    float!("material.grain_density", material.grain_density, "2500", Some(Within(1.0, 1e5)), "1 … 1e5 kg/m³", "the grains' density rho_s"),
    float!("material.solid_fraction", material.solid_fraction, "0.6", Some(Above(0.0, 1.0)), "0 < Phi <= 1", "the solid volume fraction Phi"),
    float!("material.gravity", material.gravity, "9.81", Some(Within(1e-3, 1e3)), "1e-3 … 1e3 m/s²", "gravity g"),
    other!("rheology.law", "`regularised`", "`regularised`, `jop`", "the friction law mu(I) (docs/model.md §2)"),
    float!("rheology.mu1", rheology.mu1, "0.342", Some(Above(0.0, 10.0)), "0 < mu1 <= 10", "mu_1 of mu(I) (§2)"),
    float!("rheology.mu2", rheology.mu2, "0.557", Some(Above(0.0, 10.0)), "0 < mu2 <= 10; above `rheology.mu1`", "mu_2 of mu(I) (§2)"),
    float!("rheology.i0", rheology.i0, "0.069", Some(Within(1e-6, 1e3)), "1e-6 … 1e3", "I_0 of mu(I) (§2)"),
    float!("rheology.mu_inf", rheology.mu_inf, "0.05", Some(Within(0.0, 10.0)), "0 … 10", "the upper branch's quadratic coefficient mu_inf (docs/model.md §2)"),
    float!("rheology.alpha", rheology.alpha, "1.9", Some(Within(1e-3, 10.0)), "1e-3 … 10", "the low branch's alpha, mu = sqrt(alpha / ln(A_reg / I)) (§2)"),
    float!("rheology.i1", rheology.i1, "0.005", Some(Within(1e-12, 10.0)), "1e-12 … 10", "where the low branch meets the upper, I_1 (§2)"),
    float_opt!("rheology.a_reg", rheology.a_reg, "computed for continuity", Some(Within(1e-12, 1e12)), "above `rheology.i1`, at most 1e12", "the low branch's constant A_reg (§2)"),
    float!("rheology.i_min", rheology.i_min, "1e-8", Some(Within(1e-20, 1.0)), "1e-20 … 1; below `rheology.i1` for the regularised law (at 1e-30 the first step's Newton iteration fails)", "where the low branch joins the creep floor, I_min (§2)"),
    other!("rheology.joint", "`smooth`", "`smooth`, `chord`", "how the law is joined at I_min (§2)"),
    float_opt!("rheology.blend", rheology.blend, "0.1 where the branches jump at `i1` (an `a_reg` other than the continuous one), else 0", Some(Within(0.0, 10.0)), "0 … 10 (half-width in `ln I`; 0: no blend)", "the blend of the branches at I_1 (§2)"),
    float!("mixture.d_large", mixture.d_large, "143e-6", Some(Within(1e-7, 1.0)), "1e-7 … 1 m", "the large grains' diameter d_l"),
    float!("mixture.size_ratio", mixture.size_ratio, "2", Some(Within(1.0, 100.0)), "1 … 100", "the size ratio R_d = d_l / d_s"),
    float!("mixture.chi_mu", mixture.chi_mu, "0", Some(UnitOpen), "-1 < chi_mu < 1", "the friction asymmetry chi_mu"),
    float!("segregation.diffusion", segregation.diffusion, "0.108", Some(Within(1e-12, 1e3)), "1e-12 … 1e3", "the diffusivity's constant A (§1)"),
    float!("segregation.b", segregation.b, "0.3744", Some(Within(0.0, 100.0)), "0 … 100", "the segregation flux's b (docs/model.md §1)"),
    float!("segregation.e", segregation.e, "2.0957", Some(Within(0.0, 100.0)), "0 … 100", "the segregation flux's E (§1)"),
    other!("wall.condition", "`velocity`", "`velocity`, `stress`", "what the plate imposes"),
    float!("wall.pressure", wall.pressure, "100", Some(Within(1e-3, 1e9)), "1e-3 … 1e9 Pa", "the plate's pressure p_w"),
    float!("wall.velocity", wall.velocity, "0.2", Some(Within(1e-6, 1e3)), "1e-6 … 1e3 m/s", "the plate's velocity u_w"),
    float!("wall.friction", wall.friction, "0.5", Some(Above(0.0, 10.0)), "above `rheology.mu1`, at most 10; with a stress wall and a law that saturates at `mu2` (Jop's, or `mu_inf = 0`), below `mu2`", "the wall friction mu_w"),
    other!("pressure.profile", "`constant`", "`constant`, `lithostatic`", "the pressure's profile in depth"),
    float_opt!("domain.depth", domain.depth, "the sheared-layer depth h", Some(Within(1e-6, 1e3)), "1e-6 … 1e3 m", "the domain's depth H"),
    other!("initial.kind", "`graded`", "`graded`, `mixed`, `inverse`, `file`", "the initial concentration (docs/model.md §3)"),
    float!("initial.phi", initial.phi, "0.5", Some(Within(0.0, 1.0)), "0 … 1", "phibar (graded, inverse) or phi0 (mixed)"),
    other!("initial.file", "none", "with `kind = \"file\"`: a regular file of at most 64 MB, a CSV with columns `z_hat,phi_s`, both finite, `z_hat` increasing and covering [0, 1], `phi_s` in [0, 1]; a relative path is the working directory's, else the case file's directory's", "the initial profile's file"),
    int!("grid.cells", grid.cells, i64, "200", Some(Integer(4, MAX_CELLS)), "4 … 1 000 000; for `run` (and Python's `run`), at most about 1 GB of profiles (cells × output times)", "the cells N"),
    other!("solver.integrator", "`bdf`", "`bdf`, `adams`, `ida` (SUNDIALS' CVODE and IDA); `erk`, `dirk`, `imex`, `mri` (ARKODE's explicit, diagonally implicit, additive and multirate methods; `imex` and `mri` need `model = \"coupled\"`, and `mri` a matrix: `band`, `dense` or `klu`)", "the integrator"),
    other!("solver.table", "`erk`: `ARKODE_DORMAND_PRINCE_7_4_5`; `dirk` and `mri`: `ARKODE_ESDIRK436L2SA_6_3_4`; `imex`: `ARKODE_ARK436L2SA_DIRK_6_3_4`", "for `erk` one of ARKODE's explicit tables, for `dirk` (and `mri`'s inner integrator) one of its diagonally implicit ones, for `imex` the implicit half of an additive pair (run with its `_ERK_` partner), by SUNDIALS' name (a wrong name is refused listing the right ones)", "the Runge–Kutta table"),
    other!("solver.coupling", "`ARKODE_MRI_GARK_ESDIRK34a`", "with `mri`: one of ARKODE's explicit or implicit MRI couplings (`ARKODE_MIS_KW3`, `ARKODE_MRI_GARK_ERK33a`, `ARKODE_MRI_GARK_ERK45a`, `ARKODE_MRI_GARK_IRK21a`, `ARKODE_MRI_GARK_ESDIRK34a`, `ARKODE_MRI_GARK_ESDIRK46a`)", "the multirate coupling"),
    float!("solver.slow_factor", solver.options.slow_factor, "1", Some(Within(1e-6, 1e6)), "1e-6 … 1e6", "`mri`: the slow step is this times `rtol^(1/q)` times the time reached (docs/numerics.md)"),
    other!("solver.step_control", "`filtered`", "`filtered` (the program's PI controller on the filtered error estimate), `arkode` (ARKODE's own adaptivity); for `dirk`, `imex` and `mri`'s inner DIRK (the other integrators' steps are their library's)", "who controls a one-step method's steps (docs/numerics.md)"),
    float_opt!("solver.step_safety", solver.options.step_safety, "0.9", Some(Above(0.0, 1.0)), "0 < safety <= 1", "the step controller's safety factor"),
    float_opt!("solver.step_bias", solver.options.step_bias, "1", Some(Within(1e-6, 1e6)), "1e-6 … 1e6", "the error estimate's multiplier in the step formula (not in the test)"),
    float_opt!("solver.step_growth", solver.options.step_growth, "10 (`filtered`), 20 (`arkode`)", None, "> 1, finite", "the largest factor a step grows by"),
    float_opt!("solver.step_shrink", solver.options.step_shrink, "0.2 (`filtered`), 0.3 (`arkode`)", None, "0 < shrink < 1", "the smallest factor a rejected step is cut to"),
    float_opt!("solver.step_hold", solver.options.step_hold, "1 (no hold)", None, "at least 1, below `solver.step_growth`", "growth factors up to this keep the step"),
    float_opt!("solver.step_k_i", solver.options.step_k_i, "1", Some(Within(1e-6, 2.0)), "0 < k_i <= 2", "the controller's integral gain (exponent k_i / k, k the estimate's order)"),
    float_opt!("solver.step_k_p", solver.options.step_k_p, "0 (the I controller)", Some(Within(0.0, 2.0)), "0 … 2", "the controller's proportional gain"),
    int_opt!("solver.step_max_rejects", solver.options.step_max_rejects, "20", Some(Integer(1, 1000)), "1 … 1000", "error-test failures allowed in one step"),
    other!("solver.deduce_rhs", "`true`", "`true`, `false` (not with `solver.step_control = \"filtered\"`)", "ARKStep: the implicit stages' derivatives deduced from their values rather than evaluated (docs/numerics.md)"),
    int_opt!("solver.max_nonlin_iters", solver.options.max_nonlin_iters, "SUNDIALS' (3 for CVODE and ARKStep, 4 for IDA)", Some(Integer(1, 100)), "1 … 100", "the Newton iterations of one nonlinear solve (a step of CVODE or IDA, a stage of ARKStep)"),
    int_opt!("solver.predictor", solver.options.predictor, "2 (`filtered`), 0 (`arkode`)", Some(Integer(0, 5)), "0 … 5 (ARKODE's predictors: 0 the step's start, 1 and 2 the last step's interpolant of highest and of variable order, …)", "ARKStep: the first guess of each stage's Newton iteration"),
    other!("solver.linear_solver", "`band`", "`band`, `dense`, `klu`, `gmres`", "the linear solver"),
    other!("solver.jacobian", "`analytic`", "`analytic`, `dq` (not with `klu`; with `gmres`, `analytic` is the exact Jacobian-times-vector product, for CVODE and IDA)", "the Jacobian"),
    other!("solver.nonlinear", "`newton`", "`newton`, `fixed-point` (CVODE only)", "the nonlinear iteration"),
    other!("solver.preconditioner", "`band`", "`band` (CVODE's, with `gmres`), `none`", "GMRES's preconditioner"),
    float!("solver.rtol", solver.options.rtol, "1e-8", None, "0 < rtol < 1", "the relative tolerance"),
    float!("solver.atol", solver.options.atol, "1e-10", None, "1e-300 or more (so that the error weights `1/atol` are finite), finite", "the absolute tolerance"),
    float_opt!("solver.atol_u", solver.atol_u, "`atol` (u_hat's capped at a tenth of the creep scale)", Some(Within(1e-300, 1e300)), "1e-300 … 1e300", "u_hat's absolute tolerance"),
    float_opt!("solver.atol_phi", solver.atol_phi, "`atol`", Some(Within(1e-300, 1e300)), "1e-300 … 1e300", "phi's absolute tolerance"),
    int!("solver.max_steps", solver.options.max_steps, i64, "500 000", None, ">= 1 (steps per output interval)", "the steps per output interval before too much work"),
    int!("solver.recoveries", solver.options.recoveries, i64, "4", None, "0 … 20 (automatic restarts per run; 0: none)", "the automatic restarts"),
    int_opt!("solver.max_order", solver.options.max_order, "the integrator's (5 for BDF and IDA, 12 for Adams)", None, "1 … 5 (1 … 12 for Adams); not for `erk`, `dirk`, `imex` and `mri` (a table's order is fixed)", "the highest order"),
    float_opt!("solver.init_step", solver.options.init_step, "the integrator's estimate", None, "1e-300 or more, finite", "the first step"),
    int!("solver.lsetup_frequency", solver.options.lsetup_frequency, i64, "5", None, ">= 1", "CVODE: steps between linear-solver setups"),
    int!("solver.jac_eval_frequency", solver.options.jac_eval_frequency, i64, "1", None, ">= 1", "CVODE: steps between Jacobian evaluations"),
    float!("solver.delta_gamma_max", solver.options.delta_gamma_max, "1.0", None, "> 0, finite", "CVODE: the change of gamma that forces a setup"),
    float_opt!("solver.nonlin_conv_coef", solver.options.nonlin_conv_coef, "SUNDIALS' (0.1 CVODE, 0.33 IDA)", None, "0 < c < 1", "the nonlinear convergence test's safety factor"),
    float_opt!("solver.eps_lin", solver.options.eps_lin, "SUNDIALS' 0.05", None, "0 < e < 1", "GMRES's tolerance, a fraction of the nonlinear one"),
    other!("solver.kernels", "`optimised`", "`optimised`, `sundials` (a build without the feature `kernels` runs SUNDIALS' own)", "the vector, band and Newton kernels"),
    int!("solver.threads", solver.options.threads, i64, "0 (two where the machine has two cores or more, one inside a batch's thread pool)", None, "0, 1, 2 (at most the machine's cores): the kernels' threads for systems of 4 096 unknowns (2 048 cells) or more (smaller ones run on one); the results do not depend on it; where the other core is busy, 1 is faster", "the kernels' threads"),
    other!("output.times", "1, 10, …, 1e5", "at least one; positive, finite, increasing", "the output times in t_hat"),
    int!("output.per_decade", output.per_decade, u32, "0", Some(Integer(0, 1000)), "0 … 1000", "log-spaced output times added per decade"),
];

/// The key named `name`.
pub fn key(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// The table of docs/cases.md: a row per key.
pub fn markdown_table() -> String {
    let mut s = String::from("| key | default | admissible | meaning |\n|---|---|---|---|\n");
    for k in KEYS {
        s.push_str(&format!("| `{}` | {} | {} | {} |\n", k.name, k.default, k.admissible, k.meaning));
    }
    s
}

/// Whether `key` takes a whole number (the table of keys, [`KEYS`]).
pub fn is_integer_key(name: &str) -> bool {
    key(name).is_some_and(|k| k.integer())
}


impl Case {
    /// The checks that types cannot express, on the typed values; each
    /// names the key. The numeric keys' ranges are the table of keys
    /// ([`KEYS`]); the rules between keys follow it, and the solver's
    /// are `SolverOptions::validate`'s.
    pub fn validate(&self) -> Result<(), InputError> {
        for k in KEYS {
            if let Some((range, number)) = k.numeric.as_ref().and_then(|n| Some((n.range?, (n.get)(self)?))) {
                range.check(k.name, number)?;
            }
        }
        let r = &self.rheology;
        if r.mu2 <= r.mu1 {
            return Err(InputError::new("rheology.mu2", format!("must exceed rheology.mu1 = {}, got {}", show(r.mu1), show(r.mu2))));
        }
        if r.law == Law::Regularised && r.i_min >= r.i1 {
            return Err(InputError::new("rheology.i_min", format!("must be below rheology.i1 = {}, got {}", show(r.i1), show(r.i_min))));
        }
        if let Some(a) = r.a_reg {
            if !(a > r.i1) {
                return Err(InputError::new("rheology.a_reg", format!("must exceed rheology.i1 = {}, got {}", show(r.i1), show(a))));
            }
        }
        if self.wall.friction <= r.mu1 {
            return Err(InputError::new(
                "wall.friction",
                format!("must exceed rheology.mu1 = {} (otherwise no layer is sheared), got {}", show(r.mu1), show(self.wall.friction)),
            ));
        }
        // Without mu_inf the law saturates at mu2 as I grows: a plate that
        // applies a friction of mu2 or more accelerates without bound.
        let saturates = r.law == Law::Jop || r.mu_inf == 0.0;
        if saturates && self.wall.condition == WallCondition::Stress && self.wall.friction >= r.mu2 {
            return Err(InputError::new(
                "wall.friction",
                format!(
                    "with wall.condition = \"stress\", must be below rheology.mu2 = {} (the most that {} can carry; the layer would accelerate without bound), got {}",
                    show(r.mu2),
                    if r.law == Law::Jop { "Jop's law" } else { "the law with mu_inf = 0" },
                    show(self.wall.friction)
                ),
            ));
        }
        if self.initial.kind == InitialKind::File {
            match &self.initial.file {
                None => return Err(InputError::new("initial.file", "initial.kind = \"file\" needs initial.file")),
                Some(f) if !f.exists() => {
                    return Err(InputError::new("initial.file", format!("{} does not exist", f.display())))
                }
                _ => {}
            }
        }
        self.solver
            .options
            .validate_in(&SOLVER_FIELDS, (self.resolved_model() == Model::QuasiStatic).then_some(crate::integration::QUASI_STATIC))
            .map_err(InputError::from_solver_option)?;
        if let Some(why) = crate::integration::split_refusal(self.resolved_model(), self.solver.options.integrator) {
            return Err(InputError::new("solver.integrator", why));
        }
        let t = &self.output.times;
        if t.is_empty() {
            return Err(InputError::new("output.times", "needs at least one time"));
        }
        if let Some(v) = t.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            return Err(InputError::new("output.times", format!("must be positive and finite, got {}", show(*v))));
        }
        if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
            return Err(InputError::new("output.times", format!("must increase strictly, but {} is followed by {}", show(w[0]), show(w[1]))));
        }
        Ok(())
    }

    /// This case with numeric keys set to `values` (typed, through the
    /// table of keys), checked by the same rules as a case read from a
    /// file: a map's point, a sweep's tolerance.
    pub fn with_numbers(&self, values: &[(&str, f64)]) -> Result<Case, InputError> {
        let mut c = self.clone();
        for (name, v) in values {
            let numeric = key(name)
                .and_then(|k| k.numeric.as_ref())
                .ok_or_else(|| InputError::new(*name, "is not a numeric case key (docs/cases.md lists them)"))?;
            let n = if numeric.integer { Number::Int(v.round() as i64) } else { Number::Float(*v) };
            // Checked before it is stored (a whole number's field may be narrower than i64).
            if let Some(range) = numeric.range {
                range.check(name, n)?;
            }
            (numeric.set)(&mut c, n);
        }
        c.validate()?;
        Ok(c)
    }


    /// Parameter `name` of a sensitivity run: its value and scale, and this
    /// case at `value ± RELATIVE_STEP * scale` (the value itself at the
    /// end of the key's range, where the difference is one-sided), each
    /// checked as a case. Refused: a key that is not a number, that changes
    /// the grid, the output times or the solver, or that has no value of
    /// its own here.
    pub fn perturbation(&self, name: &str) -> Result<Perturbation, InputError> {
        let refuse = |why: &str| Err(InputError::new(name, why.to_string()));
        let Some(k) = key(name) else {
            return refuse("is not a case key (docs/cases.md lists them)");
        };
        let Some(numeric) = k.numeric.as_ref() else {
            return refuse("is a choice, a text or a list, not a number: a sensitivity is to a number that enters the equations");
        };
        if name.starts_with("solver.") {
            return refuse("is a solver setting, not a parameter of the equations");
        }
        if name.starts_with("output.") || numeric.integer {
            return refuse("changes the number of cells or the output times, not a parameter of the equations");
        }
        let Some(value) = (numeric.get)(self).map(|n| n.value()) else {
            return refuse("has no value of its own in this case (it is computed from others): set it to take its sensitivity");
        };
        let scale = if value != 0.0 { value.abs() } else { 1.0 };
        let delta = crate::integration::RELATIVE_STEP * scale;
        let at = |v: f64| self.with_numbers(&[(name, v)]).and_then(|c| c.scene()).ok().map(|s| (v, s));
        let base = || self.scene().map(|s| (value, s));
        let (lo, hi) = match (at(value - delta), at(value + delta)) {
            (Some(l), Some(h)) => (l, h),
            (Some(l), None) => (l, base()?),
            (None, Some(h)) => (base()?, h),
            (None, None) => return refuse("cannot be moved by a small step either way within its admissible range"),
        };
        Ok(Perturbation { key: name.to_string(), value, scale, lo, hi })
    }
}

