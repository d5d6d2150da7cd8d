//! The periodic steady state under a sinusoidal tilt with the feedback delay τ, as a
//! harmonic series with a rigorous truncation bound.
//!
//! Under the paper's Assumption 1 the fused tilt-speed estimate is u itself, so the dead
//! band acts on the exogenous signal only and the delayed model
//! ẋ(t) = A0 x(t) + A1 x(t − τ) + B0(u(t)) + B1(u(t − τ)) is linear in the two known signals
//! u(t) and ρ(u(t)) ([`dec_model::DelayedForm`]). For α_FS = A sin(ω t), u = U cos(ω t)
//! with U = A ω, and ρ(u) = Σ_{k odd} P_k cos(k ω t) in closed form
//! ([`dead_band_series`]). When the linear delayed system is asymptotically stable (every
//! root of q left of the imaginary axis and c_L > 0) its unique periodic solution is
//!
//! x(t) = Re Σ_{k odd} [x̂_u(ikω) U δ_{k1} + x̂_ρ(ikω) P_k] e^{ikωt},
//!
//! with x̂_u, x̂_ρ the state responses Δ(s)⁻¹(b0 + b1 e^{−sτ}) of
//! [`dec_model::Model::state_response`] (e^{−iωτ} on the active-torque terms). The
//! platform row gives x4 = A sin(ω t) exactly.
//!
//! **Truncation.** The series is summed up to the odd harmonic K. For α_BS the omitted
//! terms are bounded by |x̂_ρ,1(iΩ)| ≤ C/Ω² ([`loop_response`]) and
//! |P_k| ≤ (4U/π)(sin φ₀ + cos φ₀/k)/(k² − 1), so with Σ_{k>K} 1/(k²(k² − 1)) ≤ 1/(K (K+1)²)
//! (telescoping 1/(k² − 1) = ½(1/(k−1) − 1/(k+1)) after 1/k² ≤ 1/(K+1)²),
//!
//! sup_t |α_BS(t) − α_BS,K(t)| ≤ 4 A C((K+1)ω) (sin φ₀ + cos φ₀/(K+1)) / (π ω K (K+1)²).
//!
//! The other states' tails follow from the same two bounds. On the dead band's channel
//! α̇_BS,ρ(iΩ) = iΩ α_BS,ρ(iΩ), so |α̇_BS,ρ| ≤ C/Ω; and α̂_BS = α̂_FS + α_BS − α_FS with
//! d/dt α̂_FS = ρ(u) − c_L α̂_FS, so |α̂_BS,ρ| ≤ 1/Ω + C/Ω² (|iΩ + c_L| ≥ Ω); the platform
//! row has no ρ term (x4 is exact). With 1/(k(k² − 1)) = ½(1/((k−1)k) − 1/(k(k+1))),
//! Σ_{k>K} 1/(k(k² − 1)) = 1/(2K(K+1)), so with g = sin φ₀ + cos φ₀/(K+1)
//!
//! sup_t |α̇_BS − α̇_BS,K| ≤ 2 A C g / (π K (K+1)),
//! sup_t |α̂_BS − α̂_BS,K| ≤ 2 A g / (π K (K+1)) + (the α_BS bound)
//!
//! ([`HarmonicOrbit::state_tail_bounds`]). They decay like 1/K² only, so at the K chosen
//! for α_BS they are larger than its bound (human preset, A = 0.01 rad, ω = 10 rad/s,
//! τ = 0.05 s, K = 2611: 1.3·10⁻⁸ rad/s and 9.3·10⁻¹⁰ rad against 1.0·10⁻¹² rad for α_BS;
//! a 40-period delayed run meets the orbit to 2.3·10⁻⁹ rad/s and 3.9·10⁻¹¹ rad,
//! `tests/delayed_periodic.rs`), but rigorous.
//!
//! K is the smallest odd number with this bound ≤ [`SERIES_GAIN_TOLERANCE`]·A, so every
//! extremum of α_BS, its peak-to-peak and the gain peak-to-peak/(2A) are within
//! [`SERIES_GAIN_TOLERANCE`] (in gain) of the exact ones, up to rounding. The bound
//! decays like 1/K³ (|x̂_ρ,1| ~ K_d^a/(J_B Ω²) times |P_k| ~ 1/k²): K ≈ 1,800 at
//! ω = 10 rad/s for the human preset.
//!
//! **Extrema.** α_BS,K and its derivative are sampled on a uniform grid of M ≥ 4(K+1)
//! points by one inverse FFT each; every sign change of α̇_BS,K is refined by Newton's method
//! on the series (α̈_BS,K from the same coefficients), safeguarded by bisection inside its
//! bracket. Grid values also count as candidates, so two extrema within one grid cell
//! cannot hide a larger excursion.
//!
//! At τ = 0 the sweep keeps the closed-form period map of [`crate::PeriodicOrbit`]; the
//! series works at τ = 0 too, which the tests use as an independent check.

