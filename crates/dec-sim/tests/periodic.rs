//! The periodic steady state and the sweep against independent computations:
//! - reference values (from an independent computation outside this repository, printed to 6 decimals);
//! - a fixed point and gain built only from the component-equation GL3 reference
//!   (tests/reference/mod.rs: no A, no e^{At}, no propagator), with extrema by bisection;
//! - long plain runs: one starting on the orbit (must stay on it), one from rest (must
//!   converge to it at the slowest mode's rate);
//! - θ = 0 against the frequency response |H(jω)| from A by a complex solve, and the
//!   plateau (|u| inside the dead band) against the N = 0 response;
//! - laws: homogeneity at θ = 0, and the scaling ρ_{kθ}(k u) = k ρ_θ(u) of the dead band.

mod reference;

use dec_model::{Model, Params};
use dec_sim::{
    describing_function_gain, linear_gain, sweep, sweep_point, tilt_to_sway_response, Input,
    PeriodicOrbit, Propagator, Simulation, SinusoidalTilt, SweepMethod,
};
use nalgebra::{Matrix3, Vector3, Vector4};
use proptest::prelude::*;
use reference::Reference;

const W: f64 = 10.0;

fn tilt(amplitude: f64, frequency: f64) -> SinusoidalTilt {
    SinusoidalTilt {
        amplitude,
        frequency,
    }
}

fn model_with_dead_band(dead_band: f64) -> Model {
    let mut p = Params::human();
    p.sensory.dead_band = dead_band;
    Model::new(p).expect("valid parameters")
}

/// The reference gains (human preset, fraction 0.8, ω = 10 rad/s), printed to six
/// decimal places. Six decimals is their resolution, so the check is that our value rounds
/// to the printed one: |gain - reference| <= 0.5e-6. (For 0.010532 a relative 1e-6 would
/// be 1e-8, finer than the printed digits; the full-precision check is against the
/// independent GL3 construction below, to 1e-9 relative.)
#[test]
fn independent_reference_values() {
    let model = Model::human();
    let cases = [
        (1e-4, 0.837327),
        (1e-3, 0.282792),
        (1e-2, 0.010532),
        (1e-1, 0.033461),
        (1.0, 0.036130),
    ];
    let amplitudes: Vec<f64> = cases.iter().map(|c| c.0).collect();
    let result = sweep(&model, W, &amplitudes, SweepMethod::Periodic).expect("stable");
    for (point, (a, expected)) in result.points.iter().zip(cases) {
        assert_eq!(point.tilt_amplitude, a);
        assert!(
            (point.gain - expected).abs() <= 0.5e-6,
            "A = {a}: gain {} vs reference {expected}",
            point.gain
        );
    }
    let linear = PeriodicOrbit::new(&model_with_dead_band(0.0), tilt(0.1, W)).expect("stable");
    assert!(
        (linear.gain() - 0.036429).abs() <= 0.5e-6,
        "{}",
        linear.gain()
    );
}

/// The fixed point and the gain from the component-equation reference alone: q and the
/// columns of Φ₃₃ by GL3 runs over one period (restarted at the dead-band crossings), z₀
/// by an LU solve, the extrema of α_BS by bisection on α̇_BS between reference steps.
fn reference_orbit(model: &Model, tilt: SinusoidalTilt) -> (Vector3<f64>, f64) {
    let period = tilt.period();
    let input = tilt.input();
    let forced = Reference::new(model, &input).advance(0.0, &Vector4::zeros(), period, 4000);
    let zero = Input::Zero {};
    let free = Reference::new(model, &zero);
    let mut phi = Matrix3::zeros();
    for j in 0..3 {
        let end = free.advance(0.0, &Vector4::ith(j, 1.0), period, 4000);
        phi.set_column(j, &end.fixed_rows::<3>(0));
    }
    let z0 = (Matrix3::identity() - phi)
        .lu()
        .solve(&forced.fixed_rows::<3>(0).into_owned())
        .expect("regular");
    let reference = Reference::new(model, &input);
    let steps = 1500;
    let dt = period / steps as f64;
    let states = reference.run(&Vector4::new(z0[0], z0[1], z0[2], 0.0), dt, steps, 2);
    let (mut max, mut min) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..steps {
        let (a, b) = (states[k][1], states[k + 1][1]);
        if a.signum() == b.signum() {
            continue;
        }
        let t0 = k as f64 * dt;
        let (mut lo, mut hi) = (0.0, dt);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let x = reference.advance(t0, &states[k], t0 + mid, 2);
            if x[1].signum() == a.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let x = reference.advance(t0, &states[k], t0 + 0.5 * (lo + hi), 2);
        max = max.max(x[0]);
        min = min.min(x[0]);
    }
    (z0, (max - min) / (2.0 * tilt.amplitude))
}

