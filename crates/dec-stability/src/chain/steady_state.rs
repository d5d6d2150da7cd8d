//! Whether a chain forced by a periodic tilt settles onto a periodic steady state: the
//! check `dec frf --params chain.json`, `dec sweep --params chain.json` and the explorer's
//! chain FRF make before computing one.
//!
//! The linear (`outside`, c = 1) regime must be certified stable: otherwise the forced
//! response grows. With a non-zero upper dead band the chain is nonlinear, and the
//! `inside` (c = 0) regime must be certified stable too: otherwise the upright is unstable
//! and the sway settles on a self-sustained limit cycle (`dec limit-cycle`), not on an
//! orbit of the tilt. Both verdicts are [`super::decide_regime`]'s certified counts.

use dec_model::chain::{Chain, Regime};
use thiserror::Error;

use super::{decide_regime, ChainReportError, RegimeVerdict};

/// Why a chain has no periodic steady state under a periodic tilt, or why that could not
/// be decided.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainSteadyStateError {
    /// The linear (`outside`) regime is not certified stable.
    #[error(
        "the chain's linear regime is not certified stable ({reason}), so it has no \
         periodic steady state to give an FRF"
    )]
    LinearNotStable {
        /// The regime's verdict reason.
        reason: String,
    },
    /// With a non-zero upper dead band, the `inside` regime is not certified stable.
    #[error(
        "the chain's upright with every upper dead band closed is not certified stable \
         ({reason}), so its sway settles on a limit cycle (`dec limit-cycle`), not on a \
         periodic orbit of the tilt"
    )]
    UprightNotStable {
        /// The regime's verdict reason.
        reason: String,
    },
    /// The decision failed ([`ChainReportError::is_input_error`] tells bad parameters
    /// from a numerical failure).
    #[error("{0}")]
    Analysis(#[from] ChainReportError),
}

/// Ok when the chain settles onto a periodic orbit of a periodic tilt (module docs): the
/// `outside` regime certified stable, and with a non-zero upper dead band
/// ([`dec_model::chain::ChainParams::has_upper_dead_band`]) the `inside` regime too.
pub fn require_chain_periodic_steady_state(chain: &Chain) -> Result<(), ChainSteadyStateError> {
    let outside = decide_regime(chain, Regime::Outside.compensation())?;
    if outside.verdict != RegimeVerdict::Stable {
        return Err(ChainSteadyStateError::LinearNotStable {
            reason: outside.reason,
        });
    }
    if chain.params().has_upper_dead_band() {
        let inside = decide_regime(chain, Regime::Inside.compensation())?;
        if inside.verdict != RegimeVerdict::Stable {
            return Err(ChainSteadyStateError::UprightNotStable {
                reason: inside.reason,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::chain::ChainParams;

    fn chain(params: ChainParams) -> Chain {
        Chain::new(params).expect("a valid chain")
    }

    /// The two-link preset (τ = 0.15 s; delay margins 0.1557 s inside, 0.1651 s outside)
    /// settles; at τ = 0.16 s only its inside regime has lost stability (the upright), and
    /// at 0.2 s the outside one too, and each refusal names that regime.
    #[test]
    fn the_preset_settles_and_longer_delays_do_not() {
        let preset = ChainParams::two_link();
        assert!(preset.has_upper_dead_band());
        assert_eq!(
            require_chain_periodic_steady_state(&chain(preset.clone())),
            Ok(())
        );
        let at = |delay: f64| {
            require_chain_periodic_steady_state(&chain(preset.with_delay(delay).expect("valid")))
        };
        let upright = at(0.16).expect_err("the inside regime is unstable");
        assert!(
            matches!(upright, ChainSteadyStateError::UprightNotStable { .. }),
            "{upright}"
        );
        let linear = at(0.2).expect_err("the outside regime is unstable");
        assert!(
            matches!(linear, ChainSteadyStateError::LinearNotStable { .. }),
            "{linear}"
        );
        // Without the upper dead band only the linear regime matters.
        let mut linear_chain = preset.with_delay(0.16).expect("valid");
        linear_chain.joints[1].sensory.dead_band = 0.0;
        assert!(!linear_chain.has_upper_dead_band());
        assert_eq!(
            require_chain_periodic_steady_state(&chain(linear_chain)),
            Ok(())
        );
    }
}