pub mod dead_band_series;
pub mod loop_response;
pub mod loop_stability;

use nalgebra::{Complex, Vector4};
use rustfft::FftPlanner;

use dec_model::Model;

use crate::periodic::{check_subsystem_stable, Extremum, PeriodicError, SinusoidalTilt};
use dead_band_series::{dead_band_harmonic, opening_phase};
use loop_response::LoopConstants;
use loop_stability::{loop_stability, LoopStability};

/// The truncation bound on α_BS, relative to A: the gain is exact to this (module docs).
pub const SERIES_GAIN_TOLERANCE: f64 = 1e-10;

/// Most harmonics a series orbit may need (a very slow tilt); past it the orbit is refused.
pub const MAX_HARMONICS: usize = 1_000_000;

/// Fewest grid points for the bracketing of the extrema.
const MIN_GRID: usize = 4096;

/// The periodic steady state under a [`SinusoidalTilt`], as a harmonic series (module docs).
#[derive(Debug, Clone)]
pub struct HarmonicOrbit {
    tilt: SinusoidalTilt,
    delay: f64,
    /// C_k for k = 1, 3, 5, ..., K: x(t) = Re Σ C_k e^{ikωt}.
    coefficients: Vec<Vector4<Complex<f64>>>,
    tail_bound: f64,
    /// The tail bounds of all four states (module docs).
    state_tail_bounds: [f64; 4],
    max: Extremum,
    min: Extremum,
    extrema: usize,
}

/// Checks that the delayed linear system has an attracting periodic orbit: c_L > 0 and every
/// root of q left of the imaginary axis (at τ = 0 the Routh–Hurwitz test of
/// [`check_subsystem_stable`]; for τ > 0 an argument-principle count, Stépán's formula, on
/// q(iω) sampled along the imaginary axis; a floating-point guard, see `docs/sweep.md`).
pub fn check_delayed_stable(model: &Model) -> Result<(), PeriodicError> {
    let delay = model.delay();
    if delay == 0.0 {
        return check_subsystem_stable(model);
    }
    let constants = LoopConstants::of(model);
    if constants.leak_rate <= 0.0 {
        return Err(PeriodicError::DelayedNotStable {
            delay,
            reason: "sensory.leak_rate = 0 puts the estimator's mode at 0, so the orbit is not \
                     unique"
                .into(),
        });
    }
    match loop_stability(&constants) {
        LoopStability::Stable => Ok(()),
        LoopStability::Unstable(n) => Err(PeriodicError::DelayedNotStable {
            delay,
            reason: format!(
                "{n} root(s) of q lie in the right half-plane (the delay is above the delay \
                 margin, or the gains are unstable)"
            ),
        }),
        LoopStability::Undecided => Err(PeriodicError::DelayedNotStable {
            delay,
            reason: "a root of q lies on or within rounding of the imaginary axis".into(),
        }),
    }
}

