//! The paper's Conditions 1–3 (section Simulation): the runs behind the condition
//! figures and the checks of what the paper says about each.

use dec_model::{Model, Params};
use dec_sim::{PeriodicOrbit, Scenario, SinusoidalTilt};
use nalgebra::Vector4;

use crate::claim::{at_most, failure, max_of, sig, Claim, Verdict};
use crate::error::ReproduceError;

/// Upper bound on the steps of one run (the longest here is 2,000 s at 10 ms).
const STEP_LIMIT: u64 = 1_000_000;

/// A sampled run: times (s) and states [α_BS, α̇_BS, α̂_BS, α_FS].
#[derive(Debug, Clone)]
pub struct Run {
    /// t_k in s.
    pub time: Vec<f64>,
    /// x(t_k).
    pub states: Vec<Vector4<f64>>,
}

impl Run {
    /// The samples of state component `i`.
    pub fn component(&self, i: usize) -> Vec<f64> {
        self.states.iter().map(|x| x[i]).collect()
    }

    /// The last state.
    pub fn last(&self) -> Vector4<f64> {
        self.states.last().copied().unwrap_or_else(Vector4::zeros)
    }
}

/// Runs `scenario` on `model` with the Lemma 2 propagator of `dec-sim`.
pub fn simulate(model: &Model, scenario: &Scenario) -> Result<Run, ReproduceError> {
    let propagator = scenario.propagator(model).map_err(failure)?;
    let run = scenario
        .simulation(&propagator, STEP_LIMIT)
        .map_err(failure)?;
    let (time, states) = run.map(|row| (row.t, row.state)).unzip();
    Ok(Run { time, states })
}

/// The three condition runs of the paper's figures: 20 s at 1 ms (`dec simulate --condition N`).
pub fn condition_runs(model: &Model) -> Result<[Run; 3], ReproduceError> {
    Ok([
        simulate(model, &Scenario::condition1())?,
        simulate(model, &Scenario::condition2())?,
        simulate(model, &Scenario::condition3())?,
    ])
}

/// The claims about Conditions 1–3, from the runs of [`condition_runs`].
pub fn claims(model: &Model, runs: &[Run; 3]) -> Result<Vec<Claim>, ReproduceError> {
    Ok(vec![
        condition1_second_order(model, &runs[0]),
        condition1_estimate(&runs[0]),
        condition2_tilt_constant(&runs[1]),
        condition2_residual_lean(model, &runs[1])?,
        condition3_partial_rejection(model, &runs[2])?,
        condition3_estimate_difference(model, &runs[2])?,
    ])
}

/// α_BS(t) of ẍ = a2 ẋ + (a1 + a3) x from x(0) = x0, ẋ(0) = v0, in closed form (the two
/// roots of λ² - a2 λ - (a1 + a3), real or a complex pair).
fn second_order_response(a2: f64, a13: f64, x0: f64, v0: f64, t: f64) -> f64 {
    let disc = a2 * a2 + 4.0 * a13;
    if disc > 0.0 {
        let s = disc.sqrt();
        let (r1, r2) = ((a2 + s) / 2.0, (a2 - s) / 2.0);
        let c1 = (v0 - r2 * x0) / (r1 - r2);
        c1 * (r1 * t).exp() + (x0 - c1) * (r2 * t).exp()
    } else {
        let (sigma, omega) = (a2 / 2.0, (-disc).sqrt() / 2.0);
        (sigma * t).exp() * (x0 * (omega * t).cos() + (v0 - sigma * x0) / omega * (omega * t).sin())
    }
}

