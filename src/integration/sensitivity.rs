//! Forward sensitivities of a run to its parameters (docs/numerics.md,
//! "Sensitivities"). The semi-discrete system of docs/model.md §3,
//! `dy/dt_hat = f(y; p)`, gains for each parameter `p_i` the linear system
//! `ds_i/dt_hat = J s_i + df/dp_i`, `s_i(0) = dy0/dp_i`, which CVODES or
//! IDAS integrates beside the state (sundials-wrap's `build_sensitive`).
//! `J` is the analytic Jacobian (`fv/jacobian.rs`; in the two-field
//! models kept by faces, `fv/linearised.rs`, formed in one pass with the
//! closed forms); `df/dp_i` is in closed form where `fv/param_derivatives.rs`
//! gives it (the law, the mixture, the segregation and the plate), else, as
//! `dy0/dp_i` always, central differences between two discretisations built
//! from the case with `p_i` moved by `±delta_i` (`delta_i = 6e-6 scale_i`,
//! one-sided at the end of a key's range), at the same `(t_hat, y)`: the
//! perturbed discretisation is the whole model at the other value, so the
//! parameter's effect through the depth H and the time map `t_hat = u_w t /
//! H` is in it (and in the closed forms, docs/sensitivity.md). Derivatives
//! are per unit of the parameter at fixed `t_hat` and `z_hat`; those of
//! outputs (a profile's value, the centre of mass, the wall friction) are
//! directional differences along `(s_i, 1)` in the same pair of
//! discretisations ([`SensProblem::derivative`]).

use std::rc::Rc;
use std::sync::Arc;

use sundials_wrap::{CallbackResult, JacMatrix, Parametric, SensSettings, Sensitive, System, TimeStepper};

use crate::integration::error::{InputError, RunError};
use crate::integration::scene::Scene;
use crate::integration::solve::{rhs_checked, start_of, simulate_on, ModelSystem, Outcome, Problem, Snapshot, Watch};
use crate::physics::{all_finite, ClosedForm, Discretisation, Linearisation};

/// The relative step of the central differences in a parameter: about
/// the cube root of the double precision, where truncation (`delta^2`) and
/// rounding (`eps / delta`) errors balance, both near 1e-11.
pub const RELATIVE_STEP: f64 = 6e-6;

/// One parameter: its key and value, its scale (the value, or 1 where the
/// value is 0: the sensitivities' error weights are the state's for
/// `scale * s`), and the case at two values about it (`lo < hi`, one of
/// them the value itself at the end of the key's range).
#[derive(Clone, Debug)]
pub struct Perturbation {
    pub key: String,
    pub value: f64,
    pub scale: f64,
    pub lo: (f64, Scene),
    pub hi: (f64, Scene),
}

/// What a sensitivity output names of a parameter.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Parameter {
    pub key: String,
    pub value: f64,
    pub scale: f64,
    /// The two values its differences are taken between.
    pub lo: f64,
    pub hi: f64,
}

/// A scene with parameters: its problem, and per parameter the two
/// perturbed discretisations and initial states.
pub struct SensProblem {
    pub problem: Problem,
    pub params: Vec<Parameter>,
    /// The parameters whose `df/dp` is in closed form (`fv/param_derivatives.rs`),
    /// with their index; the others are central differences.
    closed: Vec<(usize, ClosedForm)>,
    /// Whether the sensitivities take part in the error test (the default).
    pub error_control: bool,
    lo: Vec<Problem>,
    hi: Vec<Problem>,
}

impl SensProblem {
    /// The base scene's problem and, per parameter, the problems at its two
    /// values, in the base's model (a perturbed case is not re-resolved).
    /// A parameter that enters neither `f` nor `y0` of the model the base
    /// solves is refused, naming the model.
    pub fn new(base: &Scene, perturbations: Vec<Perturbation>) -> Result<SensProblem, InputError> {
        let problem = Problem::new(base);
        let (mut lo, mut hi, mut params, mut closed) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for p in perturbations {
            let make = |s: &Scene| {
                let mut s = s.clone();
                s.model = base.model;
                Problem::new(&s)
            };
            let (l, h) = (make(&p.lo.1), make(&p.hi.1));
            if l.y0.len() != problem.y0.len() || h.y0.len() != problem.y0.len() {
                return Err(InputError::new(&p.key, "changes the number of unknowns"));
            }
            if let Some(c) = ClosedForm::of_key(&p.key) {
                closed.push((params.len(), c));
            }
            params.push(Parameter { key: p.key, value: p.value, scale: p.scale, lo: p.lo.0, hi: p.hi.0 });
            lo.push(l);
            hi.push(h);
        }
        let sp = SensProblem { problem, params, closed, error_control: true, lo, hi };
        sp.check_entry()?;
        Ok(sp)
    }

