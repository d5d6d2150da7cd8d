//! The setup shared by the noise study, the synthetic FRF writer and the fit benchmark:
//! the simulating parameters, the stimulus, the amplitudes and the six free parameters.

use dec_fit::{Parameter, PrtsSequence, PrtsShape};
use dec_model::Params;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The human preset with τ = 0.15 s and c_L = 0.3 /s.
pub fn truth() -> Params {
    let mut truth = Params::human();
    truth.controller.delay = 0.15;
    truth.sensory.leak_rate = 0.3;
    truth
}

/// prts80 at Δ = 0.25 s (20 s cycle).
pub const SHAPE: PrtsShape = PrtsShape {
    sequence: PrtsSequence::Prts80,
    state_duration: 0.25,
};

/// Peak-to-peak amplitudes in rad from a comma-separated list of degrees (default
/// 0.5,1,2,4,8).
pub fn amplitudes(degrees: Option<String>) -> Vec<f64> {
    degrees
        .map(|s| s.split(',').filter_map(|d| d.parse::<f64>().ok()).collect())
        .unwrap_or_else(|| vec![0.5, 1.0, 2.0, 4.0, 8.0])
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect()
}

/// kp, kd, delay, dead_band, leak_rate, fraction.
#[allow(dead_code)] // the synthetic FRF writer fits nothing
pub const FREE: [Parameter; 6] = [
    Parameter::Kp,
    Parameter::Kd,
    Parameter::Delay,
    Parameter::DeadBand,
    Parameter::LeakRate,
    Parameter::Fraction,
];

/// `truth` with each of `free` drawn uniformly within its default bounds (ChaCha8 seeded
/// with `seed`): a start that knows nothing of the truth.
#[allow(dead_code)] // the synthetic FRF writer fits nothing
pub fn random_start(truth: &Params, free: &[Parameter], seed: u64) -> Params {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut start = truth.clone();
    for &p in free {
        let [lo, hi] = p.default_bounds();
        let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        p.set(&mut start, lo + (hi - lo) * u);
    }
    start
}
