//! The CLI's error type and its exit codes.

use thiserror::Error;

/// Everything that can stop a command.
#[derive(Debug, Error)]
pub enum CliError {
    /// Bad input from the user: a file, a value or a parameter. Exit 2.
    #[error("{0}")]
    Input(String),
    /// Writing the output failed, or a computation failed. Exit 3.
    #[error("{0}")]
    Failure(String),
}

impl CliError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failure(_) => 3,
        }
    }
}

impl From<dec_plot::PlotError> for CliError {
    /// A figure that cannot be drawn is a failure (exit 3), printed as dec-plot words it.
    fn from(e: dec_plot::PlotError) -> Self {
        CliError::Failure(e.0)
    }
}
