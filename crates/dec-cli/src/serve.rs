//! `dec serve`: the live explorer (`dec_serve`), a local HTTP server with one page over
//! the same library calls as `dec stability`, `dec region`, `dec simulate`, `dec frf` and
//! `dec likeness`. This module reads the files and prints the address; docs/explorer.md.

use std::io::Write;
use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use dec_model::chain::is_chain_document;
use dec_model::Params;
use dec_signal::likeness::Reference;

use crate::error::CliError;
use crate::input::{model_from_text, read_text};

/// Arguments of `dec serve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units) the page starts from, a single link or a chain
    /// (`segments`: one gain pair per joint); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// A normative reference (`dec likeness --reference`'s JSON) for the human-likeness
    /// score.
    #[arg(long, value_name = "REF.json")]
    reference: Option<PathBuf>,
    /// Port to listen on (0: any free port; the address is printed).
    #[arg(long, value_name = "N", default_value_t = 8080)]
    port: u16,
    /// Address to bind; the default serves this machine only.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Open the page in the desktop's browser (xdg-open, open or start).
    #[arg(long)]
    open: bool,
}

/// Runs the server until the process is stopped.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let reference = match &args.reference {
        Some(path) => Some(
            Reference::from_json_str(&read_text(path, "reference")?)
                .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?,
        ),
        None => None,
    };
    let explorer = match &args.params {
        Some(path) => {
            let text = read_text(path, "parameter")?;
            let source = path.display().to_string();
            if is_chain_document(&text) {
                if reference.is_some() {
                    return Err(CliError::Input(
                        "--reference: the human-likeness score is of a single link's FRF; \
                         a chain has one FRF per segment"
                            .into(),
                    ));
                }
                let chain = crate::chain_input::chain_from_text(path, &text, None)?;
                dec_serve::Explorer::new_chain(chain.params().clone(), source)
            } else {
                let model = model_from_text(path, &text)?;
                dec_serve::Explorer::new(model.params().clone(), source, reference)
            }
        }
        None => dec_serve::Explorer::new(Params::human(), "the human preset", reference),
    };
    let config = dec_serve::ServeConfig {
        bind: args.bind,
        port: args.port,
    };
    let open = args.open;
    dec_serve::serve(explorer, config, |address| {
        let url = format!("http://{address}/");
        let mut out = std::io::stdout();
        let _ = writeln!(out, "dec serve: the explorer is at {url} (Ctrl-C stops it)");
        let _ = out.flush();
        if open {
            open_browser(&url);
        }
    })
    .map_err(|e| match e {
        dec_serve::ServeError::Bind { .. } => CliError::Input(format!("--port, --bind: {e}")),
        other => CliError::Failure(other.to_string()),
    })?;
    Ok(ExitCode::SUCCESS)
}

/// Starts the desktop's URL opener; a failure is a warning only.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(target_os = "windows") {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener)
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        eprintln!("warning: --open: cannot start {opener}: {e}; open {url} by hand");
    }
}
