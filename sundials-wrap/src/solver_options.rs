//! The one vocabulary of integration methods: which SUNDIALS integrator,
//! nonlinear solver, linear solver, Jacobian and preconditioner, with the
//! tolerances and step controls. Serde-able (a case file's `[solver]` keys
//! are these fields), nameable (`bdf-band`, `ida-klu`, `bdf-gmres-noprec`,
//! …, for `--methods`), and validated here, once, with every pairing rule.
//! It names no physics: the caller says only whether its system is
//! differential-algebraic.

use serde::{Deserialize, Serialize};

use crate::step_control::{ControlSettings, StepControl};

/// The integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// CVODE, backward differentiation formulas (orders 1-5).
    Bdf,
    /// CVODE, Adams-Moulton (orders 1-12).
    Adams,
    /// IDA on the residual `M y' - f(y)`.
    Ida,
    /// ARKODE's ERKStep: an explicit Runge–Kutta table.
    Erk,
    /// ARKODE's ARKStep, implicit only: a diagonally implicit Runge–Kutta table.
    Dirk,
    /// ARKODE's ARKStep ImEx: an additive pair of tables on the system's
    /// split into a stiff implicit and a non-stiff explicit part.
    Imex,
    /// ARKODE's MRIStep: the system's slow part by a multirate coupling at
    /// a fixed slow step, its fast part by an inner DIRK (ARKStep).
    Mri,
}

impl Integrator {
    /// Its word in a method's name and in `solver.integrator`.
    pub fn word(self) -> &'static str {
        match self {
            Integrator::Bdf => "bdf",
            Integrator::Adams => "adams",
            Integrator::Ida => "ida",
            Integrator::Erk => "erk",
            Integrator::Dirk => "dirk",
            Integrator::Imex => "imex",
            Integrator::Mri => "mri",
        }
    }

    /// A one-step method of ARKODE, which takes a Butcher table (for
    /// `mri`, its coupling; see [`Integrator::tables`]).
    pub fn takes_table(self) -> bool {
        matches!(self, Integrator::Erk | Integrator::Dirk | Integrator::Imex | Integrator::Mri)
    }

    /// The tables its method's name may name (SUNDIALS' names) and its
    /// default: Butcher tables, for `imex` the implicit half of a pair,
    /// for `mri` the coupling (its inner DIRK's table is `solver.table`).
    pub fn tables(self) -> (&'static [&'static str], Option<&'static str>) {
        match self {
            Integrator::Erk => (ERK_TABLES, Some(DEFAULT_ERK_TABLE)),
            Integrator::Dirk => (DIRK_TABLES, Some(DEFAULT_DIRK_TABLE)),
            Integrator::Imex => (IMEX_TABLES, Some(DEFAULT_IMEX_TABLE)),
            Integrator::Mri => (MRI_COUPLINGS, Some(DEFAULT_MRI_COUPLING)),
            _ => (&[], None),
        }
    }

    /// It splits the system (`imex`, `mri`): the system must say how.
    pub fn splits(self) -> bool {
        matches!(self, Integrator::Imex | Integrator::Mri)
    }

    /// Its steps are a DIRK's, which the program's filtered control or
    /// ARKODE's own choose (`solver.step_control`; `mri`: its inner DIRK's).
    pub fn controls_steps(self) -> bool {
        matches!(self, Integrator::Dirk | Integrator::Imex | Integrator::Mri)
    }

    /// It solves a nonlinear system at each step (needs a linear solver).
    pub fn implicit(self) -> bool {
        !matches!(self, Integrator::Erk)
    }
}

/// ARKODE 5.4's explicit tables (`ARKODE_ERKTableID` of arkode_butcher_erk.h)
/// and the explicit user tables of [`crate::tables`].
pub const ERK_TABLES: &[&str] = &[
    "ARKODE_HEUN_EULER_2_1_2",
    "ARKODE_BOGACKI_SHAMPINE_4_2_3",
    "ARKODE_ARK324L2SA_ERK_4_2_3",
    "ARKODE_ZONNEVELD_5_3_4",
    "ARKODE_ARK436L2SA_ERK_6_3_4",
    "ARKODE_SAYFY_ABURUB_6_3_4",
    "ARKODE_CASH_KARP_6_4_5",
    "ARKODE_FEHLBERG_6_4_5",
    "ARKODE_DORMAND_PRINCE_7_4_5",
    "ARKODE_ARK548L2SA_ERK_8_4_5",
    "ARKODE_VERNER_8_5_6",
    "ARKODE_FEHLBERG_13_7_8",
    "ARKODE_KNOTH_WOLKE_3_3",
    "ARKODE_ARK437L2SA_ERK_7_3_4",
    "ARKODE_ARK548L2SAb_ERK_8_4_5",
    // granstokes' user table (crate::tables), the method of diffsol's Tsit45.
    "TSITOURAS_7_4_5",
];

