//! The FRF of an N-link chain (`docs/multilink.md`) under a PRTS tilt, from the resolvent of
//! its delayed linear system, for each segment's in-space angle φ_i and the whole-body COM
//! angle ψ_1 = Σ b_i φ_i / Σ b_i.
//!
//! Module 1's dead band acts on the tilt speed, which a PRTS holds at −v, 0 or +v, so
//! ρ_1(u) = c(v) u exactly with c(v) = max(0, 1 − θ_1/v), as for the single link. The upper
//! modules' dead bands act on states (the rate of the segment below); when every one of
//! them is 0, ρ_k(v) = v and the chain is exactly the linear system of the `outside`
//! regime (c = 1):
//!
//! x′(t) = A0 x(t) + Σ_d A_d x(t − τ_d) + B0 w(t) + B1 w(t − τ_1),  w = (φ_0, u, ρ_1(u)).
//!
//! Its periodic steady state under the PRTS has, at harmonic k (ω_k = 2πk/T), the
//! coefficients X_k = R(iω_k) (B0 + B1 e^{−iω_kτ_1}) (1, iω_k, c iω_k)ᵀ A_k with the
//! resolvent R(s) = (sI − A0 − Σ_d A_d e^{−sτ_d})⁻¹ and A_k the tilt's exact coefficient,
//! so H_i(iω_k) = X_k(φ_i) / A_k (the φ_i entry of X_k). Bins as for the single link
//! (Peterka 2002).
//! With a non-zero upper dead band the chain is nonlinear and this route does not apply:
//! [`crate::chain_periodic::frf::chain_prts_frf_periodic`] takes the DFT of the periodic
//! orbit of the period map instead, with the same report ([`ChainFrf`], `method`
//! `period_map`).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use thiserror::Error;

use dec_model::chain::{angle, mechanics, Chain, Regime};
use dec_signal::binning::{bin_frequency, bin_ratio, Bin};
use dec_signal::frf::{bin_points, frf_points, FrfPoint};
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::SignalError;

use crate::frf::{compensation, prts_grid, FrfError, FrfStimulus, PrtsGrid};

/// The name of the whole-body COM output.
pub const COM_OUTPUT: &str = "com";

/// Why a chain's FRF cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainFrfError {
    /// The stimulus, amplitudes, bins or size are invalid (as for the single link).
    #[error("{0}")]
    Frf(#[from] FrfError),
    /// An upper module's dead band is not 0: the chain is nonlinear.
    #[error(
        "joints[{joint}].sensory.dead_band = {dead_band}: with a dead band above the first \
         joint the chain is nonlinear (its dead band acts on a state), and its FRF needs the \
         periodic orbit of a simulation, which this route does not compute; the closed form \
         holds when every upper dead band is 0"
    )]
    UpperDeadBand {
        /// The joint (0-based).
        joint: usize,
        /// Its dead band, rad/s.
        dead_band: f64,
    },
}

impl From<SignalError> for ChainFrfError {
    fn from(e: SignalError) -> Self {
        ChainFrfError::Frf(FrfError::Signal(e))
    }
}

/// One output's FRF at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputFrf {
    /// At each energy-bearing harmonic up to the limit.
    pub harmonics: Vec<FrfPoint>,
    /// At each bin.
    pub bins: Vec<FrfPoint>,
}

/// The outputs by name, in order: each segment, then [`COM_OUTPUT`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs(pub Vec<(String, OutputFrf)>);

impl Serialize for Outputs {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, frf) in &self.0 {
            map.serialize_entry(name, frf)?;
        }
        map.end()
    }
}

/// The chain's FRF at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainAmplitudeFrf {
    /// The tilt's peak-to-peak, rad.
    pub peak_to_peak: f64,
    /// The PRTS tilt speed v, rad/s.
    pub speed: f64,
    /// c(v) = max(0, 1 − θ_1/v), module 1's dead-band gain.
    pub compensation: f64,
    /// Per segment (by name) and the COM (`com`).
    pub outputs: Outputs,
    /// How the period map converged (the `period_map` method only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<crate::chain_periodic::Convergence>,
}

/// How the FRF was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainFrfMethod {
    /// The resolvent of the linear system (every upper dead band 0).
    ClosedForm,
    /// The Fourier coefficients of the periodic orbit of the period map.
    PeriodMap,
}

/// The chain's FRF at each amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainFrf {
    /// How it was computed.
    pub method: ChainFrfMethod,
    /// The stimulus (`delay`: joint 1's, the delay of the tilt's path into the torques).
    pub stimulus: FrfStimulus,
    /// The joints' delays, s.
    pub delays: Vec<f64>,
    /// One entry per peak-to-peak amplitude, in the order given.
    pub amplitudes: Vec<ChainAmplitudeFrf>,
}

/// R(iω) (B0 + B1 e^{−iωτ_1}) (1, iω, c iω)ᵀ: the state's response per unit tilt
/// coefficient, or `None` where iω is a characteristic root.
fn state_response(
    system: &dec_model::chain::DelayedSystem<f64>,
    omega: f64,
    c: f64,
) -> Option<DVector<Complex64>> {
    let n = system.dimension();
    let s = Complex64::new(0.0, omega);
    let mut m = DMatrix::<Complex64>::zeros(n, n);
    for r in 0..n {
        for col in 0..n {
            let mut v = Complex64::new(-*system.a0.get(r, col), 0.0);
            for term in &system.delayed {
                v -= *term.a.get(r, col) * (-s * term.delay).exp();
            }
            if r == col {
                v += s;
            }
            m[(r, col)] = v;
        }
    }
    let w = [Complex64::new(1.0, 0.0), s, s * c];
    let late = (-s * system.input_delay).exp();
    let rhs = DVector::<Complex64>::from_fn(n, |r, _| {
        (0..3)
            .map(|j| {
                (Complex64::new(*system.input_undelayed.get(r, j), 0.0)
                    + *system.input_delayed.get(r, j) * late)
                    * w[j]
            })
            .sum()
    });
    let x = m.lu().solve(&rhs)?;
    x.iter()
        .all(|v| v.re.is_finite() && v.im.is_finite())
        .then_some(x)
}

