//! Synthetic FRF files for tests, benchmarks and the noise study: the model's binned FRF
//! from the state-space route of `dec-model` (`Model::tilt_to_sway`, independent of the
//! closed form the fit uses), and a measured FRF with sway noise simulated in the
//! frequency domain the way the measured route estimates it.

use dec_model::{Model, Params};
use num_complex::Complex64;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::FitError;
use crate::frf_data::{AmplitudeFrf, BinFrf, FrfFile, FrfLayout, StimulusDescription};
use crate::ic::IcParams;
use crate::stimulus::PrtsShape;

/// The stimulus description of `shape`.
fn description(shape: &PrtsShape) -> StimulusDescription {
    StimulusDescription {
        kind: "prts".to_string(),
        sequence: shape.sequence,
        state_duration: shape.state_duration,
        cycle: None,
        delay: None,
        max_frequency_hz: None,
        bins: None,
    }
}

/// H(iω_k) and |A_k|² (relative) for harmonics j = 1..=last of `shape`, H from `response`
/// at ω (rad/s).
fn harmonic_response(
    shape: &PrtsShape,
    last: usize,
    response: &dyn Fn(f64) -> Option<Complex64>,
) -> Result<Vec<(Complex64, f64)>, FitError> {
    (1..=last)
        .map(|j| {
            let k = shape.harmonic(j);
            let w = std::f64::consts::TAU * shape.frequency_hz(k);
            let h = response(w)
                .ok_or_else(|| FitError::Numerical(format!("H is singular at {w} rad/s")))?;
            Ok((h, shape.tilt_power(k)))
        })
        .collect()
}

/// The DEC's response at state speed `speed`: `Model::tilt_to_sway` with c(v).
fn dec_response(model: &Model, speed: f64) -> impl Fn(f64) -> Option<Complex64> + '_ {
    let theta = model.params().sensory.dead_band;
    let c = if speed > theta {
        1.0 - theta / speed
    } else {
        0.0
    };
    move |w| model.tilt_to_sway(w, c)
}

/// The speed v of a PRTS with tilt peak-to-peak `peak_to_peak` (rad).
pub fn speed(shape: &PrtsShape, peak_to_peak: f64) -> f64 {
    shape.speed(peak_to_peak)
}

/// The model's binned FRF (noise-free, no coherence) at each peak-to-peak amplitude (rad),
/// over the stimulus's standard bins.
pub fn model_frf(
    params: &Params,
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
) -> Result<FrfFile, FitError> {
    let model = Model::new(params.clone())?;
    let theta = params.sensory.dead_band;
    binned_frf(
        shape,
        peak_to_peaks,
        &|v, w| dec_response(&model, v)(w),
        &|v| Some(if v > theta { 1.0 - theta / v } else { 0.0 }),
    )
}

/// The independent-channel model's binned FRF (noise-free, no coherence) at each
/// peak-to-peak amplitude (rad) over the standard bins: H(s) of [`crate::ic::IcPlant`]
/// (the same at every amplitude: the model is linear).
pub fn ic_model_frf(
    params: &IcParams,
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
) -> Result<FrfFile, FitError> {
    params.validate()?;
    let plant = params.plant();
    binned_frf(
        shape,
        peak_to_peaks,
        &|_, w| Some(plant.response(Complex64::new(0.0, w))),
        &|_| None,
    )
}

/// A model FRF file (noise-free, no coherence) from any `response(v, ω)` (v the PRTS
/// speed, `None` where undefined), with `compensation(v)` stated per amplitude: what
/// [`model_frf`] does for the DEC, for another model (the chain's outputs in its tests).
pub fn binned_frf(
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
    response: &dyn Fn(f64, f64) -> Option<Complex64>,
    compensation: &dyn Fn(f64) -> Option<f64>,
) -> Result<FrfFile, FitError> {
    let bins = shape.standard_bins();
    let last = bins.iter().map(|b| b.1).max().unwrap_or(1);
    let amplitudes = peak_to_peaks
        .iter()
        .map(|&pp| {
            let v = speed(shape, pp);
            let h = harmonic_response(shape, last, &|w| response(v, w))?;
            let bins = bins
                .iter()
                .map(|&(a, b)| {
                    let range = &h[a - 1..b];
                    let total: f64 = range.iter().map(|x| x.1).sum();
                    let value: Complex64 =
                        range.iter().map(|x| x.0 * x.1).sum::<Complex64>() / total;
                    bin(shape, (a, b), value, None, None)
                })
                .collect();
            Ok(AmplitudeFrf {
                peak_to_peak: pp,
                speed: v,
                compensation: compensation(v),
                cycles_used: None,
                bins,
            })
        })
        .collect::<Result<Vec<_>, FitError>>()?;
    Ok(FrfFile {
        stimulus: description(shape),
        amplitudes,
        cycles_used: None,
        layout: FrfLayout::Model,
    })
}

fn bin(
    shape: &PrtsShape,
    (a, b): (usize, usize),
    value: Complex64,
    coherence: Option<f64>,
    radius: Option<f64>,
) -> BinFrf {
    let f = (a..=b)
        .map(|j| shape.frequency_hz(shape.harmonic(j)))
        .sum::<f64>()
        / (b + 1 - a) as f64;
    let gain = value.norm();
    let phase = value.arg().to_degrees();
    let (gain_ci95, phase_ci95_deg) = match radius {
        Some(r) if r.is_finite() => {
            let half = if r >= 1.0 {
                180.0
            } else {
                r.asin().to_degrees()
            };
            (
                Some([Some((gain * (1.0 - r)).max(0.0)), Some(gain * (1.0 + r))]),
                Some([Some(phase - half), Some(phase + half)]),
            )
        }
        _ => (None, None),
    };
    BinFrf {
        frequency_hz: f,
        re: value.re,
        im: value.im,
        gain: Some(gain),
        phase_deg: Some(phase),
        coherence,
        gain_ci95,
        phase_ci95_deg,
        first: Some(a),
        last: Some(b),
    }
}

