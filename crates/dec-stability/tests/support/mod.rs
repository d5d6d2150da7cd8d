//! The component relations of `dec_model::components` typed in rationals, and the
//! matrix A they define, for the exact-arithmetic tests.
#![allow(dead_code)]
// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use dec_model::Params;
use num_rational::BigRational;
use num_traits::{One, Zero};

pub type Q = BigRational;

pub fn q(v: f64) -> Q {
    Q::from_float(v).expect("finite")
}

/// The component relations of `components::signals` in rationals, at u = 0 (so the dead
/// band ρ(0) = 0), returning d/dt [α_BS, α̇_BS, α̂_BS, α_FS] for the reduced state `x`.
pub fn derivative(p: &Params, x: &[Q; 4]) -> [Q; 4] {
    let mgh = q(p.body.mass) * q(p.body.gravity) * q(p.body.com_height);
    let k_g = match (p.gravity_compensation.gain, p.gravity_compensation.fraction) {
        (Some(g), None) => q(g),
        (None, Some(f)) => q(f) * &mgh,
        _ => unreachable!("validated"),
    };
    let (body_sway, body_sway_rate, platform_tilt) = (&x[0], &x[1], &x[3]);
    // α̂_FS = α̂_BS - α̌_BF, α_BF = α_BS - α_FS.
    let ankle_angle = body_sway - platform_tilt;
    let tilt_estimate = &x[2] - &ankle_angle;
    let tilt_speed = Q::zero();
    let ankle_angle_rate = body_sway_rate - &tilt_speed;
    let tilt_estimate_rate = Q::zero() - q(p.sensory.leak_rate) * &tilt_estimate;
    let body_sway_estimate = &tilt_estimate + &ankle_angle;
    let body_sway_estimate_rate = &tilt_estimate_rate + &ankle_angle_rate;
    let gravity_torque = &mgh * body_sway;
    let passive_torque =
        q(p.passive.stiffness) * &ankle_angle + q(p.passive.damping) * &ankle_angle_rate;
    let compensation = &k_g * body_sway;
    let servo =
        q(p.controller.kp) * &body_sway_estimate + q(p.controller.kd) * &body_sway_estimate_rate;
    let ankle_torque = servo - compensation;
    let acceleration = (ankle_torque + passive_torque + gravity_torque) / q(p.body.inertia);
    [
        body_sway_rate.clone(),
        acceleration,
        body_sway_estimate_rate,
        tilt_speed,
    ]
}

/// A, column j = the derivative at e_j (the relations are linear and homogeneous at u = 0).
pub fn exact_a(p: &Params) -> [[Q; 4]; 4] {
    let mut a: [[Q; 4]; 4] = Default::default();
    for j in 0..4 {
        let e: [Q; 4] = std::array::from_fn(|k| if k == j { Q::one() } else { Q::zero() });
        let column = derivative(p, &e);
        for (i, value) in column.into_iter().enumerate() {
            a[i][j] = value;
        }
    }
    a
}
