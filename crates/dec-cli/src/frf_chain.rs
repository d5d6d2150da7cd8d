//! `dec frf --params chain.json`: the FRF of an N-link chain under a PRTS, per segment and
//! for the whole-body COM: in closed form (`dec_sim::chain_frf::chain_prts_frf`) when every
//! upper dead band is 0, else from the periodic orbit of the period map
//! (`dec_sim::chain_periodic::frf::chain_prts_frf_periodic`). Refused when the chain's
//! linear (`outside`) regime is not certified stable (no periodic steady state), and for
//! the nonlinear chain also when the `inside` regime is not (the upright is then unstable
//! and the sway settles on a limit cycle, `dec limit-cycle`, not on an orbit of the tilt).

use std::path::Path;

use dec_model::cancel::Cancel;
use dec_sim::chain_frf::{ChainFrf, ChainFrfError};
use dec_sim::chain_periodic::frf::{chain_model_frf, ChainPeriodicFrfError};
use dec_sim::chain_periodic::ChainPeriodicError;
use dec_stability::chain::{require_chain_periodic_steady_state, ChainSteadyStateError};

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
    let nonlinear = chain.params().has_upper_dead_band();
    let frf = chain_model_frf(&chain, request, bins, &Cancel::never()).map_err(|e| match e {
        ChainPeriodicFrfError::Orbit {
            source: ChainPeriodicError::NotConverged { .. },
            ..
        }
        | ChainPeriodicFrfError::Frf(ChainFrfError::Frf(dec_sim::frf::FrfError::Singular {
            ..
        })) => CliError::Failure(e.to_string()),
        // The closed form's request errors are the request's own, not the file's.
        other if !nonlinear => CliError::Input(other.to_string()),
        other => CliError::Input(format!("{source}: {other}")),
    })?;
    let text = if csv {
        chain_csv(&frf)
    } else {
        crate::output::json_text(&frf, "the FRF")?
    };
    Ok((text, frf))
}

/// Refuses (exit 2) a chain without a periodic steady state to compute
/// (`dec_stability::chain::require_chain_periodic_steady_state`: its linear regime not
/// certified stable, or with a non-zero upper dead band its `inside` regime not).
pub(crate) fn require_periodic_steady_state(
    chain: &dec_model::chain::Chain,
    source: &str,
) -> Result<(), CliError> {
    require_chain_periodic_steady_state(chain).map_err(|e| match e {
        ChainSteadyStateError::Analysis(e) if !e.is_input_error() => {
            CliError::Failure(format!("stability analysis of {source}: {e}"))
        }
        other => CliError::Input(format!("{source}: {other}")),
    })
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
