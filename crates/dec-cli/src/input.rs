//! Reading the user's files: parameters (default: the embedded human preset).

use std::path::Path;

use dec_model::{Model, Params};

use crate::error::CliError;

/// Reads a whole text file of at most `dec_model::text_file::MAX_INPUT_BYTES`, naming it in the error
/// (`dec_model::text_file::read_text`, shared with the Python module).
pub fn read_text(path: &Path, what: &str) -> Result<String, CliError> {
    dec_model::text_file::read_text(path, what).map_err(|e| CliError::Input(e.to_string()))
}

/// Largest ||A||₁ (1/s) taken as a body's dynamics: a time scale of a microsecond, far
/// beyond any human or humanoid (the human preset has ||A||₁ ≈ 40 1/s). A faster model
/// comes from mis-scaled parameters, and errors about the step size or the tilt frequency
/// then name the parameters instead ([`implausibly_fast`]).
pub const FASTEST_PLAUSIBLE_RATE: f64 = 1e6;

/// The input error naming the parameters when `model`'s ||A||₁ exceeds
/// [`FASTEST_PLAUSIBLE_RATE`], for an error that would otherwise blame `flag`.
pub fn implausibly_fast(model: &Model, params: Option<&Path>, flag: &str) -> Option<CliError> {
    let a = model.a_matrix();
    let rate = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
    if rate <= FASTEST_PLAUSIBLE_RATE {
        return None;
    }
    let source = params.map_or("the human preset".to_string(), |p| p.display().to_string());
    let (field, value) = model.most_extreme_parameter();
    Some(CliError::Input(format!(
        "{source}: the parameters make ||A||_1 = {rate:.3e} 1/s (time scale {:.3e} s), far faster \
         than any body (at most {FASTEST_PLAUSIBLE_RATE:e} 1/s), so no {flag} suits them; the most \
         extreme parameter is {field} = {value:e}: check its magnitude and units",
        1.0 / rate
    )))
}

/// The model from `--params FILE`, or the embedded human preset without it.
pub fn load_model(params: Option<&Path>) -> Result<Model, CliError> {
    match params {
        None => Model::new(Params::human()).map_err(|e| CliError::Input(e.to_string())),
        Some(path) => model_from_text(path, &read_text(path, "parameter")?),
    }
}

/// The single-link model of a parameter file's text already read from `path` (a file is
/// read once: a FIFO cannot be read twice); a chain file is refused.
pub fn model_from_text(path: &Path, text: &str) -> Result<Model, CliError> {
    if dec_model::chain::is_chain_document(text) {
        return Err(CliError::Input(format!(
            "{}: a chain (a parameter file with `segments`) is read by `dec stability`, \
             `dec frf`, `dec region`, `dec design` and `dec simulate` only so far; this \
             command takes a single-link file (docs/multilink.md)",
            path.display()
        )));
    }
    let params = Params::from_json_str(text)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    Model::new(params).map_err(|e| CliError::Input(e.to_string()))
}

pub use crate::output::print_stdout;
