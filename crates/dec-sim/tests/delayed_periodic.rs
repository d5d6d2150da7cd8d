//! The periodic steady state with the feedback delay (the harmonic series of
//! `HarmonicOrbit`) against independent computations:
//! - the delayed time-domain propagator (method of steps, `ModelPropagator`) run for many
//!   periods from the orbit's state, its last period against the series;
//! - at τ = 0 the series against the closed-form period map of `PeriodicOrbit`, and at a
//!   tiny τ the series against that τ = 0 closed form;
//! - the refusal above the delay margin, and the delayed describing-function prediction.

use dec_model::{Model, Params};
use dec_sim::{
    describing_function_gain, linear_gain, sweep_point, HarmonicOrbit, ModelPropagator,
    PeriodicError, PeriodicOrbit, SinusoidalTilt, SweepMethod, SERIES_GAIN_TOLERANCE,
};

const W: f64 = 10.0;
const AMPLITUDES: [f64; 6] = [1e-4, 1e-3, 3e-3, 1e-2, 0.1, 1.0];

fn tilt(amplitude: f64, frequency: f64) -> SinusoidalTilt {
    SinusoidalTilt {
        amplitude,
        frequency,
    }
}

fn delayed(tau: f64) -> Model {
    Model::new(Params::human().with_delay(tau).unwrap()).unwrap()
}

/// The delayed propagator started on the series orbit, x0 = x(0), with the history
/// convention x = x0, u = 0 before t = 0. The history differs from the orbit's past, so
/// there is a transient; the estimator α̂_FS is driven by u alone and starts on the orbit,
/// so the transient lives in the roots of q only, which at τ = 0.05 s decay by a factor of
/// about 300 every 10 periods (measured: 5e-7 after 10, 2e-9 after 20, 5e-12 after 30).
/// After 39 periods it is below 1e-13, the propagator's error at T/1000 steps is at
/// rounding level (docs/simulation.md: 1e-9 over 20 s is the worst case), so over the
/// 40th period |α_BS(sim) − α_BS(series)| ≤ tail bound + 1e-12 rad, and each other state
/// within its own bound ([`HarmonicOrbit::state_tail_bounds`]). The platform tilt
/// x4 = A sin(ωt) agrees to rounding accumulated over the run (1e-12 A).
#[test]
fn delayed_propagator_converges_to_the_series_orbit() {
    let tau = 0.05;
    let model = delayed(tau);
    let tl = tilt(0.01, W);
    let orbit = HarmonicOrbit::new(&model, tl).unwrap();
    let steps_per_period = 1000;
    let periods = 40;
    let propagator = ModelPropagator::new(&model, tl.period() / steps_per_period as f64).unwrap();
    let input = tl.input();
    let run = propagator
        .simulation(
            &input,
            orbit.state(0.0),
            0.0,
            (periods * steps_per_period) as u64,
        )
        .unwrap();
    let (mut first, mut last) = (0.0f64, 0.0f64);
    let mut last_states = [0.0f64; 4];
    for (i, row) in run.enumerate() {
        let expected = orbit.state(row.t);
        let error = (row.state[0] - expected[0]).abs();
        if i < steps_per_period {
            first = first.max(error);
        }
        if i >= (periods - 1) * steps_per_period {
            last = last.max(error);
            for j in 0..4 {
                last_states[j] = last_states[j].max((row.state[j] - expected[j]).abs());
            }
        }
        assert!((row.state[3] - expected[3]).abs() < 1e-12 * tl.amplitude);
    }
    // Every state of the last period within its own tail bound (plus the same 1e-12 for the
    // propagator and the rest of the transient); the bounds are not vacuous (below 1e-4 A).
    let bounds = orbit.state_tail_bounds();
    assert_eq!(bounds[0], orbit.tail_bound());
    for j in 0..4 {
        assert!(
            bounds[j] < 1e-4 * tl.amplitude,
            "state {j}: bound {:e}",
            bounds[j]
        );
        assert!(
            last_states[j] <= bounds[j] + 1e-12,
            "state {j}: last period {:e} > {:e} + 1e-12",
            last_states[j],
            bounds[j]
        );
    }
    let tolerance = orbit.tail_bound() + 1e-12;
    assert!(
        first > 1e3 * tolerance,
        "the history convention gives a transient: {first:e}"
    );
    assert!(last <= tolerance, "last period: {last:e} > {tolerance:e}");
    // The extrema of the run's last period bracket the series' (grid samples never exceed).
    assert!(orbit.sway_max().value >= orbit.state(orbit.sway_max().time)[0] - 1e-15);
}