/// ARKODE 5.4's diagonally implicit tables (`ARKODE_DIRKTableID` of
/// arkode_butcher_dirk.h) and the implicit user tables of [`crate::tables`].
pub const DIRK_TABLES: &[&str] = &[
    "ARKODE_SDIRK_2_1_2",
    "ARKODE_BILLINGTON_3_3_2",
    "ARKODE_TRBDF2_3_3_2",
    "ARKODE_KVAERNO_4_2_3",
    "ARKODE_ARK324L2SA_DIRK_4_2_3",
    "ARKODE_CASH_5_2_4",
    "ARKODE_CASH_5_3_4",
    "ARKODE_SDIRK_5_3_4",
    "ARKODE_KVAERNO_5_3_4",
    "ARKODE_ARK436L2SA_DIRK_6_3_4",
    "ARKODE_KVAERNO_7_4_5",
    "ARKODE_ARK548L2SA_DIRK_8_4_5",
    "ARKODE_ARK437L2SA_DIRK_7_3_4",
    "ARKODE_ARK548L2SAb_DIRK_8_4_5",
    "ARKODE_ESDIRK324L2SA_4_2_3",
    "ARKODE_ESDIRK325L2SA_5_2_3",
    "ARKODE_ESDIRK32I5L2SA_5_2_3",
    "ARKODE_ESDIRK436L2SA_6_3_4",
    "ARKODE_ESDIRK43I6L2SA_6_3_4",
    "ARKODE_QESDIRK436L2SA_6_3_4",
    "ARKODE_ESDIRK437L2SA_7_3_4",
    "ARKODE_ESDIRK547L2SA_7_4_5",
    "ARKODE_ESDIRK547L2SA2_7_4_5",
    // granstokes' user table (crate::tables), the method of diffsol's ESDIRK34.
    "JKT_ESDIRK_4_4_3",
];

/// ARKODE 5.4's additive ImEx pairs by their implicit halves: each
/// `..._DIRK_...` runs with its `..._ERK_...` partner ([`imex_partner`]).
pub const IMEX_TABLES: &[&str] = &[
    "ARKODE_ARK324L2SA_DIRK_4_2_3",
    "ARKODE_ARK436L2SA_DIRK_6_3_4",
    "ARKODE_ARK437L2SA_DIRK_7_3_4",
    "ARKODE_ARK548L2SA_DIRK_8_4_5",
    "ARKODE_ARK548L2SAb_DIRK_8_4_5",
];

/// The explicit half of an ImEx pair of [`IMEX_TABLES`].
pub fn imex_partner(dirk: &str) -> String {
    dirk.replace("_DIRK_", "_ERK_")
}

/// ARKODE 5.4's explicit and implicit MRI couplings (`ARKODE_MRITableID`
/// of arkode_mristep.h, without the ImEx ones).
pub const MRI_COUPLINGS: &[&str] = &[
    "ARKODE_MIS_KW3",
    "ARKODE_MRI_GARK_ERK33a",
    "ARKODE_MRI_GARK_ERK45a",
    "ARKODE_MRI_GARK_IRK21a",
    "ARKODE_MRI_GARK_ESDIRK34a",
    "ARKODE_MRI_GARK_ESDIRK46a",
];

/// ARKODE 5.4's ImEx MRI couplings: they need the slow part split again,
/// which the model's slow part (segregation, one function) is not.
pub const IMEX_MRI_COUPLINGS: &[&str] = &["ARKODE_IMEX_MRI_GARK3a", "ARKODE_IMEX_MRI_GARK3b", "ARKODE_IMEX_MRI_GARK4"];

/// `imex`'s pair: Kennedy & Carpenter's ARK4(3)6L[2]SA (ARKStep's own
/// default ImEx method of order 4).
pub const DEFAULT_IMEX_TABLE: &str = "ARKODE_ARK436L2SA_DIRK_6_3_4";
/// `mri`'s coupling: the implicit MRI-GARK-ESDIRK34a of order 3 (an
/// explicit one would hold the slow step to segregation diffusion's
/// stability limit; docs/numerics.md).
pub const DEFAULT_MRI_COUPLING: &str = "ARKODE_MRI_GARK_ESDIRK34a";

/// `erk`'s table: Dormand–Prince 5(4), the method of SciPy's RK45.
pub const DEFAULT_ERK_TABLE: &str = "ARKODE_DORMAND_PRINCE_7_4_5";
/// `dirk`'s table: an L-stable, stiffly accurate ESDIRK of order 4
/// (Kennedy & Carpenter's 6-stage ESDIRK4(3)6L[2]SA).
pub const DEFAULT_DIRK_TABLE: &str = "ARKODE_ESDIRK436L2SA_6_3_4";

