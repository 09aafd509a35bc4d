//! Layer 1, the physics and its discretisation (docs/model.md): mu(I) and
//! its regularisation (§2), the mixture, the pressure and the wall
//! (§1), the initial profiles (§3), the exact solutions (§4), the time
//! scales (§5) and the finite volumes with their analytic Jacobian (§7).
//! It knows neither the case file nor SUNDIALS; what the other layers use
//! is re-exported here, and the modules are private.

mod analytic;
mod fv;
mod initial;
mod lanes;
mod params;
mod rheology;
mod roots;
mod scales;

pub use analytic::{g_inverse, g_of_phi, integrate, paper_logistic, steady_velocity, FrictionForm, SteadyConcentration};
pub use fv::{CellState, ClosedForm, Discretisation, JacobianSink, Linearisation, Model};
pub use initial::{InitialKind, InitialProfile};
pub use lanes::{all_finite, avx2_fma};
pub use params::{Domain, Material, Mixture, Params, Physical, Pressure, Segregation, Wall, WallCondition};
pub use rheology::{Law, Rheology, RheologyConstants};
pub use scales::Scales;
