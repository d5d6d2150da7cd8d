//! Sensor and motor noise on an N-link chain (`docs/noise.md`, "Chains"): each module's
//! sensed rate carries its own Ornstein–Uhlenbeck vestibular noise before its dead band
//! (module 1: the tilt speed, u + n_1; module k ≥ 2: the rate of the segment below,
//! φ′_{k−1} + n_k) and each joint's torque its own motor noise m_k, all independent with
//! the scenario's `noise` settings. The Monte Carlo study of the single link
//! ([`crate::noise::NoiseStudy`]) with the statistics per segment (φ_k) and for the
//! whole-body COM angle ψ_1 = Σ b_k φ_k / Σ b_k (b_k the gravity moments, as
//! [`crate::chain_frf`]).
//!
//! - [`ChainNoiseStudy`]: the study; [`ChainNoiseStudy::run`] gives a
//!   [`ChainNoiseReport`] (one entry per dead-band setting, per output the statistics of
//!   [`crate::noise::DeadBandStatistics`]).
//! - [`NoiseRequest::chain_study`]: the request of `dec noise --params chain.json`.
//! - [`parse_chain_noise_scenario_document`]: a chain scenario with a `noise` object.
//!
//! Randomness as for the single link: run r draws from ChaCha8 seeded with `seed`, stream
//! r: the stationary start (3N states, then n_1..n_N, then m_1..m_N), then per step the
//! vestibular innovations of modules 1..N, then the motor ones. With one segment every
//! draw, the step and the statistics are the single link's (`tests/chain_noise.rs`).

mod predict;
mod step;

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Serialize, Serializer};

use dec_model::chain::{mechanics, ChainParams};

use crate::chain_sim::{
    parse_chain_scenario_document, ChainInitialState, ChainScenario, ChainScenarioDocument,
};
use crate::input::Input;
use crate::noise::error::NoiseError;
use crate::noise::predict::PredictionMethod;
use crate::noise::psd::{Welch, WelchPlan};
use crate::noise::request::{NoiseRequest, NoiseRequestError};
use crate::noise::stats::SwayAccumulator;
use crate::noise::study::{RunStatistics, Spectrum, SwayEstimates};
use crate::noise::{NoiseSpec, OuTransition};
use crate::scenario_file::ScenarioDocumentError;
use crate::SimError;

use predict::{output_psd, stationary};
use step::{ChainNoisyStep, Rings};

/// The name of the whole-body COM output.
pub const COM_OUTPUT: &str = crate::chain_frf::COM_OUTPUT;

/// A Monte Carlo noise study of a chain scenario over several dead-band settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainNoiseStudy {
    /// The deterministic initial state added to the stationary draw.
    pub x0: ChainInitialState,
    /// The platform tilt speed u(t).
    pub input: Input,
    /// The noise sources (the same settings for every module and joint) and the seed.
    pub noise: NoiseSpec,
    /// Monte Carlo runs, >= 1.
    pub runs: u64,
    /// Recorded time per run, s.
    pub duration: f64,
    /// Simulated and discarded time before recording, s (>= 0).
    pub burn_in: f64,
    /// Grid step, s.
    pub dt: f64,
    /// The dead-band settings: each value θ (rad/s) replaces every module's dead band; None:
    /// one setting, the chain file's own dead bands.
    pub dead_bands: Option<Vec<f64>>,
    /// Welch settings.
    pub spectrum: Spectrum,
}

/// The stationary prediction of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainOutputPrediction {
    /// Exact (every θ = 0) or statistical linearisation.
    pub method: PredictionMethod,
    /// E(y²), rad².
    pub mean_square_sway: f64,
    /// √E(y²), rad.
    pub rms_sway: f64,
    /// E(y′²), rad²/s².
    pub mean_square_sway_velocity: f64,
    /// E|y′| = √(2/π · E(y′²)), rad/s.
    pub mean_abs_sway_velocity: f64,
}

/// The statistics of one output (a segment's angle φ_k or the COM angle) at one setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputStatistics {
    /// The sway statistics of the output y (`mean_sway`, …, `psd` in the JSON).
    #[serde(flatten)]
    pub sway: SwayEstimates,
    /// The Lyapunov prediction (quiet stance, no delay only).
    pub prediction: Option<ChainOutputPrediction>,
    /// The prediction's PSD at the study's frequencies, rad²/Hz.
    pub predicted_psd: Option<Vec<f64>>,
}

