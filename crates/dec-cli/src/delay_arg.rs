//! The `--delay T` flag shared by `dec stability`, `dec design` and `dec region`: it
//! overrides the parameter file's `controller.delay`.

use dec_model::{Model, MAX_DELAY};

use crate::error::CliError;

/// The model with τ replaced by `--delay`, when given. NaN, negative and absurd delays
/// (above [`MAX_DELAY`]) are bad input naming `--delay`.
pub fn apply(model: Model, delay: Option<f64>) -> Result<Model, CliError> {
    let Some(delay) = delay else {
        return Ok(model);
    };
    if !delay.is_finite() {
        return Err(CliError::Input(format!(
            "--delay: must be a finite number of seconds, got {delay}"
        )));
    }
    if delay < 0.0 {
        return Err(CliError::Input(format!(
            "--delay: must be at least 0 s, got {delay}"
        )));
    }
    if delay > MAX_DELAY {
        return Err(CliError::Input(format!(
            "--delay: must be at most {MAX_DELAY} s, got {delay:e}"
        )));
    }
    let params = model
        .params()
        .with_delay(delay)
        .map_err(|e| CliError::Input(format!("--delay: {e}")))?;
    Model::new(params).map_err(|e| CliError::Input(format!("--delay: {e}")))
}
