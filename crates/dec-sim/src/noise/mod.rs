//! Sensor and motor noise: Ornstein–Uhlenbeck vestibular noise before the dead band
//! (the estimator sees ρ(u + n)) and optional motor torque noise on T_a, Monte Carlo
//! sway statistics, and their predictions (see `docs/noise.md`).
//!
//! - [`NoiseSpec`]: the scenario's `"noise"` object.
//! - [`OrnsteinUhlenbeck`]: the noise process and its exact grid transition ([`ou`]).
//! - [`NoisyPropagator`]: e^{Ah} with a first-order hold of the forcing ([`step`]);
//!   [`DelayedNoisyPropagator`] the same for τ > 0 with the delayed active torque
//!   ([`delayed`]).
//! - [`NoiseStudy`]: runs × dead-band values, in parallel, with one ChaCha8 stream per run
//!   index, so results are identical whatever the thread count ([`study`]).
//! - [`NoisyTrajectory`]: one run's rows from a given x0, for `dec simulate` with noise
//!   ([`trajectory`]).
//! - [`noise_hypothesis`]: the paper's hypothesis at its parameters, small enough for
//!   `dec reproduce` ([`hypothesis`]).
//! - [`predict_quiet_stance`]: the Lyapunov covariance, exact at θ = 0, statistical
//!   linearisation for θ > 0 ([`predict`]).

pub mod delayed;
pub mod error;
pub mod hypothesis;
pub mod ou;
pub mod predict;
pub mod psd;
pub mod request;
pub mod stats;
pub mod step;
pub mod study;
pub mod trajectory;

use serde::{Deserialize, Serialize};

pub use delayed::DelayedNoisyPropagator;
pub use error::NoiseError;
pub use hypothesis::{noise_hypothesis, HypothesisRow, NoiseHypothesis, HUMAN_VESTIBULAR_NOISE};
pub use ou::{OrnsteinUhlenbeck, OuTransition};
pub use predict::{
    augmented_system, continuous_lyapunov, predict_quiet_stance, predicted_sway_psd,
    random_input_gain, stationary_covariance, NoiseSource, PredictionMethod, StationaryPrediction,
};
pub use psd::WelchPlan;
pub use request::{NoiseRequest, NoiseRequestError, DEFAULT_MAX_STEPS};
pub use stats::{student_t_975, Estimate};
pub use step::{hold_integrals, NoisyPropagator};
pub use study::{
    DeadBandStatistics, NoiseReport, NoiseStudy, PsdEstimate, RunStatistics, Spectrum,
    SwayEstimates,
};
pub use trajectory::{
    merge_noise, NoiseOverrides, NoisyRow, NoisyTrajectory, OverrideError, OverrideField,
    DEFAULT_CORRELATION_TIME,
};

/// The default seed of [`NoiseSpec::seed`].
pub const DEFAULT_SEED: u64 = 1;

/// The `"noise"` object of a scenario:
///
/// ```json
/// { "vestibular": { "sd": 0.0035, "correlation_time": 0.1 },
///   "motor": { "sd": 1.0, "correlation_time": 0.1 }, "seed": 1 }
/// ```
/// Either source may be omitted. The vestibular noise n (rad/s) is added to the
/// vestibular sway-rate signal, so it reaches the model only through ρ(u + n); the motor
/// noise m (N·m) is added to the active torque T_a.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Vestibular sway-rate noise n, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vestibular: Option<OrnsteinUhlenbeck>,
    /// Motor torque noise m on T_a, N·m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<OrnsteinUhlenbeck>,
    /// Seed of the random streams (an integer in [0, 2^64)); run r uses ChaCha8 stream r.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_seed() -> u64 {
    DEFAULT_SEED
}

impl NoiseSpec {
    /// Checks both sources (sd >= 0, correlation_time > 0), naming `noise.vestibular.sd` etc.
    pub fn validate(&self) -> Result<(), NoiseError> {
        if let Some(v) = &self.vestibular {
            v.validate("noise.vestibular")?;
        }
        if let Some(m) = &self.motor {
            m.validate("noise.motor")?;
        }
        Ok(())
    }

    /// The present sources in the order of the augmented state: vestibular, then motor.
    pub fn sources(&self) -> impl Iterator<Item = (NoiseSource, OrnsteinUhlenbeck)> + '_ {
        self.vestibular
            .map(|v| (NoiseSource::Vestibular, v))
            .into_iter()
            .chain(self.motor.map(|m| (NoiseSource::Motor, m)))
    }
}
