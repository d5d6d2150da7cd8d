//! `dec`: command-line front end of the DEC balance-model toolkit.
//!
//! A thin shell: parse arguments, call the library crates, print JSON or CSV.
//! Exit status: 0 success; 1 the verdict asked for by `--fail-unstable` is
//! `unstable`; 2 bad input (arguments, files, parameters), with one message on
//! stderr and nothing on stdout; 3 an output or numerical failure; 4 the verdict
//! asked for by `--fail-unstable` is `undecided`.

mod bode;
mod chain_input;
mod delay_arg;
mod design;
mod design_chain;
mod design_delay;
mod design_human_like;
mod error;
mod eurobench;
mod fit;
mod fit_chain;
mod fit_compare;
mod frf;
mod frf_chain;
mod frf_outputs;
mod frf_trials;
mod group;
mod input;
mod likeness;
mod limit_cycle;
mod noise;
mod noise_chain;
mod output;
mod plot;
mod plot_nonlinearity;
mod recording_args;
mod region;
mod region_chain;
mod region_delay;
mod reproduce;
mod robust;
mod scenario_title;
mod serve;
mod simulate;
mod simulate_chain;
mod stability;
mod stimulus;
mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Analyse and simulate the DEC model of human and humanoid balance.
#[derive(Debug, Parser)]
#[command(name = "dec", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per process: the size of the largest variant (`frf` with the recording
// options) costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
enum Command {
    /// Eigenvalues, Lemma 1 and the exact stability conditions, as one JSON report.
    Stability(stability::Args),
    /// Simulate a scenario or one of the paper's Conditions 1-3, as CSV or JSON.
    Simulate(simulate::Args),
    /// Support-tilt to body-sway gain against tilt amplitude (exact periodic orbit and
    /// describing function), as JSON or CSV, optionally plotted.
    Sweep(sweep::Args),
    /// A chain's self-sustained sway oscillations with no input: each cycle's period, sway
    /// per segment, Floquet multipliers and stability, beside the describing-function predictions.
    LimitCycle(limit_cycle::Args),
    /// Active gains that place the dominant pair of eigenvalues (natural frequency and damping, or two poles).
    Design(design::Args),
    /// Stability map over a K_p^a × K_d^a grid: verdicts, spectral abscissa, Lemma 1, boundary lines.
    Region(region::Args),
    /// Worst-case stability margins over a box of uncertain parameters.
    Robust(robust::Args),
    /// The input nonlinearities f(u) and g(u) with the dead band marked, as an SVG plot.
    PlotNonlinearity(plot_nonlinearity::Args),
    /// Fit the model to measured FRFs (`dec frf` JSON): estimates, standard errors,
    /// 95% intervals and correlations.
    Fit(fit::Args),
    /// Sway statistics under vestibular (and motor) noise for a list of dead bands: Monte
    /// Carlo with 95% intervals beside the Lyapunov / statistical-linearisation prediction.
    Noise(noise::Args),
    /// Re-derive the paper's numbers and figures, with a claim-by-claim report.
    Reproduce(reproduce::Args),
    /// Posturography tilt stimuli (PRTS, sine, sum of sines) as CSV `t,tilt,tilt_speed`.
    Stimulus(stimulus::Args),
    /// Frequency response functions: the model's under a PRTS, or one estimated from a recording.
    Frf(frf::Args),
    /// The linear tilt-to-sway frequency response H(iω) with the feedback delay (Bode table).
    Bode(bode::Args),
    /// The human-likeness score of an FRF (or of the model's) against a normative group,
    /// and references built from a group's FRFs.
    Likeness(likeness::Args),
    /// Subjects' FRFs pooled per bin: the group FRF with bootstrap intervals of its gain
    /// and phase.
    Group(group::Args),
    /// Eurobench performance indicators: the PRTS protocol's FRF and human-likeness score
    /// of a recorded trial, as the benchmark's YAML files.
    Eurobench(eurobench::Args),
    /// The live explorer: a local web page over gains, delay, dead band and body, with the
    /// verdict, delay margin, roots, chart, response, FRF and score updated on every change.
    Serve(serve::Args),
}

/// clap's message for an argument error as one line: its text up to the usage and tips
/// (the first blank line), lines joined (a list of missing arguments stays in it).
fn one_line(error: &clap::Error) -> String {
    let text = error.render().to_string();
    let head = text.split("\n\n").next().unwrap_or_default();
    head.lines()
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version to stdout (exit 0), and the help to stderr for a
            // missing subcommand (exit 2); any other argument error is one line on stderr
            // (exit 2), as every other bad input.
            if !e.use_stderr()
                || e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                let _ = e.print();
                return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
            }
            eprintln!("{}", one_line(&e));
            return ExitCode::from(2);
        }
    };
    if let Err(e) = output::install_signal_cleanup() {
        eprintln!("error: {e}");
        return ExitCode::from(e.exit_code());
    }
    let outcome = match cli.command {
        Command::Stability(args) => stability::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::LimitCycle(args) => limit_cycle::run(&args),
        Command::Design(args) => design::run(&args),
        Command::Region(args) => region::run(&args),
        Command::Robust(args) => robust::run(&args),
        Command::PlotNonlinearity(args) => plot_nonlinearity::run(&args),
        Command::Fit(args) => fit::run(&args),
        Command::Noise(args) => noise::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Stimulus(args) => stimulus::run(&args),
        Command::Frf(args) => frf::run(&args),
        Command::Bode(args) => bode::run(&args),
        Command::Likeness(args) => likeness::run(&args),
        Command::Group(args) => group::run(&args),
        Command::Eurobench(args) => eurobench::run(&args),
        Command::Serve(args) => serve::run(&args),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
