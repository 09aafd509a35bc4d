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
}

/// Any failure of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// The integrator stopped; the outputs up to `t_hat` are on disk.
    #[error("solver failed at t_hat = {t_hat:e}: {source}")]
    Solver {
        t_hat: f64,
        #[source]
        source: sundials_wrap::Error,
    },
    #[error("output: {0}")]
    Io(#[from] std::io::Error),
    #[error("output: {0}")]
    Csv(#[from] csv::Error),
    #[error("output: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Chart(#[from] crate::chart::ChartError),
}

impl RunError {
    /// Process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Input(_) => 2,
            _ => 1,
        }
    }
}
