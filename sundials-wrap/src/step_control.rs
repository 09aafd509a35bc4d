//! Who chooses a one-step method's steps, and the program's own choice: a
//! PI controller on the filtered error estimate (docs/numerics.md, "Step
//! control of the one-step methods").
//!
//! `Filtered` takes each step of ARKStep in fixed-step mode and judges it
//! itself: the embedded error `E = Σ (b_j − d_j) h k_j`
//! ([`crate::tableau::EstimateWeights`]) is passed through the Newton
//! matrix, `E_f = (I − hγJ)⁻¹ E`, and the step is accepted when
//! `‖E_f‖ ≤ 1` in ARKODE's weighted RMS norm; otherwise it is undone
//! (`ARKStepReset` to the step's start) and retried shorter. `Arkode`
//! leaves the steps to ARKODE's own adaptivity, which tests the raw `E`.

use serde::{Deserialize, Serialize};

/// Who controls a one-step method's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepControl {
    /// The program's PI controller on the filtered error estimate.
    #[default]
    Filtered,
    /// ARKODE's own adaptivity on its raw estimate.
    Arkode,
}

impl StepControl {
    /// Its word in a method's name and in `solver.step_control`.
    pub fn word(self) -> &'static str {
        match self {
            StepControl::Filtered => "filtered",
            StepControl::Arkode => "arkode",
        }
    }
}

/// The settings of a step controller. With `Filtered` they are the
/// program's; with `Arkode` they are given to ARKODE (`safety`:
/// `ARKStepSetSafetyFactor`, `bias`: `ARKStepSetErrorBias`, `growth`:
/// `ARKStepSetMaxGrowth`, `shrink`: `ARKStepSetMaxEFailGrowth`, `hold`:
/// `ARKStepSetFixedStepBounds(1, hold)`, the gains: `ARKStepSetAdaptivityMethod`,
/// `max_rejects`: `ARKStepSetMaxErrTestFails`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSettings {
    /// The factor on every new step (below 1).
    pub safety: f64,
    /// The error estimate's multiplier in the step formula (not in the
    /// acceptance test).
    pub bias: f64,
    /// The largest factor a step may grow by.
    pub growth: f64,
    /// The smallest factor a rejected step is cut to (and a bound on the
    /// factor after repeated rejections).
    pub shrink: f64,
    /// Growth factors from 1 up to this keep the step as it is (so that the
    /// Newton matrix stays valid); 1: none.
    pub hold: f64,
    /// The controller's integral and proportional gains: the new step is
    /// `h · safety · (bias e_n)^−(k_i + k_p)/k · (bias e_{n−1})^(k_p/k)`,
    /// `k` the estimate's order; `k_p = 0` is the I controller.
    pub k_i: f64,
    pub k_p: f64,
    /// Error-test failures allowed in one step before the run stops.
    pub max_rejects: u32,
}

impl ControlSettings {
    /// The program's controller's defaults (docs/numerics.md).
    pub const FILTERED: ControlSettings =
        ControlSettings { safety: 0.9, bias: 1.0, growth: 10.0, shrink: 0.2, hold: 1.0, k_i: 1.0, k_p: 0.0, max_rejects: 20 };
    /// ARKODE's own control, tuned (docs/numerics.md): the I controller,
    /// bias 1, safety 0.9, no hold band, 20 error-test failures a step.
    pub const ARKODE: ControlSettings =
        ControlSettings { safety: 0.9, bias: 1.0, growth: 20.0, shrink: 0.3, hold: 1.0, k_i: 1.0, k_p: 0.0, max_rejects: 20 };

    /// The defaults of `control`.
    pub fn of(control: StepControl) -> ControlSettings {
        match control {
            StepControl::Filtered => ControlSettings::FILTERED,
            StepControl::Arkode => ControlSettings::ARKODE,
        }
    }

    /// Every setting's range, or the first that is out of it (its field
    /// name and why).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let bad = |k: &'static str, why: &str, v: f64| Err((k, format!("{why}, got {v}")));
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return bad("step_safety", "must satisfy 0 < safety <= 1", self.safety);
        }
        if !(self.bias > 0.0 && self.bias.is_finite()) {
            return bad("step_bias", "must be > 0 and finite", self.bias);
        }
        if !(self.growth > 1.0 && self.growth.is_finite()) {
            return bad("step_growth", "must be > 1 and finite", self.growth);
        }
        if !(self.shrink > 0.0 && self.shrink < 1.0) {
            return bad("step_shrink", "must satisfy 0 < shrink < 1", self.shrink);
        }
        if !(self.hold >= 1.0 && self.hold < self.growth) {
            return bad("step_hold", &format!("must be at least 1 and below the growth limit {}", self.growth), self.hold);
        }
        if !(self.k_i > 0.0 && self.k_i <= 2.0) {
            return bad("step_k_i", "must satisfy 0 < k_i <= 2", self.k_i);
        }
        if !(self.k_p >= 0.0 && self.k_p <= 2.0) {
            return bad("step_k_p", "must satisfy 0 <= k_p <= 2", self.k_p);
        }
        if !(1..=1000).contains(&self.max_rejects) {
            return Err(("step_max_rejects", format!("must be 1 … 1000, got {}", self.max_rejects)));
        }
        Ok(())
    }
}

