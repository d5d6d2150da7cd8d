//! Reading the user's files: parameters (default: the embedded human preset).

use std::path::Path;

use dec_model::{Model, Params};

use crate::error::CliError;

/// Reads a whole text file, naming it in the error.
pub fn read_text(path: &Path, what: &str) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("cannot read {what} file {}: {e}", path.display())))
}

/// The model from `--params FILE`, or the embedded human preset without it.
pub fn load_model(params: Option<&Path>) -> Result<Model, CliError> {
    let params = match params {
        None => Params::human(),
        Some(path) => {
            let text = read_text(path, "parameter")?;
            Params::from_json_str(&text)
                .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?
        }
    };
    Model::new(params).map_err(|e| CliError::Input(e.to_string()))
}

/// Writes `text` to stdout, mapping a closed pipe or full disk to a failure.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| CliError::Failure(format!("cannot write output: {e}")))
}
