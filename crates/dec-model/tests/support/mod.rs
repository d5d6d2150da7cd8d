//! Strategies shared by the dec-model property tests.

use dec_model::{GravityCompensation, Params};
use nalgebra::Vector4;
use proptest::prelude::*;

/// Valid parameter sets over wide physical ranges, with K_G given either as a gain or as
/// a fraction of m g h, and the feedback delay τ (s) drawn from `delay`.
pub fn params_strategy(delay: impl Strategy<Value = f64>) -> impl Strategy<Value = Params> {
    (
        (1.0..200.0f64, 0.3..2.5f64, 1.0..300.0f64, 1.0..25.0f64),
        (-500.0..500.0f64, -200.0..200.0f64),
        (prop::bool::ANY, -2.0..2.0f64),
        (0.0..1.0f64, 0.0..0.1f64),
        (-5000.0..5000.0f64, -3000.0..3000.0f64, delay),
    )
        .prop_map(
            |((m, h, j, g), (kpp, kdp), (as_gain, kg), (cl, th), (kpa, kda, tau))| {
                let mut p = Params::human();
                p.body.mass = m;
                p.body.com_height = h;
                p.body.inertia = j;
                p.body.gravity = g;
                p.passive.stiffness = kpp;
                p.passive.damping = kdp;
                p.gravity_compensation = if as_gain {
                    GravityCompensation {
                        gain: Some(kg * 1000.0),
                        fraction: None,
                    }
                } else {
                    GravityCompensation {
                        gain: None,
                        fraction: Some(kg),
                    }
                };
                p.sensory.leak_rate = cl;
                p.sensory.dead_band = th;
                p.controller.kp = kpa;
                p.controller.kd = kda;
                p.controller.delay = tau;
                p
            },
        )
}

/// Reduced states with every entry in [-1, 1).
pub fn state_strategy() -> impl Strategy<Value = Vector4<f64>> {
    prop::array::uniform4(-1.0..1.0f64).prop_map(Vector4::from)
}