/// At τ = 0 the series and the closed-form period map are two exact routes to the same
/// orbit: the gains agree to the series' tolerance (1e-10) plus the period map's rounding.
/// At τ = 1e-12 s the gain moves by at most |dG/dτ|·τ (|dG/dτ| ≲ 100 s⁻¹ here, from the
/// τ = 0.05 s gains), far below the tolerance, so the series at tiny τ must also match the
/// τ = 0 closed form.
#[test]
fn series_matches_the_delay_free_closed_form_at_zero_and_tiny_delay() {
    let free = Model::human();
    for tau in [0.0, 1e-12] {
        let model = delayed(tau);
        for a in AMPLITUDES {
            let closed = PeriodicOrbit::new(&free, tilt(a, W)).unwrap();
            let series = HarmonicOrbit::new(&model, tilt(a, W)).unwrap();
            assert!(series.tail_bound() <= SERIES_GAIN_TOLERANCE * a);
            let gap = (series.gain() - closed.gain()).abs();
            assert!(
                gap <= SERIES_GAIN_TOLERANCE + 1e-12,
                "tau = {tau}, A = {a}: {} vs {} ({gap:e})",
                series.gain(),
                closed.gain()
            );
            // The orbit itself, not only its extrema, at the period map's grid points.
            let dt = closed.dt();
            for (k, x) in closed.states().iter().enumerate().step_by(37) {
                let y = series.state(k as f64 * dt);
                assert!((x[0] - y[0]).abs() <= series.tail_bound() + 1e-11 * a);
            }
        }
    }
}

/// The human preset's delay margin is 0.108237 s (dec-stability's crossing analysis,
/// docs/delay.md): the sweep point is computed just below it and refused above it.
#[test]
fn above_the_delay_margin_there_is_no_periodic_steady_state() {
    assert!(sweep_point(&delayed(0.108), W, 0.01, SweepMethod::Periodic).is_ok());
    for tau in [0.109, 0.15] {
        match sweep_point(&delayed(tau), W, 0.01, SweepMethod::Periodic) {
            Err(PeriodicError::DelayedNotStable { delay, reason }) => {
                assert_eq!(delay, tau);
                assert!(reason.contains("2 root(s)"), "{reason}");
            }
            other => panic!("tau = {tau}: {other:?}"),
        }
    }
    match sweep_point(&delayed(0.15), W, 0.01, SweepMethod::Simulate) {
        Err(PeriodicError::DelayedNotStable { delay, .. }) => assert_eq!(delay, 0.15),
        other => panic!("simulate above the margin: {other:?}"),
    }
}

/// The simulate method with the delay (a run from rest of the delayed propagator until
/// successive periods agree) against the harmonic series of `HarmonicOrbit`, two
/// independent routes, at τ = 0.1 s: the gains agree within 1e-6 (the series' tail
/// bound, the parabola's O(dt³) extrema at T/1000 and the settling tolerance are all far
/// below). The leak rate is raised to c_L = 0.3 /s so the estimator's mode (c_L = 0.0125 /s
/// in the preset: about 2 000 periods) settles in a test's time.
#[test]
fn simulated_delayed_sweep_point_matches_the_series() {
    let mut params = Params::human().with_delay(0.1).unwrap();
    params.sensory.leak_rate = 0.3;
    let model = Model::new(params).unwrap();
    for amplitude in [1e-4, 1e-3, 0.01, 0.1] {
        let started = std::time::Instant::now();
        let simulated = sweep_point(&model, W, amplitude, SweepMethod::Simulate).unwrap();
        let series = sweep_point(&model, W, amplitude, SweepMethod::Periodic).unwrap();
        let gap = (simulated.gain / series.gain - 1.0).abs();
        eprintln!(
            "A = {amplitude}: simulated gain {:.12}, series {:.12}, relative gap {gap:.2e} ({:.2?})",
            simulated.gain,
            series.gain,
            started.elapsed()
        );
        assert!(gap < 1e-6, "A = {amplitude}: {gap:e}");
        assert_eq!(
            simulated.gain_describing_function,
            series.gain_describing_function
        );
    }
}

/// With the delay the plateau (|u| inside the band, A < θ/ω) is exactly the linear
/// response with N = 0; at large amplitude the exact gain approaches |H_1(iω)| at τ as the
/// band's share 1 − N ∝ 1/A shrinks (at τ = 0.1 s the loop is near its resonance, so the
/// gap is not below 1 − N itself, but it must shrink about tenfold from A = 0.1 to 1);
/// the sweep's describing-function column is |H_N(iω)| with e^{−iωτ}.
#[test]
fn delayed_sweep_points_meet_the_linear_limits() {
    let model = delayed(0.1);
    let plateau = model.tilt_to_sway(W, 0.0).unwrap().norm();
    let p = sweep_point(&model, W, 1e-4, SweepMethod::Periodic).unwrap();
    assert!((p.gain - plateau).abs() < 1e-12, "{} vs {plateau}", p.gain);
    assert_eq!(p.gain_describing_function, plateau);
    let linear = linear_gain(&model, W);
    assert_eq!(linear, model.tilt_to_sway(W, 1.0).unwrap().norm());
    let gap = |a: f64| {
        let p = sweep_point(&model, W, a, SweepMethod::Periodic).unwrap();
        assert_eq!(
            p.gain_describing_function,
            describing_function_gain(&model, a, W)
        );
        (p.gain / linear - 1.0).abs()
    };
    let (near, far) = (gap(0.1), gap(1.0));
    assert!(far < near / 5.0 && far < 0.01, "{near:e} {far:e}");
    // The delay matters: the τ = 0.1 s gain differs from the delay-free one.
    let delay_free = sweep_point(&Model::human(), W, 1.0, SweepMethod::Periodic).unwrap();
    let p = sweep_point(&model, W, 1.0, SweepMethod::Periodic).unwrap();
    assert!(p.gain > 2.0 * delay_free.gain);
}
