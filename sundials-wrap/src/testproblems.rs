//! Test problems with exact solutions, shared by the wrapper's tests, its
//! example and the memory check. They name no granstokes physics.

use crate::{CallbackResult, JacMatrix};

/// The heat equation `u_t = u_xx` on (0, 1), `u = 0` at both ends, second-order
/// central differences on `n` interior points, `u(x, 0) = sin(pi x)`.
///
/// The semi-discrete system has the exact solution
/// `u_i(t) = sin(pi x_i) exp(-lambda t)`, `lambda = (4/h^2) sin^2(pi h / 2)`,
/// so an integrator's error against it is the time-integration error alone.
#[derive(Clone, Copy, Debug)]
pub struct Heat {
    pub n: usize,
}

impl Heat {
    pub fn h(&self) -> f64 {
        1.0 / (self.n as f64 + 1.0)
    }
    pub fn x(&self, i: usize) -> f64 {
        (i as f64 + 1.0) * self.h()
    }
    pub fn lambda(&self) -> f64 {
        let h = self.h();
        4.0 / (h * h) * (std::f64::consts::PI * h / 2.0).sin().powi(2)
    }
    pub fn initial(&self) -> Vec<f64> {
        (0..self.n).map(|i| (std::f64::consts::PI * self.x(i)).sin()).collect()
    }
    pub fn exact(&self, t: f64) -> Vec<f64> {
        let d = (-self.lambda() * t).exp();
        self.initial().into_iter().map(|u| u * d).collect()
    }
    /// `f(u)`, the discrete Laplacian.
    pub fn rhs(&self) -> impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static {
        let c = 1.0 / (self.h() * self.h());
        move |_t, u, du| {
            laplacian(c, u, du);
            Ok(())
        }
    }
    /// The tridiagonal Jacobian, written through [`JacMatrix`] so that it
    /// serves dense, band and KLU alike.
    pub fn jac(&self) -> impl FnMut(f64, &[f64], &[f64], &mut JacMatrix) -> CallbackResult + 'static {
        let (n, c) = (self.n, 1.0 / (self.h() * self.h()));
        move |_t, _u, _fu, j| {
            laplacian_jacobian(n, c, j);
            Ok(())
        }
    }
}

/// `out = c (u_{i-1} - 2 u_i + u_{i+1})`, zero beyond both ends.
fn laplacian(c: f64, u: &[f64], out: &mut [f64]) {
    let n = u.len();
    for i in 0..n {
        let l = if i > 0 { u[i - 1] } else { 0.0 };
        let r = if i + 1 < n { u[i + 1] } else { 0.0 };
        out[i] = c * (l - 2.0 * u[i] + r);
    }
}

/// [`laplacian`]'s Jacobian added into a zeroed matrix of any kind.
fn laplacian_jacobian(n: usize, c: f64, j: &mut JacMatrix) {
    for i in 0..n {
        j.add(i, i, -2.0 * c);
        if i > 0 {
            j.add(i, i - 1, c);
        }
        if i + 1 < n {
            j.add(i, i + 1, c);
        }
    }
}

/// Max-norm distance between two vectors.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// An index-1 DAE with a known solution:
/// `y1' = -2 y1 + y2`, `0 = y1 + y2 - exp(-t)`, `y1(0) = 1`, so
/// `y1 = (e^-t + e^-3t)/2`, `y2 = (e^-t - e^-3t)/2`; the consistent start
/// is `y2(0) = 0`, `y1'(0) = -2`.
pub struct Dae;

impl Dae {
    pub fn exact(t: f64) -> [f64; 2] {
        let (a, b) = ((-t).exp(), (-3.0 * t).exp());
        [(a + b) / 2.0, (a - b) / 2.0]
    }
    /// The residual `F(t, y, y')`.
    pub fn residual(t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> CallbackResult {
        r[0] = yp[0] + 2.0 * y[0] - y[1];
        r[1] = y[0] + y[1] - (-t).exp();
        Ok(())
    }
    /// The iteration matrix `dF/dy + cj dF/dy'`.
    pub fn jacobian(_t: f64, cj: f64, _y: &[f64], _yp: &[f64], _r: &[f64], j: &mut JacMatrix) -> CallbackResult {
        j.set(0, 0, cj + 2.0);
        j.set(0, 1, -1.0);
        j.set(1, 0, 1.0);
        j.set(1, 1, 1.0);
        Ok(())
    }
}

/// The heat problem as a [`crate::System`], for [`crate::build`].
impl crate::System for Heat {
    fn len(&self) -> usize {
        self.n
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.rhs()(t, y, ydot)
    }
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        self.jac()(t, y, &[], jac)
    }
    fn bandwidths(&self) -> (usize, usize) {
        (1, 1)
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        (0..self.n).flat_map(|i| [(i, i.saturating_sub(1)), (i, i), (i, (i + 1).min(self.n - 1))]).collect()
    }
    /// A split by rows for `imex` and `mri`: the second half of the rod is
    /// the slow (explicit) part.
    fn slow_rows(&self) -> Option<Vec<bool>> {
        Some((0..self.n).map(|i| i >= self.n / 2).collect())
    }
}

