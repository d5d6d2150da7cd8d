//! Frequency-response points as reported: frequency, complex value, gain and unwrapped
//! phase; and the F-distribution confidence bounds of an estimated FRF.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// One point of a frequency response function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrfPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Real part of H.
    pub re: f64,
    /// Imaginary part of H.
    pub im: f64,
    /// |H|.
    pub gain: f64,
    /// arg H in degrees, unwrapped along the list (see [`frf_points`]).
    pub phase_deg: f64,
    /// For a bin: its first energy-harmonic index j (from 1; see [`crate::binning::Bin`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first: Option<usize>,
    /// For a bin: its last energy-harmonic index j.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last: Option<usize>,
}

/// The points for values H_i at frequencies f_i, the phase unwrapped in order: the first
/// phase lies in (−180°, 180°], each next one differs from its predecessor by less than 180°.
pub fn frf_points(frequencies_hz: &[f64], values: &[Complex64]) -> Vec<FrfPoint> {
    let mut previous: Option<f64> = None;
    frequencies_hz
        .iter()
        .zip(values)
        .map(|(&f, &h)| {
            let mut phase = h.arg().to_degrees();
            if let Some(p) = previous {
                if phase.is_finite() && p.is_finite() {
                    phase += 360.0 * ((p - phase) / 360.0).round();
                }
            }
            previous = Some(phase);
            FrfPoint {
                frequency_hz: f,
                re: h.re,
                im: h.im,
                gain: h.norm(),
                phase_deg: phase,
                first: None,
                last: None,
            }
        })
        .collect()
}

/// The points of binned values: [`frf_points`] with each bin's harmonic range
/// (`first`, `last`) recorded, so that a reader need not recognise the bin by its frequency.
pub fn bin_points(
    frequencies_hz: &[f64],
    values: &[Complex64],
    bins: &[crate::binning::Bin],
) -> Vec<FrfPoint> {
    let mut points = frf_points(frequencies_hz, values);
    for (p, b) in points.iter_mut().zip(bins) {
        p.first = Some(b.first);
        p.last = Some(b.last);
    }
    points
}

/// The upper quantile F_{2,ν;α} of the F distribution with 2 and ν degrees of freedom at
/// probability p = 1 − α (e.g. 0.95): its CDF is 1 − (1 + 2x/ν)^{−ν/2}, so
/// F = (ν/2) ((1 − p)^{−2/ν} − 1). NaN unless ν > 0 and 0 < p < 1.
pub fn f_quantile_2(nu: f64, p: f64) -> f64 {
    if !(nu > 0.0 && p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    0.5 * nu * ((1.0 - p).powf(-2.0 / nu) - 1.0)
}

/// The relative radius r of the 95% confidence circle of an FRF estimate with coherence γ²
/// and ν = 2 n_d degrees of freedom (Bendat & Piersol, *Random Data*, eq. 9.90):
///
/// r² = 2/(ν − 2) · F_{2,ν−2;0.05} · (1 − γ²)/γ²,  |H − Ĥ| <= r |Ĥ| with 95% probability.
///
/// Infinite when ν <= 2 (no residual degrees of freedom) or γ² = 0.
pub fn confidence_radius_95(coherence: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 2.0 || coherence.is_nan() || coherence <= 0.0 {
        return f64::INFINITY;
    }
    let gamma2 = coherence.min(1.0);
    let f = f_quantile_2(dof - 2.0, 0.95);
    (2.0 / (dof - 2.0) * f * (1.0 - gamma2) / gamma2).sqrt()
}

/// Gain bounds |Ĥ|(1 ∓ r) (the lower clamped at 0) and phase bounds φ ∓ asin r in degrees
/// (±180° once r >= 1): the extent of the confidence circle of radius r|Ĥ| around Ĥ.
pub fn confidence_bounds(gain: f64, phase_deg: f64, radius: f64) -> ([f64; 2], [f64; 2]) {
    let gain_bounds = [(gain * (1.0 - radius)).max(0.0), gain * (1.0 + radius)];
    let half = if radius >= 1.0 {
        180.0
    } else {
        radius.asin().to_degrees()
    };
    (gain_bounds, [phase_deg - half, phase_deg + half])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_is_unwrapped() {
        let freqs = [1.0, 2.0, 3.0, 4.0];
        let values: Vec<Complex64> = [170.0f64, -170.0, -100.0, 10.0]
            .iter()
            .map(|d| Complex64::from_polar(2.0, d.to_radians()))
            .collect();
        let points = frf_points(&freqs, &values);
        let phases: Vec<f64> = points.iter().map(|p| p.phase_deg).collect();
        for (got, want) in phases.iter().zip([170.0, 190.0, 260.0, 370.0]) {
            assert!((got - want).abs() < 1e-9, "{phases:?}");
        }
        assert!((points[0].gain - 2.0).abs() < 1e-15);
    }

    /// The closed-form quantile against the CDF and published table values
    /// (F_{2,8;0.05} = 4.46, F_{2,20;0.05} = 3.49, F_{2,∞} → χ²₂/2 = 2.996).
    #[test]
    fn f_quantile_matches_tables() {
        assert!((f_quantile_2(8.0, 0.95) - 4.459).abs() < 1e-3);
        assert!((f_quantile_2(20.0, 0.95) - 3.493).abs() < 1e-3);
        assert!((f_quantile_2(1e9, 0.95) - 0.5 * -2.0 * 0.05f64.ln()).abs() < 1e-6);
        let x = f_quantile_2(12.0, 0.9);
        let cdf = 1.0 - (1.0 + 2.0 * x / 12.0).powf(-6.0);
        assert!((cdf - 0.9).abs() < 1e-14);
        assert!(f_quantile_2(0.0, 0.95).is_nan());
    }

    #[test]
    fn radius_limits() {
        assert_eq!(confidence_radius_95(1.0, 10.0), 0.0);
        assert!(confidence_radius_95(0.5, 2.0).is_infinite());
        let r = confidence_radius_95(0.9, 50.0);
        assert!(r > 0.0 && r < 0.3);
        let (g, p) = confidence_bounds(2.0, 10.0, 0.5);
        assert_eq!(g, [1.0, 3.0]);
        assert!((p[1] - 40.0).abs() < 1e-12);
    }
}
