//! What `dec noise` (and `dec.noise` in Python) is asked for: a scenario with a `noise`
//! object, the Monte Carlo settings and the dead-band values, turned into a checked
//! [`NoiseStudy`] by [`NoiseRequest::study`].

use dec_model::Params;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::noise::error::NoiseError;
use crate::noise::study::{NoiseStudy, Spectrum};
use crate::Scenario;

/// The default limit on the steps of a study: 2·10⁹ (about 3 minutes on two cores).
pub const DEFAULT_MAX_STEPS: u64 = 2_000_000_000;

/// The Monte Carlo settings of a noise study; `None` fields come from the scenario or the
/// parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseRequest {
    /// Monte Carlo runs (>= 1).
    pub runs: u64,
    /// Recorded seconds per run (default: the scenario's `t_end`).
    pub duration: Option<f64>,
    /// Seconds simulated and discarded before recording.
    pub burn_in: f64,
    /// Dead-band values θ, rad/s (default: the parameters' `sensory.dead_band`).
    pub dead_bands: Option<Vec<f64>>,
    /// The seed (default: the scenario's `noise.seed`).
    pub seed: Option<u64>,
    /// Grid step, s (default: the scenario's `dt`).
    pub dt: Option<f64>,
    /// Welch settings.
    pub spectrum: Spectrum,
    /// The most steps (runs · dead-band values · (burn_in + duration) / dt) accepted.
    pub max_steps: u64,
}

impl Default for NoiseRequest {
    /// The CLI's defaults: 200 runs, no burn-in, 40 s Welch segments up to 5 Hz.
    fn default() -> Self {
        Self {
            runs: 200,
            duration: None,
            burn_in: 0.0,
            dead_bands: None,
            seed: None,
            dt: None,
            spectrum: Spectrum {
                segment_duration: 40.0,
                max_frequency: 5.0,
            },
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

/// Why a noise request is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NoiseRequestError {
    /// The scenario has no `noise` object.
    #[error("the scenario has no \"noise\" field (e.g. \"noise\": {{\"vestibular\": {{\"sd\": 0.0035, \"correlation_time\": 0.1}}}})")]
    NoNoise,
    /// A field of the study is invalid (the message names it).
    #[error("{0}")]
    Study(NoiseError),
    /// The study needs more than `max_steps` steps.
    #[error("the study needs {steps:e} steps (runs * dead-band values * (burn_in + duration) / dt), more than max_steps {limit}; raise it if this is intended")]
    TooManySteps {
        /// The steps needed.
        steps: f64,
        /// `max_steps`.
        limit: u64,
    },
}

impl NoiseRequest {
    /// The study of `scenario` under these settings, validated against `params` and the
    /// step limit (nothing is simulated yet; run it with [`NoiseStudy::run`]).
    pub fn study(
        &self,
        scenario: &Scenario,
        params: &Params,
    ) -> Result<NoiseStudy, NoiseRequestError> {
        let noise = self.seeded(scenario.noise.as_ref())?;
        let study = NoiseStudy {
            x0: scenario.x0,
            input: scenario.input.clone(),
            noise,
            runs: self.runs,
            duration: self.duration.unwrap_or(scenario.t_end),
            burn_in: self.burn_in,
            dt: self.dt.unwrap_or(scenario.dt),
            dead_bands: self
                .dead_bands
                .clone()
                .unwrap_or_else(|| vec![params.sensory.dead_band]),
            spectrum: self.spectrum,
        };
        study.validate(params).map_err(NoiseRequestError::Study)?;
        study.welch_plan().map_err(NoiseRequestError::Study)?;
        self.check_steps(study.total_steps())?;
        Ok(study)
    }

    /// The scenario's `noise` object with the request's seed, if given; none is refused.
    pub(crate) fn seeded(
        &self,
        noise: Option<&crate::noise::NoiseSpec>,
    ) -> Result<crate::noise::NoiseSpec, NoiseRequestError> {
        let Some(mut noise) = noise.cloned() else {
            return Err(NoiseRequestError::NoNoise);
        };
        if let Some(seed) = self.seed {
            noise.seed = seed;
        }
        Ok(noise)
    }

    /// Refuses a study of more than `max_steps` grid steps in all.
    pub(crate) fn check_steps(&self, steps: f64) -> Result<(), NoiseRequestError> {
        if steps > self.max_steps as f64 {
            return Err(NoiseRequestError::TooManySteps {
                steps,
                limit: self.max_steps,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_takes_the_scenarios_defaults_and_refuses_a_missing_noise_object() {
        let params = Params::human();
        let mut scenario = Scenario::condition(1).expect("condition 1");
        let request = NoiseRequest::default();
        assert_eq!(
            request.study(&scenario, &params),
            Err(NoiseRequestError::NoNoise)
        );
        scenario.noise = Some(
            serde_json::from_str(r#"{"vestibular": {"sd": 0.0035, "correlation_time": 0.1}}"#)
                .expect("noise"),
        );
        let study = request.study(&scenario, &params).expect("valid");
        assert_eq!(study.dead_bands, vec![params.sensory.dead_band]);
        assert_eq!(study.duration, scenario.t_end);
        let tight = NoiseRequest {
            max_steps: 10,
            ..NoiseRequest::default()
        };
        assert!(matches!(
            tight.study(&scenario, &params),
            Err(NoiseRequestError::TooManySteps { limit: 10, .. })
        ));
    }
}