/// The outputs by name, in order: each segment, then [`COM_OUTPUT`].
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseOutputs(pub Vec<(String, OutputStatistics)>);

impl Serialize for NoiseOutputs {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, stats) in &self.0 {
            map.serialize_entry(name, stats)?;
        }
        map.end()
    }
}

/// The statistics of one dead-band setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSettingStatistics {
    /// θ_k per module (joint order), rad/s.
    pub dead_bands: Vec<f64>,
    /// K_k per module: the gains replacing the dead bands in the stationary start and the
    /// prediction.
    pub describing_gains: Vec<f64>,
    /// Per segment (by name) and the COM (`com`).
    pub outputs: NoiseOutputs,
}

/// The report of a chain noise study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainNoiseReport {
    /// Monte Carlo runs.
    pub runs: u64,
    /// Recorded time per run, s.
    pub duration: f64,
    /// Discarded time per run, s.
    pub burn_in: f64,
    /// Grid step, s.
    pub dt: f64,
    /// The feedback delay of each joint, s.
    pub delays: Vec<f64>,
    /// How each run starts.
    pub start: String,
    /// The noise sources and seed.
    pub noise: NoiseSpec,
    /// Welch segment length, s.
    pub psd_segment: f64,
    /// Frequencies of the PSDs, Hz.
    pub frequencies: Vec<f64>,
    /// One entry per dead-band setting, in the order given.
    pub results: Vec<ChainSettingStatistics>,
}

/// A chain scenario document with its `noise` object.
#[derive(Debug, Clone)]
pub struct ChainNoiseScenarioDocument {
    /// The scenario without the noise.
    pub scenario: ChainScenarioDocument,
    /// The `noise` object, if any.
    pub noise: Option<NoiseSpec>,
}

/// Parses a chain scenario document with a `noise` object (errors name the JSON path,
/// `noise.vestibular.sd`, `x0.phi[1]`).
pub fn parse_chain_noise_scenario_document(
    text: &str,
    base_dir: &Path,
) -> Result<ChainNoiseScenarioDocument, ScenarioDocumentError> {
    let parse = |path: String, message: String| {
        ScenarioDocumentError::Scenario(SimError::Parse { path, message })
    };
    let mut value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| parse(".".into(), format!("not valid JSON: {e}")))?;
    let noise = match value.as_object_mut().and_then(|o| o.remove("noise")) {
        None => None,
        Some(v) => {
            let text = v.to_string();
            let mut de = serde_json::Deserializer::from_str(&text);
            let spec: NoiseSpec = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let path = e.path().to_string();
                let path = if path == "." {
                    "noise".to_string()
                } else {
                    format!("noise.{path}")
                };
                parse(path, e.into_inner().to_string())
            })?;
            Some(spec)
        }
    };
    let scenario = parse_chain_scenario_document(&value.to_string(), base_dir)?;
    Ok(ChainNoiseScenarioDocument { scenario, noise })
}

impl NoiseRequest {
    /// The chain study of `scenario` (with its `noise`) under these settings, validated
    /// against `params` and the step limit (nothing is simulated yet).
    pub fn chain_study(
        &self,
        scenario: &ChainScenario,
        noise: Option<&NoiseSpec>,
        params: &ChainParams,
    ) -> Result<ChainNoiseStudy, NoiseRequestError> {
        let noise = self.seeded(noise)?;
        let study = ChainNoiseStudy {
            x0: scenario.x0.clone(),
            input: scenario.input.clone(),
            noise,
            runs: self.runs,
            duration: self.duration.unwrap_or(scenario.t_end),
            burn_in: self.burn_in,
            dt: self.dt.unwrap_or(scenario.dt),
            dead_bands: self.dead_bands.clone(),
            spectrum: self.spectrum,
        };
        study.validate(params).map_err(NoiseRequestError::Study)?;
        self.check_steps(study.total_steps())?;
        Ok(study)
    }
}

fn steps_of(seconds: f64, dt: f64) -> f64 {
    (seconds / dt).round()
}

