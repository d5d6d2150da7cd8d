//! Whether the linear delayed loop is asymptotically stable, by the argument principle on
//! the imaginary axis (Stépán's formula: G. Stépán, "Retarded Dynamical Systems: Stability
//! and Characteristic Functions", Longman 1989, Thm 2.19): the second-order retarded
//! quasi-polynomial q has N = 1 − Δ/π roots in the open right half-plane, Δ the change of
//! arg q(iω) for ω from 0 to ∞.
//!
//! Here Δ is tracked in floating point: arg q(iω) is unwrapped over a grid on [0, ω̄] fine
//! enough that e^{−iωτ} turns by at most 1/64 rad per step; past
//! ω̄ = (|K_d^a| + √(K_d^a² + 4 J_B (|m g h + K_p^p| + |K_p^a − K_G|))) / (2 J_B) the real part
//! of q(iω) is negative, so q(iω) stays in the left half-plane and its argument tends to
//! the π nearest to the tracked one. This is a guard of dec-sim's own (dec-sim does not
//! depend on dec-stability); `dec sweep` decides the verdict first with dec-stability's
//! certified count, and a count that does not come out an integer, or a sample of q within
//! rounding of zero, is reported as undecided rather than guessed.

use nalgebra::Complex;

use super::loop_response::LoopConstants;

/// Fewest grid points on [0, ω̄].
const MIN_SAMPLES: f64 = 4096.0;
/// Most grid points on [0, ω̄] (a very long delay with stiff gains); past it: undecided.
const MAX_SAMPLES: f64 = 4_000_000.0;

/// The outcome of the count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopStability {
    /// Every root of q has negative real part.
    Stable,
    /// This many roots of q lie in the open right half-plane.
    Unstable(u32),
    /// A root lies on or within rounding of the imaginary axis, or the count is out of range.
    Undecided,
}

/// The number of roots of q in the open right half-plane (module docs).
pub fn loop_stability(constants: &LoopConstants) -> LoopStability {
    let j = constants.inertia;
    let da = constants.active_damping.abs();
    let stiff = constants.undelayed_stiffness.abs() + constants.delayed_stiffness.abs();
    let top = (da + (da * da + 4.0 * j * stiff).sqrt()) / (2.0 * j) * (1.0 + 1e-9) + 1e-300;
    let samples = (top * constants.delay * 64.0).max(MIN_SAMPLES);
    if !(top.is_finite() && samples <= MAX_SAMPLES) {
        return LoopStability::Undecided;
    }
    let n = samples.ceil() as usize;
    let scale = |w: f64| {
        j * w * w + constants.passive_damping.abs() * w + stiff + da * w + f64::MIN_POSITIVE
    };
    let mut previous = constants.q(Complex::new(0.0, 0.0));
    if previous.norm() <= 1e-12 * scale(0.0) {
        return LoopStability::Undecided;
    }
    let start = previous.arg();
    let mut phase = start;
    for i in 1..=n {
        let w = top * i as f64 / n as f64;
        let value = constants.q(Complex::new(0.0, w));
        if value.norm() <= 1e-12 * scale(w) {
            return LoopStability::Undecided;
        }
        // The turn from the previous sample, in (−π, π].
        phase += (value / previous).arg();
        previous = value;
    }
    // Re q(iω) < 0 beyond ω̄: the argument ends at the π nearest to the tracked phase.
    let end = std::f64::consts::PI
        + std::f64::consts::TAU * ((phase - std::f64::consts::PI) / std::f64::consts::TAU).round();
    let count = 1.0 - (end - start) / std::f64::consts::PI;
    let rounded = count.round();
    if (count - rounded).abs() > 1e-6 || rounded < 0.0 {
        return LoopStability::Undecided;
    }
    match rounded as u32 {
        0 => LoopStability::Stable,
        m => LoopStability::Unstable(m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::{Model, Params};

    /// The human preset's delay margin is 0.108237 s (docs/delay.md, from dec-stability's
    /// crossing analysis, an independent route): stable below it, two roots right of the
    /// axis above it; at τ = 0 the verdict is the Routh–Hurwitz one of the quadratic.
    #[test]
    fn the_human_preset_loses_stability_at_its_delay_margin() {
        let at = |tau: f64| {
            let model = Model::new(Params::human().with_delay(tau).unwrap()).unwrap();
            loop_stability(&LoopConstants::of(&model))
        };
        for tau in [0.0, 0.01, 0.1, 0.108] {
            assert_eq!(at(tau), LoopStability::Stable, "tau = {tau}");
        }
        for tau in [0.109, 0.15, 0.3] {
            assert_eq!(at(tau), LoopStability::Unstable(2), "tau = {tau}");
        }
        let mut p = Params::human();
        p.controller.kp = 100.0; // below the gravity torque: one real root right of 0
        let model = Model::new(p).unwrap();
        assert_eq!(
            loop_stability(&LoopConstants::of(&model)),
            LoopStability::Unstable(1)
        );
    }
}
