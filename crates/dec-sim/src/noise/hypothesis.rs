//! The paper's noise hypothesis, measured at its parameters (`docs/noise.md`, "The
//! hypothesis, measured"): does the dead band θ cut noise-driven sway, by how much, and
//! what does it cost in tilt rejection?
//!
//! Sized for `dec reproduce` (well under a second): per θ the quiet-stance RMS sway from the
//! stationary prediction (exact Lyapunov at θ = 0, statistical linearisation
//! K = erfc(θ/(σ_v√2)) for θ > 0), a small Monte Carlo beside it with and without the tilt
//! stimulus u = A ω cos ωt, and the noise-free sweep gain (exact periodic orbit) at the
//! same A and ω. The full-size tables (100 runs × 300 s) are in `docs/noise.md`.

use serde::Serialize;

use dec_model::{Model, Params};

use crate::input::Input;
use crate::noise::error::NoiseError;
use crate::noise::predict::predict_quiet_stance;
use crate::noise::stats::Estimate;
use crate::noise::study::{NoiseStudy, Spectrum};
use crate::noise::{NoiseSpec, OrnsteinUhlenbeck};
use crate::sweep::{sweep_point, SweepMethod};

/// Human-like vestibular rate noise: σ_v = 0.71 deg/s = 0.0124 rad/s (the plateau of human
/// vestibular rotation-velocity thresholds, Grabherr et al. 2008, Exp. Brain Res. 186,
/// 677–681, read as one standard deviation), T_c = 0.1 s (an assumption).
pub const HUMAN_VESTIBULAR_NOISE: OrnsteinUhlenbeck = OrnsteinUhlenbeck {
    sd: 0.0124,
    correlation_time: 0.1,
};

/// The tilt stimulus: α_FS = A sin ωt with A = 0.01 rad, ω = 1 rad/s.
pub const STIMULUS_AMPLITUDE: f64 = 0.01;
/// ω of the tilt stimulus, rad/s.
pub const STIMULUS_FREQUENCY: f64 = 1.0;

/// One dead-band value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HypothesisRow {
    /// θ, rad/s.
    pub dead_band: f64,
    /// K = erfc(θ/(σ_v√2)).
    pub describing_gain: f64,
    /// Predicted quiet-stance RMS of α_BS (exact at θ = 0), rad.
    pub predicted_rms_sway_quiet: f64,
    /// Monte Carlo quiet-stance RMS of α_BS, rad.
    pub rms_sway_quiet: Estimate,
    /// Monte Carlo RMS of α_BS with the tilt stimulus, rad.
    pub rms_sway_tilt: Estimate,
    /// Noise-free sweep gain (peak-to-peak α_BS / α_FS) at the stimulus.
    pub sweep_gain: f64,
}

/// The verdict's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseHypothesis {
    /// The vestibular noise used.
    pub vestibular: OrnsteinUhlenbeck,
    /// Monte Carlo runs, their recorded length (s) and grid step (s).
    pub runs: u64,
    /// Recorded time per run, s.
    pub duration: f64,
    /// Time simulated before recording, s (0: the runs start from the stationary
    /// distribution of the linearised model, exact at θ = 0).
    pub burn_in: f64,
    /// Grid step, s.
    pub dt: f64,
    /// A, rad, and ω, rad/s, of the tilt stimulus.
    pub stimulus_amplitude: f64,
    /// ω, rad/s.
    pub stimulus_frequency: f64,
    /// The paper's θ (the parameters' `sensory.dead_band`), rad/s.
    pub paper_dead_band: f64,
    /// One row per θ, ascending (0 and the paper's θ included).
    pub rows: Vec<HypothesisRow>,
    /// 1 − predicted RMS at the paper's θ / at θ = 0: the fraction of noise-driven sway
    /// the dead band removes.
    pub quiet_sway_reduction_at_paper_dead_band: f64,
    /// Sweep gain at θ = 0 and at the paper's θ.
    pub sweep_gain_without_dead_band: f64,
    /// Sweep gain at the paper's θ.
    pub sweep_gain_at_paper_dead_band: f64,
    /// The predicted quiet-stance RMS is lower at the paper's θ than at θ = 0.
    pub dead_band_cuts_noise_sway: bool,
    /// The sweep gain is higher at the paper's θ than at θ = 0 (worse tilt rejection).
    pub dead_band_costs_tilt_rejection: bool,
    /// The Monte Carlo's 95 % intervals of the quiet-stance RMS at θ = 0 and at the
    /// paper's θ each contain the predicted value.
    pub monte_carlo_brackets_prediction: bool,
}