/// `name` as one of `integrator`'s tables, or why not (listing them).
pub fn table_of(integrator: Integrator, name: &str) -> Result<&'static str, String> {
    let (tables, _) = integrator.tables();
    if tables.is_empty() {
        return Err(format!("{} takes no table (erk, dirk, imex and mri do)", integrator.word()));
    }
    tables.iter().copied().find(|t| *t == name).ok_or_else(|| {
        let known = |l: &[&str]| l.contains(&name);
        let kind = match integrator {
            Integrator::Mri if known(IMEX_MRI_COUPLINGS) => format!("`{name}` is an ImEx coupling, and the slow part (segregation) is one function"),
            Integrator::Mri if known(ERK_TABLES) || known(DIRK_TABLES) => format!("`{name}` is a Butcher table, not an MRI coupling"),
            Integrator::Mri => format!("`{name}` is no MRI coupling ARKODE 5.4 knows"),
            Integrator::Imex if known(DIRK_TABLES) || known(ERK_TABLES) => format!("`{name}` is not the implicit half of an additive pair"),
            Integrator::Erk if known(DIRK_TABLES) => format!("`{name}` is not an explicit table"),
            Integrator::Dirk if known(ERK_TABLES) => format!("`{name}` is not an implicit table"),
            _ if known(MRI_COUPLINGS) || known(IMEX_MRI_COUPLINGS) => format!("`{name}` is an MRI coupling, not a Butcher table"),
            _ => format!("`{name}` is no table ARKODE 5.4 knows (nor a user table of granstokes)"),
        };
        format!("{kind}; {} takes {}", integrator.word(), tables.join(", "))
    })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverKind {
    Band,
    Dense,
    Klu,
    Gmres,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianKind {
    /// The caller's Jacobian.
    Analytic,
    /// SUNDIALS' difference quotients.
    Dq,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NonlinearKind {
    Newton,
    FixedPoint,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreconditionerKind {
    /// CVODE's banded difference-quotient preconditioner (GMRES only).
    Band,
    None,
}

/// Which implementation of SUNDIALS' serial vector operations, band matrix
/// operations, band LU and (for BDF with the band solver) Newton iteration
/// runs: sundials-wrap's optimised C kernels (`csrc/kernels.h` states what
/// each replaces and how equal it is) or the linked SUNDIALS' own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernels {
    #[default]
    Optimised,
    Sundials,
}

impl Kernels {
    /// This choice where the build has the optimised kernels (the cargo
    /// feature `kernels`, on by default), SUNDIALS' own otherwise.
    pub fn effective(self) -> Kernels {
        if crate::fast::BUILT {
            self
        } else {
            Kernels::Sundials
        }
    }
}

/// The smallest absolute tolerance (and first step): below it `1/atol`
/// overflows and the error weights are not finite.
pub const MIN_ATOL: f64 = 1e-300;

/// A number as a message shows it: an exponent when very large or small.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A bad option: the field (as in a case's `[solver]` section) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {reason}")]
pub struct OptionError {
    pub key: String,
    pub reason: String,
}

/// The choices a method name spells: `bdf-band`, `ida-klu-dq`,
/// `dirk-band:ARKODE_TRBDF2_3_3_2`, …
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MethodChoice {
    pub integrator: Integrator,
    pub nonlinear: NonlinearKind,
    pub linear_solver: LinearSolverKind,
    pub jacobian: JacobianKind,
    pub preconditioner: PreconditionerKind,
    /// A one-step method's table (one of its [`Integrator::tables`]); its default when `None`.
    pub table: Option<&'static str>,
    /// Who controls a DIRK's steps (`dirk`, `imex`, `mri`'s inner DIRK).
    pub control: StepControl,
}

/// The methods of `--methods default`.
pub const DEFAULT_METHODS: &str = "bdf-band,bdf-klu,bdf-dense,bdf-gmres,ida-band,adams-band";

impl MethodChoice {
    /// Parses a name made of `-`-separated words, in any order: an
    /// integrator `bdf | adams | ida`; a linear solver `band | dense | klu |
    /// gmres` (default band) or `fixedpoint` (no linear solver, CVODE only);
    /// `dq` for difference-quotient Jacobians (GMRES's products are
    /// difference quotients unless `analytic` is named: then the exact
    /// product from the analytic Jacobian, CVODE and IDA);
    /// `noprec` for GMRES without the band preconditioner; `arkode` (or
    /// `filtered`, the default) for who controls a DIRK's steps.
    pub fn parse(name: &str) -> Result<MethodChoice, String> {
        let mut m = SolverOptions::default().method();
        let mut seen_integrator = false;
        let (name, table) = match name.trim().split_once(':') {
            Some((n, t)) => (n, Some(t.trim())),
            None => (name.trim(), None),
        };
        let analytic_named = name.split('-').any(|w| w == "analytic");
        for w in name.split('-') {
            match w {
                "bdf" | "adams" | "ida" | "erk" | "dirk" | "imex" | "mri" => {
                    if seen_integrator {
                        return Err("names two integrators".into());
                    }
                    seen_integrator = true;
                    m.integrator = match w {
                        "bdf" => Integrator::Bdf,
                        "adams" => Integrator::Adams,
                        "erk" => Integrator::Erk,
                        "dirk" => Integrator::Dirk,
                        "imex" => Integrator::Imex,
                        "mri" => Integrator::Mri,
                        _ => Integrator::Ida,
                    };
                }
                "band" => m.linear_solver = LinearSolverKind::Band,
                "dense" => m.linear_solver = LinearSolverKind::Dense,
                "klu" => m.linear_solver = LinearSolverKind::Klu,
                "gmres" => m.linear_solver = LinearSolverKind::Gmres,
                "fixedpoint" => m.nonlinear = NonlinearKind::FixedPoint,
                "dq" => m.jacobian = JacobianKind::Dq,
                "analytic" => m.jacobian = JacobianKind::Analytic,
                "noprec" => m.preconditioner = PreconditionerKind::None,
                "arkode" => m.control = StepControl::Arkode,
                "filtered" => m.control = StepControl::Filtered,
                o => {
                    return Err(format!(
                        "unknown word `{o}` (integrator bdf|adams|ida|erk|dirk|imex|mri; band|dense|klu|gmres|fixedpoint; dq; noprec; arkode|filtered for dirk, imex and mri; `:TABLE` for erk, dirk and imex, `:COUPLING` for mri)"
                    ))
                }
            }
        }
        if !seen_integrator {
            return Err("names no integrator (bdf, adams, ida, erk, dirk, imex or mri)".into());
        }
        if m.control == StepControl::Arkode && !m.integrator.controls_steps() {
            return Err(format!("`arkode` (ARKODE's own step control) is for dirk, imex and mri, not {}", m.integrator.word()));
        }
        if let Some(t) = table {
            m.table = Some(table_of(m.integrator, t)?);
        }
        // GMRES takes difference-quotient products unless `analytic` says
        // otherwise; IDA has no band preconditioner.
        if m.linear_solver == LinearSolverKind::Gmres && !analytic_named {
            m.jacobian = JacobianKind::Dq;
        }
        if m.integrator == Integrator::Ida && m.linear_solver == LinearSolverKind::Gmres {
            m.preconditioner = PreconditionerKind::None;
        }
        Ok(m)
    }

    /// The canonical name (what `parse` reads back).
    pub fn name(&self) -> String {
        let i = self.integrator.word();
        let table = self.table.map(|t| format!(":{t}")).unwrap_or_default();
        if self.integrator == Integrator::Erk {
            return format!("erk{table}");
        }
        if matches!(self.integrator, Integrator::Dirk | Integrator::Imex | Integrator::Mri) {
            let mut m = *self;
            m.integrator = Integrator::Bdf;
            m.table = None;
            m.control = StepControl::Filtered;
            let control = if self.control == StepControl::Arkode { "-arkode" } else { "" };
            return format!("{i}{}{control}{table}", m.name().trim_start_matches("bdf"));
        }
        if self.nonlinear == NonlinearKind::FixedPoint {
            return format!("{i}-fixedpoint");
        }
        let ls = match self.linear_solver {
            LinearSolverKind::Band => "band",
            LinearSolverKind::Dense => "dense",
            LinearSolverKind::Klu => "klu",
            LinearSolverKind::Gmres => "gmres",
        };
        let mut s = format!("{i}-{ls}");
        if self.jacobian == JacobianKind::Dq && self.linear_solver != LinearSolverKind::Gmres {
            s.push_str("-dq");
        }
        if self.jacobian == JacobianKind::Analytic && self.linear_solver == LinearSolverKind::Gmres {
            s.push_str("-analytic");
        }
        if self.linear_solver == LinearSolverKind::Gmres
            && self.preconditioner == PreconditionerKind::None
            && self.integrator != Integrator::Ida
        {
            s.push_str("-noprec");
        }
        s
    }
}

/// A comma-separated list of method names, or `default`.
pub fn parse_method_list(list: &str) -> Result<Vec<MethodChoice>, String> {
    let list = if list.trim() == "default" { DEFAULT_METHODS } else { list };
    let methods = list
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|n| MethodChoice::parse(n).map_err(|why| format!("`{}`: {why}", n.trim())))
        .collect::<Result<Vec<_>, _>>()?;
    if methods.is_empty() {
        return Err("no method given".into());
    }
    Ok(methods)
}

/// Functions `fn name() -> T { value }` for `#[serde(default = "name")]`.
macro_rules! defaults {
    ($($f:ident: $t:ty = $v:expr),* $(,)?) => {
        $(fn $f() -> $t { $v })*
    };
}
defaults! {
    d_rtol: f64 = 1e-8, d_atol: f64 = 1e-10, d_max_steps: i64 = 500_000,
    d_lsetup_frequency: i64 = 5, d_jac_eval_frequency: i64 = 1, d_delta_gamma_max: f64 = 1.0,
    d_integrator: Integrator = Integrator::Bdf, d_ls: LinearSolverKind = LinearSolverKind::Band,
    d_jac: JacobianKind = JacobianKind::Analytic, d_nonlinear: NonlinearKind = NonlinearKind::Newton,
    d_prec: PreconditionerKind = PreconditionerKind::Band, d_recoveries: i64 = 4, d_slow_factor: f64 = 1.0,
    d_true: bool = true,
}

/// Everything that says how a system is integrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverOptions {
    #[serde(default = "d_integrator")]
    pub integrator: Integrator,
    #[serde(default = "d_ls")]
    pub linear_solver: LinearSolverKind,
    #[serde(default = "d_jac")]
    pub jacobian: JacobianKind,
    #[serde(default = "d_nonlinear")]
    pub nonlinear: NonlinearKind,
    #[serde(default = "d_prec")]
    pub preconditioner: PreconditionerKind,
    #[serde(default = "d_rtol")]
    pub rtol: f64,
    /// The absolute tolerance (a caller may refine it per component).
    #[serde(default = "d_atol")]
    pub atol: f64,
    /// Steps per output interval before `TOO_MUCH_WORK`.
    #[serde(default = "d_max_steps")]
    pub max_steps: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_order: Option<i64>,
    /// The first step; default the integrator's own estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_step: Option<f64>,
    /// CVODE: at most this many steps between linear-solver setups
    /// (CVodeSetLSetupFrequency). Default 5, not SUNDIALS' 20: a problem
    /// whose Jacobian changes within a few steps (granstokes' start from
    /// rest, docs/numerics.md) spends fewer steps with fresher matrices.
    #[serde(default = "d_lsetup_frequency")]
    pub lsetup_frequency: i64,
    /// CVODE: at most this many steps between Jacobian evaluations
    /// (CVodeSetJacEvalFrequency). Default 1 (a fresh Jacobian at every
    /// setup), not SUNDIALS' 51.
    #[serde(default = "d_jac_eval_frequency")]
    pub jac_eval_frequency: i64,
    /// CVODE: a linear-solver setup when gamma (the step times the
    /// method's leading coefficient) has changed by more than this fraction
    /// since the last one (CVodeSetDeltaGammaMaxLSetup). Default 1.0, not
    /// SUNDIALS' 0.3: with a fresh Jacobian at every setup, fewer setups
    /// for step-size changes cost less at the same error
    /// (docs/performance.md).
    #[serde(default = "d_delta_gamma_max")]
    pub delta_gamma_max: f64,
    /// Safety factor of the nonlinear convergence test
    /// (CVodeSetNonlinConvCoef / IDASetNonlinConvCoef; SUNDIALS' defaults
    /// 0.1 and 0.33).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonlin_conv_coef: Option<f64>,
    /// GMRES: the linear solve's tolerance as a fraction of the nonlinear
    /// one (CVodeSetEpsLin / IDASetEpsLin; SUNDIALS' default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_lin: Option<f64>,
    /// sundials-wrap's optimised kernels (default) or SUNDIALS' own.
    #[serde(default)]
    pub kernels: Kernels,
    /// At most this many automatic recoveries per run: after a recoverable
    /// failure (too much work, repeated convergence or error-test
    /// failures) the caller restarts from the last accepted state with a
    /// lower maximum order, then a tighter rtol. 0 turns them off.
    #[serde(default = "d_recoveries")]
    pub recoveries: i64,
    /// The Butcher table of a one-step method (`erk`, `dirk`, `imex`: the
    /// implicit half of its pair; `mri`: its inner DIRK's), by SUNDIALS'
    /// name; the method's default when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<String>,
    /// `mri`'s coupling, by SUNDIALS' name; its default when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<String>,
    /// `mri`'s slow step factor `c` (the slow step is `c rtol^(1/q)` times
    /// the time reached; docs/numerics.md).
    #[serde(default = "d_slow_factor")]
    pub slow_factor: f64,
    /// `dirk`, `imex` and `mri`'s inner DIRK: who controls the steps — the
    /// program's PI controller on the filtered error estimate (default) or
    /// ARKODE's own adaptivity (docs/numerics.md).
    #[serde(default)]
    pub step_control: StepControl,
    /// The step controller's settings ([`ControlSettings`]); each unset
    /// one is the control's default ([`ControlSettings::of`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_safety: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_bias: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_growth: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_shrink: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_hold: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_k_i: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_k_p: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_max_rejects: Option<i64>,
    /// ARKStep: the implicit stages' derivatives deduced from their values
    /// (`ARKStepSetDeduceImplicitRhs`) rather than evaluated; the filtered
    /// control needs it. Default true.
    #[serde(default = "d_true")]
    pub deduce_rhs: bool,
    /// Newton iterations allowed in one nonlinear solve (a CVODE or IDA
    /// step, an ARKStep stage); SUNDIALS' default when unset (3, IDA's 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_nonlin_iters: Option<i64>,
    /// ARKStep: the stages' Newton predictor (`ARKStepSetPredictorMethod`,
    /// 0–5); the control's default ([`crate::step_control::default_predictor`])
    /// when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predictor: Option<i64>,
    /// Threads for the kernels of large systems (loops over
    /// `par::PAR_MIN` unknowns or more split in two halves): 1, 2, or 0
    /// (the default) for two where the machine has two cores or more and
    /// the run is not one of several running at once. The results do not
    /// depend on it.
    #[serde(default)]
    pub threads: i64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            integrator: d_integrator(),
            linear_solver: d_ls(),
            jacobian: d_jac(),
            nonlinear: d_nonlinear(),
            preconditioner: d_prec(),
            rtol: d_rtol(),
            atol: d_atol(),
            max_steps: d_max_steps(),
            max_order: None,
            init_step: None,
            lsetup_frequency: d_lsetup_frequency(),
            jac_eval_frequency: d_jac_eval_frequency(),
            delta_gamma_max: d_delta_gamma_max(),
            nonlin_conv_coef: None,
            eps_lin: None,
            kernels: Kernels::Optimised,
            recoveries: d_recoveries(),
            table: None,
            coupling: None,
            slow_factor: d_slow_factor(),
            step_control: StepControl::Filtered,
            step_safety: None,
            step_bias: None,
            step_growth: None,
            step_shrink: None,
            step_hold: None,
            step_k_i: None,
            step_k_p: None,
            step_max_rejects: None,
            deduce_rhs: true,
            max_nonlin_iters: None,
            predictor: None,
            threads: 0,
        }
    }
}

