//! Writing figures: every command that offers `--plot FILE` draws with `dec_plot` and
//! writes the figure through these functions, atomically (see `crate::output`), in the
//! format of the file's extension: `.png` (2× raster) and `.pdf` are rendered from the SVG
//! by `dec_plot::export`, `.svg` gets the SVG document, and any other name is refused
//! before any work ([`check_plot_target`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Writes an SVG document to `path`, naming the file on failure. The plot is written to a
/// temporary file in the same directory and renamed into place, so a failed write never
/// leaves a half-written plot behind.
pub fn write_svg(path: &Path, svg: &str) -> Result<(), CliError> {
    stage_svg(path, svg)?.commit(|e| plot_write_error(path, e))
}

/// Writes an SVG document to a temporary file beside `path`, to be renamed into place with
/// [`crate::output::Staged::commit`] once the command's other output has succeeded.
pub fn stage_svg(path: &Path, svg: &str) -> Result<crate::output::Staged, CliError> {
    let target = crate::output::resolve_target(path, "--plot")?;
    let fail = |e: std::io::Error| plot_write_error(path, e);
    let bytes = encode_for(path, svg)?;
    crate::output::stage(&target, |file| file.write_all(&bytes).map_err(fail), fail)
}

/// The bytes of the figure `svg` in the format `path`'s extension names (`.png`, `.pdf`;
/// SVG for any other name).
pub fn encode_for(path: &Path, svg: &str) -> Result<Vec<u8>, CliError> {
    let format = path
        .extension()
        .and_then(|e| e.to_str())
        .and_then(dec_plot::export::Format::from_extension)
        .unwrap_or(dec_plot::export::Format::Svg);
    Ok(dec_plot::export::encode(svg, format)?)
}

/// The failure (exit 3) of writing the plot `path`.
pub fn plot_write_error(path: &Path, e: std::io::Error) -> CliError {
    CliError::Failure(format!("cannot write plot {}: {e}", path.display()))
}

/// Refuses a `--plot` target that cannot be written, before any work or output, and
/// returns where the plot will land ([`crate::output::resolve_target`]: the folder must
/// exist, the path must name a file, an existing target must be a regular file or a link
/// to one). Every command with `--plot` calls this first, so a typo in the path costs
/// nothing and exits 2 (docs/cli.md), instead of failing with exit 3 after the computation.
/// The file's extension must name a format (`.svg`, `.png` or `.pdf`, any case): a
/// figure is never written in a format its name does not say.
pub fn check_plot_target(path: &Path) -> Result<PathBuf, CliError> {
    let target = crate::output::resolve_target(path, "--plot")?;
    let extension = path.extension().and_then(|e| e.to_str());
    if extension
        .and_then(dec_plot::export::Format::from_extension)
        .is_none()
    {
        return Err(CliError::Input(format!(
            "--plot {}: {}; name the file .svg, .png or .pdf",
            path.display(),
            match extension {
                Some(e) => format!("'.{e}' is not a figure format"),
                None => "the file name has no extension".to_string(),
            }
        )));
    }
    Ok(target)
}