/// The hypothesis at `params` (the paper's: [`Params::human`]); its feedback delay is set
/// to 0 (the paper's model is delay-free, and the sweep needs it).
pub fn noise_hypothesis(params: &Params) -> Result<NoiseHypothesis, NoiseError> {
    let mut params = params.clone();
    params.controller.delay = 0.0;
    let paper = params.sensory.dead_band;
    let mut dead_bands = vec![0.0, 0.001, paper, 0.005, 0.01, 0.02];
    dead_bands.sort_by(f64::total_cmp);
    dead_bands.dedup();
    let noise = NoiseSpec {
        vestibular: Some(HUMAN_VESTIBULAR_NOISE),
        motor: None,
        seed: 1,
    };
    // Each run starts from the stationary Gaussian of the statistically linearised model
    // (`study.rs`: exact at θ = 0), so no burn-in is needed at θ = 0; at θ > 0 that start is
    // an approximation, the reason the Monte Carlo is compared with the prediction by its
    // intervals.
    let (runs, duration, dt) = (40, 10.0, 0.002);
    let burn_in = 0.0;
    let study = |input: Input| NoiseStudy {
        x0: [0.0; 4],
        input,
        noise: noise.clone(),
        runs,
        duration,
        burn_in,
        dt,
        dead_bands: dead_bands.clone(),
        spectrum: Spectrum {
            segment_duration: 10.0,
            max_frequency: 1.0,
        },
    };
    let quiet = study(Input::Zero {}).run(&params)?;
    let tilt = study(Input::Cosine {
        amplitude: STIMULUS_AMPLITUDE * STIMULUS_FREQUENCY,
        frequency: STIMULUS_FREQUENCY,
        phase: 0.0,
        offset: 0.0,
    })
    .run(&params)?;
    let mut rows = Vec::with_capacity(dead_bands.len());
    for (i, &dead_band) in dead_bands.iter().enumerate() {
        let mut p = params.clone();
        p.sensory.dead_band = dead_band;
        let model = Model::new(p).map_err(|e| NoiseError::Params(e.to_string()))?;
        let prediction = predict_quiet_stance(&model, &noise)?;
        let sweep = sweep_point(
            &model,
            STIMULUS_FREQUENCY,
            STIMULUS_AMPLITUDE,
            SweepMethod::Periodic,
        )
        .map_err(|e| NoiseError::Params(format!("sweep at dead band {dead_band}: {e}")))?;
        rows.push(HypothesisRow {
            dead_band,
            describing_gain: prediction.describing_gain,
            predicted_rms_sway_quiet: prediction.rms_sway,
            rms_sway_quiet: quiet.results[i].sway.rms_sway,
            rms_sway_tilt: tilt.results[i].sway.rms_sway,
            sweep_gain: sweep.gain,
        });
    }
    let at = |theta: f64| {
        rows.iter()
            .find(|r| r.dead_band == theta)
            .cloned()
            .ok_or_else(|| NoiseError::Params(format!("dead band {theta} missing")))
    };
    let (zero, at_paper) = (at(0.0)?, at(paper)?);
    let inside = |r: &HypothesisRow| {
        let q = &r.rms_sway_quiet;
        matches!((q.low, q.high), (Some(low), Some(high))
            if low <= r.predicted_rms_sway_quiet && r.predicted_rms_sway_quiet <= high)
    };
    let monte_carlo_brackets_prediction = inside(&zero) && inside(&at_paper);
    Ok(NoiseHypothesis {
        vestibular: HUMAN_VESTIBULAR_NOISE,
        runs,
        duration,
        burn_in,
        dt,
        stimulus_amplitude: STIMULUS_AMPLITUDE,
        stimulus_frequency: STIMULUS_FREQUENCY,
        paper_dead_band: paper,
        quiet_sway_reduction_at_paper_dead_band: 1.0
            - at_paper.predicted_rms_sway_quiet / zero.predicted_rms_sway_quiet,
        sweep_gain_without_dead_band: zero.sweep_gain,
        sweep_gain_at_paper_dead_band: at_paper.sweep_gain,
        dead_band_cuts_noise_sway: at_paper.predicted_rms_sway_quiet
            < zero.predicted_rms_sway_quiet,
        dead_band_costs_tilt_rejection: at_paper.sweep_gain > zero.sweep_gain,
        monte_carlo_brackets_prediction,
        rows,
    })
}