/// The stages' Newton predictor of each control where the options name
/// none (`ARKStepSetPredictorMethod`): for the filtered control the last
/// step's interpolant of variable order (2), whose order falls as it
/// extrapolates further, against the step's start (0) 1.3–1.7 times fewer
/// Newton iterations, and without the Newton failures the interpolant of
/// highest order (1) gives ESDIRK5(4)7 at every other step; for ARKODE's
/// own its default, the step's start (0) (docs/numerics.md).
pub fn default_predictor(control: StepControl) -> i64 {
    match control {
        StepControl::Filtered => 2,
        StepControl::Arkode => 0,
    }
}

/// The PI controller of [`StepControl::Filtered`]: the factor of the
/// next step from the weighted norms of this step's and the last accepted
/// step's filtered estimates.
#[derive(Clone, Debug)]
pub struct PiController {
    pub settings: ControlSettings,
    /// The estimate's order `k` (`min(p, q) + 1`).
    order: f64,
    /// The last accepted step's norm, if the history holds since the last
    /// rejection or restart.
    prev: Option<f64>,
}

/// The smallest norm the formulas take (a zero estimate grows by `growth`).
const TINY_NORM: f64 = 1e-10;

impl PiController {
    pub fn new(settings: ControlSettings, order: i32) -> Self {
        PiController { settings, order: order.max(1) as f64, prev: None }
    }

    /// The estimate's order `k`.
    pub fn order(&self) -> f64 {
        self.order
    }

    /// Forgets the history (after a restart, a reset or a failure).
    pub fn forget(&mut self) {
        self.prev = None;
    }

    /// The factor of the next step after an accepted one of norm `e` (at
    /// most 1): the PI formula within `[shrink, growth]`, and 1 where it
    /// lies in `[1, hold]`.
    pub fn accepted(&mut self, e: f64) -> f64 {
        let s = &self.settings;
        let e = (s.bias * e).max(TINY_NORM);
        let mut f = s.safety * e.powf(-(s.k_i + s.k_p) / self.order);
        if let Some(p) = self.prev {
            f *= (s.bias * p).max(TINY_NORM).powf(s.k_p / self.order);
        }
        self.prev = Some(e / s.bias);
        let f = f.clamp(s.shrink, s.growth);
        if (1.0..=s.hold).contains(&f) {
            1.0
        } else {
            f
        }
    }

    /// The factor of the retry after a rejected step of norm `e` (above 1),
    /// its `rejects`-th in a row: the I formula, at most `safety`, at
    /// least `shrink`; from the third rejection on, `shrink` itself.
    pub fn rejected(&mut self, e: f64, rejects: u32) -> f64 {
        let s = &self.settings;
        self.prev = None;
        if rejects >= 3 {
            return s.shrink;
        }
        (s.safety * (s.bias * e).powf(-1.0 / self.order)).clamp(s.shrink, s.safety)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_grows_shrinks_and_holds_within_its_bounds() {
        let mut c = PiController::new(ControlSettings { hold: 1.5, ..ControlSettings::FILTERED }, 3);
        // e = 1e-3 at order 3: 0.9 · 10 = 9, within the growth limit 10.
        assert!((c.accepted(1e-3) - 9.0).abs() < 1e-12);
        // A zero estimate grows by the limit.
        assert_eq!(c.accepted(0.0), 10.0);
        // 0.9 · 0.5^(-1/3) = 1.134: in the hold band.
        assert_eq!(c.accepted(0.5), 1.0);
        // 0.9 · 0.95^(-1/3) = 0.915 < 1: applied.
        assert!((c.accepted(0.95) - 0.9 * 0.95f64.powf(-1.0 / 3.0)).abs() < 1e-12);
        let r = c.rejected(8.0, 1);
        assert!((r - 0.45).abs() < 1e-12, "{r}");
        assert_eq!(c.rejected(1e9, 2), 0.2);
        assert_eq!(c.rejected(1.01, 3), 0.2);
    }

    #[test]
    fn the_proportional_gain_uses_the_last_accepted_norm() {
        let mut c = PiController::new(ControlSettings { k_i: 0.3, k_p: 0.4, ..ControlSettings::FILTERED }, 2);
        let f1 = c.accepted(0.25);
        assert!((f1 - 0.9 * 0.25f64.powf(-0.35)).abs() < 1e-12);
        let f2 = c.accepted(0.5);
        assert!((f2 - 0.9 * 0.5f64.powf(-0.35) * 0.25f64.powf(0.2)).abs() < 1e-12);
        c.forget();
        assert!((c.accepted(0.5) - 0.9 * 0.5f64.powf(-0.35)).abs() < 1e-12);
    }

    #[test]
    fn settings_out_of_range_name_their_key() {
        assert_eq!(ControlSettings { safety: 1.5, ..ControlSettings::FILTERED }.check().unwrap_err().0, "step_safety");
        assert_eq!(ControlSettings { hold: 20.0, ..ControlSettings::FILTERED }.check().unwrap_err().0, "step_hold");
        assert_eq!(ControlSettings { max_rejects: 0, ..ControlSettings::FILTERED }.check().unwrap_err().0, "step_max_rejects");
        ControlSettings::FILTERED.check().unwrap();
        ControlSettings::ARKODE.check().unwrap();
    }
}
