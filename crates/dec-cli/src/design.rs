//! `dec design`: active gains that place the dominant pair of eigenvalues.

use std::path::PathBuf;
use std::process::ExitCode;

use dec_stability::{place_poles, DesignError, DesignOptions, PoleRequest};
use num_complex::Complex64;

use crate::error::CliError;
use crate::input::{load_model, print_stdout};

/// Arguments of `dec design`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("request").required(true).args(["natural_frequency", "poles", "fastest", "most_human_like"])))]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Natural frequency ω of the dominant pair, rad/s (> 0); needs --damping.
    #[arg(
        long,
        value_name = "W",
        requires = "damping",
        allow_hyphen_values = true
    )]
    natural_frequency: Option<f64>,
    /// Damping ratio ζ of the dominant pair (dimensionless).
    #[arg(
        long,
        value_name = "Z",
        requires = "natural_frequency",
        allow_hyphen_values = true
    )]
    damping: Option<f64>,
    /// Two poles in 1/s, comma-separated: two real numbers (`-1,-4`) or a
    /// conjugate pair (`-2+3i,-2-3i`; `j` works for `i`).
    #[arg(
        long,
        value_name = "P1,P2",
        allow_hyphen_values = true,
        conflicts_with = "natural_frequency"
    )]
    poles: Option<String>,
    /// Accept poles with positive real part.
    #[arg(long)]
    allow_unstable: bool,
    /// Feedback delay τ in s, overriding the file's `controller.delay`; with τ > 0 the
    /// roots of the delayed characteristic function are placed (see `docs/delay.md`).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// The gains with the fastest decay at the delay (a dominant triple real root).
    #[arg(long, conflicts_with_all = ["natural_frequency", "poles"])]
    fastest: bool,
    /// With a delay: accept a placed pair that another root dominates.
    #[arg(long)]
    allow_not_dominant: bool,
    /// The parameters whose PRTS FRF is nearest a normative group (the smallest
    /// human-likeness score D against --reference), certified stable with at least
    /// --min-margin of delay margin (docs/likeness.md).
    #[arg(long, requires = "reference", conflicts_with_all = ["natural_frequency", "poles", "fastest"])]
    most_human_like: bool,
    #[command(flatten)]
    human_like: crate::design_human_like::HumanLikeArgs,
    /// Write the parameter file with the designed gains here (JSON).
    #[arg(long, value_name = "OUT.json")]
    write_params: Option<PathBuf>,
    /// With a chain file and --fastest: the seed of the search's random restarts (default 1).
    #[arg(long, value_name = "N")]
    search_seed: Option<u64>,
    /// With a chain file and --fastest: random restarts besides the file's gains (default 4).
    #[arg(long, value_name = "N")]
    restarts: Option<usize>,
    /// With a chain file and --fastest: objective values per Nelder–Mead run (default 400).
    #[arg(long, value_name = "N")]
    evaluations: Option<usize>,
    /// With a chain file and --fastest: one module's search box,
    /// JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX (N·m/rad, N·m·s/rad; repeatable; other modules keep
    /// the default box K_p in [-3 g B, 0], K_d in [-g B s, 0]).
    #[arg(
        long = "box",
        value_name = "JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX",
        allow_hyphen_values = true
    )]
    search_box: Vec<String>,
}

/// Parses one pole: `a`, `a+bi`, `a-bi`, `bi` (with `i` or `j`; `e` exponents allowed).
pub fn parse_complex(text: &str) -> Result<Complex64, String> {
    let t = text.trim();
    let bad = || format!("`{text}` is not a number like -2, -2+3i or -2-3i");
    let Some(body) = t.strip_suffix('i').or_else(|| t.strip_suffix('j')) else {
        return t
            .parse::<f64>()
            .map(|re| Complex64::new(re, 0.0))
            .map_err(|_| bad());
    };
    // The sign that starts the imaginary part: the last + or - not at the start
    // and not part of an exponent (1e-3).
    let bytes = body.as_bytes();
    let split = (1..bytes.len())
        .rev()
        .find(|&k| (bytes[k] == b'+' || bytes[k] == b'-') && !matches!(bytes[k - 1], b'e' | b'E'));
    let (re_text, im_text) = match split {
        Some(k) => (&body[..k], &body[k..]),
        None => ("0", body),
    };
    let re = re_text.parse::<f64>().map_err(|_| bad())?;
    let im = match im_text {
        "" | "+" => 1.0,
        "-" => -1.0,
        s => s.parse::<f64>().map_err(|_| bad())?,
    };
    Ok(Complex64::new(re, im))
}

