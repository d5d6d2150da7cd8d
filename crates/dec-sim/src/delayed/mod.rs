//! The delayed model ẋ(t) = A0 x(t) + A1 x(t − τ) + B0(u(t)) + B1(u(t − τ))
//! (`docs/derivation.md` §9) by the method of steps: the variation-of-constants step with
//! e^{A0 h}, the delayed terms as known forcing from the stored history, dense output of
//! the quadrature's order, steps split at every kink (`docs/simulation.md`, "Feedback
//! delay").
//!
//! - [`DelayedPropagator`]: the constant matrices for one model and step.
//! - [`DelayedSimulation`]: a run (iterator of [`Row`]s) with its ring-buffer history.
//! - [`ModelPropagator`], [`ModelSimulation`]: the one the model calls for — the delay-free
//!   [`Propagator`] and [`Simulation`] when τ = 0 (bit for bit the same results), the
//!   delayed ones otherwise.

pub(crate) mod history;
pub(crate) mod jet;
mod propagator;
mod simulation;
mod smooth;

use nalgebra::Vector4;

use dec_model::Model;

use crate::error::SimError;
use crate::input::Input;
use crate::propagator::Propagator;
use crate::simulation::{Row, Simulation};

pub use propagator::{DelayedPropagator, MAX_DELAY_SUBSTEPS, MAX_HISTORY_STEPS, MAX_RUN_SUBSTEPS};
pub use simulation::{DelayedSimulation, MAX_BREAKPOINT_LEVEL};

/// The propagator for a model: delay-free if τ = 0, delayed otherwise.
// One propagator lives per model and step; the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum ModelPropagator {
    /// τ = 0: Lemma 2's propagator on ẋ = A x + B(u).
    Undelayed(Propagator),
    /// τ > 0: the method of steps on the delayed split.
    Delayed(DelayedPropagator),
}

impl ModelPropagator {
    /// [`Propagator::new`] for τ = 0, [`DelayedPropagator::new`] otherwise.
    pub fn new(model: &Model, dt: f64) -> Result<Self, SimError> {
        if model.delay() == 0.0 {
            Propagator::new(model, dt).map(Self::Undelayed)
        } else {
            DelayedPropagator::new(model, dt).map(Self::Delayed)
        }
    }

    /// The output step dt, s.
    pub fn dt(&self) -> f64 {
        match self {
            Self::Undelayed(p) => p.dt(),
            Self::Delayed(p) => p.dt(),
        }
    }

    /// A run from `x0` at `t_start` for `steps` steps (history x = x0, u = 0 before
    /// `t_start` when delayed).
    pub fn simulation<'a>(
        &'a self,
        input: &'a Input,
        x0: Vector4<f64>,
        t_start: f64,
        steps: u64,
    ) -> Result<ModelSimulation<'a>, SimError> {
        Ok(match self {
            Self::Undelayed(p) => {
                ModelSimulation::Undelayed(Simulation::new(p, input, x0, t_start, steps)?)
            }
            Self::Delayed(p) => {
                ModelSimulation::Delayed(DelayedSimulation::new(p, input, x0, t_start, steps)?)
            }
        })
    }
}

/// A run of [`ModelPropagator`]: an iterator of `steps + 1` [`Row`]s, the initial one first.
// One run lives per simulation; the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum ModelSimulation<'a> {
    /// The delay-free run.
    Undelayed(Simulation<'a>),
    /// The delayed run.
    Delayed(DelayedSimulation<'a>),
    /// The delayed run on a PRTS's periodic orbit, after its warm-up.
    DelayedPeriodic(crate::prts_start::DelayedPeriodicRun<'a>),
}

impl ModelSimulation<'_> {
    /// Runs to the end and returns the final row.
    pub fn run_to_end(&mut self) -> Row {
        match self {
            Self::Undelayed(s) => s.run_to_end(),
            Self::Delayed(s) => s.run_to_end(),
            Self::DelayedPeriodic(s) => s.run_to_end(),
        }
    }

    /// Steps taken so far.
    pub fn steps_done(&self) -> u64 {
        match self {
            Self::Undelayed(s) => s.steps_done(),
            Self::Delayed(s) => s.steps_done(),
            Self::DelayedPeriodic(s) => s.steps_done(),
        }
    }
}

impl Iterator for ModelSimulation<'_> {
    type Item = Row;

    fn next(&mut self) -> Option<Row> {
        match self {
            Self::Undelayed(s) => s.next(),
            Self::Delayed(s) => s.next(),
            Self::DelayedPeriodic(s) => s.next(),
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        match self {
            Self::Undelayed(s) => s.size_hint(),
            Self::Delayed(s) => s.size_hint(),
            Self::DelayedPeriodic(s) => s.size_hint(),
        }
    }
}
