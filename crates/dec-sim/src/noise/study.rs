//! The Monte Carlo study: runs × dead-band values, the sway statistics of posturography
//! per run, their means over runs with 95% intervals, and the predictions beside them.
//!
//! Each run starts from the stationary distribution: (α_BS, α̇_BS, α̂_BS, n, m) is drawn
//! from the Gaussian whose covariance solves the Lyapunov equation of the model with the
//! dead band replaced by its random-input gain ([`super::predict`]); exact at θ = 0 with
//! u = 0, an approximation for θ > 0 (then `burn_in` seconds can be simulated and
//! discarded first). The estimator's slow mode (1/c_L = 80 s with the paper's values)
//! therefore needs no burn-in at θ = 0, and the statistics are about the true mean 0
//! (not each run's own mean): mean square and RMS are of α_BS itself.
//!
//! Randomness: run r draws from ChaCha8 seeded with `seed`, stream r (rand_chacha), in a
//! fixed order (the initial state, then per step the vestibular and the motor innovation).
//! Runs are computed in parallel (rayon) and combined in run order, so a study gives the
//! same bits whatever the thread count; all dead-band values see the same noise paths
//! (common random numbers), which makes their differences less noisy.

use nalgebra::{DMatrix, DVector, Vector4};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use dec_model::{Model, Params};

use crate::input::Input;
use crate::noise::delayed::{DelayedNoisyPropagator, SignalRing};
use crate::noise::error::NoiseError;
use crate::noise::predict::{
    predict_quiet_stance, predicted_sway_psd, random_input_gain, stationary_covariance,
    StationaryPrediction,
};
use crate::noise::psd::{Welch, WelchPlan};
use crate::noise::stats::{Estimate, SwayAccumulator};
use crate::noise::step::NoisyPropagator;
use crate::noise::{NoiseSpec, OuTransition};
use crate::propagator::Propagator;
use crate::simulation::Simulation;

/// Welch settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spectrum {
    /// Longest segment, s: the segment is the largest power of two of samples that fits
    /// (and fits the recorded run). Resolution 1 / segment.
    pub segment_duration: f64,
    /// Highest frequency reported, Hz.
    pub max_frequency: f64,
}

impl Default for Spectrum {
    fn default() -> Self {
        Self {
            segment_duration: 40.0,
            max_frequency: 5.0,
        }
    }
}

/// A Monte Carlo noise study of one scenario over several dead-band values θ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseStudy {
    /// The deterministic initial state added to the stationary draw.
    pub x0: [f64; 4],
    /// The platform tilt speed u(t) (zero for quiet stance), evaluated on [0, burn_in + duration].
    pub input: Input,
    /// The noise sources and the seed.
    pub noise: NoiseSpec,
    /// Monte Carlo runs, >= 1.
    pub runs: u64,
    /// Recorded time per run, s.
    pub duration: f64,
    /// Simulated and discarded time before recording, s (>= 0).
    pub burn_in: f64,
    /// Grid step, s.
    pub dt: f64,
    /// The dead-band values θ (rad/s) to compare; each replaces `sensory.dead_band`.
    pub dead_bands: Vec<f64>,
    /// Welch settings.
    pub spectrum: Spectrum,
}

/// One run's statistics over its recorded samples t = burn_in + k dt, k = 0..=N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStatistics {
    /// Mean of α_BS, rad.
    pub mean_sway: f64,
    /// Mean of α_BS², rad².
    pub mean_square_sway: f64,
    /// Mean of |α̇_BS| (the model's rate state), rad/s.
    pub mean_abs_sway_velocity: f64,
    /// Σ |α_BS(t_{k+1}) − α_BS(t_k)| / duration, rad/s.
    pub sway_path_per_second: f64,
    /// Welch PSD of α_BS at the study's frequencies, rad²/Hz.
    pub psd: Vec<f64>,
}