/// A measured FRF with sway noise: at harmonic k of cycle n the response is
/// Y = H_k A_k + N_{k,n}, N complex Gaussian with E|N|² = |H_k A_k|² (1 − γ₀²)/γ₀² (so the
/// expected coherence is about γ₀² in every bin), the tilt A_k exact. Auto- and
/// cross-spectra are averaged over `cycles` cycles and the bins, then H = G_xy/G_xx,
/// γ² = |G_xy|²/(G_xx G_yy) and the 95% radius of Bendat & Piersol (eq. 9.90) with
/// ν = 2 × cycles × harmonics degrees of freedom, as the measured route does.
pub fn noisy_frf(
    params: &Params,
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
    cycles: usize,
    coherence: f64,
    seed: u64,
) -> Result<FrfFile, FitError> {
    let model = Model::new(params.clone())?;
    noisy(
        shape,
        peak_to_peaks,
        &|v, w| dec_response(&model, v)(w),
        cycles,
        coherence,
        seed,
    )
}

/// [`noisy_frf`] of the independent-channel model `params`.
pub fn ic_noisy_frf(
    params: &IcParams,
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
    cycles: usize,
    coherence: f64,
    seed: u64,
) -> Result<FrfFile, FitError> {
    params.validate()?;
    let plant = params.plant();
    noisy(
        shape,
        peak_to_peaks,
        &|_, w| Some(plant.response(Complex64::new(0.0, w))),
        cycles,
        coherence,
        seed,
    )
}

/// [`noisy_frf`] of any `response(v, ω)` (v the PRTS speed).
pub fn noisy(
    shape: &PrtsShape,
    peak_to_peaks: &[f64],
    response: &dyn Fn(f64, f64) -> Option<Complex64>,
    cycles: usize,
    coherence: f64,
    seed: u64,
) -> Result<FrfFile, FitError> {
    let bins = shape.standard_bins();
    let last = bins.iter().map(|b| b.1).max().unwrap_or(1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = move || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let noise_ratio = (1.0 - coherence) / coherence;
    let amplitudes = peak_to_peaks
        .iter()
        .map(|&pp| {
            let v = speed(shape, pp);
            let h = harmonic_response(shape, last, &|w| response(v, w))?;
            // Per harmonic: G_xx, G_xy, G_yy averaged over cycles.
            let spectra: Vec<(f64, Complex64, f64)> = h
                .iter()
                .map(|&(hk, power)| {
                    let x = power.sqrt();
                    let sigma = (hk.norm_sqr() * power * noise_ratio / 2.0).sqrt();
                    let (mut gxy, mut gyy) = (Complex64::new(0.0, 0.0), 0.0);
                    for _ in 0..cycles {
                        let (u1, u2) = (uniform(), uniform());
                        let radius = (-2.0 * u1.ln()).sqrt() * sigma;
                        let angle = std::f64::consts::TAU * u2;
                        let noise = Complex64::from_polar(radius, angle);
                        let y = hk * x + noise;
                        gxy += y * x;
                        gyy += y.norm_sqr();
                    }
                    let n = cycles as f64;
                    (x * x, gxy / n, gyy / n)
                })
                .collect();
            let bins = bins
                .iter()
                .map(|&(a, b)| {
                    let range = &spectra[a - 1..b];
                    let gxx: f64 = range.iter().map(|s| s.0).sum();
                    let gxy: Complex64 = range.iter().map(|s| s.1).sum();
                    let gyy: f64 = range.iter().map(|s| s.2).sum();
                    let gamma2 = gxy.norm_sqr() / (gxx * gyy);
                    let dof = 2.0 * cycles as f64 * (b + 1 - a) as f64;
                    bin(
                        shape,
                        (a, b),
                        gxy / gxx,
                        Some(gamma2),
                        Some(radius_95(gamma2, dof)),
                    )
                })
                .collect();
            Ok(AmplitudeFrf {
                peak_to_peak: pp,
                speed: v,
                compensation: None,
                cycles_used: Some(cycles),
                bins,
            })
        })
        .collect::<Result<Vec<_>, FitError>>()?;
    Ok(FrfFile {
        stimulus: description(shape),
        amplitudes,
        cycles_used: Some(cycles),
        layout: FrfLayout::Model,
    })
}

/// r with |H − Ĥ| <= r|Ĥ| at 95%: r² = 2/(ν − 2) F_{2,ν−2;0.05} (1 − γ²)/γ²,
/// F_{2,m;0.05} = (m/2)(0.05^{−2/m} − 1).
fn radius_95(gamma2: f64, dof: f64) -> f64 {
    if !(dof > 2.0 && gamma2 > 0.0) {
        return f64::INFINITY;
    }
    let m = dof - 2.0;
    let f = 0.5 * m * (0.05f64.powf(-2.0 / m) - 1.0);
    (2.0 / m * f * (1.0 - gamma2.min(1.0)) / gamma2).sqrt()
}