    /// Refuses a parameter whose `df/dp` vanishes identically at the start
    /// and at a sheared state, and whose `dy0/dp` vanishes: it does not
    /// enter the equations this model solves (a segregation constant in
    /// the momentum model, which solves no segregation), and its
    /// sensitivity would be a zero that says nothing.
    fn check_entry(&self) -> Result<(), InputError> {
        let d = &self.problem.disc;
        let mut sheared = self.problem.y0.clone();
        for k in 0..d.len() {
            let z = (d.cell_of(k) as f64 + 0.5) / d.n as f64;
            sheared[k] = if d.is_velocity(k) { 1.0 - z } else { 0.2 + 0.6 * z };
        }
        let s0 = self.s0();
        let (mut out, mut scratch) = (vec![vec![0.0; d.len()]; self.params.len()], vec![0.0; d.len()]);
        for (i, p) in self.params.iter().enumerate() {
            let mut enters = s0[i].iter().any(|v| *v != 0.0);
            for y in [&self.problem.y0, &sheared] {
                // A state out of the model's domain says nothing either way.
                if self.df_dp_one(i, y, &mut out[i], &mut scratch).is_ok() {
                    enters |= out[i].iter().any(|v| *v != 0.0);
                }
            }
            if !enters {
                return Err(InputError::new(
                    &p.key,
                    format!("does not enter the equations this case solves (the {} model): its sensitivity would be zero by construction", model_word(d)),
                ));
            }
        }
        Ok(())
    }

    /// `dy0/dp_i` per parameter.
    pub fn s0(&self) -> Vec<Vec<f64>> {
        self.params
            .iter()
            .enumerate()
            .map(|(i, p)| self.hi[i].y0.iter().zip(&self.lo[i].y0).map(|(h, l)| (h - l) / (p.hi - p.lo)).collect())
            .collect()
    }

    /// `out[i] = df/dp_i` at `y` for every parameter: the closed forms in
    /// one pass, the others by central differences; `scratch` a vector of
    /// `y`'s length.
    pub fn df_dp(&self, y: &[f64], out: &mut [Vec<f64>], scratch: &mut [f64]) -> CallbackResult {
        if !self.closed.is_empty() {
            self.problem.disc.df_dp_closed(y, &self.closed, out);
            // A state out of the model's domain: as the right-hand side, a retry.
            if self.closed.iter().any(|(j, _)| out[*j].iter().any(|v| !v.is_finite())) {
                return Err(sundials_wrap::CallbackError::Recoverable);
            }
        }
        self.df_dp_differences(y, out, scratch)
    }

    /// [`SensProblem::df_dp`] and, in the same pass over the faces as the
    /// closed forms, `J` at `y` into `lin` (the two-field models,
    /// [`Discretisation::linearises`]).
    pub fn linearise(&self, y: &[f64], out: &mut [Vec<f64>], lin: &mut Linearisation, scratch: &mut [f64]) -> CallbackResult {
        self.problem.disc.linearise(y, &self.closed, out, lin);
        // A state out of the model's domain: as the right-hand side, a retry.
        if !lin.is_finite() || self.closed.iter().any(|(j, _)| !all_finite(&out[*j])) {
            return Err(sundials_wrap::CallbackError::Recoverable);
        }
        self.df_dp_differences(y, out, scratch)
    }

    /// The parameters' `df/dp` that are not in closed form, by central
    /// differences.
    fn df_dp_differences(&self, y: &[f64], out: &mut [Vec<f64>], scratch: &mut [f64]) -> CallbackResult {
        for i in 0..self.params.len() {
            if !self.closed.iter().any(|(j, _)| *j == i) {
                self.df_dp_one(i, y, &mut out[i], scratch)?;
            }
        }
        Ok(())
    }

    /// `out = df/dp_i` at `y` by central differences, with `f_lo` a scratch
    /// vector of `y`'s length.
    fn df_dp_one(&self, i: usize, y: &[f64], out: &mut [f64], f_lo: &mut [f64]) -> CallbackResult {
        rhs_checked(&self.lo[i].disc, y, f_lo)?;
        rhs_checked(&self.hi[i].disc, y, out)?;
        let w = self.params[i].hi - self.params[i].lo;
        for (o, l) in out.iter_mut().zip(f_lo.iter()) {
            *o = (*o - l) / w;
        }
        Ok(())
    }

    /// The derivative of a field (`Discretisation::u` or `::phi`) in every
    /// cell with respect to parameter `i` at a state `y` with sensitivity
    /// `s`: the sensitivity itself where the model solves the field, else
    /// the difference of the field the model prescribes (the frozen
    /// concentration of the momentum model, the uniform shear of the
    /// segregation model) between the two discretisations.
    pub fn cell_derivatives(&self, i: usize, y: &[f64], s: &[f64], field: Field) -> Vec<f64> {
        let d = &self.problem.disc;
        let p = &self.params[i];
        let (index, value): (fn(&Discretisation, usize) -> Option<usize>, fn(&Discretisation, &[f64], usize) -> f64) = match field {
            Field::U => (Discretisation::iu, Discretisation::u),
            Field::Phi => (Discretisation::iphi, Discretisation::phi),
        };
        (0..d.n)
            .map(|c| match index(d, c) {
                Some(k) => s[k],
                None => (value(&self.hi[i].disc, y, c) - value(&self.lo[i].disc, y, c)) / (p.hi - p.lo),
            })
            .collect()
    }