fn parse_poles(text: &str) -> Result<(Complex64, Complex64), CliError> {
    let parts: Vec<&str> = text.split(',').collect();
    let [first, second] = parts[..] else {
        return Err(CliError::Input(format!(
            "--poles: give exactly two poles separated by a comma, got `{text}`"
        )));
    };
    let parse = |s: &str| parse_complex(s).map_err(|e| CliError::Input(format!("--poles: {e}")));
    Ok((parse(first)?, parse(second)?))
}

fn flag_of(field: &str) -> &'static str {
    match field {
        "natural_frequency" => "--natural-frequency",
        "damping_ratio" => "--damping",
        "poles" => "--poles",
        _ => "--params",
    }
}

fn design_error(e: &DesignError) -> CliError {
    let flag = flag_of(e.field());
    match e {
        DesignError::UnstablePole { pole, .. } => CliError::Input(format!(
            "{flag}: pole {pole} has positive real part (the design would be unstable); pass \
             --allow-unstable to accept it"
        )),
        DesignError::Params(_) | DesignError::Stability(_) => {
            CliError::Input(format!("the requested poles give invalid gains: {e}"))
        }
        _ => {
            let text = e.to_string();
            let prefix = format!("{}: ", e.field());
            let rest = text.strip_prefix(&prefix).unwrap_or(&text);
            CliError::Input(format!("{flag}: {rest}"))
        }
    }
}