#[test]
fn orbit_matches_the_component_equation_reference() {
    let model = Model::human();
    for a in [1e-4, 1e-3, 3e-3, 1e-2, 1e-1, 1.0] {
        let orbit = PeriodicOrbit::new(&model, tilt(a, W)).expect("stable");
        let (z0, gain) = reference_orbit(&model, tilt(a, W));
        let start = orbit.initial_state();
        // Both computations round relative to the size of the states they integrate (z0
        // itself can be small where the orbit passes near 0 at t = 0), and the solve of
        // (I - Φ₃₃) z0 = q amplifies errors in q by ||(I - Φ₃₃)⁻¹|| ≈ 1/(1 - e^{-c_L T})
        // ≈ 128: thousands of steps of rounding (~1e-14 of the state) become ~1e-12.
        let scale = orbit.states().iter().map(|x| x.amax()).fold(0.0, f64::max);
        let error = (start.fixed_rows::<3>(0) - z0).amax();
        assert!(
            error <= 1e-10 * scale,
            "A = {a}: z0 error {error:e} (state size {scale:e})"
        );
        assert_eq!(start[3], 0.0);
        let relative = (orbit.gain() - gain).abs() / gain;
        assert!(
            relative <= 1e-9,
            "A = {a}: gain {} vs {gain} ({relative:e})",
            orbit.gain()
        );
        assert!(
            orbit.closure_error() <= 1e-14,
            "{:e}",
            orbit.closure_error()
        );
    }
}

/// A plain run started on the orbit stays on it, period after period (200 periods).
#[test]
fn long_run_started_on_the_orbit_stays_on_it() {
    let model = Model::human();
    for a in [1e-3, 1e-2, 1.0] {
        let orbit = PeriodicOrbit::new(&model, tilt(a, W)).expect("stable");
        let steps_per_period = orbit.states().len() as u64 - 1;
        let propagator = Propagator::new(&model, orbit.dt()).expect("valid dt");
        let input = tilt(a, W).input();
        let periods = 200;
        let run = Simulation::new(
            &propagator,
            &input,
            orbit.initial_state(),
            0.0,
            periods * steps_per_period,
        )
        .expect("valid run");
        // Rounding is relative to the size of the state, whose largest entry is x2 or x4;
        // 1e5 steps of it, remembered by the slow mode for ~80 s, reach ~1e-12. An error
        // in z0 would not fade: after 200 periods (126 s) e^{-c_L t} keeps a fifth of it.
        let scale = orbit.states().iter().map(|x| x.amax()).fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for (k, row) in run.enumerate() {
            let on_orbit = orbit.states()[k % steps_per_period as usize];
            worst = worst.max((row.state - on_orbit).amax());
        }
        assert!(
            worst <= 1e-11 * scale,
            "A = {a}: drift {worst:e} (state size {scale:e})"
        );
    }
}

/// A plain run from rest converges to the orbit, with the error falling at the rate of the
/// slowest mode (-c_L for the human preset; the other two, -0.84 and -12.6 1/s, are gone
/// after a minute): between 300 s and 600 s it shrinks by e^{-c_L · 300 s} = 0.0235, and
/// after 1,500 s it is below 1e-8 of the orbit's size. (The ratio is not checked out to
/// 1,500 s: there the transient, ~1e-12, meets the run's own rounding floor.)
#[test]
fn long_run_from_rest_converges_to_the_orbit() {
    let model = Model::human();
    let a = 1e-2;
    let orbit = PeriodicOrbit::new(&model, tilt(a, W)).expect("stable");
    let steps_per_period = 128u64;
    let period = tilt(a, W).period();
    let propagator = Propagator::new(&model, period / steps_per_period as f64).expect("valid dt");
    let input = tilt(a, W).input();
    let periods_at = |t: f64| (t / period).round() as u64;
    let checkpoints = [periods_at(300.0), periods_at(600.0)];
    let periods_late = periods_at(1500.0);
    let mut run = Simulation::new(
        &propagator,
        &input,
        Vector4::zeros(),
        0.0,
        periods_late * steps_per_period,
    )
    .expect("valid run");
    let start = orbit.initial_state();
    let mut errors = Vec::new();
    for (k, row) in run.by_ref().enumerate() {
        if checkpoints
            .iter()
            .any(|&p| k as u64 == p * steps_per_period)
        {
            errors.push((row.state - start).amax());
        }
    }
    let late = (run.state() - start).amax();
    let size = orbit.states().iter().map(|x| x.amax()).fold(0.0, f64::max);
    assert!(
        late <= 1e-8 * size,
        "error after 1500 s: {late:e} (orbit size {size:e})"
    );
    let c_l = model.params().sensory.leak_rate;
    let elapsed = (checkpoints[1] - checkpoints[0]) as f64 * period;
    let expected_ratio = (-c_l * elapsed).exp();
    let ratio = errors[1] / errors[0];
    assert!(
        (ratio / expected_ratio - 1.0).abs() < 0.01,
        "decay ratio {ratio:e} ({errors:?}), slowest mode predicts {expected_ratio:e}"
    );
}

