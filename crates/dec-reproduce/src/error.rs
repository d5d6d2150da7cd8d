//! The reproduction's typed errors.

use thiserror::Error;

/// A file the sink could not take: the file's name as the sink knows it (a path for a
/// folder sink) and the I/O error.
#[derive(Debug, Error)]
#[error("cannot write {file}: {source}")]
pub struct SinkError {
    /// The file, as the sink names it (the full path for a folder).
    pub file: String,
    /// What went wrong.
    #[source]
    pub source: std::io::Error,
}

/// Everything that can stop the reproduction. Its inputs are the paper's, fixed in the
/// code, so every variant but [`ReproduceError::Sink`] is a defect of the toolkit, not
/// bad user input.
#[derive(Debug, Error)]
pub enum ReproduceError {
    /// A library computation failed on the paper's inputs.
    #[error("reproduce: {0}")]
    Computation(String),
    /// A figure could not be drawn (dec-plot's message).
    #[error("{0}")]
    Plot(#[from] dec_plot::PlotError),
    /// A data file could not be serialised.
    #[error("cannot serialise {file}: {message}")]
    Serialise {
        /// The file being written.
        file: String,
        /// serde_json's message.
        message: String,
    },
    /// The sink refused a file.
    #[error(transparent)]
    Sink(#[from] SinkError),
}
