//! Past the delay margin the free response grows at the rate of the rightmost root of the
//! characteristic function q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ}(K_p^a − K_G + K_d^a λ)
//! (`docs/derivation.md` §9), found here by Newton's method from the crossing frequency
//! iω_c of the human preset's margin (τ_c = 0.108237 s, ω_c = 12.4454 rad/s).

use dec_model::{Model, Params};
use dec_sim::{DelayedPropagator, DelayedSimulation, Input, Scenario};
use nalgebra::Complex;

/// q(λ) and q'(λ) for the model's parameters.
fn characteristic(model: &Model, lambda: Complex<f64>) -> (Complex<f64>, Complex<f64>) {
    let p = model.params();
    let j = p.body.inertia;
    let kdp = p.passive.damping;
    let stiffness = p.body.mass * p.body.gravity * p.body.com_height + p.passive.stiffness;
    let proportional = p.controller.kp - model.gravity_compensation_gain();
    let kda = p.controller.kd;
    let tau = p.controller.delay;
    let e = (-lambda * tau).exp();
    let active = proportional + lambda * kda;
    let q = lambda * lambda * j - lambda * kdp - stiffness - e * active;
    let dq = lambda * (2.0 * j) - kdp + e * active * tau - e * kda;
    (q, dq)
}

fn newton(model: &Model, start: Complex<f64>) -> Complex<f64> {
    let mut lambda = start;
    for _ in 0..100 {
        let (q, dq) = characteristic(model, lambda);
        let step = q / dq;
        lambda -= step;
        if step.norm() < 1e-14 * lambda.norm() {
            break;
        }
    }
    lambda
}

/// Local maxima of α_BS, each refined by the parabola through it and its neighbours.
fn peaks(times: &[f64], sway: &[f64]) -> Vec<(f64, f64)> {
    let dt = times[1] - times[0];
    (1..sway.len() - 1)
        .filter(|&k| sway[k] > sway[k - 1] && sway[k] >= sway[k + 1])
        .map(|k| {
            let (l, c, r) = (sway[k - 1], sway[k], sway[k + 1]);
            let offset = 0.5 * (l - r) / (l - 2.0 * c + r);
            (times[k] + offset * dt, c - 0.25 * (l - r) * offset)
        })
        .collect()
}

#[test]
fn free_response_past_the_margin_grows_at_the_rightmost_root() {
    // The margin itself: q(iω_c) ≈ 0 at τ_c.
    let at_margin = Model::new(Params::human().with_delay(0.108237).unwrap()).unwrap();
    let root = newton(&at_margin, Complex::new(0.0, 12.4454));
    assert!(
        root.re.abs() < 1e-4 && (root.im - 12.4454).abs() < 1e-3,
        "{root}"
    );

    let model = Model::new(Params::human().with_delay(0.115).unwrap()).unwrap();
    let lambda = newton(&model, Complex::new(0.0, 12.4454));
    assert!(characteristic(&model, lambda).0.norm() < 1e-9);
    assert!(
        lambda.re > 0.0,
        "past the margin the root is unstable: {lambda}"
    );
    // Condition 1 keeps α̂_FS = x3 − x1 + x4 = 0, so only the roots of q are excited.
    let scenario = Scenario::condition1();
    let propagator = DelayedPropagator::new(&model, 0.001).unwrap();
    let rows: Vec<_> = DelayedSimulation::new(
        &propagator,
        &Input::Zero {},
        scenario.initial_state(),
        0.0,
        30_000,
    )
    .unwrap()
    .collect();
    let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let sway: Vec<f64> = rows.iter().map(|r| r.state[0]).collect();
    let late: Vec<_> = peaks(&times, &sway)
        .into_iter()
        .filter(|p| p.0 > 10.0)
        .collect();
    assert!(late.len() > 20);
    // Least-squares slope of ln(peak) against time, and the mean period.
    let n = late.len() as f64;
    let (st, sy) = late
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1.ln()));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = late.iter().fold((0.0, 0.0), |a, p| {
        (
            a.0 + (p.0 - mt) * (p.1.ln() - my),
            a.1 + (p.0 - mt) * (p.0 - mt),
        )
    });
    let rate = num / den;
    let period = (late[late.len() - 1].0 - late[0].0) / (n - 1.0);
    let frequency = std::f64::consts::TAU / period;
    eprintln!(
        "tau = 0.115: rightmost root {:.6}{:+.6}i; measured growth {rate:.6} 1/s at {frequency:.6} rad/s",
        lambda.re, lambda.im
    );
    assert!(
        (rate / lambda.re - 1.0).abs() < 1e-3,
        "{rate} vs {}",
        lambda.re
    );
    assert!(
        (frequency / lambda.im - 1.0).abs() < 1e-4,
        "{frequency} vs {}",
        lambda.im
    );
    // Just below the margin the same response decays.
    let stable = Model::new(Params::human().with_delay(0.1).unwrap()).unwrap();
    assert!(newton(&stable, Complex::new(0.0, 12.4454)).re < 0.0);
}