/// Everything one setting's runs share.
struct RunContext<'a> {
    study: &'a ChainNoiseStudy,
    step: ChainNoisyStep,
    x0: Vec<f64>,
    vestibular: Option<OuTransition>,
    motor: Option<OuTransition>,
    factor: DMatrix<f64>,
    /// ψ_1 = Σ w_k φ_k.
    com: Vec<f64>,
    burn_steps: u64,
    record_steps: u64,
    welch: &'a WelchPlan,
    /// Module 1's θ, for the error of a run that turns non-finite.
    dead_band: f64,
}

impl ChainNoiseStudy {
    /// The chain at one setting: every module's dead band replaced by `value`.
    fn setting(params: &ChainParams, value: Option<f64>) -> ChainParams {
        let mut p = params.clone();
        if let Some(theta) = value {
            for joint in &mut p.joints {
                joint.sensory.dead_band = theta;
            }
        }
        p
    }

    /// The single link's study with this one's run settings and `dead_bands`: its checks
    /// of the settings and its Welch plan serve the chain's as they are.
    fn single_link(&self, dead_bands: Vec<f64>) -> crate::noise::NoiseStudy {
        crate::noise::NoiseStudy {
            x0: [0.0; 4],
            input: self.input.clone(),
            noise: self.noise.clone(),
            runs: self.runs,
            duration: self.duration,
            burn_in: self.burn_in,
            dt: self.dt,
            dead_bands,
            spectrum: self.spectrum,
        }
    }

    fn settings(&self) -> Vec<Option<f64>> {
        match &self.dead_bands {
            None => vec![None],
            Some(values) => values.iter().map(|&v| Some(v)).collect(),
        }
    }

    /// Checks the study and the chain, naming the field at fault.
    pub fn validate(&self, params: &ChainParams) -> Result<(), NoiseError> {
        params
            .validate()
            .map_err(|e| NoiseError::Params(e.to_string()))?;
        let single = self.single_link(self.dead_bands.clone().unwrap_or_else(|| vec![0.0]));
        single.validate_settings()?;
        single.welch_plan()?;
        self.input.validate()?;
        self.x0
            .augmented(params.len())
            .map_err(|e| NoiseError::Params(e.to_string()))?;
        for setting in self.settings() {
            let p = Self::setting(params, setting);
            p.validate()
                .map_err(|e| NoiseError::Params(e.to_string()))?;
            ChainNoisyStep::new(&p, self.dt)?;
        }
        Ok(())
    }

    /// The number of steps the study simulates: runs × settings × (burn_in + duration)/dt.
    pub fn total_steps(&self) -> f64 {
        self.runs as f64
            * self.settings().len() as f64
            * steps_of(self.burn_in + self.duration, self.dt)
    }

    fn is_quiet_stance(&self, n: usize) -> bool {
        matches!(self.input, Input::Zero {})
            && self
                .x0
                .augmented(n)
                .is_ok_and(|x| x.iter().all(|&v| v == 0.0))
    }

    /// A one-line account of how runs start.
    pub fn start_description(&self) -> String {
        let draw = "each run starts from a draw of the stationary Gaussian of the chain without its delays and with each dead band \
                    replaced by its random-input gain erfc(theta/(s*sqrt 2)) (exact for theta = 0, u = 0 and no delay)";
        if self.burn_in > 0.0 {
            format!(
                "{draw}, then {} s are simulated and discarded",
                self.burn_in
            )
        } else {
            format!("{draw}; no burn-in")
        }
    }

