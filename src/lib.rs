//! granstokes: the granular Stokes' first problem of Trewhela (J. Fluid
//! Mech. 2024) — a sheared bidisperse granular layer with mu(I) rheology and
//! size segregation — solved with SUNDIALS through `sundials-wrap`.
//! The model it implements is `docs/model.md`.
//!
//! Data flow: [`case::Case`] (TOML) → [`params::Params`] →
//! [`fv::Discretisation`] → [`solve::Problem`] → CVODE → [`solve::Outcome`]
//! → [`output`] (CSV profiles, JSON run record).

/// Functions `fn name() -> T { value }` for `#[serde(default = "name")]`.
#[macro_export]
#[doc(hidden)]
macro_rules! serde_defaults {
    ($($f:ident: $t:ty = $v:expr),* $(,)?) => {
        $(fn $f() -> $t { $v })*
    };
}

/// `eprintln!` that never panics: a line to a closed or full stderr is
/// dropped (`granstokes run ... 2>&1 | head -1` goes on to write its files).
#[macro_export]
macro_rules! say {
    ($($arg:tt)+) => {{
        use ::std::io::Write as _;
        let _ = ::std::writeln!(::std::io::stderr(), $($arg)+);
    }};
}

pub mod analytic;
pub mod batch;
pub mod case;
pub mod chart;
pub mod commands;
pub mod diagnosis;
pub mod error;
pub mod fv;
pub mod initial;
pub mod interrupt;
pub mod lanes;
pub mod oracle;
pub mod output;
pub mod params;
pub mod progress;
pub mod rheology;
pub mod roots;
pub mod scales;
pub mod scene;
pub mod solve;

/// Version of the SUNDIALS headers the main crate was built against.
pub const SUNDIALS_HEADERS: &str = env!("GRANSTOKES_SUNDIALS_HEADERS");
