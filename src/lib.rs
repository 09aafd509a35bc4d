//! granstokes: the granular Stokes' first problem of Trewhela (J. Fluid
//! Mech. 2024) — a sheared bidisperse granular layer with mu(I) rheology and
//! size segregation — solved with SUNDIALS through `sundials-wrap`.
//! The model it implements is `docs/model.md`.
//!
//! Four layers, each a folder with one face (its `mod.rs`), each
//! importing only those below it (docs/design.md): [`physics`] (mu(I), the
//! mixture, the exact solutions, the finite volumes), [`integration`] (a
//! scene, the integrators through sundials-wrap, the oracles), [`io`] (the
//! case file, CSV and JSON, charts) and [`commands`].
//!
//! Data flow: [`io::Case`] (TOML) → [`physics::Params`] →
//! [`physics::Discretisation`] → [`integration::Problem`] →
//! `sundials_wrap::build` → [`integration::Report`] → [`io`] (CSV
//! profiles, JSON run record).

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

pub mod commands;
pub mod integration;
pub mod io;
pub mod physics;

/// Version of the SUNDIALS headers the main crate was built against.
pub const SUNDIALS_HEADERS: &str = env!("GRANSTOKES_SUNDIALS_HEADERS");