    /// The derivative of an output `g(disc, y)` with respect to parameter
    /// `i` at a state `y` with sensitivity `s`: `(g(hi, y + (hi - p) s) -
    /// g(lo, y - (p - lo) s)) / (hi - lo)`, which is `dg/dy s + dg/dp` to
    /// second order in the step.
    pub fn derivative(&self, i: usize, y: &[f64], s: &[f64], g: impl Fn(&Discretisation, &[f64]) -> f64) -> f64 {
        let p = &self.params[i];
        let shift = |d: f64| -> Vec<f64> { y.iter().zip(s).map(|(a, b)| a + d * b).collect() };
        let (yh, yl) = (shift(p.hi - p.value), shift(p.lo - p.value));
        (g(&self.hi[i].disc, &yh) - g(&self.lo[i].disc, &yl)) / (p.hi - p.lo)
    }
}

/// A field of the profiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    U,
    Phi,
}

/// The name of the model a discretisation solves.
fn model_word(d: &Discretisation) -> &'static str {
    match d.model {
        crate::physics::Model::Coupled => "coupled",
        crate::physics::Model::Momentum => "momentum",
        crate::physics::Model::Segregation => "segregation",
        crate::physics::Model::QuasiStatic => "quasi-static",
    }
}

/// The model's system with its parameters: every [`System`] call is the
/// base model's, and `df/dp` the central differences of [`SensProblem`].
struct ParametricModel {
    base: Rc<ModelSystem>,
    sp: Rc<SensProblem>,
    /// The scratch vector of the differences (the callbacks allocate nothing).
    scratch: std::cell::RefCell<Vec<f64>>,
    /// `J` at the last state of [`SensProblem::linearise`].
    lin: std::cell::RefCell<Linearisation>,
}

impl System for ParametricModel {
    fn len(&self) -> usize {
        self.base.len()
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.base.rhs(t, y, ydot)
    }
    fn residual(&self, t: f64, y: &[f64], yp: &[f64], mass: &[f64], r: &mut [f64]) -> CallbackResult {
        self.base.residual(t, y, yp, mass, r)
    }
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        self.base.jacobian(t, y, jac)
    }
    fn bandwidths(&self) -> (usize, usize) {
        self.base.bandwidths()
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        self.base.stencil()
    }
    fn jacobian_fills_band(&self) -> bool {
        self.base.jacobian_fills_band()
    }
    fn mass(&self) -> Option<Vec<f64>> {
        self.base.mass()
    }
}

impl Parametric for ParametricModel {
    fn parameters(&self) -> usize {
        self.sp.params.len()
    }
    fn df_dp(&self, _t: f64, y: &[f64], out: &mut [Vec<f64>]) -> CallbackResult {
        self.sp.df_dp(y, out, &mut self.scratch.borrow_mut())
    }
    fn linearise(&self, _t: f64, y: &[f64], out: &mut [Vec<f64>]) -> Result<bool, sundials_wrap::CallbackError> {
        if !self.sp.problem.disc.linearises() {
            return Ok(false);
        }
        self.sp.linearise(y, out, &mut self.lin.borrow_mut(), &mut self.scratch.borrow_mut())?;
        Ok(true)
    }
    fn linearised_times_plus(&self, v: &[f64], base: &[f64], out: &mut [f64]) {
        self.sp.problem.disc.linearised_times_plus(&self.lin.borrow(), v, base, out)
    }
}

/// The integrator of a sensitivity run: the scene's (CVODES or IDAS) with
/// the sensitivities from `dy0/dp`, their error weights scaled by each
/// parameter's scale, error control on.
fn sensitive_integrator(sp: &Rc<SensProblem>, watch: Arc<dyn Watch>) -> Result<Box<dyn TimeStepper>, sundials_wrap::Error> {
    let problem = &sp.problem;
    let system = Rc::new(ParametricModel { base: ModelSystem::new(&problem.disc, watch), sp: sp.clone(), scratch: std::cell::RefCell::new(vec![0.0; problem.y0.len()]), lin: std::cell::RefCell::new(Linearisation::for_cells(problem.disc.n)) });
    let mut settings = SensSettings::new(sp.params.iter().map(|p| p.scale).collect());
    settings.error_control = sp.error_control;
    let sens = Sensitive { s0: sp.s0(), settings };
    sundials_wrap::build_sensitive(system, &start_of(problem), &problem.scene.solver, &sens)
}

/// Integrates the scene with its sensitivities through its output times,
/// as `solve::simulate` does (the same recovery ladder; `on_output` sees
/// each snapshot with its sensitivities as soon as it is reached).
pub fn simulate_sensitive(sp: &Rc<SensProblem>, watch: Arc<dyn Watch>, on_output: &mut dyn FnMut(&Snapshot) -> Result<(), RunError>) -> Result<Outcome, RunError> {
    let build = |w: Arc<dyn Watch>| sensitive_integrator(sp, w);
    simulate_on(&sp.problem, watch, &build, on_output)
}
