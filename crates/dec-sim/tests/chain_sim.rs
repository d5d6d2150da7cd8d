//! The chain simulation (`dec_sim::chain_sim`) against two independent routes:
//! - one segment: the single link's own simulation (`ModelPropagator`, a different model and
//!   code), with and without the delay, through dead-band crossings;
//! - two segments: a classical Runge–Kutta integration of the chain's component equations
//!   (`dec_model::chain::components::state_derivative_delayed`, which knows no matrix of the
//!   linear system) at a step of 25 µs, restarted at every state event (located by bisection
//!   on the step length) and at every breakpoint the delays carry, the delayed states read
//!   from the reference's own cubic Hermite history (the method of steps on a fine mesh).

mod support;

use dec_model::chain::components::{state_derivative_delayed, ChainState, DeadBands};
use dec_model::chain::ChainParams;
use dec_model::Model;
use dec_sim::chain_sim::{chain_scenario_from_json_str, ChainSimulation};
use dec_sim::{Input, ModelPropagator};
use nalgebra::Vector4;
use proptest::prelude::*;

/// The adult body as a single link and as a one-segment chain (J_B = I_1 + m h²).
fn pair(delay: f64) -> (Model, ChainParams) {
    support::one_segment_pair(delay)
}

/// N = 1: every row equals the single link's (σ̂ = α̂_BS − α_BF = α̂_BS − α_BS + α_FS).
#[test]
fn one_segment_is_the_single_link() {
    let inputs = [
        Input::Cosine {
            amplitude: 0.05,
            frequency: 2.0,
            phase: 0.3,
            offset: 0.0,
        },
        Input::Step {
            value: 0.01,
            time: 0.1234567,
        },
        Input::Prts {
            sequence: dec_signal::prts::PrtsSequence::Prts80,
            state_duration: 0.25,
            peak_to_peak: 0.035,
        },
    ];
    let x0 = [0.02, -0.01, 0.005, 0.003];
    for delay in [0.0, 0.15] {
        let (model, chain) = pair(delay);
        for input in &inputs {
            let dt = 0.001;
            let steps = 4000;
            let prop = ModelPropagator::new(&model, dt).expect("propagator");
            let single: Vec<_> = prop
                .simulation(input, Vector4::from(x0), 0.0, steps)
                .expect("single run")
                .collect();
            let ours_x0 = vec![x0[0], x0[1], x0[2] - x0[0] + x0[3], x0[3]];
            let run = ChainSimulation::new(&chain, input, ours_x0, 0.0, dt, steps).expect("run");
            let mut worst: f64 = 0.0;
            let mut count = 0;
            for (a, b) in run.zip(&single) {
                assert!((a.t - b.t).abs() < 1e-12);
                let s = b.state;
                let want = [s[0], s[1], s[2] - s[0] + s[3], s[3]];
                for (x, y) in a.state.iter().zip(want) {
                    worst = worst.max((x - y).abs());
                }
                count += 1;
            }
            assert_eq!(count, single.len());
            eprintln!("N = 1, τ = {delay}, {input:?}: {worst:.1e}");
            assert!(worst <= 1e-12, "τ = {delay}, {input:?}: {worst:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// The independent reference for two segments.

/// A cosine tilt speed u = a cos(ω t) (a = 0: none), φ_0 = α0 + (a/ω) sin(ω t).
#[derive(Clone, Copy)]
struct Tilt {
    a: f64,
    w: f64,
    alpha0: f64,
}

impl Tilt {
    fn u(&self, t: f64) -> f64 {
        if t < 0.0 {
            0.0
        } else {
            self.a * (self.w * t).cos()
        }
    }
    fn phi0(&self, t: f64) -> f64 {
        if t < 0.0 || self.a == 0.0 {
            self.alpha0
        } else {
            self.alpha0 + self.a / self.w * (self.w * t).sin()
        }
    }
    /// The times in [0, t_end] where |u| = θ.
    fn crossings(&self, theta: f64, t_end: f64) -> Vec<f64> {
        let mut out = Vec::new();
        if self.a == 0.0 || theta >= self.a.abs() {
            return out;
        }
        let tau = std::f64::consts::TAU;
        for q in [theta / self.a, -theta / self.a] {
            let b = q.acos();
            for base in [b, tau - b] {
                let mut n = 0.0;
                loop {
                    let t = (base + n * tau) / self.w;
                    if t > t_end {
                        break;
                    }
                    out.push(t);
                    n += 1.0;
                }
            }
        }
        out
    }
}

/// (t, x, x′ to the right, x′ to the left).
type MeshPoint = (f64, Vec<f64>, Vec<f64>, Vec<f64>);

struct Reference {
    params: ChainParams,
    tilt: Tilt,
    x0: Vec<f64>,
    /// Mesh points (t, x, x′ to the right, x′ to the left), increasing.
    mesh: Vec<MeshPoint>,
    events: usize,
    /// The located events: (t, joint).
    event_times: Vec<(f64, usize)>,
}

fn state(n: usize, x: &[f64], tilt: f64, u: f64) -> ChainState {
    ChainState {
        angles: x[..n].to_vec(),
        rates: x[n..2 * n].to_vec(),
        support_estimates: x[2 * n..3 * n].to_vec(),
        platform_tilt: tilt,
        tilt_speed: u,
    }
}

impl Reference {
    /// The state, tilt and tilt speed at the past instant t, one-sided by `reference` (an
    /// instant inside the mesh interval and the input's smooth piece wanted).
    fn past(&self, t: f64, reference: f64) -> (Vec<f64>, f64, f64) {
        if reference < 0.0 {
            return (self.x0.clone(), self.tilt.alpha0, 0.0);
        }
        let i = self
            .mesh
            .partition_point(|m| m.0 < reference)
            .clamp(1, self.mesh.len() - 1);
        let (t0, x0, f0, _) = &self.mesh[i - 1];
        let (t1, x1, _, f1) = &self.mesh[i];
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        let x = (0..x0.len())
            .map(|j| h00 * x0[j] + h10 * h * f0[j] + h01 * x1[j] + h11 * h * f1[j])
            .collect();
        (x, self.tilt.phi0(t), self.tilt.u(t))
    }

    /// The component equations' derivative at t, the delayed values one-sided by
    /// `reference` (inside the step being taken).
    fn derivative(&self, t: f64, x: &[f64], reference: f64) -> Vec<f64> {
        let n = self.params.len();
        let now = state(n, x, self.tilt.phi0(t), self.tilt.u(t));
        let delayed: Vec<ChainState> = (0..n)
            .map(|k| {
                let d = self.params.joint_delay(k);
                if d == 0.0 {
                    now.clone()
                } else {
                    let (xp, tilt, u) = self.past(t - d, reference - d);
                    state(n, &xp, tilt, u)
                }
            })
            .collect();
        state_derivative_delayed(&self.params, &now, &delayed, DeadBands::Nonlinear)
    }

    fn rk4(&self, t: f64, x: &[f64], h: f64) -> Vec<f64> {
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| p + s * q).collect()
        };
        let r = t + h / 2.0;
        let k1 = self.derivative(t, x, r);
        let k2 = self.derivative(t + h / 2.0, &add(x, &k1, h / 2.0), r);
        let k3 = self.derivative(t + h / 2.0, &add(x, &k2, h / 2.0), r);
        let k4 = self.derivative(t + h, &add(x, &k3, h), r);
        (0..x.len())
            .map(|j| x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]))
            .collect()
    }

    /// The level an upper module's support rate crosses between x and y, if any.
    fn crossing(&self, x: &[f64], y: &[f64]) -> Option<(usize, f64)> {
        let n = self.params.len();
        for k in 1..n {
            let theta = self.params.joints[k].sensory.dead_band;
            if theta == 0.0 {
                continue;
            }
            let (a, b) = (x[n + k - 1], y[n + k - 1]);
            for level in [theta, -theta] {
                if (a - level) * (b - level) < 0.0 {
                    return Some((k, level));
                }
            }
        }
        None
    }

    fn run(params: ChainParams, tilt: Tilt, x0: Vec<f64>, t_end: f64, h: f64) -> Self {
        let n = params.len();
        let mut delays: Vec<f64> = (0..n)
            .map(|k| params.joint_delay(k))
            .filter(|d| *d > 0.0)
            .collect();
        delays.sort_by(f64::total_cmp);
        delays.dedup();
        let mut reference = Self {
            params,
            tilt,
            x0: x0.clone(),
            mesh: Vec::new(),
            events: 0,
            event_times: Vec::new(),
        };
        let f0 = reference.derivative(0.0, &x0, 1e-9);
        reference.mesh.push((0.0, x0.clone(), f0.clone(), f0));
        // Breakpoints: the start, the input's crossings of θ_1, carried by every delay.
        let mut kinks = vec![0.0];
        kinks.extend(tilt.crossings(reference.params.joints[0].sensory.dead_band, t_end));
        let carry = |p: f64, out: &mut Vec<f64>| {
            let mut level = vec![p];
            for _ in 0..5 {
                let next: Vec<f64> = level
                    .iter()
                    .flat_map(|q| delays.iter().map(move |d| q + d))
                    .collect();
                out.extend(&next);
                level = next;
            }
        };
        let mut breakpoints = Vec::new();
        for &k in &kinks {
            breakpoints.push(k);
            carry(k, &mut breakpoints);
        }
        let mut t = 0.0;
        let mut x = x0;
        while t < t_end - 1e-15 {
            breakpoints.retain(|b| *b > t + 1e-13);
            let next_bp = breakpoints.iter().copied().fold(f64::INFINITY, f64::min);
            let mut step = h.min(next_bp - t).min(t_end - t);
            let mut y = reference.rk4(t, &x, step);
            if let Some((k, level)) = reference.crossing(&x, &y) {
                let rate = n + k - 1;
                let (mut lo, mut hi) = (0.0, step);
                for _ in 0..70 {
                    let mid = 0.5 * (lo + hi);
                    let ym = reference.rk4(t, &x, mid);
                    if (x[rate] - level) * (ym[rate] - level) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                step = hi;
                y = reference.rk4(t, &x, step);
                reference.events += 1;
                reference.event_times.push((t + step, k));
                carry(t + step, &mut breakpoints);
            }
            let left = reference.derivative(t + step, &y, t + step / 2.0);
            t += step;
            x = y;
            let right = reference.derivative(t, &x, t + 1e-9);
            reference.mesh.push((t, x.clone(), right, left));
        }
        reference
    }

    fn at(&self, t: f64) -> Vec<f64> {
        self.past(t, t).0
    }
}

fn two_link(delay: f64, hip_delay: Option<f64>) -> ChainParams {
    let mut p = ChainParams::two_link();
    p.delay = delay;
    p.joints[1].delay = hip_delay;
    p
}

/// Our run against the reference at every output row; returns (worst error, our events,
/// the reference's), after holding each event's instant and joint to the reference's
/// (1e-11 s: the reference bisects its own RK4 step, good to about 1e-12 s).
fn compare(params: ChainParams, tilt: Tilt, x0: Vec<f64>, t_end: f64) -> (f64, u64, usize) {
    let dt = 0.001;
    let input = if tilt.a == 0.0 {
        Input::Zero {}
    } else {
        Input::Cosine {
            amplitude: tilt.a,
            frequency: tilt.w,
            phase: 0.0,
            offset: 0.0,
        }
    };
    let mut aug = x0.clone();
    aug.push(tilt.alpha0);
    let steps = (t_end / dt).round() as u64;
    let mut run = ChainSimulation::new(&params, &input, aug, 0.0, dt, steps).expect("run");
    let reference = Reference::run(params, tilt, x0, t_end, 2.5e-5);
    let mut worst: f64 = 0.0;
    for row in run.by_ref() {
        let want = reference.at(row.t);
        for (a, b) in row.state.iter().zip(&want) {
            worst = worst.max((a - b).abs());
        }
        worst = worst.max((row.state[row.state.len() - 1] - tilt.phi0(row.t)).abs());
    }
    let mut latest: f64 = 0.0;
    for (ours, theirs) in run.event_log().iter().zip(&reference.event_times) {
        assert_eq!(ours.joint, theirs.1);
        latest = latest.max((ours.t - theirs.0).abs());
    }
    eprintln!("largest event-time difference {latest:.1e} s");
    assert!(latest < 1e-11, "{latest:e}");
    (worst, run.events(), reference.events)
}

/// Two links without delay, free response: the hip module's band opens and closes.
#[test]
fn two_links_without_delay_match_the_component_equations() {
    let x0 = vec![0.01, -0.01, 0.02, -0.03, 0.0, 0.0];
    let (worst, ours, theirs) = compare(
        two_link(0.0, None),
        Tilt {
            a: 0.0,
            w: 1.0,
            alpha0: 0.0,
        },
        x0,
        3.0,
    );
    eprintln!("two links, τ = 0, free: {worst:.1e}, events {ours} (reference {theirs})");
    assert!(
        ours >= 2,
        "the upper band must open and close: {ours} events"
    );
    assert_eq!(ours as usize, theirs);
    assert!(worst <= 1e-9, "{worst:e}");
}

/// Two links with the preset's delay under a cosine tilt crossing θ_1, from a perturbation.
#[test]
fn two_links_with_delay_match_the_component_equations() {
    let x0 = vec![0.005, -0.004, 0.01, -0.02, 0.001, 0.0];
    let tilt = Tilt {
        a: 0.03,
        w: 3.0,
        alpha0: 0.002,
    };
    let (worst, ours, theirs) = compare(two_link(0.15, None), tilt, x0, 3.0);
    eprintln!("two links, τ = 0.15, cosine: {worst:.1e}, events {ours} (reference {theirs})");
    assert!(
        ours >= 2,
        "the upper band must open and close: {ours} events"
    );
    assert_eq!(ours as usize, theirs);
    assert!(worst <= 1e-9, "{worst:e}");
}

/// Per-joint delays (ankle 0.15 s, hip 0.08 s).
#[test]
fn two_links_with_joint_delays_match_the_component_equations() {
    let x0 = vec![0.005, -0.004, 0.01, -0.02, 0.001, 0.0];
    let tilt = Tilt {
        a: 0.02,
        w: 2.0,
        alpha0: 0.0,
    };
    let (worst, ours, theirs) = compare(two_link(0.15, Some(0.08)), tilt, x0, 3.0);
    eprintln!("two links, τ = 0.15/0.08, cosine: {worst:.1e}, events {ours} (reference {theirs})");
    assert!(
        ours >= 2,
        "the upper band must open and close: {ours} events"
    );
    assert_eq!(ours as usize, theirs);
    assert!(worst <= 1e-9, "{worst:e}");
}

/// The scenario document: named x0, lengths checked by field.
#[test]
fn scenario_names_the_field_at_fault() {
    let s = chain_scenario_from_json_str(
        r#"{"x0": {"phi": [0.01, 0.0]}, "input": {"kind": "zero"}, "t_end": 0.01}"#,
    )
    .expect("scenario");
    let p = ChainParams::two_link();
    assert_eq!(s.x0.augmented(2).expect("x0")[0], 0.01);
    let bad = chain_scenario_from_json_str(
        r#"{"x0": {"phi": [0.01]}, "input": {"kind": "zero"}, "t_end": 0.01}"#,
    )
    .expect("parses");
    let e = bad
        .simulation(&p, 1000)
        .map(|_| ())
        .expect_err("one angle for two segments");
    assert!(e.to_string().contains("x0.phi"), "{e}");
    let e =
        chain_scenario_from_json_str(r#"{"x0": {"phi": [0.01, "a"]}, "input": {"kind": "zero"}}"#)
            .expect_err("a string");
    assert!(e.to_string().contains("x0.phi[1]"), "{e}");
}

fn run_states(params: &ChainParams, input: &Input, steps: u64) -> Vec<Vec<f64>> {
    ChainSimulation::new(
        params,
        input,
        vec![0.0; 3 * params.len() + 1],
        0.0,
        0.002,
        steps,
    )
    .expect("run")
    .map(|r| r.state)
    .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// With every dead band 0 the chain is linear: from rest the response to a weighted sum
    /// of two sum-of-sines tilts is the weighted sum of the responses.
    #[test]
    fn superposition_without_dead_bands(
        a in 0.001f64..0.05, b in 0.0f64..0.05, f1 in 0.1f64..2.0, f2 in 0.1f64..2.0,
        p1 in 0.0f64..6.0, p2 in 0.0f64..6.0, delay in prop_oneof![Just(0.0), 0.05f64..0.2],
    ) {
        let mut params = two_link(delay, None);
        for j in &mut params.joints {
            j.sensory.dead_band = 0.0;
        }
        let sines = |amps: [f64; 2]| Input::SumOfSines {
            frequencies_hz: vec![f1, f2],
            amplitudes: amps.to_vec(),
            phases: vec![p1, p2],
        };
        let one = run_states(&params, &sines([1.0, 0.0]), 300);
        let two = run_states(&params, &sines([0.0, 1.0]), 300);
        let both = run_states(&params, &sines([a, b]), 300);
        let mut scale: f64 = 1e-300;
        for ((x, y), z) in one.iter().zip(&two).zip(&both) {
            for j in 0..z.len() {
                scale = scale.max(z[j].abs());
                let want = a * x[j] + b * y[j];
                prop_assert!((z[j] - want).abs() <= 1e-13 + 1e-10 * want.abs(), "{} vs {}", z[j], want);
            }
        }
        prop_assert!(scale > 0.0);
    }
}

/// Sizes are capped before any work, and a bad start is named.
#[test]
fn refusals_name_what_is_wrong() {
    use dec_sim::chain_sim::ChainSimError;
    let zero = Input::Zero {};
    let tiny_delay = two_link(1e-6, None);
    let e = ChainSimulation::new(&tiny_delay, &zero, vec![0.0; 7], 0.0, 0.1, 10)
        .map(|_| ())
        .expect_err("10⁵ substeps a step");
    assert!(matches!(e, ChainSimError::TooManySubsteps { .. }), "{e}");
    let mut x0 = vec![0.0; 7];
    x0[2] = f64::NAN;
    let e = ChainSimulation::new(&two_link(0.15, None), &zero, x0, 0.0, 0.001, 10)
        .map(|_| ())
        .expect_err("NaN");
    assert!(e.to_string().contains("x0[2]"), "{e}");
    let e = ChainSimulation::new(&two_link(0.15, None), &zero, vec![0.0; 6], 0.0, 0.001, 10)
        .map(|_| ())
        .expect_err("short");
    assert!(e.to_string().contains("needs 7"), "{e}");
    let e = ChainSimulation::new(&two_link(0.15, None), &zero, vec![0.0; 7], 0.0, 0.0, 10)
        .map(|_| ())
        .expect_err("dt = 0");
    assert!(matches!(e, ChainSimError::StepSize(_)), "{e}");
}