impl RunStatistics {
    /// The statistics of run `run` from its accumulators over `duration` seconds; a
    /// non-finite one (the run diverged) is refused naming the run and `dead_band`.
    pub(crate) fn from_accumulators(
        accumulator: SwayAccumulator,
        welch: Welch,
        duration: f64,
        run: u64,
        dead_band: f64,
    ) -> Result<Self, NoiseError> {
        let (mean_sway, mean_square_sway, mean_abs_sway_velocity, sway_path_per_second) =
            accumulator.finish(duration);
        let stats = Self {
            mean_sway,
            mean_square_sway,
            mean_abs_sway_velocity,
            sway_path_per_second,
            psd: welch.finish(),
        };
        let finite = [
            mean_square_sway,
            mean_abs_sway_velocity,
            sway_path_per_second,
        ]
        .iter()
        .chain(&stats.psd)
        .all(|v| v.is_finite());
        if finite {
            Ok(stats)
        } else {
            Err(NoiseError::NonFinite { run, dead_band })
        }
    }
}

/// A PSD over runs: mean and 95% interval per frequency (rad²/Hz).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PsdEstimate {
    /// Mean over runs.
    pub mean: Vec<f64>,
    /// Lower ends (None with one run).
    pub low: Option<Vec<f64>>,
    /// Upper ends.
    pub high: Option<Vec<f64>>,
}

/// The sway statistics of one output over the runs, each mean with its 95% interval
/// (Student's t over runs): what posturography reports of a sway angle y.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwayEstimates {
    /// Mean of y, rad (0 in expectation for quiet stance).
    pub mean_sway: Estimate,
    /// E(y²), rad².
    pub mean_square_sway: Estimate,
    /// √E(y²) (the interval is the square root of the mean square's), rad.
    pub rms_sway: Estimate,
    /// E|y′|, rad/s.
    pub mean_abs_sway_velocity: Estimate,
    /// Sway path per second, rad/s.
    pub sway_path_per_second: Estimate,
    /// Welch PSD of y.
    pub psd: PsdEstimate,
}

impl SwayEstimates {
    /// The estimates over `runs` (one output's statistics per run, in run order), the PSD
    /// at its first `bins` frequencies.
    pub(crate) fn over_runs(runs: &[&RunStatistics], bins: usize) -> Self {
        let column =
            |f: fn(&RunStatistics) -> f64| -> Vec<f64> { runs.iter().map(|r| f(r)).collect() };
        let mean_square_sway = Estimate::over_runs(&column(|r| r.mean_square_sway));
        let per_bin: Vec<Estimate> = (0..bins)
            .map(|j| {
                let values: Vec<f64> = runs
                    .iter()
                    .map(|r| r.psd.get(j).copied().unwrap_or(f64::NAN))
                    .collect();
                Estimate::over_runs(&values)
            })
            .collect();
        Self {
            mean_sway: Estimate::over_runs(&column(|r| r.mean_sway)),
            mean_square_sway,
            rms_sway: mean_square_sway.map_monotone(f64::sqrt),
            mean_abs_sway_velocity: Estimate::over_runs(&column(|r| r.mean_abs_sway_velocity)),
            sway_path_per_second: Estimate::over_runs(&column(|r| r.sway_path_per_second)),
            psd: PsdEstimate {
                mean: per_bin.iter().map(|e| e.mean).collect(),
                low: per_bin.iter().map(|e| e.low).collect(),
                high: per_bin.iter().map(|e| e.high).collect(),
            },
        }
    }
}

/// The statistics for one dead-band value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeadBandStatistics {
    /// θ, rad/s.
    pub dead_band: f64,
    /// The sway statistics of α_BS (`mean_sway`, …, `psd` in the JSON).
    #[serde(flatten)]
    pub sway: SwayEstimates,
    /// Lyapunov prediction (exact at θ = 0, statistical linearisation for θ > 0); only for
    /// quiet stance (u = 0, x0 = 0).
    pub prediction: Option<StationaryPrediction>,
    /// The prediction's PSD at the study's frequencies, rad²/Hz.
    pub predicted_psd: Option<Vec<f64>>,
}

/// The report of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseReport {
    /// Monte Carlo runs.
    pub runs: u64,
    /// Recorded time per run, s.
    pub duration: f64,
    /// Discarded time per run, s.
    pub burn_in: f64,
    /// Grid step, s.
    pub dt: f64,
    /// The model's feedback delay τ (`controller.delay`), s.
    pub delay: f64,
    /// How each run starts.
    pub start: String,
    /// The noise sources and seed.
    pub noise: NoiseSpec,
    /// Welch segment length, s.
    pub psd_segment: f64,
    /// Frequencies of the PSDs, Hz.
    pub frequencies: Vec<f64>,
    /// One entry per dead-band value, in the order given.
    pub results: Vec<DeadBandStatistics>,
}

