//! Errors of the SUNDIALS layer. Every SUNDIALS return code goes through one
//! helper per package (`check_cv`, `check_ida`, ...), which keeps the name of
//! the function, the flag and the flag's name as SUNDIALS spells it.

use std::ffi::CStr;
use std::os::raw::c_char;

use crate::ffi;

/// An error from SUNDIALS or from the wrapper's own checks.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// A constructor returned NULL (out of memory or invalid arguments).
    #[error("{func} returned NULL")]
    Null { func: &'static str },
    /// A SUNDIALS function returned a failure flag.
    #[error("{func} failed with {name} ({flag}){}{}", fmt_t(*t), fmt_msg(message))]
    Sundials {
        func: &'static str,
        flag: i32,
        name: String,
        /// The time reached, for solver calls.
        t: Option<f64>,
        /// The message SUNDIALS' error handler gave, if any.
        message: Option<String>,
    },
    /// A user callback panicked; the panic was caught before it could cross
    /// `extern "C"` and the integrator stopped.
    #[error("callback panicked during {func} at t = {t:e}: {message}")]
    CallbackPanic { func: &'static str, t: f64, message: String },
    /// The wrapper refused an argument before calling SUNDIALS.
    #[error("invalid argument: {0}")]
    Invalid(String),
}

fn fmt_t(t: Option<f64>) -> String {
    t.map(|t| format!(" at t = {t:e}")).unwrap_or_default()
}

fn fmt_msg(m: &Option<String>) -> String {
    m.as_ref().map(|m| format!(": {m}")).unwrap_or_default()
}

impl Error {
    /// The SUNDIALS flag, if this error carries one.
    pub fn flag(&self) -> Option<i32> {
        match self {
            Error::Sundials { flag, .. } => Some(*flag),
            _ => None,
        }
    }
    /// The SUNDIALS flag name (`CV_TOO_MUCH_WORK`, ...), if any.
    pub fn flag_name(&self) -> Option<&str> {
        match self {
            Error::Sundials { name, .. } => Some(name),
            Error::CallbackPanic { .. } => Some("CALLBACK_PANIC"),
            _ => None,
        }
    }
    /// The time reached, if known.
    pub fn t(&self) -> Option<f64> {
        match self {
            Error::Sundials { t, .. } => *t,
            Error::CallbackPanic { t, .. } => Some(*t),
            _ => None,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// Which SUNDIALS package's flag-name table to use.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Package {
    Cvode,
    CvodeLs,
    /// ARKODE's ARKStep (and its linear-solver interface), ERKStep.
    Ark,
    ArkLs,
    Erk,
    Mri,
    MriLs,
    Ida,
    IdaLs,
    /// SUNLinearSolver/SUNMatrix/SUNNonlinSol generic codes.
    Generic,
}

fn owned_name(p: *mut c_char) -> String {
    if p.is_null() {
        return "unknown".into();
    }
    // SAFETY: SUNDIALS returns a NUL-terminated string it malloc'ed; we copy
    // it and free it with the C allocator.
    unsafe {
        let s = CStr::from_ptr(p).to_string_lossy().into_owned();
        ffi::free(p as *mut std::ffi::c_void);
        s
    }
}

/// The SUNDIALS name of `flag` in package `pkg`.
pub(crate) fn flag_name(pkg: Package, flag: i32) -> String {
    // SAFETY: these functions accept any flag value.
    unsafe {
        match pkg {
            Package::Cvode => owned_name(ffi::CVodeGetReturnFlagName(flag as _)),
            Package::CvodeLs => owned_name(ffi::CVodeGetLinReturnFlagName(flag as _)),
            Package::Ark => owned_name(ffi::ARKStepGetReturnFlagName(flag as _)),
            Package::ArkLs => owned_name(ffi::ARKStepGetLinReturnFlagName(flag as _)),
            Package::Erk => owned_name(ffi::ERKStepGetReturnFlagName(flag as _)),
            Package::Mri => owned_name(ffi::MRIStepGetReturnFlagName(flag as _)),
            Package::MriLs => owned_name(ffi::MRIStepGetLinReturnFlagName(flag as _)),
            Package::Ida => owned_name(ffi::IDAGetReturnFlagName(flag as _)),
            Package::IdaLs => owned_name(ffi::IDAGetLinReturnFlagName(flag as _)),
            Package::Generic => format!("SUN_FLAG_{flag}"),
        }
    }
}

/// Turns a SUNDIALS return code into a `Result`: negative is an error.
pub(crate) fn check(pkg: Package, code: i32, func: &'static str) -> Result<i32> {
    if code < 0 {
        Err(Error::Sundials { func, flag: code, name: flag_name(pkg, code), t: None, message: None })
    } else {
        Ok(code)
    }
}

/// Turns a NULL pointer from a SUNDIALS constructor into an error.
pub(crate) fn non_null<T>(p: *mut T, func: &'static str) -> Result<*mut T> {
    if p.is_null() {
        Err(Error::Null { func })
    } else {
        Ok(p)
    }
}

/// Generates option setters that pass one value to a SUNDIALS `Set`
/// function of the solver memory `self.mem.0` and check its flag:
/// `setters!(Package::Cvode; /// doc
///  set_max_steps(n: i64) => CVodeSetMaxNumSteps as c_long;)`.
macro_rules! setters {
    ($pkg:expr; $( $(#[$doc:meta])* $name:ident($arg:ident: $ty:ty) => $ffi:ident $(as $cast:ty)?; )*) => {
        $(
            $(#[$doc])*
            pub fn $name(&mut self, $arg: $ty) -> Result<()> {
                // SAFETY: the solver memory is live; the setter stores a value.
                check($pkg, unsafe { ffi::$ffi(self.mem.0, $arg $(as $cast)?) }, stringify!($ffi)).map(drop)
            }
        )*
    };
}
pub(crate) use setters;
