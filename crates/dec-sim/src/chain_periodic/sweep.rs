//! The chain's amplitude sweep under a sinusoidal tilt α_FS = A sin(ωt) (u = Aω cos ωt),
//! as the single link's `dec sweep`: per amplitude, each segment's and the COM's gain
//! (peak-to-peak sway / peak-to-peak tilt) and first-harmonic response on the periodic
//! orbit of the period map ([`super::chain_periodic_orbit`]).

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

use dec_model::chain::{angle, mechanics, ChainParams};
use num_complex::Complex64;

use super::{chain_periodic_orbit, ChainPeriodicError, ChainPeriodicInput, Convergence};
use crate::chain_frf::COM_OUTPUT;

/// Most amplitudes of one chain sweep.
pub const MAX_CHAIN_SWEEP_AMPLITUDES: usize = 200;

/// One output at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepOutput {
    /// (max φ − min φ) / (2A) on the orbit (extrema refined by a parabola through the
    /// extreme grid value and its neighbours).
    pub gain: f64,
    /// max φ − min φ, rad.
    pub sway_peak_to_peak: f64,
    /// |Φ_1| / A, the first harmonic's gain (Φ_1 the orbit's Fourier coefficient at ω).
    pub fundamental_gain: f64,
    /// Its phase against the tilt, degrees.
    pub fundamental_phase_deg: f64,
}

/// The outputs by name: each segment, then `com`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutputs(pub Vec<(String, SweepOutput)>);

impl Serialize for SweepOutputs {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, o) in &self.0 {
            map.serialize_entry(name, o)?;
        }
        map.end()
    }
}

/// One amplitude of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSweepPoint {
    /// A, rad.
    pub tilt_amplitude: f64,
    /// A ω, rad/s.
    pub speed_amplitude: f64,
    /// Per segment and the COM.
    pub outputs: SweepOutputs,
    /// How the period map converged.
    pub orbit: Convergence,
}

/// The chain's sweep at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSweep {
    /// ω, rad/s.
    pub frequency: f64,
    /// The joints' delays, s.
    pub delays: Vec<f64>,
    /// θ_k of every joint, rad/s.
    pub dead_bands: Vec<f64>,
    /// θ_1/ω, rad: below it the tilt speed never leaves module 1's band.
    pub threshold_amplitude: f64,
    /// Always `period_map`.
    pub method: &'static str,
    /// One per amplitude, in the order asked.
    pub points: Vec<ChainSweepPoint>,
}

/// Why a sweep is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainSweepError {
    /// A bad request.
    #[error("{0}")]
    Input(String),
    /// The orbit at one amplitude.
    #[error("at tilt amplitude {amplitude} rad: {source}")]
    Orbit {
        /// A, rad.
        amplitude: f64,
        /// Why.
        source: ChainPeriodicError,
    },
}

/// The sweep of `params` at ω = `frequency` over `amplitudes` (rad), grid step at most
/// `grid_step` (module docs).
pub fn chain_sweep(
    params: &ChainParams,
    frequency: f64,
    amplitudes: &[f64],
    grid_step: f64,
) -> Result<ChainSweep, ChainSweepError> {
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(ChainSweepError::Input(format!(
            "frequency: must be a positive finite angular frequency in rad/s, got {frequency}"
        )));
    }
    if amplitudes.is_empty() || amplitudes.len() > MAX_CHAIN_SWEEP_AMPLITUDES {
        return Err(ChainSweepError::Input(format!(
            "amplitudes: 1 to {MAX_CHAIN_SWEEP_AMPLITUDES} values, got {}",
            amplitudes.len()
        )));
    }
    if let Some(a) = amplitudes.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
        return Err(ChainSweepError::Input(format!(
            "amplitudes: each must be positive and finite, got {a}"
        )));
    }
    params
        .validate()
        .map_err(|e| ChainSweepError::Input(e.to_string()))?;
    let n = params.len();
    let moments: Vec<f64> = mechanics::gravity_moments(params);
    let total: f64 = moments.iter().sum();
    let mut names: Vec<String> = params.segments.iter().map(|s| s.name.clone()).collect();
    names.push(COM_OUTPUT.into());
    let mut points = Vec::with_capacity(amplitudes.len());
    for &a in amplitudes {
        let orbit = chain_periodic_orbit(
            params,
            &ChainPeriodicInput::Cosine {
                amplitude: a * frequency,
                omega: frequency,
            },
            grid_step,
        )
        .map_err(|source| ChainSweepError::Orbit {
            amplitude: a,
            source,
        })?;
        // The tilt A sin ωt has the coefficient A/(2i) at ω.
        let tilt = Complex64::new(0.0, -0.5 * a);
        let coefficients: Vec<Complex64> = (0..n)
            .map(|i| orbit.angle_coefficient(i, frequency))
            .collect();
        let com_c: Complex64 = (0..n)
            .map(|i| coefficients[i] * moments[i])
            .sum::<Complex64>()
            / total;
        let mut outputs = Vec::with_capacity(n + 1);
        for (k, name) in names.iter().enumerate() {
            let value = |x: &[f64]| {
                if k < n {
                    x[angle(k)]
                } else {
                    (0..n).map(|i| moments[i] * x[angle(i)]).sum::<f64>() / total
                }
            };
            let series: Vec<f64> = orbit.states.iter().map(|x| value(x)).collect();
            let (hi, lo) = super::extrema(&series);
            let c = if k < n { coefficients[k] } else { com_c };
            let h = c / tilt;
            outputs.push((
                name.clone(),
                SweepOutput {
                    gain: (hi - lo) / (2.0 * a),
                    sway_peak_to_peak: hi - lo,
                    fundamental_gain: h.norm(),
                    fundamental_phase_deg: h.arg().to_degrees(),
                },
            ));
        }
        points.push(ChainSweepPoint {
            tilt_amplitude: a,
            speed_amplitude: a * frequency,
            outputs: SweepOutputs(outputs),
            orbit: orbit.convergence,
        });
    }
    Ok(ChainSweep {
        frequency,
        delays: (0..n).map(|k| params.joint_delay(k)).collect(),
        dead_bands: params.joints.iter().map(|j| j.sensory.dead_band).collect(),
        threshold_amplitude: params.joints[0].sensory.dead_band / frequency,
        method: "period_map",
        points,
    })
}
