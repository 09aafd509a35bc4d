//! `sundials-wrap`: the one safe layer over Debian's SUNDIALS 6.4.1.
//!
//! It is the only code in granstokes that touches SUNDIALS, and it names no
//! physics. It offers CVODE (BDF or Adams, Newton or fixed-point iteration)
//! and IDA (residual form, differential/algebraic id, `IDACalcIC`,
//! constraints), linked as CVODES and IDAS, with dense, band, KLU (sparse
//! CSC) and SPGMR linear solvers. A caller describes its problem as a
//! [`System`] and gets the integrator its [`SolverOptions`] name from
//! [`build`], as a [`TimeStepper`] (`stepper`). CVODES and IDAS integrate
//! forward sensitivities beside the state ([`build_sensitive`], `sens`).
//!
//! # Ownership
//!
//! Each integrator ([`Cvode`], [`Ida`]) owns its own SUNDIALS context and
//! every object made in it: vectors, matrix, linear and nonlinear solvers, the
//! solver memory. Nothing is global. Objects are freed in the order of
//! SUNDIALS' own examples (integrator memory, then solvers, then matrix and
//! vectors, the context last); see the field order of [`Cvode`].
//!
//! # Callbacks
//!
//! Right-hand sides, residuals and Jacobians are Rust closures stored in a
//! `Box` whose address is given to SUNDIALS as `user_data`, so it never moves.
//! Every `extern "C"` trampoline runs the closure under `catch_unwind`:
//! `Err(CallbackError::Recoverable)` becomes a positive return (SUNDIALS
//! retries with a smaller step), `Err(CallbackError::Fatal)` a negative one,
//! and a panic is caught, stored, reported as a negative return, and turned
//! into [`Error::CallbackPanic`] once the SUNDIALS call has returned. No panic
//! crosses `extern "C"`.

pub mod ark;
mod callback;
mod context;
pub mod fast;
mod linsol;
pub mod mri;
pub mod cvode;
pub mod error;
mod ffi;
#[cfg(all(test, feature = "kernels"))]
mod kernel_tests;
pub mod ida;
pub mod matrix;
mod nvector;
pub mod options;
pub mod par;
pub mod sens;
pub mod solver_options;
pub mod stats;
pub mod step_control;
pub mod stepper;
pub mod tableau;
pub mod tables;
pub mod testproblems;

pub use callback::{CallbackError, CallbackResult};
pub use ark::{Dirk, Erk};
pub use mri::Mri;
pub use cvode::Cvode;
pub use error::Error;
pub use ida::Ida;
pub use matrix::{BandAdder, JacMatrix, SparsePattern};
pub use options::{Shape, Tolerance};
pub use solver_options::{
    parse_method_list, table_of, Fields, DIRK_TABLES, ERK_TABLES, Integrator, JacobianKind, Kernels, LinearSolverKind, MethodChoice, NonlinearKind, OptionError, PreconditionerKind,
    SolverOptions,
};
pub use sens::SensSettings;
pub use stats::Stats;
pub use step_control::{ControlSettings, StepControl};
pub use tableau::Tableau;
pub use stepper::{build, build_cvode, build_ida, build_sensitive, BandJacobian, Capabilities, Parametric, Sensitive, Start, System, TimeStepper};

// sundials-sys builds a vendored SUNDIALS 7 when bindgen cannot read the
// system headers. The API differs, and the project is specified against
// Debian's 6.4.1, so a 7.x binding is a compile error, not a silent switch.
const _: () = assert!(
    sundials_sys::SUNDIALS_VERSION_MAJOR == 6,
    "sundials-sys bound a SUNDIALS that is not 6.x (its vendored copy?): install libsundials-dev and libclang-dev"
);

/// Version of the SUNDIALS headers this crate was compiled against.
pub const HEADER_VERSION: &str = env!("GS_SUNDIALS_HEADER_VERSION");

/// Version reported at run time by the linked SUNDIALS library
/// (`SUNDIALSGetVersion`).
pub fn library_version() -> String {
    let mut buf = [0 as std::os::raw::c_char; 64];
    // SAFETY: the buffer is writable and its length is passed.
    let rc = unsafe { ffi::SUNDIALSGetVersion(buf.as_mut_ptr(), buf.len() as i32) };
    if rc != 0 {
        return "unknown".into();
    }
    // SAFETY: SUNDIALSGetVersion writes a NUL-terminated string into buf.
    unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// Version string compiled into the C kernels (`SUNDIALS_VERSION` macro).
pub fn kernels_header_version() -> String {
    // SAFETY: returns a pointer to a static string literal.
    unsafe { std::ffi::CStr::from_ptr(ffi::gs_header_version()) }
        .to_string_lossy()
        .into_owned()
}

#[doc(hidden)]
pub mod testing {
    //! Cross-checks of this crate's matrix indexing against SUNDIALS' own
    //! macros (through csrc/macros.c). For tests only.
    pub use crate::matrix::testing::*;
}
