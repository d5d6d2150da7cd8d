//! The growth of the free response past the delay margin, measured in the time domain.
//!
//! A run of the delayed propagator ([`ModelPropagator`]) from a state with α̂_FS = 0 and
//! u = 0 (the paper's Condition 1, x(0) = [π/10, 0.1, π/10, 0]) excites only the roots of
//! q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ}(K_p^a − K_G + K_d^a λ): α̂_FS obeys
//! d/dt α̂_FS = ρ(u) − c_L α̂_FS = −c_L α̂_FS and stays 0, and the platform stays level. Once
//! the faster roots have died out, α_BS ≈ C e^{σ t} cos(ω t + φ) with σ + iω the rightmost
//! root, so the local maxima of α_BS lie on ln(peak) = ln C' + σ t, one period 2π/ω apart.
//!
//! The measurement: every local maximum of the sampled α_BS is refined by the parabola
//! through it and its two neighbours; over the maxima after [`FreeGrowthOptions::fit_from`]
//! the growth rate σ is the least-squares slope of ln(peak) against the peak time and the
//! frequency is 2π (n − 1) / (t_n − t_1). With dt = 1 ms the parabola's O(dt²) bias in the
//! peak times cancels in the spacing, so both are accurate to about 1e-4 relative. A
//! reproduction compares them with the rightmost root of dec-stability's delay analysis
//! (the cross-check is a test of the workspace, as dec-sim does not depend on dec-stability).

use nalgebra::Vector4;
use serde::Serialize;
use thiserror::Error;

use dec_model::{Model, Params};

use crate::delayed::ModelPropagator;
use crate::error::SimError;
use crate::input::Input;
use crate::scenario::Scenario;

/// The feedback delay of the paper's growth claim, s: past the human preset's delay margin
/// (0.108237 s).
pub const PAPER_GROWTH_DELAY: f64 = 0.15;

/// How a free response is run and measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreeGrowthOptions {
    /// The initial state x(0) (history x = x(0), u = 0 before 0).
    pub initial_state: [f64; 4],
    /// The step, s.
    pub dt: f64,
    /// The run's length, s.
    pub duration: f64,
    /// Peaks before this time are not fitted (the faster roots' transient), s.
    pub fit_from: f64,
}

impl Default for FreeGrowthOptions {
    /// Condition 1's state, dt = 1 ms, 20 s, fitted from 5 s.
    fn default() -> Self {
        Self {
            initial_state: Scenario::condition1().x0,
            dt: 0.001,
            duration: 20.0,
            fit_from: 5.0,
        }
    }
}

/// The measured growth of a free response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeGrowth {
    /// τ of the model, s.
    pub delay: f64,
    /// The run and fit settings.
    pub options: FreeGrowthOptions,
    /// Number of maxima of α_BS fitted.
    pub peaks_fitted: usize,
    /// σ, the least-squares slope of ln(peak α_BS) against time, 1/s (> 0: growing).
    pub growth_rate: f64,
    /// ω = 2π (n − 1) / (t_n − t_1) over the fitted maxima, rad/s.
    pub frequency: f64,
    /// The root-mean-square residual of the ln(peak) fit (0 for a pure exponential).
    pub log_fit_residual: f64,
    /// The first and the last fitted maximum, (time s, α_BS rad).
    pub first_peak: [f64; 2],
    /// The last fitted maximum, (time s, α_BS rad).
    pub last_peak: [f64; 2],
}

/// Why a growth measurement failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GrowthError {
    /// The propagator refused the run.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Too few maxima after `fit_from` to fit, or one not positive (no oscillation).
    #[error(
        "the free response has {found} positive maxima of alpha_BS after {fit_from} s; at \
         least 4 are needed to measure a growth rate (the response does not oscillate)"
    )]
    TooFewPeaks {
        /// Maxima found.
        found: usize,
        /// The fit's start, s.
        fit_from: f64,
    },
    /// A setting that is not a positive finite time, or `fit_from` not below `duration`.
    #[error("growth measurement options: {0}")]
    Options(String),
}

/// The paper's claim: the human preset's gains with τ = [`PAPER_GROWTH_DELAY`], free response
/// from Condition 1, measured with [`FreeGrowthOptions::default`].
pub fn paper_free_growth() -> Result<FreeGrowth, GrowthError> {
    let params = Params::human()
        .with_delay(PAPER_GROWTH_DELAY)
        .map_err(|e| GrowthError::Options(e.to_string()))?;
    let model = Model::new(params).map_err(|e| GrowthError::Options(e.to_string()))?;
    measure_free_growth(&model, &FreeGrowthOptions::default())
}

