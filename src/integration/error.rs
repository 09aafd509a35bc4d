//! Errors of the granstokes layers: bad input (exit code 2, nothing written)
//! and solver failures (exit code 1, what was computed is kept).

/// A problem with the case or the command line, naming the key.
#[derive(Debug, Clone, thiserror::Error)]
#[error("invalid input: `{key}`: {reason}")]
pub struct InputError {
    pub key: String,
    pub reason: String,
}

impl InputError {
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        InputError { key: key.into(), reason: reason.into() }
    }

    /// A bad solver option of a case (its key is a case key: the options
    /// were checked with [`SOLVER_FIELDS`]).
    pub fn from_solver_option(e: sundials_wrap::OptionError) -> Self {
        InputError::new(e.key, e.reason)
    }
}

/// How solver-option errors name their fields: as the case's `[solver]` keys.
pub const SOLVER_FIELDS: sundials_wrap::Fields<'static> = sundials_wrap::Fields { prefix: "solver." };

/// Any failure of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// The integrator stopped; the outputs up to `t_hat` are on disk.
    #[error("the run stopped at t_hat = {t_hat:.6e}: {source}")]
    Solver {
        t_hat: f64,
        #[source]
        source: Failure,
    },
    /// SIGINT or SIGTERM stopped a many-run command; the finished points are on disk.
    #[error("interrupted by signal {signal}; what was finished is kept")]
    Interrupted { signal: i32 },
    /// A result that is not finite everywhere (nothing is written as ok).
    #[error("{0}")]
    NonFinite(String),
    #[error("output: {0}")]
    Io(#[from] std::io::Error),
    #[error("output: {0}")]
    Csv(#[from] csv::Error),
    #[error("output: {0}")]
    Json(#[from] serde_json::Error),
    /// A chart could not be drawn (the data files are written).
    #[error("{0}")]
    Chart(String),
}

impl RunError {
    /// Process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Input(_) => 2,
            RunError::Solver { source: Failure::Interrupted { signal, .. }, .. } | RunError::Interrupted { signal } => 128 + signal,
            _ => 1,
        }
    }
}

/// Why a run stopped before its last output time.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Failure {
    /// SUNDIALS (or the wrapper) stopped.
    #[error(transparent)]
    Solver(#[from] sundials_wrap::Error),
    /// The integrator returned a state that is not finite everywhere.
    #[error("the state at t_hat = {t_hat:e} is not finite ({what})")]
    NonFinite { t_hat: f64, what: String },
    /// SIGINT or SIGTERM (`commands::interrupt`).
    #[error("interrupted by signal {signal} at t_hat = {t_hat:e}")]
    Interrupted { t_hat: f64, signal: i32 },
}

/// A failure as `run.json` records it: the SUNDIALS function, the flag
/// and its name, and the message.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FailureRecord {
    pub function: String,
    pub flag: Option<i32>,
    pub flag_name: Option<String>,
    pub message: String,
}

impl Failure {
    /// The record of this failure.
    pub fn record(&self) -> FailureRecord {
        FailureRecord {
            function: match self {
                Failure::Solver(sundials_wrap::Error::Sundials { func, .. } | sundials_wrap::Error::CallbackPanic { func, .. }) => func.to_string(),
                _ => String::new(),
            },
            flag: self.flag(),
            flag_name: self.flag_name().map(str::to_string),
            message: self.to_string(),
        }
    }

    /// A short name: SUNDIALS' flag (`CV_TOO_MUCH_WORK`), `NON_FINITE` or `INTERRUPTED`.
    pub fn flag_name(&self) -> Option<&str> {
        match self {
            Failure::Solver(e) => e.flag_name(),
            Failure::NonFinite { .. } => Some("NON_FINITE"),
            Failure::Interrupted { .. } => Some("INTERRUPTED"),
        }
    }
    /// SUNDIALS' flag, if any.
    pub fn flag(&self) -> Option<i32> {
        match self {
            Failure::Solver(e) => e.flag(),
            _ => None,
        }
    }
    /// The time reached, if known.
    pub fn t(&self) -> Option<f64> {
        match self {
            Failure::Solver(e) => e.t(),
            Failure::NonFinite { t_hat, .. } | Failure::Interrupted { t_hat, .. } => Some(*t_hat),
        }
    }
}