    /// Runs the study: per setting and output, the statistics with 95% intervals and,
    /// for quiet stance without delay, the predictions.
    pub fn run(&self, params: &ChainParams) -> Result<ChainNoiseReport, NoiseError> {
        self.validate(params)?;
        let single = self.single_link(vec![0.0]);
        let welch = single.welch_plan()?;
        let frequencies = welch.frequencies();
        let n = params.len();
        let mut names: Vec<String> = params.segments.iter().map(|s| s.name.clone()).collect();
        names.push(COM_OUTPUT.to_string());
        let mut results = Vec::new();
        for setting in self.settings() {
            let p = Self::setting(params, setting);
            let step = ChainNoisyStep::new(&p, self.dt)?;
            let (covariance, gains, system) = stationary(&p, &step, &self.noise)?;
            // The draw in the coordinates (φ, φ′, ŝ) with ŝ_k = σ̂_k + φ_k − φ_{k−1}, each
            // module's estimate of its own segment's in-space angle (the single link's
            // α̂_BS); mapped back to σ̂ after the draw.
            let size = covariance.nrows();
            let mut to_own = DMatrix::<f64>::identity(size, size);
            for k in 0..n {
                to_own[(2 * n + k, k)] = 1.0;
                if k > 0 {
                    to_own[(2 * n + k, k - 1)] = -1.0;
                }
            }
            let own = &to_own * &covariance * to_own.transpose();
            let own = (&own + own.transpose()) * 0.5;
            let eigen = own.symmetric_eigen();
            let roots = DVector::from_iterator(
                eigen.eigenvalues.len(),
                eigen.eigenvalues.iter().map(|v| v.max(0.0).sqrt()),
            );
            let factor = &eigen.eigenvectors * DMatrix::from_diagonal(&roots);
            let moments = mechanics::gravity_moments::<f64>(&p);
            let total: f64 = moments.iter().sum();
            let com: Vec<f64> = moments.iter().map(|b| b / total).collect();
            let context = RunContext {
                study: self,
                x0: self
                    .x0
                    .augmented(n)
                    .map_err(|e| NoiseError::Params(e.to_string()))?,
                vestibular: self.noise.vestibular.map(|v| v.transition(self.dt)),
                motor: self.noise.motor.map(|m| m.transition(self.dt)),
                factor,
                com: com.clone(),
                burn_steps: steps_of(self.burn_in, self.dt) as u64,
                record_steps: steps_of(self.duration, self.dt) as u64,
                welch: &welch,
                dead_band: p.joints[0].sensory.dead_band,
                step,
            };
            let runs: Vec<Vec<RunStatistics>> = (0..self.runs)
                .into_par_iter()
                .map(|run| context.simulate(run))
                .collect::<Result<_, _>>()?;
            let delay_free = (0..n).all(|k| p.joint_delay(k) == 0.0);
            let exact = p.joints.iter().all(|j| j.sensory.dead_band == 0.0);
            let predict = self.is_quiet_stance(n) && delay_free;
            let outputs = names
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let per_run: Vec<&RunStatistics> = runs.iter().map(|r| &r[i]).collect();
                    // The output as c·y over (φ, φ′, σ̂): a segment's angle or the COM's.
                    let weights: Vec<f64> = if i < n {
                        (0..n).map(|k| if k == i { 1.0 } else { 0.0 }).collect()
                    } else {
                        com.clone()
                    };
                    let (prediction, predicted_psd) = if predict {
                        let quadratic = |offset: usize| -> f64 {
                            let mut s = 0.0;
                            for (a, wa) in weights.iter().enumerate() {
                                for (b, wb) in weights.iter().enumerate() {
                                    s += wa * wb * covariance[(offset + a, offset + b)];
                                }
                            }
                            s.max(0.0)
                        };
                        let sway = quadratic(0);
                        let rate = quadratic(n);
                        let mut c = vec![0.0; 3 * n];
                        c[..n].copy_from_slice(&weights);
                        (
                            Some(ChainOutputPrediction {
                                method: if exact {
                                    PredictionMethod::ExactLyapunov
                                } else {
                                    PredictionMethod::StatisticalLinearisation
                                },
                                mean_square_sway: sway,
                                rms_sway: sway.sqrt(),
                                mean_square_sway_velocity: rate,
                                mean_abs_sway_velocity: (2.0 / std::f64::consts::PI * rate).sqrt(),
                            }),
                            Some(output_psd(&system, 3 * n, &c, &frequencies)),
                        )
                    } else {
                        (None, None)
                    };
                    (
                        name.clone(),
                        OutputStatistics {
                            sway: SwayEstimates::over_runs(&per_run, frequencies.len()),
                            prediction,
                            predicted_psd,
                        },
                    )
                })
                .collect();
            results.push(ChainSettingStatistics {
                dead_bands: p.joints.iter().map(|j| j.sensory.dead_band).collect(),
                describing_gains: gains,
                outputs: NoiseOutputs(outputs),
            });
        }
        Ok(ChainNoiseReport {
            runs: self.runs,
            duration: self.duration,
            burn_in: self.burn_in,
            dt: self.dt,
            delays: (0..n).map(|k| params.joint_delay(k)).collect(),
            start: self.start_description(),
            noise: self.noise.clone(),
            psd_segment: welch.segment() as f64 * self.dt,
            frequencies,
            results,
        })
    }
}