impl SolverOptions {
    /// The five method choices.
    pub fn method(&self) -> MethodChoice {
        MethodChoice {
            integrator: self.integrator,
            nonlinear: self.nonlinear,
            linear_solver: self.linear_solver,
            jacobian: self.jacobian,
            preconditioner: self.preconditioner,
            table: self.named_table().and_then(|t| table_of(self.integrator, t).ok()),
            control: if self.integrator.controls_steps() { self.step_control } else { StepControl::Filtered },
        }
    }

    /// The step controller's settings: those given, the control's
    /// defaults for the rest.
    pub fn control_settings(&self) -> ControlSettings {
        let d = ControlSettings::of(self.step_control);
        ControlSettings {
            safety: self.step_safety.unwrap_or(d.safety),
            bias: self.step_bias.unwrap_or(d.bias),
            growth: self.step_growth.unwrap_or(d.growth),
            shrink: self.step_shrink.unwrap_or(d.shrink),
            hold: self.step_hold.unwrap_or(d.hold),
            k_i: self.step_k_i.unwrap_or(d.k_i),
            k_p: self.step_k_p.unwrap_or(d.k_p),
            max_rejects: self.step_max_rejects.map_or(d.max_rejects, |n| n.clamp(0, u32::MAX as i64) as u32),
        }
    }