/// Everything one dead-band value's runs share.
struct RunContext<'a> {
    study: &'a NoiseStudy,
    propagator: NoisyPropagator,
    /// For τ > 0: the delayed propagator used instead of `propagator`.
    delayed: Option<DelayedNoisyPropagator>,
    vestibular: Option<OuTransition>,
    motor: Option<OuTransition>,
    /// L with L Lᵀ = P, the stationary covariance of (y, n, m).
    factor: DMatrix<f64>,
    burn_steps: u64,
    record_steps: u64,
    welch: &'a WelchPlan,
    dead_band: f64,
}

fn steps_of(seconds: f64, dt: f64) -> f64 {
    (seconds / dt).round()
}

impl NoiseStudy {
    /// Checks the study and the model, naming the field at fault.
    pub fn validate(&self, params: &Params) -> Result<(), NoiseError> {
        self.validate_settings()?;
        let model = Model::new(params.clone()).map_err(|e| NoiseError::Params(e.to_string()))?;
        if model.delay() > 0.0 {
            DelayedNoisyPropagator::new(&model, self.dt)?;
        }
        // The deterministic part (input, x0, dt; the same checks with or without delay): step size, input and x0 over the whole run.
        let total = steps_of(self.burn_in + self.duration, self.dt);
        let mut undelayed = model.params().clone();
        undelayed.controller.delay = 0.0;
        let undelayed = Model::new(undelayed).map_err(|e| NoiseError::Params(e.to_string()))?;
        let propagator = Propagator::new(&undelayed, self.dt)?;
        Simulation::new(
            &propagator,
            &self.input,
            Vector4::from(self.x0),
            0.0,
            total as u64,
        )?;
        Ok(())
    }