/// The DAE as a [`crate::System`]: `M y' = f(t, y)` with `M = diag(1, 0)`,
/// `f = (-2 y1 + y2, exp(-t) - y1 - y2)`.
impl crate::System for Dae {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        ydot[0] = -2.0 * y[0] + y[1];
        ydot[1] = (-t).exp() - y[0] - y[1];
        Ok(())
    }
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        jac.set(0, 0, -2.0);
        jac.set(0, 1, 1.0);
        jac.set(1, 0, -1.0);
        jac.set(1, 1, -1.0);
        Ok(())
    }
    fn bandwidths(&self) -> (usize, usize) {
        (1, 1)
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1), (1, 0), (1, 1)]
    }
    fn mass(&self) -> Option<Vec<f64>> {
        Some(vec![1.0, 0.0])
    }
}

/// The heat equation with parameters, `u_t = kappa u_xx`, `u(x, 0) = a
/// sin(pi x)`, on [`Heat`]'s grid, as a [`crate::Parametric`] system with
/// `p = (kappa, a)`. Exact: `u = a sin(pi x) exp(-kappa lambda t)`, so
/// `du/dkappa = -lambda t u` and `du/da = u / a`.
#[derive(Clone, Copy, Debug)]
pub struct ParamHeat {
    pub heat: Heat,
    pub kappa: f64,
    pub a: f64,
}

impl ParamHeat {
    pub fn initial(&self) -> Vec<f64> {
        self.heat.initial().into_iter().map(|u| self.a * u).collect()
    }
    pub fn exact(&self, t: f64) -> Vec<f64> {
        let d = self.a * (-self.kappa * self.heat.lambda() * t).exp();
        self.heat.initial().into_iter().map(|u| u * d).collect()
    }
    /// The exact sensitivities at `t`: to `kappa`, then to `a`.
    pub fn exact_sensitivities(&self, t: f64) -> [Vec<f64>; 2] {
        let u = self.exact(t);
        let l = self.heat.lambda();
        [u.iter().map(|v| -l * t * v).collect(), u.iter().map(|v| v / self.a).collect()]
    }
    /// The initial sensitivities: zero to `kappa`, `sin(pi x)` to `a`.
    pub fn initial_sensitivities(&self) -> Vec<Vec<f64>> {
        vec![vec![0.0; self.heat.n], self.heat.initial()]
    }
    fn laplacian(&self, u: &[f64], out: &mut [f64]) {
        laplacian(1.0 / (self.heat.h() * self.heat.h()), u, out);
    }
}

impl crate::System for ParamHeat {
    fn len(&self) -> usize {
        self.heat.n
    }
    fn rhs(&self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.laplacian(y, ydot);
        ydot.iter_mut().for_each(|v| *v *= self.kappa);
        Ok(())
    }
    fn jacobian(&self, _t: f64, _y: &[f64], j: &mut JacMatrix) -> CallbackResult {
        laplacian_jacobian(self.heat.n, self.kappa / (self.heat.h() * self.heat.h()), j);
        Ok(())
    }
    fn bandwidths(&self) -> (usize, usize) {
        (1, 1)
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        let n = self.heat.n;
        (0..n).flat_map(|i| [(i, i.wrapping_sub(1)), (i, i), (i, i + 1)]).filter(|&(_, j)| j < n).collect()
    }
}

impl crate::Parametric for ParamHeat {
    fn parameters(&self) -> usize {
        2
    }
    /// `df/dkappa = u_xx`; `f` does not depend on `a`.
    fn df_dp(&self, _t: f64, y: &[f64], out: &mut [Vec<f64>]) -> CallbackResult {
        self.laplacian(y, &mut out[0]);
        out[1].fill(0.0);
        Ok(())
    }
}