    /// The table the method's name names: the coupling for `mri`, the
    /// table otherwise.
    fn named_table(&self) -> Option<&str> {
        if self.integrator == Integrator::Mri { self.coupling.as_deref() } else { self.table.as_deref() }
    }

    /// These options with the method `m`.
    pub fn with_method(&self, m: &MethodChoice) -> SolverOptions {
        SolverOptions {
            integrator: m.integrator,
            nonlinear: m.nonlinear,
            linear_solver: m.linear_solver,
            jacobian: m.jacobian,
            preconditioner: m.preconditioner,
            table: if m.integrator == Integrator::Mri { self.table.clone() } else { m.table.map(String::from) },
            coupling: if m.integrator == Integrator::Mri { m.table.map(String::from) } else { None },
            step_control: if m.integrator.controls_steps() { m.control } else { self.step_control },
            ..self.clone()
        }
    }

    /// The table a one-step method's name names (`mri`: its coupling):
    /// the one given, or its default.
    pub fn table_name(&self) -> Option<&'static str> {
        self.method().table.or(self.integrator.tables().1)
    }

    /// `mri`'s inner DIRK table: `table`, or `dirk`'s default.
    pub fn inner_table(&self) -> &'static str {
        self.table.as_deref().and_then(|t| table_of(Integrator::Dirk, t).ok()).unwrap_or(DEFAULT_DIRK_TABLE)
    }

    /// Whether the options use a matrix that a user Jacobian can fill.
    pub fn has_matrix(&self) -> bool {
        self.nonlinear == NonlinearKind::Newton && self.linear_solver != LinearSolverKind::Gmres
    }

    /// Every check of values and pairings. `dae`: the system has algebraic
    /// equations (only IDA takes it). Keys are the field names.
    pub fn validate(&self, dae: bool) -> Result<(), OptionError> {
        self.validate_in(&Fields::PLAIN, dae.then_some("the system"))
    }

    /// [`SolverOptions::validate`] in the caller's words ([`Fields`]; `dae`
    /// says what makes the system differential-algebraic, if it is).
    pub fn validate_in(&self, at: &Fields, dae: Option<&str>) -> Result<(), OptionError> {
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(at.error("rtol", format!("must satisfy 0 < rtol < 1, got {}", num(self.rtol))));
        }
        // The error weights 1/(rtol |y| + atol) must be finite.
        if self.atol > 0.0 && self.atol < MIN_ATOL {
            return Err(at.error("atol", format!("must be at least {MIN_ATOL:e} (the error weights 1/atol must be finite), got {}", num(self.atol))));
        }
        if let Some(h) = self.init_step.filter(|h| *h > 0.0 && *h < MIN_ATOL) {
            return Err(at.error("init_step", format!("must be at least {MIN_ATOL:e}, got {}", num(h))));
        }
        for (k, v) in [
            ("atol", Some(self.atol)),
            ("nonlin_conv_coef", self.nonlin_conv_coef),
            ("eps_lin", self.eps_lin),
            ("init_step", self.init_step),
        ] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(at.error(k, format!("must be > 0 and finite, got {}", num(v))));
                }
            }
        }
        // A Krylov tolerance at or above the nonlinear one's accepts any
        // iterate; a convergence factor of 1 or more, any correction.
        for (k, v) in [("nonlin_conv_coef", self.nonlin_conv_coef), ("eps_lin", self.eps_lin)] {
            if let Some(v) = v {
                if v >= 1.0 {
                    return Err(at.error(k, format!("must be below 1 (a fraction of the nonlinear tolerance), got {}", num(v))));
                }
            }
        }
        if self.max_steps < 1 {
            return Err(at.error("max_steps", format!("must be >= 1, got {}", self.max_steps)));
        }
        if !(0..=20).contains(&self.recoveries) {
            return Err(at.error("recoveries", format!("must be from 0 (none) to 20, got {}", self.recoveries)));
        }
        if !(0..=2).contains(&self.threads) {
            return Err(at.error("threads", format!("must be 1, 2 or 0 (two where the machine has two cores), got {}", self.threads)));
        }
        if !(self.delta_gamma_max > 0.0 && self.delta_gamma_max.is_finite()) {
            return Err(at.error("delta_gamma_max", format!("must be a finite fraction > 0, got {}", num(self.delta_gamma_max))));
        }
        for (k, v) in [("lsetup_frequency", self.lsetup_frequency), ("jac_eval_frequency", self.jac_eval_frequency)] {
            if v < 1 {
                return Err(at.error(k, format!("must be >= 1 (steps), got {v}")));
            }
        }
        match (self.integrator, &self.table, &self.coupling) {
            (Integrator::Mri, t, c) => {
                if let Some(t) = t {
                    table_of(Integrator::Dirk, t).map_err(|why| at.error("table", format!("{why} (mri's table is its inner DIRK's)")))?;
                }
                if let Some(c) = c {
                    table_of(Integrator::Mri, c).map_err(|why| at.error("coupling", why))?;
                }
            }
            (i, t, c) => {
                if let Some(t) = t {
                    table_of(i, t).map_err(|why| at.error("table", why))?;
                }
                if c.is_some() {
                    return Err(at.error("coupling", format!("{} = \"{}\" takes no coupling (mri does)", at.name("integrator"), i.word())));
                }
            }
        }
        if let Some(n) = self.step_max_rejects.filter(|n| !(1..=1000).contains(n)) {
            return Err(at.error("step_max_rejects", format!("must be 1 … 1000, got {n}")));
        }
        self.control_settings().check().map_err(|(k, why)| at.error(k, why))?;
        if let Some(n) = self.max_nonlin_iters.filter(|n| !(1..=100).contains(n)) {
            return Err(at.error("max_nonlin_iters", format!("must be 1 … 100, got {n}")));
        }
        if let Some(p) = self.predictor.filter(|p| !(0..=5).contains(p)) {
            return Err(at.error("predictor", format!("must be one of ARKODE's predictors 0 … 5, got {p}")));
        }
        if !self.deduce_rhs && self.step_control == StepControl::Filtered && self.integrator.controls_steps() {
            return Err(at.error(
                "deduce_rhs",
                format!("{} = \"filtered\" forms its estimate from the deduced stage derivatives: set {} = \"arkode\" to evaluate them", at.name("step_control"), at.name("step_control")),
            ));
        }
        if !(self.slow_factor > 0.0 && self.slow_factor.is_finite()) {
            return Err(at.error("slow_factor", format!("must be > 0 and finite, got {}", num(self.slow_factor))));
        }
        if let (Some(_), true) = (self.max_order, self.integrator.takes_table()) {
            return Err(at.error("max_order", format!("a Runge–Kutta method's order is its table's ({} = \"{}\" takes none)", at.name("integrator"), self.integrator.word())));
        }
        if let Some(q) = self.max_order {
            let top = if self.integrator == Integrator::Adams { 12 } else { 5 };
            if !(1..=top).contains(&q) {
                return Err(at.error("max_order", format!("must be 1..={top} for {:?}, got {q}", self.integrator)));
            }
        }
        self.method().validate_in(at, dae)
    }
}

