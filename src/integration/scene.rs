//! A scene: everything one run needs, resolved and typed — the physical
//! parameters (docs/model.md §1), the equations solved (the model, §3), the
//! initial concentration, the grid, the solver options and the output
//! times. A case file becomes a scene once (`Case::scene`); the physics, the
//! discretisation and the integration layer take scenes and their parts,
//! never the case file.

use sundials_wrap::{MethodChoice, SolverOptions};

use crate::integration::error::{InputError, SOLVER_FIELDS};
use crate::physics::Model;
use crate::physics::InitialProfile;
use crate::physics::Params;

/// What makes a system differential-algebraic, in a case's words (the
/// quasi-static model is the one that is).
pub const QUASI_STATIC: &str = "model = \"quasi-static\"";

/// Why `integrator` cannot integrate `model`, if it cannot: `imex` and
/// `mri` split the momentum from segregation, which needs both fields.
pub fn split_refusal(model: Model, integrator: sundials_wrap::Integrator) -> Option<String> {
    (integrator.splits() && model != Model::Coupled).then(|| {
        format!(
            "{} splits the momentum (fast, implicit) from segregation (slow), which needs model = \"coupled\"; model {:?} has one field or no inertia (use dirk)",
            integrator.word(),
            model
        )
    })
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub params: Params,
    /// The equations solved (`auto` already resolved).
    pub model: Model,
    pub initial: InitialProfile,
    /// Number of finite-volume cells (at least 4).
    pub cells: usize,
    pub solver: SolverOptions,
    /// The absolute tolerance of `u_hat`, when given (otherwise
    /// `solve::effective_atol`'s default).
    pub atol_u: Option<f64>,
    /// The absolute tolerance of `phi`, when given (otherwise `solver.atol`).
    pub atol_phi: Option<f64>,
    /// Output times in `t_hat`, increasing.
    pub times: Vec<f64>,
}

impl Scene {
    /// The initial concentration of each cell.
    pub fn phi0(&self) -> Vec<f64> {
        self.initial.cells(self.cells)
    }

    /// The mean of the initial concentration (the conserved `phibar`).
    pub fn phibar(&self) -> f64 {
        let v = self.phi0();
        v.iter().sum::<f64>() / v.len() as f64
    }

    /// Whether the system has algebraic equations (needs IDA).
    pub fn is_dae(&self) -> bool {
        self.model == Model::QuasiStatic
    }

    /// This scene with method `m`, checked against its model; an invalid
    /// pairing is an input error naming `--methods`.
    pub fn with_method(&self, m: &MethodChoice) -> Result<Scene, InputError> {
        let solver = self.solver.with_method(m);
        solver.validate_in(&SOLVER_FIELDS, self.is_dae().then_some(QUASI_STATIC)).map_err(|e| {
            let e = InputError::from_solver_option(e);
            InputError::new("--methods", format!("{}: `{}`: {}", m.name(), e.key, e.reason))
        })?;
        if let Some(why) = split_refusal(self.model, m.integrator) {
            return Err(InputError::new("--methods", format!("{}: {why}", m.name())));
        }
        Ok(Scene { solver, ..self.clone() })
    }
}