/// θ = 0: the system is linear, so the orbit is the sinusoidal response and the gain is
/// |H(jω)| from the complex solve with A, at every frequency and amplitude.
#[test]
fn linear_model_gain_is_the_frequency_response() {
    let model = model_with_dead_band(0.0);
    for w in [0.3, 1.0, 2.0, 4.0, 10.0, 30.0, 100.0] {
        let expected = linear_gain(&model, w);
        let orbit = PeriodicOrbit::new(&model, tilt(0.05, w)).expect("stable");
        let relative = (orbit.gain() - expected).abs() / expected;
        assert!(
            relative <= 1e-10,
            "ω = {w}: {} vs |H| = {expected} ({relative:e})",
            orbit.gain()
        );
        // The describing function is exactly 1 without dead band.
        assert_eq!(describing_function_gain(&model, 0.05, w), expected);
    }
}

/// The plateau: while A ω <= θ the tilt speed never leaves the dead band, the estimate
/// α̂_FS stays zero and the system is linear with N = 0; the exact gain is |H_0(jω)| and
/// so is the describing-function gain.
#[test]
fn plateau_gain_is_the_uncompensated_response() {
    let model = Model::human();
    let theta = model.params().sensory.dead_band;
    let plateau = tilt_to_sway_response(&model, W, 0.0).norm();
    for a in [1e-6, 1e-5, 1e-4, 0.99 * theta / W] {
        let point = sweep_point(&model, W, a, SweepMethod::Periodic).expect("stable");
        let relative = (point.gain - plateau).abs() / plateau;
        assert!(relative <= 1e-10, "A = {a}: {} vs {plateau}", point.gain);
        assert_eq!(point.describing_function, 0.0);
        assert_eq!(point.gain_describing_function, plateau);
    }
}

/// The plain-simulation method (settling rule, parabolic peaks) agrees with the exact one.
#[test]
fn simulate_method_agrees_with_periodic_method() {
    let model = Model::human();
    for a in [3e-3, 1e-2] {
        let exact = sweep_point(&model, W, a, SweepMethod::Periodic).expect("stable");
        let simulated = sweep_point(&model, W, a, SweepMethod::Simulate).expect("stable");
        let relative = (simulated.gain - exact.gain).abs() / exact.gain;
        assert!(
            relative <= 1e-6,
            "A = {a}: {} vs {} ({relative:e})",
            simulated.gain,
            exact.gain
        );
        assert_eq!(
            simulated.gain_describing_function,
            exact.gain_describing_function
        );
    }
}

/// The gain does not depend on the grid that brackets the extrema.
#[test]
fn gain_does_not_depend_on_the_grid() {
    let model = Model::human();
    for a in [1e-3, 1e-2, 0.3] {
        let coarse = PeriodicOrbit::with_steps(&model, tilt(a, W), 64).expect("stable");
        let fine = PeriodicOrbit::with_steps(&model, tilt(a, W), 4096).expect("stable");
        let relative = (coarse.gain() - fine.gain()).abs() / fine.gain();
        assert!(relative <= 1e-11, "A = {a}: {relative:e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Homogeneity at θ = 0: the gain is the same for every amplitude.
    #[test]
    fn linear_gain_is_independent_of_amplitude(log_a in -6.0f64..1.0, w in 0.5f64..40.0) {
        let model = model_with_dead_band(0.0);
        let gain = PeriodicOrbit::new(&model, tilt(10f64.powf(log_a), w)).expect("stable").gain();
        let expected = linear_gain(&model, w);
        prop_assert!((gain - expected).abs() <= 1e-9 * expected);
    }

    /// ρ_{kθ}(k u) = k ρ_θ(u), so scaling θ and A by the same k scales the whole orbit by
    /// k and leaves the gain unchanged: the curve depends on A only through A ω / θ.
    #[test]
    fn gain_depends_on_amplitude_over_dead_band(log_a in -4.0f64..0.0, log_k in -1.0f64..1.0) {
        let k = 10f64.powf(log_k);
        let a = 10f64.powf(log_a);
        let base = PeriodicOrbit::new(&Model::human(), tilt(a, W)).expect("stable").gain();
        let theta = Model::human().params().sensory.dead_band;
        let scaled = PeriodicOrbit::new(&model_with_dead_band(k * theta), tilt(k * a, W))
            .expect("stable")
            .gain();
        prop_assert!((scaled - base).abs() <= 1e-9 * base, "{} vs {}", scaled, base);
    }
}