    /// The checks of [`Self::validate`] that need no model: the noise, runs, dt, duration,
    /// burn-in, dead-band values and Welch settings (shared with the chain's study).
    pub(crate) fn validate_settings(&self) -> Result<(), NoiseError> {
        self.noise.validate()?;
        if self.runs == 0 {
            return Err(NoiseError::NoRuns);
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(crate::SimError::StepSize(self.dt).into());
        }
        if !(self.duration.is_finite() && steps_of(self.duration, self.dt) >= 2.0) {
            return Err(NoiseError::Duration {
                field: "duration",
                requirement: "of at least two steps dt",
                value: self.duration,
            });
        }
        if !(self.burn_in.is_finite() && self.burn_in >= 0.0) {
            return Err(NoiseError::Duration {
                field: "burn_in",
                requirement: ">= 0",
                value: self.burn_in,
            });
        }
        if self.dead_bands.is_empty() {
            return Err(NoiseError::NoDeadBand);
        }
        for (index, &value) in self.dead_bands.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NoiseError::DeadBand { index, value });
            }
        }
        let s = self.spectrum;
        if !(s.segment_duration.is_finite() && s.segment_duration > 0.0) {
            return Err(NoiseError::Spectrum(format!(
                "the PSD segment must be a positive number of seconds, got {}",
                s.segment_duration
            )));
        }
        if !(s.max_frequency.is_finite() && s.max_frequency > 0.0) {
            return Err(NoiseError::Spectrum(format!(
                "the PSD's highest frequency must be a positive number of Hz, got {}",
                s.max_frequency
            )));
        }
        Ok(())
    }

    /// The number of steps the study simulates: runs × values × (burn_in + duration)/dt.
    pub fn total_steps(&self) -> f64 {
        self.runs as f64
            * self.dead_bands.len() as f64
            * steps_of(self.burn_in + self.duration, self.dt)
    }

    /// The Welch plan: segment of the largest power of two of samples within
    /// `segment_duration` and within the recorded samples.
    pub fn welch_plan(&self) -> Result<WelchPlan, NoiseError> {
        let recorded = steps_of(self.duration, self.dt) + 1.0;
        let wanted = (self.spectrum.segment_duration / self.dt)
            .floor()
            .min(recorded);
        if wanted < 16.0 {
            return Err(NoiseError::Spectrum(format!(
                "the PSD segment needs at least 16 samples; the run and segment give {wanted}"
            )));
        }
        let segment = 1usize << (wanted.log2().floor() as u32).min(24);
        let resolution = 1.0 / (segment as f64 * self.dt);
        let nyquist_bins = segment / 2;
        let bins = ((self.spectrum.max_frequency / resolution).floor() as usize).min(nyquist_bins);
        if bins == 0 {
            return Err(NoiseError::Spectrum(format!(
                "the PSD's highest frequency {} Hz is below its resolution {resolution} Hz",
                self.spectrum.max_frequency
            )));
        }
        Ok(WelchPlan::new(segment, 1.0 / self.dt, bins))
    }

    fn is_quiet_stance(&self) -> bool {
        matches!(self.input, Input::Zero {}) && self.x0.iter().all(|&v| v == 0.0)
    }

    /// A one-line account of how runs start.
    pub fn start_description(&self) -> String {
        let draw = "each run starts from a draw of the stationary Gaussian of the model with the dead band \
                    replaced by its random-input gain erfc(theta/(sd*sqrt 2)) (exact for theta = 0 and u = 0)";
        if self.burn_in > 0.0 {
            format!(
                "{draw}, then {} s are simulated and discarded",
                self.burn_in
            )
        } else {
            format!("{draw}; no burn-in")
        }
    }

    fn context<'a>(
        &'a self,
        params: &Params,
        dead_band: f64,
        welch: &'a WelchPlan,
    ) -> Result<RunContext<'a>, NoiseError> {
        let mut p = params.clone();
        p.sensory.dead_band = dead_band;
        let model = Model::new(p).map_err(|e| NoiseError::Params(e.to_string()))?;
        let sd = self.noise.vestibular.map_or(0.0, |v| v.sd);
        let covariance =
            stationary_covariance(&model, &self.noise, random_input_gain(dead_band, sd))?;
        let eigen = covariance.symmetric_eigen();
        let roots = DVector::from_iterator(
            eigen.eigenvalues.len(),
            eigen.eigenvalues.iter().map(|v| v.max(0.0).sqrt()),
        );
        let factor = &eigen.eigenvectors * DMatrix::from_diagonal(&roots);
        Ok(RunContext {
            study: self,
            propagator: NoisyPropagator::new(&model, self.dt)?,
            delayed: if model.delay() > 0.0 {
                Some(DelayedNoisyPropagator::new(&model, self.dt)?)
            } else {
                None
            },
            vestibular: self.noise.vestibular.map(|v| v.transition(self.dt)),
            motor: self.noise.motor.map(|m| m.transition(self.dt)),
            factor,
            burn_steps: steps_of(self.burn_in, self.dt) as u64,
            record_steps: steps_of(self.duration, self.dt) as u64,
            welch,
            dead_band,
        })
    }

    /// The per-run statistics at one dead-band value, in run order (computed in parallel).
    pub fn run_statistics(
        &self,
        params: &Params,
        dead_band: f64,
    ) -> Result<Vec<RunStatistics>, NoiseError> {
        self.validate(params)?;
        let welch = self.welch_plan()?;
        let context = self.context(params, dead_band, &welch)?;
        (0..self.runs)
            .into_par_iter()
            .map(|run| context.simulate(run))
            .collect()
    }

    /// Runs the study: statistics per dead-band value with 95% intervals and predictions.
    pub fn run(&self, params: &Params) -> Result<NoiseReport, NoiseError> {
        self.validate(params)?;
        let welch = self.welch_plan()?;
        let frequencies = welch.frequencies();
        let mut results = Vec::with_capacity(self.dead_bands.len());
        for &dead_band in &self.dead_bands {
            let context = self.context(params, dead_band, &welch)?;
            let runs: Vec<RunStatistics> = (0..self.runs)
                .into_par_iter()
                .map(|run| context.simulate(run))
                .collect::<Result<_, _>>()?;
            let runs: Vec<&RunStatistics> = runs.iter().collect();
            let sway = SwayEstimates::over_runs(&runs, frequencies.len());
            let (prediction, predicted_psd) =
                if self.is_quiet_stance() && params.controller.delay == 0.0 {
                    let mut p = params.clone();
                    p.sensory.dead_band = dead_band;
                    let model = Model::new(p).map_err(|e| NoiseError::Params(e.to_string()))?;
                    let prediction = predict_quiet_stance(&model, &self.noise)?;
                    let spectrum = predicted_sway_psd(
                        &model,
                        &self.noise,
                        prediction.describing_gain,
                        &frequencies,
                    );
                    (Some(prediction), Some(spectrum))
                } else {
                    (None, None)
                };
            results.push(DeadBandStatistics {
                dead_band,
                sway,
                prediction,
                predicted_psd,
            });
        }
        Ok(NoiseReport {
            runs: self.runs,
            duration: self.duration,
            burn_in: self.burn_in,
            dt: self.dt,
            delay: params.controller.delay,
            start: self.start_description(),
            noise: self.noise.clone(),
            psd_segment: welch.segment() as f64 * self.dt,
            frequencies,
            results,
        })
    }
}

