//! `dec frf --params chain.json`: the FRF of an N-link chain under a PRTS, per segment and
//! for the whole-body COM: in closed form (`dec_sim::chain_frf::chain_prts_frf`) when every
//! upper dead band is 0, else from the periodic orbit of the period map
//! (`dec_sim::chain_periodic::frf::chain_prts_frf_periodic`). Refused when the chain's
//! linear (`outside`) regime is not certified stable (no periodic steady state), and for
//! the nonlinear chain also when the `inside` regime is not (the upright is then unstable
//! and the sway settles on a limit cycle, `dec limit-cycle`, not on an orbit of the tilt).

use std::path::Path;

use dec_model::chain::Regime;
use dec_sim::chain_frf::{chain_prts_frf, ChainFrf, ChainFrfError};
use dec_sim::chain_periodic::frf::{chain_prts_frf_periodic, ChainPeriodicFrfError};
use dec_sim::chain_periodic::{ChainPeriodicError, DEFAULT_GRID_STEP};
use dec_stability::chain::{decide_regime, RegimeVerdict};

use crate::error::CliError;

/// The chain's FRF as JSON (or CSV with `csv`) and the FRF itself (for `--plot`), for
/// `frf::run`: the chain file's text read from `path`, `--delay`, and the checked request
/// with its bins.
pub(crate) fn model_route(
    path: &Path,
    text: &str,
    delay: Option<f64>,
    csv: bool,
    request: &dec_sim::frf_request::ModelFrfRequest,
    bins: &[dec_signal::binning::Bin],
) -> Result<(String, ChainFrf), CliError> {
    let source = path.display().to_string();
    let chain = crate::chain_input::chain_from_text(path, text, delay)?;
    require_periodic_steady_state(&chain, &source)?;
    let frf = if is_nonlinear(&chain) {
        chain_prts_frf_periodic(
            &chain,
            request.sequence,
            request.state_duration,
            &request.peak_to_peak,
            request.max_frequency,
            bins,
            DEFAULT_GRID_STEP,
        )
        .map_err(|e| match e {
            ChainPeriodicFrfError::Orbit {
                source: ChainPeriodicError::NotConverged { .. },
                ..
            } => CliError::Failure(e.to_string()),
            ChainPeriodicFrfError::Frf(ChainFrfError::Frf(dec_sim::frf::FrfError::Singular {
                ..
            })) => CliError::Failure(e.to_string()),
            other => CliError::Input(format!("{source}: {other}")),
        })?
    } else {
        chain_prts_frf(
            &chain,
            request.sequence,
            request.state_duration,
            &request.peak_to_peak,
            request.max_frequency,
            bins,
        )
        .map_err(|e| match e {
            ChainFrfError::UpperDeadBand { .. } => CliError::Input(format!("{source}: {e}")),
            ChainFrfError::Frf(dec_sim::frf::FrfError::Singular { .. }) => {
                CliError::Failure(e.to_string())
            }
            other => CliError::Input(other.to_string()),
        })?
    };
    let text = if csv {
        chain_csv(&frf)
    } else {
        crate::output::json_text(&frf, "the FRF")?
    };
    Ok((text, frf))
}

/// Whether any upper dead band is not 0 (the chain is then nonlinear).
pub(crate) fn is_nonlinear(chain: &dec_model::chain::Chain) -> bool {
    chain
        .params()
        .joints
        .iter()
        .skip(1)
        .any(|j| j.sensory.dead_band != 0.0)
}

/// Refuses (exit 2) a chain without a periodic steady state to compute: its linear
/// (`outside`) regime not certified stable, or, with a non-zero upper dead band, its
/// `inside` regime not (the upright is then unstable and the sway settles on a limit
/// cycle, not on an orbit of the tilt).
pub(crate) fn require_periodic_steady_state(
    chain: &dec_model::chain::Chain,
    source: &str,
) -> Result<(), CliError> {
    let decide = |regime: Regime| {
        decide_regime(chain, regime.compensation()).map_err(|e| {
            if e.is_input_error() {
                CliError::Input(format!("{source}: {e}"))
            } else {
                CliError::Failure(format!("stability analysis of {source}: {e}"))
            }
        })
    };
    let outside = decide(Regime::Outside)?;
    if outside.verdict != RegimeVerdict::Stable {
        return Err(CliError::Input(format!(
            "{source}: the chain's linear regime is not certified stable ({}), so it has no \
             periodic steady state to give an FRF",
            outside.reason
        )));
    }
    if is_nonlinear(chain) {
        let inside = decide(Regime::Inside)?;
        if inside.verdict != RegimeVerdict::Stable {
            return Err(CliError::Input(format!(
                "{source}: the chain's upright with every upper dead band closed is not \
                 certified stable ({}), so its sway settles on a limit cycle (`dec \
                 limit-cycle`), not on a periodic orbit of the tilt",
                inside.reason
            )));
        }
    }
    Ok(())
}

/// One row per amplitude × output × harmonic or bin.
fn chain_csv(frf: &ChainFrf) -> String {
    let mut out = String::from("peak_to_peak,output,kind,frequency_hz,re,im,gain,phase_deg\n");
    for a in &frf.amplitudes {
        for (name, output) in &a.outputs.0 {
            for (kind, points) in [("harmonic", &output.harmonics), ("bin", &output.bins)] {
                for p in points {
                    out.push_str(&format!(
                        "{:?},{name},{kind},{:?},{:?},{:?},{:?},{:?}\n",
                        a.peak_to_peak, p.frequency_hz, p.re, p.im, p.gain, p.phase_deg
                    ));
                }
            }
        }
    }
    out
}