/// The FRF of `chain` under the PRTS `sequence` with state duration Δ (s) at each
/// peak-to-peak amplitude (rad), at the energy-bearing harmonics up to `max_frequency_hz`,
/// binned by `bins` (module docs). Every upper dead band must be 0; stability (the
/// `outside` regime's) is the caller's to check.
pub fn chain_prts_frf(
    chain: &Chain,
    sequence: PrtsSequence,
    state_duration: f64,
    peak_to_peaks: &[f64],
    max_frequency_hz: f64,
    bins: &[Bin],
) -> Result<ChainFrf, ChainFrfError> {
    let params = chain.params();
    if let Some((joint, j)) = params
        .joints
        .iter()
        .enumerate()
        .skip(1)
        .find(|(_, j)| j.sensory.dead_band != 0.0)
    {
        return Err(ChainFrfError::UpperDeadBand {
            joint,
            dead_band: j.sensory.dead_band,
        });
    }
    let system = chain.regime(Regime::Outside);
    assemble(
        params,
        ChainFrfMethod::ClosedForm,
        sequence,
        state_duration,
        peak_to_peaks,
        max_frequency_hz,
        bins,
        &mut |stimulus, c, harmonics, frequencies| {
            let mut out = Vec::with_capacity(harmonics.len());
            for (&k, &f) in harmonics.iter().zip(frequencies) {
                let x = state_response(&system, stimulus.angular_frequency(k), c)
                    .ok_or(FrfError::Singular { frequency_hz: f })?;
                out.push((0..params.len()).map(|i| x[angle(i)]).collect());
            }
            Ok((out, None))
        },
    )
}

/// Per-harmonic segment responses H_i(iω_k) for one amplitude (its stimulus, c(v), the
/// harmonics and their frequencies), with the orbit's convergence if any.
pub(crate) type Responder<'a> = dyn FnMut(
        &PrtsStimulus,
        f64,
        &[usize],
        &[f64],
    ) -> Result<
        (
            Vec<Vec<Complex64>>,
            Option<crate::chain_periodic::Convergence>,
        ),
        ChainFrfError,
    > + 'a;

/// The report from per-harmonic segment responses: the COM, the bins, the stimulus.
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble(
    params: &dec_model::chain::ChainParams,
    method: ChainFrfMethod,
    sequence: PrtsSequence,
    state_duration: f64,
    peak_to_peaks: &[f64],
    max_frequency_hz: f64,
    bins: &[Bin],
    respond: &mut Responder<'_>,
) -> Result<ChainFrf, ChainFrfError> {
    let PrtsGrid {
        base,
        harmonics,
        frequencies,
    } = prts_grid(
        sequence,
        state_duration,
        peak_to_peaks,
        max_frequency_hz,
        bins,
    )?;
    let segments = params.len();
    let moments: Vec<f64> = mechanics::gravity_moments(params);
    let total: f64 = moments.iter().sum();
    let mut names: Vec<String> = params.segments.iter().map(|s| s.name.clone()).collect();
    names.push(COM_OUTPUT.to_string());
    let dead_band = params.joints[0].sensory.dead_band;
    let bin_freqs: Vec<f64> = bins
        .iter()
        .map(|b| bin_frequency(b, &frequencies))
        .collect();
    let mut amplitudes = Vec::with_capacity(peak_to_peaks.len());
    for &peak_to_peak in peak_to_peaks {
        let stimulus = PrtsStimulus {
            peak_to_peak,
            ..base
        };
        stimulus.validate()?;
        let c = compensation(stimulus.speed(), dead_band);
        let (per_harmonic, orbit) = respond(&stimulus, c, &harmonics, &frequencies)?;
        let mut responses = vec![Vec::with_capacity(harmonics.len()); segments + 1];
        let mut power = Vec::with_capacity(harmonics.len());
        for (&k, x) in harmonics.iter().zip(&per_harmonic) {
            let mut com = Complex64::new(0.0, 0.0);
            for (i, response) in responses.iter_mut().take(segments).enumerate() {
                let h = x[i];
                com += h * moments[i];
                response.push(h);
            }
            responses[segments].push(com / total);
            power.push(stimulus.tilt_coefficient(k).norm_sqr());
        }
        let outputs = names
            .iter()
            .zip(&responses)
            .map(|(name, response)| {
                let cross: Vec<Complex64> =
                    response.iter().zip(&power).map(|(h, p)| h * p).collect();
                let values: Vec<Complex64> =
                    bins.iter().map(|b| bin_ratio(b, &cross, &power)).collect();
                (
                    name.clone(),
                    OutputFrf {
                        harmonics: frf_points(&frequencies, response),
                        bins: bin_points(&bin_freqs, &values, bins),
                    },
                )
            })
            .collect();
        amplitudes.push(ChainAmplitudeFrf {
            peak_to_peak,
            speed: stimulus.speed(),
            compensation: c,
            outputs: Outputs(outputs),
            orbit,
        });
    }
    Ok(ChainFrf {
        method,
        stimulus: FrfStimulus {
            kind: "prts".to_string(),
            sequence,
            state_duration,
            cycle: base.cycle(),
            max_frequency_hz,
            delay: params.joint_delay(0),
            bins: bins.to_vec(),
        },
        delays: (0..segments).map(|k| params.joint_delay(k)).collect(),
        amplitudes,
    })
}