/// The chain's design: `--fastest` only; the flags of the single link's designs refused.
fn run_chain(args: &Args, path: &std::path::Path, text: &str) -> Result<ExitCode, CliError> {
    let refused = [
        (args.natural_frequency.is_some(), "--natural-frequency"),
        (args.damping.is_some(), "--damping"),
        (args.poles.is_some(), "--poles"),
        (args.allow_unstable, "--allow-unstable"),
        (args.allow_not_dominant, "--allow-not-dominant"),
        (args.most_human_like, "--most-human-like"),
    ];
    let named: Vec<&str> = refused.iter().filter(|r| r.0).map(|r| r.1).collect();
    if !named.is_empty() {
        return Err(CliError::Input(format!(
            "{}: not available for a chain file; a chain is designed with --fastest \
             (docs/multilink.md)",
            named.join(", ")
        )));
    }
    let chain = crate::chain_input::chain_from_text(path, text, args.delay)?;
    let defaults = dec_stability::chain::DesignOptions::default();
    let texts: Vec<&str> = args.search_box.iter().map(String::as_str).collect();
    let bounds = if texts.is_empty() {
        None
    } else {
        Some(
            dec_stability::chain::bounds_from_texts(&chain, &texts)
                .map_err(|e| CliError::Input(format!("--{e}")))?,
        )
    };
    let options = dec_stability::chain::DesignOptions {
        bounds,
        seed: args.search_seed.unwrap_or(defaults.seed),
        restarts: args.restarts.unwrap_or(defaults.restarts),
        evaluations: args.evaluations.unwrap_or(defaults.evaluations),
    };
    crate::design_chain::run(&chain, path, &options, args.write_params.as_deref())
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    crate::output::refuse_overwriting_inputs(
        &args
            .params
            .iter()
            .map(|p| ("--params", p.as_path()))
            .collect::<Vec<_>>(),
        &args
            .write_params
            .iter()
            .map(|p| ("--write-params", p.as_path()))
            .collect::<Vec<_>>(),
    )?;
    let params_target = match &args.write_params {
        Some(path) => Some(crate::output::resolve_target(path, "--write-params")?),
        None => None,
    };
    // The file is read once (a FIFO cannot be read twice), then taken as a chain or a
    // single link.
    let model = match &args.params {
        Some(path) => {
            let text = crate::input::read_text(path, "parameter")?;
            if dec_model::chain::is_chain_document(&text) {
                return run_chain(args, path, &text);
            }
            crate::input::model_from_text(path, &text)?
        }
        None => load_model(None)?,
    };
    for (given, flag) in [
        (args.search_seed.is_some(), "--search-seed"),
        (args.restarts.is_some(), "--restarts"),
        (args.evaluations.is_some(), "--evaluations"),
        (!args.search_box.is_empty(), "--box"),
    ] {
        if given {
            return Err(CliError::Input(format!(
                "{flag}: applies to the search of a chain file (`segments`) with --fastest only; \
                 the single link's fastest design is in closed form"
            )));
        }
    }
    let model = crate::delay_arg::apply(model, args.delay)?;
    let delayed_options = crate::design_delay::Options {
        allow_unstable: args.allow_unstable,
        allow_not_dominant: args.allow_not_dominant,
        write_params: args.write_params.as_deref(),
    };
    if args.most_human_like {
        return crate::design_human_like::run(
            &model,
            &args.human_like,
            args.write_params.as_deref(),
        );
    }
    if args.fastest {
        let fastest = crate::design_delay::Request::Fastest;
        return crate::design_delay::run(&model, fastest, &delayed_options);
    }
    let request = match (&args.poles, args.natural_frequency, args.damping) {
        (Some(text), _, _) => {
            let (first, second) = parse_poles(text)?;
            PoleRequest::Poles { first, second }
        }
        (None, Some(natural_frequency), Some(damping_ratio)) => PoleRequest::NaturalFrequency {
            natural_frequency,
            damping_ratio,
        },
        _ => {
            return Err(CliError::Input(
                "give --natural-frequency and --damping, or --poles".to_string(),
            ))
        }
    };
    if model.delay() > 0.0 {
        let place = crate::design_delay::Request::Place(request);
        return crate::design_delay::run(&model, place, &delayed_options);
    }
    let options = DesignOptions {
        allow_unstable: args.allow_unstable,
    };
    let design = place_poles(&model, &request, options).map_err(|e| design_error(&e))?;
    let text = crate::output::json_text(&design, "the design")?;
    if let (Some(path), Some(target)) = (&args.write_params, &params_target) {
        let params = crate::output::json_text(design.model.params(), "the parameters")?;
        let fail = |e: std::io::Error| {
            CliError::Failure(format!(
                "--write-params: cannot write {}: {e}",
                path.display()
            ))
        };
        crate::output::write_atomically(
            target,
            |file| std::io::Write::write_all(file, params.as_bytes()).map_err(fail),
            fail,
        )?;
    }
    print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::parse_complex;
    use num_complex::Complex64;

    #[test]
    fn pole_syntax() {
        let c = |re, im| Complex64::new(re, im);
        for (text, z) in [
            ("-2", c(-2.0, 0.0)),
            ("-2+3i", c(-2.0, 3.0)),
            ("-2-3i", c(-2.0, -3.0)),
            ("-2.5e-1-3e2j", c(-0.25, -300.0)),
            ("3i", c(0.0, 3.0)),
            ("-i", c(0.0, -1.0)),
            (" -1+i ", c(-1.0, 1.0)),
            ("1e-3", c(0.001, 0.0)),
        ] {
            assert_eq!(parse_complex(text), Ok(z), "{text}");
        }
        for text in ["", "abc", "-2+3", "-2+3k", "1+2i+3i", "--2"] {
            assert!(parse_complex(text).is_err(), "{text}");
        }
    }
}
