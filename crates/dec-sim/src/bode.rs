//! The linear frequency response from platform tilt α_FS to body sway α_BS with the feedback
//! delay, H(iω) = α_BS/α_FS (`docs/derivation.md` §9, [`dec_model::Model::tilt_to_sway`]:
//! e^{−iωτ} on the active-torque terms), as a Bode table: gain |H|, phase arg H in degrees
//! unwrapped along the frequencies, real and imaginary parts.
//!
//! The dead band is replaced by a constant gain c (ρ(u) = c u): c = 1 is the model with
//! θ = 0, the large-amplitude limit with the tilt estimate (the compensation) on; c = 0 the
//! small-amplitude limit inside the dead band, the estimate never opening.

use serde::Serialize;
use thiserror::Error;

use dec_model::Model;

/// One frequency of a Bode table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BodePoint {
    /// ω, rad/s.
    pub frequency: f64,
    /// |H(iω)|, rad/rad.
    pub gain: f64,
    /// arg H(iω) in degrees, unwrapped: consecutive points differ by less than 180°.
    pub phase_degrees: f64,
    /// Re H(iω).
    pub real: f64,
    /// Im H(iω).
    pub imaginary: f64,
}

/// Why a Bode table cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BodeError {
    /// A frequency that is not positive and finite.
    #[error("frequency must be a positive finite angular frequency in rad/s, got {0}")]
    Frequency(f64),
    /// The response is singular or not finite (iω a characteristic root).
    #[error(
        "the response is not finite at {0} rad/s (a characteristic root on the imaginary axis)"
    )]
    Singular(f64),
}

/// H(iω) at each frequency (rad/s) with the dead band replaced by `dead_band_gain`.
pub fn bode(
    model: &Model,
    frequencies: &[f64],
    dead_band_gain: f64,
) -> Result<Vec<BodePoint>, BodeError> {
    let mut points: Vec<BodePoint> = Vec::with_capacity(frequencies.len());
    for &frequency in frequencies {
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(BodeError::Frequency(frequency));
        }
        let h = model
            .tilt_to_sway(frequency, dead_band_gain)
            .filter(|h| h.re.is_finite() && h.im.is_finite())
            .ok_or(BodeError::Singular(frequency))?;
        let mut phase = h.arg().to_degrees();
        if let Some(previous) = points.last() {
            phase += 360.0 * ((previous.phase_degrees - phase) / 360.0).round();
        }
        points.push(BodePoint {
            frequency,
            gain: h.norm(),
            phase_degrees: phase,
            real: h.re,
            imaginary: h.im,
        });
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::Params;

    /// At τ = 0 the table is the delay-free response of `harmonic`; with τ the phase lags by
    /// less than the pure delay would suggest only through the loop, and it is unwrapped.
    #[test]
    fn delay_free_table_matches_the_harmonic_response_and_phase_is_unwrapped() {
        let model = Model::human();
        let w: Vec<f64> = (1..=50).map(|k| 0.2 * f64::from(k)).collect();
        for c in [0.0, 1.0] {
            for p in bode(&model, &w, c).unwrap() {
                let h = crate::harmonic::tilt_to_sway_response(&model, p.frequency, c);
                assert!((h.re - p.real).abs() < 1e-12 && (h.im - p.imaginary).abs() < 1e-12);
            }
        }
        let delayed = Model::new(Params::human().with_delay(0.05).unwrap()).unwrap();
        let table = bode(&delayed, &w, 1.0).unwrap();
        for pair in table.windows(2) {
            assert!((pair[1].phase_degrees - pair[0].phase_degrees).abs() < 180.0);
        }
        assert!(bode(&model, &[1.0, f64::NAN], 1.0).is_err());
        assert!(bode(&model, &[0.0], 1.0).is_err());
    }
}
