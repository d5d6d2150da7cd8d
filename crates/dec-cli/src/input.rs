//! Reading the user's files: parameters (default: the embedded human preset).

use std::path::Path;

use dec_model::{Model, Params};

use crate::error::CliError;

/// The largest input file read, in bytes (a samples CSV of a few million rows
/// fits; `/dev/zero` or a wrong file does not exhaust memory).
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// Reads a whole text file of at most [`MAX_INPUT_BYTES`], naming it in the error.
pub fn read_text(path: &Path, what: &str) -> Result<String, CliError> {
    use std::io::Read;
    let cannot = |e: std::io::Error| {
        CliError::Input(format!("cannot read {what} file {}: {e}", path.display()))
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(CliError::Input(format!(
            "{what} file {} is larger than {} MiB",
            path.display(),
            MAX_INPUT_BYTES / (1024 * 1024)
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        CliError::Input(format!(
            "{what} file {} is not UTF-8 text: {e}",
            path.display()
        ))
    })?;
    // A UTF-8 byte-order mark is not JSON; editors on some systems add one.
    Ok(text
        .strip_prefix('\u{feff}')
        .map(str::to_string)
        .unwrap_or(text))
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
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        // A closed pipe (`dec ... | head`) is the reader's choice, not a failure.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Failure(format!("cannot write output: {e}"))),
    }
}

/// The model with its feedback delay replaced by `--delay T` (s), if given; a negative, NaN
/// or too long delay is bad input naming the flag and the field.
pub fn with_delay(model: Model, delay: Option<f64>) -> Result<Model, CliError> {
    let Some(delay) = delay else {
        return Ok(model);
    };
    model
        .params()
        .with_delay(delay)
        .and_then(Model::new)
        .map_err(|e| CliError::Input(format!("--delay {delay}: {e}")))
}