/// The bound of the module docs on sup |α_BS − α_BS,K| for the odd harmonic K, rad
/// (infinite where C((K+1)ω) does not exist yet).
fn tail_bound(constants: &LoopConstants, tilt: SinusoidalTilt, dead_band: f64, k: usize) -> f64 {
    let Some(phi0) = opening_phase(tilt.speed_amplitude(), dead_band) else {
        return 0.0;
    };
    let kf = k as f64;
    let Some(c) = loop_response::tail_constant(constants, (kf + 1.0) * tilt.frequency) else {
        return f64::INFINITY;
    };
    4.0 * tilt.amplitude * c * (phi0.sin() + phi0.cos() / (kf + 1.0))
        / (std::f64::consts::PI * tilt.frequency * kf * (kf + 1.0) * (kf + 1.0))
}

/// The tails of [α_BS, α̇_BS, α̂_BS, α_FS] after harmonic `k`, given α_BS's (module docs).
fn state_tail_bounds(
    constants: &LoopConstants,
    tilt: SinusoidalTilt,
    dead_band: f64,
    k: usize,
    sway: f64,
) -> [f64; 4] {
    let Some(phi0) = opening_phase(tilt.speed_amplitude(), dead_band) else {
        return [0.0; 4];
    };
    let kf = k as f64;
    let Some(c) = loop_response::tail_constant(constants, (kf + 1.0) * tilt.frequency) else {
        return [f64::INFINITY, f64::INFINITY, f64::INFINITY, 0.0];
    };
    let g = phi0.sin() + phi0.cos() / (kf + 1.0);
    let common = 2.0 * tilt.amplitude * g / (std::f64::consts::PI * kf * (kf + 1.0));
    [sway, c * common, common + sway, 0.0]
}

