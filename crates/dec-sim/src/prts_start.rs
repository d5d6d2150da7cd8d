//! The state on the periodic steady state under a PRTS, to start a simulated recording
//! there instead of from rest.
//!
//! A recording that starts from rest carries a transient in every bin: the DEC's slowest
//! mode is the leaky integrator's, e^{−c_L t}, slower than a cycle for human values
//! (c_L = 0.0125/s: 80 s against a 20 s `prts80` cycle), so dropping the first cycle does
//! not remove it. For a PRTS the tilt speed is −v, 0 or +v and sums to zero over a cycle,
//! so α_FS returns to 0 after each cycle and the (α_BS, α̇_BS, α̂_BS) part z obeys
//! z(T) = Φ z(0) + q with Φ = e^{A₃₃T} and q the state after one cycle from rest (the
//! propagator's, exact for a piecewise-constant input). Its periodic solution starts at
//! z₀ = (I − Φ)⁻¹ q, which exists when A₃₃ is stable (1 is then no eigenvalue of Φ).

use dec_model::Model;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::error::SimError;
use crate::input::Input;
use crate::periodic::{check_subsystem_stable, PeriodicError};
use crate::scenario::Scenario;

/// Why a periodic start cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PeriodicStartError {
    /// The input is not a PRTS.
    #[error("a periodic start needs a prts input, got {0}")]
    NotPrts(String),
    /// The model has a feedback delay (its state is a history, not four numbers).
    #[error("a periodic start is computed for the delay-free model (controller.delay = {0} s)")]
    Delayed(f64),
    /// The subsystem is not stable: no periodic steady state.
    #[error("{0}")]
    NotStable(#[from] PeriodicError),
    /// The PRTS or the run is invalid.
    #[error("{0}")]
    Sim(#[from] SimError),
}

/// x(0) = [α_BS, α̇_BS, α̂_BS, 0] on the periodic steady state of `model` under the PRTS
/// `input` (which starts at the beginning of its cycle at t = 0).
pub fn prts_periodic_start(model: &Model, input: &Input) -> Result<[f64; 4], PeriodicStartError> {
    let Input::Prts {
        sequence,
        state_duration,
        ..
    } = input
    else {
        return Err(PeriodicStartError::NotPrts(format!("{input:?}")));
    };
    if model.delay() != 0.0 {
        return Err(PeriodicStartError::Delayed(model.delay()));
    }
    check_subsystem_stable(model)?;
    let cycle = sequence.len() as f64 * state_duration;
    // One cycle from rest, one output row per state (the propagator splits at the state
    // boundaries, so the step does not affect the result).
    let run = Scenario {
        x0: [0.0; 4],
        input: input.clone(),
        t_end: cycle,
        dt: *state_duration,
        noise: None,
    };
    let propagator = run.propagator(model)?;
    let end = run.simulation(&propagator, 1 << 20)?.run_to_end();
    let q = Vector3::new(end.state[0], end.state[1], end.state[2]);
    let a33: Matrix3<f64> = model.a_matrix().fixed_view::<3, 3>(0, 0).into_owned();
    let phi = (a33 * cycle).exp();
    let z0 = (Matrix3::identity() - phi)
        .lu()
        .solve(&q)
        .ok_or(PeriodicStartError::NotStable(PeriodicError::NotStable {
            eigenvalues: a33.complex_eigenvalues().iter().copied().collect(),
        }))?;
    Ok([z0[0], z0[1], z0[2], 0.0])
}