impl MethodChoice {
    /// The pairing rules; `dae`: the system has algebraic equations.
    pub fn validate(&self, dae: bool) -> Result<(), OptionError> {
        self.validate_in(&Fields::PLAIN, dae.then_some("the system"))
    }

    /// The pairing rules, in the caller's words: `at` names the fields,
    /// `dae` what makes the system differential-algebraic (if it is).
    pub fn validate_in(&self, at: &Fields, dae: Option<&str>) -> Result<(), OptionError> {
        let f = |name: &str| at.name(name);
        if let (Some(why), false) = (dae, self.integrator == Integrator::Ida) {
            return Err(at.error("integrator", format!("{why} is differential-algebraic: it needs {} = \"ida\"", f("integrator"))));
        }
        if self.integrator.takes_table() && self.integrator.implicit() && self.nonlinear == NonlinearKind::FixedPoint {
            return Err(at.error(
                "nonlinear",
                format!("{} = \"fixed-point\" is a CVODE option; {} = \"{}\" uses Newton", f("nonlinear"), f("integrator"), self.integrator.word()),
            ));
        }
        if self.integrator == Integrator::Mri && self.linear_solver == LinearSolverKind::Gmres {
            return Err(at.error(
                "linear_solver",
                format!("{} = \"mri\" takes a matrix for its slow and fast Newton iterations (band, dense or klu), not gmres", f("integrator")),
            ));
        }
        if self.integrator == Integrator::Ida && self.nonlinear == NonlinearKind::FixedPoint {
            return Err(at.error(
                "nonlinear",
                format!("{} = \"fixed-point\" is a CVODE option; {} = \"ida\" uses Newton", f("nonlinear"), f("integrator")),
            ));
        }
        if self.integrator == Integrator::Ida
            && self.linear_solver == LinearSolverKind::Gmres
            && self.preconditioner == PreconditionerKind::Band
        {
            return Err(at.error(
                "preconditioner",
                format!(
                    "the band preconditioner is CVODE's; with {} = \"ida\" and {} = \"gmres\" use {} = \"none\"",
                    f("integrator"),
                    f("linear_solver"),
                    f("preconditioner")
                ),
            ));
        }
        if self.jacobian == JacobianKind::Dq && self.linear_solver == LinearSolverKind::Klu {
            return Err(at.error(
                "jacobian",
                format!(
                    "{} = \"dq\" cannot be used with {} = \"klu\" (SUNDIALS has no difference-quotient sparse Jacobian)",
                    f("jacobian"),
                    f("linear_solver")
                ),
            ));
        }
        Ok(())
    }
}