impl RunContext<'_> {
    /// One run: the statistics of each segment's angle, then the COM angle.
    fn simulate(&self, run: u64) -> Result<Vec<RunStatistics>, NoiseError> {
        let step = &self.step;
        let n = step.segments;
        let dim = step.dim;
        let mut rng = ChaCha8Rng::seed_from_u64(self.study.noise.seed);
        rng.set_stream(run);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let size = self.factor.nrows();
        let xi = DVector::from_fn(size, |_, _| normal());
        let mut z = &self.factor * xi;
        for k in 0..n {
            z[2 * n + k] -= z[k] - if k > 0 { z[k - 1] } else { 0.0 };
        }
        let mut x = self.x0.clone();
        for i in 0..3 * n {
            x[i] += z[i];
        }
        let mut index = 3 * n;
        let mut vestibular = vec![0.0; n];
        if self.vestibular.is_some() {
            for v in &mut vestibular {
                *v = z[index];
                index += 1;
            }
        }
        let mut motor = vec![0.0; n];
        if self.motor.is_some() {
            for m in &mut motor {
                *m = z[index];
                index += 1;
            }
        }
        let input = &self.study.input;
        let dt = self.study.dt;
        let quiet = matches!(input, Input::Zero {});
        let outputs = n + 1;
        let mut accumulators = vec![SwayAccumulator::default(); outputs];
        let mut welches: Vec<Welch> = (0..outputs).map(|_| Welch::new(self.welch)).collect();
        let total = self.burn_steps + self.record_steps;
        let record = |x: &[f64], accumulators: &mut [SwayAccumulator], welches: &mut [Welch]| {
            for k in 0..n {
                accumulators[k].push(x[k], x[n + k]);
                welches[k].push(x[k]);
            }
            let psi: f64 = self.com.iter().zip(x).map(|(w, v)| w * v).sum();
            let psi_rate: f64 = self.com.iter().zip(&x[n..]).map(|(w, v)| w * v).sum();
            accumulators[n].push(psi, psi_rate);
            welches[n].push(psi);
        };
        let uppers = step.upper.len();
        let mut rings = Rings::new(step);
        let u0 = input.value(0.0);
        let mut rho1 = step.first_band(u0, vestibular[0]);
        let mut bands = vec![0.0; uppers];
        step.upper_bands(&x, &vestibular, &mut bands);
        rings.push(step, &x, u0, rho1, &bands);
        let mut w = vec![0.0; dim];
        rings.delayed_term(step, 0, &mut w);
        let mut forcing = vec![0.0; dim];
        step.forcing(u0, rho1, &bands, &motor, &w, &mut forcing);
        let mut next = vec![0.0; dim];
        let mut x_next = vec![0.0; dim];
        for k in 0..total {
            if k >= self.burn_steps {
                record(&x, &mut accumulators, &mut welches);
            }
            if let Some(t) = &self.vestibular {
                for v in &mut vestibular {
                    *v = t.next(*v, normal());
                }
            }
            if let Some(t) = &self.motor {
                for m in &mut motor {
                    *m = t.next(*m, normal());
                }
            }
            let u = if quiet {
                0.0
            } else {
                input.value((k + 1) as f64 * dt)
            };
            rings.delayed_term(step, k as isize + 1, &mut w);
            rho1 = step.first_band(u, vestibular[0]);
            if uppers > 0 {
                // Predictor: the upper bands from X_k with the new noise.
                step.upper_bands(&x, &vestibular, &mut bands);
                step.forcing(u, rho1, &bands, &motor, &w, &mut next);
                step.step(&x, &forcing, &next, &mut x_next);
                step.upper_bands(&x_next, &vestibular, &mut bands);
            }
            step.forcing(u, rho1, &bands, &motor, &w, &mut next);
            step.step(&x, &forcing, &next, &mut x_next);
            std::mem::swap(&mut x, &mut x_next);
            rings.push(step, &x, u, rho1, &bands);
            std::mem::swap(&mut forcing, &mut next);
        }
        record(&x, &mut accumulators, &mut welches);
        let duration = self.record_steps as f64 * dt;
        let mut stats = Vec::with_capacity(outputs);
        for (accumulator, welch) in accumulators.into_iter().zip(welches) {
            stats.push(RunStatistics::from_accumulators(
                accumulator,
                welch,
                duration,
                run,
                self.dead_band,
            )?);
        }
        Ok(stats)
    }
}