/// Runs the free response (u = 0) of `model` and measures the growth of α_BS (module docs).
pub fn measure_free_growth(
    model: &Model,
    options: &FreeGrowthOptions,
) -> Result<FreeGrowth, GrowthError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(options.dt) && positive(options.duration)) {
        return Err(GrowthError::Options(format!(
            "dt = {} s and duration = {} s must be positive and finite",
            options.dt, options.duration
        )));
    }
    if !(options.fit_from.is_finite()
        && options.fit_from >= 0.0
        && options.fit_from < options.duration)
    {
        return Err(GrowthError::Options(format!(
            "fit_from = {} s must lie in [0, duration = {} s)",
            options.fit_from, options.duration
        )));
    }
    let steps = (options.duration / options.dt).round();
    if steps > crate::sweep::MAX_SIMULATE_STEPS as f64 {
        return Err(GrowthError::Options(format!(
            "{steps} steps exceed the limit of {}",
            crate::sweep::MAX_SIMULATE_STEPS
        )));
    }
    let propagator = ModelPropagator::new(model, options.dt)?;
    let input = Input::Zero {};
    let run = propagator.simulation(
        &input,
        Vector4::from(options.initial_state),
        0.0,
        steps as u64,
    )?;
    let mut window = [(0.0, 0.0); 3];
    let mut peaks = Vec::new();
    for (k, row) in run.enumerate() {
        window = [window[1], window[2], (row.t, row.state[0])];
        if k < 2 {
            continue;
        }
        let [(_, l), (t, c), (_, r)] = window;
        if c > l && c >= r {
            let curvature = l - 2.0 * c + r;
            let offset = 0.5 * (l - r) / curvature;
            let peak = (t + offset * options.dt, c - 0.25 * (l - r) * offset);
            if peak.0 >= options.fit_from {
                peaks.push(peak);
            }
        }
    }
    let too_few = GrowthError::TooFewPeaks {
        found: peaks.iter().filter(|p| p.1 > 0.0).count(),
        fit_from: options.fit_from,
    };
    if peaks.len() < 4 || peaks.iter().any(|p| !(p.1 > 0.0 && p.1.is_finite())) {
        return Err(too_few);
    }
    let n = peaks.len() as f64;
    let mean_t = peaks.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = peaks.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let (num, den) = peaks.iter().fold((0.0, 0.0), |a, p| {
        let dt = p.0 - mean_t;
        (a.0 + dt * (p.1.ln() - mean_y), a.1 + dt * dt)
    });
    let growth_rate = num / den;
    let residual = (peaks
        .iter()
        .map(|p| {
            let fit = mean_y + growth_rate * (p.0 - mean_t);
            (p.1.ln() - fit).powi(2)
        })
        .sum::<f64>()
        / n)
        .sqrt();
    let (first, last) = (peaks[0], peaks[peaks.len() - 1]);
    Ok(FreeGrowth {
        delay: model.delay(),
        options: *options,
        peaks_fitted: peaks.len(),
        growth_rate,
        frequency: std::f64::consts::TAU * (n - 1.0) / (last.0 - first.0),
        log_fit_residual: residual,
        first_peak: [first.0, first.1],
        last_peak: [last.0, last.1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At τ = 0 the free response from Condition 1 decays at the rate of the delay-free
    /// eigenvalues of A (nalgebra's eigenvalues of the 4×4 matrix, a different route from the
    /// time-domain fit); the human preset is overdamped at τ = 0, so K_d^a = −100 N m s/rad
    /// gives an oscillating pair (about −0.42 ± 3.2i). The paper's claim at τ = 0.15 s grows.
    #[test]
    fn delay_free_decay_matches_the_eigenvalues_and_the_paper_claim_grows() {
        let mut params = Params::human();
        params.controller.kd = -100.0;
        let model = Model::new(params).unwrap();
        let options = FreeGrowthOptions {
            duration: 20.0,
            fit_from: 2.0,
            ..FreeGrowthOptions::default()
        };
        let measured = measure_free_growth(&model, &options).unwrap();
        let oscillating = model
            .a_matrix()
            .complex_eigenvalues()
            .iter()
            .copied()
            .filter(|l| l.im > 0.0)
            .max_by(|a, b| a.re.total_cmp(&b.re))
            .unwrap();
        assert!(
            (measured.growth_rate / oscillating.re - 1.0).abs() < 1e-3,
            "{} vs {oscillating}",
            measured.growth_rate
        );
        assert!(measured.peaks_fitted >= 6, "{}", measured.peaks_fitted);
        assert!((measured.frequency / oscillating.im - 1.0).abs() < 1e-4);
        let paper = paper_free_growth().unwrap();
        assert_eq!(paper.delay, PAPER_GROWTH_DELAY);
        assert!(paper.growth_rate > 0.0 && paper.last_peak[1] > paper.first_peak[1]);
        assert!(matches!(
            measure_free_growth(
                &model,
                &FreeGrowthOptions {
                    fit_from: 30.0,
                    ..options
                }
            ),
            Err(GrowthError::Options(_))
        ));
    }
}