/// The smallest odd K with [`tail_bound`] ≤ [`SERIES_GAIN_TOLERANCE`]·A.
fn harmonics_needed(
    constants: &LoopConstants,
    tilt: SinusoidalTilt,
    dead_band: f64,
) -> Result<usize, PeriodicError> {
    let ok = |k: usize| {
        tail_bound(constants, tilt, dead_band, k) <= SERIES_GAIN_TOLERANCE * tilt.amplitude
    };
    let mut hi = 1usize;
    while !ok(hi) {
        if hi > MAX_HARMONICS {
            return Err(PeriodicError::Harmonics { needed: hi });
        }
        hi = 2 * hi + 1;
    }
    // ok(hi), and the bound decreases in K: bisect over the odd numbers below hi.
    let mut lo = hi / 2; // odd (or 0), not ok unless 0
    if lo == 0 {
        return Ok(hi);
    }
    while hi - lo > 2 {
        let mid = lo + (((hi - lo) / 2) & !1);
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    if hi > MAX_HARMONICS {
        return Err(PeriodicError::Harmonics { needed: hi });
    }
    Ok(hi)
}

impl HarmonicOrbit {
    /// The orbit of `model` (any τ ≥ 0) under `tilt` (module docs).
    pub fn new(model: &Model, tilt: SinusoidalTilt) -> Result<Self, PeriodicError> {
        tilt.validate()?;
        check_delayed_stable(model)?;
        let constants = LoopConstants::of(model);
        let dead_band = model.params().sensory.dead_band;
        let speed = tilt.speed_amplitude();
        let last = harmonics_needed(&constants, tilt, dead_band)?;
        let not_finite = || PeriodicError::NotFinite {
            tilt_amplitude: tilt.amplitude,
            frequency: tilt.frequency,
        };
        let mut coefficients = Vec::with_capacity(last / 2 + 1);
        for k in (1..=last).step_by(2) {
            let s = Complex::new(0.0, k as f64 * tilt.frequency);
            let response = model.state_response(s).ok_or_else(not_finite)?;
            let mut c = response.dead_band * Complex::from(dead_band_harmonic(speed, dead_band, k));
            if k == 1 {
                c += response.tilt_speed * Complex::from(speed);
            }
            coefficients.push(c);
        }
        let tail = tail_bound(&constants, tilt, dead_band, last);
        let state_tail_bounds = state_tail_bounds(&constants, tilt, dead_band, last, tail);
        let sway: Vec<Complex<f64>> = coefficients.iter().map(|c| c[0]).collect();
        let (max, min, extrema) = extrema(&sway, tilt);
        if !(max.value.is_finite() && min.value.is_finite()) {
            return Err(not_finite());
        }
        Ok(Self {
            tilt,
            delay: model.delay(),
            coefficients,
            tail_bound: tail,
            state_tail_bounds,
            max,
            min,
            extrema,
        })
    }

    /// The tilt this orbit answers.
    pub fn tilt(&self) -> SinusoidalTilt {
        self.tilt
    }

    /// τ of the model, s.
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// K, the highest (odd) harmonic summed.
    pub fn harmonics(&self) -> usize {
        2 * self.coefficients.len() - 1
    }

    /// The complex amplitudes C_k of the state for k = 1, 3, ..., K:
    /// x(t) = Re Σ C_k e^{ikωt}.
    pub fn coefficients(&self) -> &[Vector4<Complex<f64>>] {
        &self.coefficients
    }

    /// The bound on sup_t |α_BS(t) − α_BS,K(t)| in rad (module docs); at most
    /// [`SERIES_GAIN_TOLERANCE`]·A.
    pub fn tail_bound(&self) -> f64 {
        self.tail_bound
    }

    /// Bounds on sup_t |x_j(t) − x_j,K(t)| for the four states [α_BS, α̇_BS, α̂_BS, α_FS]
    /// (rad, rad/s, rad, rad): the truncation error of [`HarmonicOrbit::state`], rounding
    /// aside (module docs). The first is [`HarmonicOrbit::tail_bound`]; the last is 0.
    pub fn state_tail_bounds(&self) -> [f64; 4] {
        self.state_tail_bounds
    }

    /// The truncated series' state at time t (s) on the orbit.
    pub fn state(&self, time: f64) -> Vector4<f64> {
        let phase = (self.tilt.frequency * time) % std::f64::consts::TAU;
        let step = Complex::from_polar(1.0, 2.0 * phase);
        let mut rotation = Complex::from_polar(1.0, phase);
        let mut x = Vector4::zeros();
        for c in &self.coefficients {
            x += c.map(|v| (v * rotation).re);
            rotation *= step;
        }
        x
    }

    /// The largest α_BS on the orbit.
    pub fn sway_max(&self) -> Extremum {
        self.max
    }

    /// The smallest α_BS on the orbit.
    pub fn sway_min(&self) -> Extremum {
        self.min
    }

    /// The number of zeros of α̇_BS found in one period.
    pub fn extrema_count(&self) -> usize {
        self.extrema
    }

    /// max α_BS − min α_BS, rad.
    pub fn sway_peak_to_peak(&self) -> f64 {
        self.max.value - self.min.value
    }

    /// The gain (max α_BS − min α_BS) / (2A).
    pub fn gain(&self) -> f64 {
        self.sway_peak_to_peak() / (2.0 * self.tilt.amplitude)
    }
}

/// Re Σ (ikω)^order c_k e^{ikωt} over the odd k of `sway`.
fn series_at(sway: &[Complex<f64>], frequency: f64, time: f64, order: u32) -> f64 {
    let phase = (frequency * time) % std::f64::consts::TAU;
    let step = Complex::from_polar(1.0, 2.0 * phase);
    let mut rotation = Complex::from_polar(1.0, phase);
    let mut sum = 0.0;
    for (i, c) in sway.iter().enumerate() {
        let k = (2 * i + 1) as f64;
        let factor = Complex::new(0.0, k * frequency).powu(order);
        sum += (factor * c * rotation).re;
        rotation *= step;
    }
    sum
}

/// The extrema of α_BS,K over one period: grid by inverse FFT, each sign change of α̇_BS,K
/// refined by safeguarded Newton (module docs).
fn extrema(sway: &[Complex<f64>], tilt: SinusoidalTilt) -> (Extremum, Extremum, usize) {
    let last = 2 * sway.len() - 1;
    let grid = (4 * (last + 1)).next_power_of_two().max(MIN_GRID);
    let period = tilt.period();
    let w = tilt.frequency;
    let fft = FftPlanner::new().plan_fft_inverse(grid);
    let sampled = |order: u32| {
        let mut buffer = vec![Complex::new(0.0, 0.0); grid];
        for (i, c) in sway.iter().enumerate() {
            let k = 2 * i + 1;
            buffer[k] = Complex::new(0.0, k as f64 * w).powu(order) * c;
        }
        fft.process(&mut buffer);
        buffer.into_iter().map(|v| v.re).collect::<Vec<f64>>()
    };
    let values = sampled(0);
    let rates = sampled(1);
    let dt = period / grid as f64;
    let mut max = Extremum {
        time: 0.0,
        value: f64::NEG_INFINITY,
    };
    let mut min = Extremum {
        time: 0.0,
        value: f64::INFINITY,
    };
    let mut consider = |e: Extremum| {
        if e.value > max.value {
            max = e;
        }
        if e.value < min.value {
            min = e;
        }
    };
    for (j, &v) in values.iter().enumerate() {
        consider(Extremum {
            time: j as f64 * dt,
            value: v,
        });
    }
    let mut count = 0;
    for j in 0..grid {
        let (a, b) = (rates[j], rates[(j + 1) % grid]);
        if a == 0.0 {
            count += 1;
            continue;
        }
        if a.signum() == b.signum() || b == 0.0 {
            continue;
        }
        let t0 = j as f64 * dt;
        let root = newton_in_bracket(
            |t| (series_at(sway, w, t, 1), series_at(sway, w, t, 2)),
            t0,
            t0 + dt,
            a,
        );
        count += 1;
        consider(Extremum {
            time: root % period,
            value: series_at(sway, w, root, 0),
        });
    }
    (max, min, count)
}

/// The root of f in (lo, hi), f(lo) = `at_lo` and f(hi) of opposite signs, by Newton's method
/// with a bisection step whenever Newton would leave the bracket.
fn newton_in_bracket<F>(f: F, mut lo: f64, mut hi: f64, at_lo: f64) -> f64
where
    F: Fn(f64) -> (f64, f64),
{
    let lo_sign = at_lo.signum();
    let mut t = 0.5 * (lo + hi);
    for _ in 0..100 {
        let (value, slope) = f(t);
        if value == 0.0 {
            return t;
        }
        if value.signum() == lo_sign {
            lo = t;
        } else {
            hi = t;
        }
        let newton = t - value / slope;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - t).abs() <= 2.0 * f64::EPSILON * t.abs().max(hi - lo)
            || hi - lo <= f64::EPSILON * hi.abs()
        {
            return next;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_in_bracket_finds_a_known_root() {
        let root = newton_in_bracket(|t: f64| (t.cos(), -t.sin()), 1.0, 2.0, 1f64.cos());
        assert!((root - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    /// The chosen K is the smallest odd number meeting the tolerance.
    #[test]
    fn harmonics_needed_is_minimal() {
        let model = Model::new(dec_model::Params::human().with_delay(0.1).unwrap()).unwrap();
        let constants = LoopConstants::of(&model);
        let theta = model.params().sensory.dead_band;
        for (a, w) in [(0.01, 10.0), (1.0, 1.0), (1e-3, 3.0)] {
            let tilt = SinusoidalTilt {
                amplitude: a,
                frequency: w,
            };
            let k = harmonics_needed(&constants, tilt, theta).unwrap();
            assert_eq!(k % 2, 1);
            assert!(tail_bound(&constants, tilt, theta, k) <= SERIES_GAIN_TOLERANCE * a);
            if k > 1 {
                assert!(tail_bound(&constants, tilt, theta, k - 2) > SERIES_GAIN_TOLERANCE * a);
            }
        }
    }
}