/// How errors name the option fields: bare (`rtol`), or below a caller's
/// section (`solver.rtol` for a case file's `[solver]`).
pub struct Fields<'a> {
    pub prefix: &'a str,
}

impl Fields<'_> {
    /// The fields by their own names.
    pub const PLAIN: Fields<'static> = Fields { prefix: "" };

    fn name(&self, field: &str) -> String {
        format!("{}{field}", self.prefix)
    }

    fn error(&self, field: &str, reason: impl Into<String>) -> OptionError {
        OptionError { key: self.name(field), reason: reason.into() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for n in [
            "bdf-band", "bdf-band-dq", "bdf-klu", "bdf-dense", "bdf-gmres", "bdf-gmres-noprec", "adams-band",
            "adams-fixedpoint", "ida-band", "ida-klu", "ida-dense-dq", "ida-gmres", "bdf-gmres-analytic", "bdf-gmres-analytic-noprec",
        ] {
            assert_eq!(MethodChoice::parse(n).unwrap().name(), n);
        }
        assert_eq!(MethodChoice::parse("band-bdf").unwrap().name(), "bdf-band");
        assert!(MethodChoice::parse("rk4").is_err());
        assert!(MethodChoice::parse("band").is_err());
        assert!(MethodChoice::parse("bdf-ida").is_err());
        assert_eq!(parse_method_list("default").unwrap().len(), 6);
        assert!(parse_method_list(" , ").is_err());
    }

    #[test]
    fn every_pairing_rule_names_its_field() {
        let bad = |name: &str, dae: bool| MethodChoice::parse(name).unwrap().validate(dae).unwrap_err().key;
        assert_eq!(bad("bdf-klu-dq", false), "jacobian");
        assert_eq!(bad("ida-fixedpoint", false), "nonlinear");
        assert_eq!(bad("bdf-band", true), "integrator");
        assert_eq!(MethodChoice::parse("bdf-gmres").unwrap().jacobian, JacobianKind::Dq);
        MethodChoice::parse("bdf-gmres-analytic").unwrap().validate(false).unwrap();
        let mut ida_prec = MethodChoice::parse("ida-gmres").unwrap();
        ida_prec.preconditioner = PreconditionerKind::Band;
        assert_eq!(ida_prec.validate(false).unwrap_err().key, "preconditioner");
        for ok in ["bdf-band", "ida-band", "ida-klu", "bdf-gmres", "adams-fixedpoint", "ida-gmres-analytic"] {
            MethodChoice::parse(ok).unwrap().validate(ok.starts_with("ida")).unwrap();
        }
    }

    #[test]
    fn defaults_are_those_of_an_empty_section() {
        let empty: SolverOptions = serde::Deserialize::deserialize(serde::de::value::MapDeserializer::<
            std::iter::Empty<(String, String)>,
            serde::de::value::Error,
        >::new(std::iter::empty()))
        .unwrap();
        assert_eq!(empty, SolverOptions::default());
        SolverOptions::default().validate(false).unwrap();
        let o = SolverOptions { max_order: Some(7), ..Default::default() };
        assert_eq!(o.validate(false).unwrap_err().key, "max_order");
    }
}