fn condition1_second_order(model: &Model, run: &Run) -> Claim {
    let c = model.coefficients();
    let (a2, a13) = (c.a2, c.a1 + c.a3);
    let x0 = run.states[0];
    let error = max_of(
        run.time
            .iter()
            .zip(&run.states)
            .map(|(&t, x)| (x[0] - second_order_response(a2, a13, x0[0], x0[1], t)).abs()),
    );
    let disc = a2 * a2 + 4.0 * a13;
    let kind = if disc > 0.0 {
        let s = disc.sqrt();
        format!(
            "two real roots {} and {} 1/s (overdamped)",
            sig((a2 + s) / 2.0),
            sig((a2 - s) / 2.0)
        )
    } else {
        format!(
            "the pair {} ± {}i 1/s",
            sig(a2 / 2.0),
            sig((-disc).sqrt() / 2.0)
        )
    };
    Claim::new(
        "condition1_second_order",
        "Condition 1 is the free response of a linear second-order system",
        "Example.tex, Simulation, Condition 1 and Fig. Exp1",
        "With x(0) = [π/10, 0.1, π/10, 0] and u = 0 the response is the characteristic one of a linear second-order system.",
        "dec simulate --condition 1",
        format!(
            "With α̂_BS = α_BS and α_FS = 0, row 2 of A reduces to α̈_BS = a2 α̇_BS + (a1 + a3) α_BS, \
             characteristic polynomial λ² - a2 λ - (a1 + a3) with {kind}. Largest difference between \
             its closed-form solution and the simulated α_BS (20 s at 1 ms): {} rad; α_BS(20 s) = {} rad.",
            at_most(error, 1e-12),
            sig(run.last()[0])
        ),
        if error < 1e-9 {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    )
}

fn condition1_estimate(run: &Run) -> Claim {
    let estimate_gap = max_of(run.states.iter().map(|x| (x[2] - x[0]).abs()));
    // α̂_FS = α̂_BS - α_BF = x3 - (x1 - x4), paper eq. (gettingalfahat).
    let tilt_estimate = max_of(run.states.iter().map(|x| (x[2] - (x[0] - x[3])).abs()));
    let tilt = max_of(run.states.iter().map(|x| x[3].abs()));
    Claim::new(
        "condition1_estimate_equals_sway",
        "Condition 1: α̂_BS = α_BS and the leaky integrator stays at zero",
        "Example.tex, Simulation, Condition 1 and caption of Fig. Exp1",
        "The estimate α̂_BS is equivalent to α_BS when α_FS = 0; the leaky integrator used in the estimate of α_FS is constantly at zero.",
        "dec simulate --condition 1",
        format!(
            "Over 20 s: max |α_FS| = {}, max |α̂_BS - α_BS| = {} rad, max |α̂_FS| = {} rad. \
             (With u = 0 and α̂_FS(0) = 0, d/dt α̂_FS = -c_L α̂_FS keeps it at zero.)",
            at_most(tilt, 1e-12),
            at_most(estimate_gap, 1e-12),
            at_most(tilt_estimate, 1e-12)
        ),
        if tilt == 0.0 && estimate_gap < 1e-10 && tilt_estimate < 1e-10 {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    )
}

fn condition2_tilt_constant(run: &Run) -> Claim {
    let tilt0 = run.states[0][3];
    let drift = max_of(run.states.iter().map(|x| (x[3] - tilt0).abs()));
    Claim::new(
        "condition2_tilt_constant",
        "Condition 2: x4 behaves as a constant signal",
        "Example.tex, Simulation, Condition 2",
        "With x(0) = [π/10, 0.1, π/10, π/15] and u = 0 the response is that of a linear system in which x4 is a constant signal affecting x2 and x3.",
        "dec simulate --condition 2",
        format!(
            "Over 20 s at 1 ms: max |x4(t) - π/15| = {} rad (ẋ4 = u = 0; the last row of A is zero). \
             x4 enters ẋ2 through a4 and ẋ3 through -b.",
            at_most(drift, 1e-12)
        ),
        if drift < 1e-12 {
            Verdict::Structural
        } else {
            Verdict::Fails
        },
    )
}

/// The equilibrium lean under a constant tilt `tilt` (rad) in closed form from the entries
/// of A: with x2 = 0, row 3 gives x3 = -(A₃₁ x1 + A₃₄ x4)/A₃₃ and row 2 then gives
/// x1 = (A₂₃ A₃₄/A₃₃ - A₂₄) x4 / (A₂₁ - A₂₃ A₃₁/A₃₃) (1-based indices). Returns (x1, x3).
pub fn steady_lean(model: &Model, tilt: f64) -> (f64, f64) {
    let a = model.a_matrix();
    let lean = (a[(1, 2)] * a[(2, 3)] / a[(2, 2)] - a[(1, 3)]) * tilt
        / (a[(1, 0)] - a[(1, 2)] * a[(2, 0)] / a[(2, 2)]);
    let estimate = -(a[(2, 0)] * lean + a[(2, 3)] * tilt) / a[(2, 2)];
    (lean, estimate)
}

fn condition2_residual_lean(model: &Model, run: &Run) -> Result<Claim, ReproduceError> {
    let tilt = run.states[0][3];
    let (lean, estimate) = steady_lean(model, tilt);
    let mut long = Scenario::condition2();
    long.t_end = 2000.0;
    long.dt = 0.01;
    let end = simulate(model, &long)?.last();
    let lean_error = (end[0] - lean).abs();
    let estimate_error = (end[2] - estimate).abs();
    let at20 = run.last();
    Ok(Claim::new(
        "condition2_residual_lean",
        "Condition 2: residual lean due to the body-sway-estimate error",
        "Example.tex, Simulation, Condition 2 and Fig. Exp2",
        "There is a residual lean α_BS due to the error in the body sway estimate α̂_BS.",
        "dec simulate --condition 2 --t-end 2000 --dt 0.01",
        format!(
            "Equilibrium from A with x4 = π/15 = {} rad: α_BS = {} rad, α̂_BS = {} rad, so the \
             estimate error α̂_BS - α_BS = {} rad is minus the whole tilt (the leaky integrator has \
             forgotten it: α̂_FS = 0). A 2,000 s run ends at α_BS = {} rad and α̂_BS = {} rad \
             (differences {} and {}). The 20 s of the figure are not yet there (leak time constant \
             1/c_L = {} s): α_BS(20 s) = {} rad, α̂_BS(20 s) - α_BS(20 s) = {} rad.",
            sig(tilt),
            sig(lean),
            sig(estimate),
            sig(estimate - lean),
            sig(end[0]),
            sig(end[2]),
            at_most(lean_error, 1e-9),
            at_most(estimate_error, 1e-9),
            sig(1.0 / model.params().sensory.leak_rate),
            sig(at20[0]),
            sig(at20[2] - at20[0])
        ),
        if lean.abs() > 0.01 * tilt.abs()
            && ((estimate - lean) + tilt).abs() < 1e-12
            && lean_error < 1e-8
            && estimate_error < 1e-8
        {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    ))
}

/// Peak-to-peak α_BS over the last `period` seconds of a run.
fn last_period_peak_to_peak(run: &Run, period: f64) -> f64 {
    let t_end = run.time.last().copied().unwrap_or(0.0);
    let (lo, hi) = run
        .time
        .iter()
        .zip(&run.states)
        .filter(|(t, _)| **t >= t_end - period)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, x)| {
            (lo.min(x[0]), hi.max(x[0]))
        });
    hi - lo
}

/// Condition 3's tilt: u = 0.1 cos(10 t), so α_FS = 0.01 sin(10 t).
const CONDITION3_TILT: SinusoidalTilt = SinusoidalTilt {
    amplitude: 0.01,
    frequency: 10.0,
};

fn condition3_partial_rejection(model: &Model, run: &Run) -> Result<Claim, ReproduceError> {
    let tilt_p2p = 2.0 * CONDITION3_TILT.amplitude;
    let run_gain = last_period_peak_to_peak(run, CONDITION3_TILT.period()) / tilt_p2p;
    let orbit = PeriodicOrbit::new(model, CONDITION3_TILT).map_err(failure)?;
    let steady_gain = orbit.gain();
    let uncompensated =
        dec_sim::tilt_to_sway_response(model, CONDITION3_TILT.frequency, 0.0).norm();
    // Partial rejection: the compensated gain is below the uncompensated |H_0(jω)| but not 0.
    let partial = |g: f64| g > 0.0 && g < uncompensated;
    let conclusion = if partial(run_gain) && partial(steady_gain) {
        "Both gains lie between 0 and the uncompensated gain: the tilt is attenuated but not removed."
    } else {
        "The gains are not between 0 and the uncompensated gain: no partial rejection."
    };
    Ok(Claim::new(
        "condition3_partial_rejection",
        "Condition 3: partial rejection of the sinusoidal tilt",
        "Example.tex, Simulation, Condition 3 and Fig. Exp3",
        "With x(0) = 0 and u = 0.1 cos(10 t) the forced response shows a partial rejection of the external disturbance.",
        "dec simulate --condition 3; dec sweep --frequency 10 --amplitudes 0.01",
        format!(
            "α_FS = 0.01 sin(10 t). Gain (peak-to-peak α_BS / peak-to-peak α_FS) over the last period \
             of the 20 s run: {}; on the periodic steady state: {}. Without compensation (dead band \
             never open) it would be |H_0(jω)| = {}. {conclusion}",
            sig(run_gain),
            sig(steady_gain),
            sig(uncompensated)
        ),
        if partial(run_gain) && partial(steady_gain) {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    ))
}

/// The model's parameters with θ = 0 (written out as `no-dead-band.json`).
pub fn without_dead_band_params(model: &Model) -> Params {
    let mut params = model.params().clone();
    params.sensory.dead_band = 0.0;
    params
}

fn condition3_estimate_difference(model: &Model, run: &Run) -> Result<Claim, ReproduceError> {
    let gap = |run: &Run| max_of(run.states.iter().map(|x| (x[0] - x[2]).abs()));
    let with_dead_band = gap(run);
    let linear = Model::new(without_dead_band_params(model)).map_err(failure)?;
    let without_dead_band = gap(&simulate(&linear, &Scenario::condition3())?);
    Ok(Claim::new(
        "condition3_estimate_difference",
        "Condition 3: the nonlinearity shows as α_BS ≠ α̂_BS",
        "Example.tex, Simulation, Condition 3",
        "The effect of the nonlinearity is reflected in the difference between α_BS and its estimate α̂_BS.",
        "dec simulate --condition 3; dec simulate --condition 3 --params docs/reproduction/no-dead-band.json",
        format!(
            "α_BS - α̂_BS = α_FS - α̂_FS, the tilt-estimate error. Over the 20 s run its largest size \
             is {} rad with θ = {} rad/s, and {} rad with θ = 0 (the leak alone), {} times less.",
            sig(with_dead_band),
            sig(model.params().sensory.dead_band),
            sig(without_dead_band),
            sig(with_dead_band / without_dead_band)
        ),
        if with_dead_band > 10.0 * without_dead_band {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The equilibrium makes rows 2 and 3 of A x vanish (x2 = 0); row 1 is x2 itself.
    #[test]
    fn steady_lean_is_an_equilibrium() {
        let model = Model::human();
        let tilt = PI_15;
        let (lean, estimate) = steady_lean(&model, tilt);
        let x = Vector4::new(lean, 0.0, estimate, tilt);
        let dx = model.a_matrix() * x;
        assert!(dx.amax() < 1e-14, "{dx}");
    }

    const PI_15: f64 = std::f64::consts::PI / 15.0;

    /// The closed form satisfies its initial conditions and, by central differences, the ODE.
    #[test]
    fn second_order_response_solves_the_ode() {
        for (a2, a13) in [(-13.4, -10.6), (0.0045, -10.6), (-1.0, -25.0)] {
            let x = |t: f64| second_order_response(a2, a13, 0.3, 0.1, t);
            assert!((x(0.0) - 0.3).abs() < 1e-15);
            let h = 1e-4;
            assert!(((x(h) - x(-h)) / (2.0 * h) - 0.1).abs() < 1e-6);
            for t in [0.5, 1.7, 4.0] {
                let (xm, x0, xp) = (x(t - h), x(t), x(t + h));
                let acc = (xp - 2.0 * x0 + xm) / (h * h);
                let vel = (xp - xm) / (2.0 * h);
                assert!(
                    (acc - a2 * vel - a13 * x0).abs() < 1e-5,
                    "a2 = {a2}, t = {t}"
                );
            }
        }
    }
}