impl RunContext<'_> {
    fn simulate(&self, run: u64) -> Result<RunStatistics, NoiseError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.study.noise.seed);
        rng.set_stream(run);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let dim = self.factor.nrows();
        let xi = DVector::from_fn(dim, |_, _| normal());
        let z = &self.factor * xi;
        let x0 = self.study.x0;
        let mut x = Vector4::new(x0[0] + z[0], x0[1] + z[1], x0[2] + z[2], x0[3]);
        let mut index = 3;
        let mut vestibular = 0.0;
        if self.vestibular.is_some() {
            vestibular = z[index];
            index += 1;
        }
        let mut motor = 0.0;
        if self.motor.is_some() {
            motor = z[index];
        }
        let input = &self.study.input;
        let dt = self.study.dt;
        let quiet = matches!(input, Input::Zero {});
        let mut accumulator = SwayAccumulator::default();
        let mut welch = Welch::new(self.welch);
        let total = self.burn_steps + self.record_steps;
        if let Some(delayed) = &self.delayed {
            // The delayed model (module `delayed`): same random draws in the same order.
            let m = delayed.delay_steps() as isize;
            let mut ring = SignalRing::new(delayed.history_len());
            let u0 = input.value(0.0);
            let rho0 = delayed.dead_band_output(u0, vestibular);
            ring.push(delayed.delayed_signal(&x, u0, rho0));
            let w0 = delayed.delayed_term(ring.get(-m), ring.get(-m - 1));
            let mut forcing = Vector4::new(u0, rho0, motor, w0);
            for k in 0..total {
                if k >= self.burn_steps {
                    accumulator.push(x[0], x[1]);
                    welch.push(x[0]);
                }
                if let Some(t) = &self.vestibular {
                    vestibular = t.next(vestibular, normal());
                }
                if let Some(t) = &self.motor {
                    motor = t.next(motor, normal());
                }
                let u = if quiet {
                    0.0
                } else {
                    input.value((k + 1) as f64 * dt)
                };
                let next_index = k as isize + 1;
                let w =
                    delayed.delayed_term(ring.get(next_index - m), ring.get(next_index - m - 1));
                let rho = delayed.dead_band_output(u, vestibular);
                let next = Vector4::new(u, rho, motor, w);
                x = delayed.step(&x, &forcing, &next);
                ring.push(delayed.delayed_signal(&x, u, rho));
                forcing = next;
            }
            return self.finish(run, x, accumulator, welch);
        }
        let mut forcing = self.propagator.forcing(input.value(0.0), vestibular, motor);
        for k in 0..total {
            if k >= self.burn_steps {
                accumulator.push(x[0], x[1]);
                welch.push(x[0]);
            }
            if let Some(t) = &self.vestibular {
                vestibular = t.next(vestibular, normal());
            }
            if let Some(t) = &self.motor {
                motor = t.next(motor, normal());
            }
            let u = if quiet {
                0.0
            } else {
                input.value((k + 1) as f64 * dt)
            };
            let next = self.propagator.forcing(u, vestibular, motor);
            x = self.propagator.step(&x, &forcing, &next);
            forcing = next;
        }
        self.finish(run, x, accumulator, welch)
    }

    /// The run's statistics from its accumulators, after the last state `x`.
    fn finish(
        &self,
        run: u64,
        x: Vector4<f64>,
        mut accumulator: SwayAccumulator,
        mut welch: Welch,
    ) -> Result<RunStatistics, NoiseError> {
        let dt = self.study.dt;
        accumulator.push(x[0], x[1]);
        welch.push(x[0]);
        RunStatistics::from_accumulators(
            accumulator,
            welch,
            self.record_steps as f64 * dt,
            run,
            self.dead_band,
        )
    }
}
