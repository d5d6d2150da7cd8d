//! Typed errors of the noise studies; each names the field at fault.

use thiserror::Error;

use crate::error::{readable, SimError};

/// Everything that can make a noise study invalid or impossible.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NoiseError {
    /// A noise standard deviation that is negative or not finite.
    #[error("{field} must be a finite number >= 0, got {}", readable(*.value))]
    StandardDeviation {
        /// The field, e.g. `noise.vestibular.sd`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A correlation time that is not a positive finite number.
    #[error("{field} must be a positive finite number of seconds, got {}", readable(*.value))]
    CorrelationTime {
        /// The field, e.g. `noise.motor.correlation_time`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// Zero Monte Carlo runs.
    #[error("runs must be at least 1, got 0")]
    NoRuns,
    /// A duration or burn-in that is not a finite number of seconds (positive for the
    /// duration, >= 0 for the burn-in), or shorter than two steps.
    #[error("{field} must be a finite number of seconds {requirement}, got {}", readable(*.value))]
    Duration {
        /// `duration` or `burn_in`.
        field: &'static str,
        /// What the field must be.
        requirement: &'static str,
        /// The value found.
        value: f64,
    },
    /// A dead-band threshold that is negative or not finite.
    #[error("dead_band[{index}] must be a finite number of rad/s >= 0, got {}", readable(*.value))]
    DeadBand {
        /// Position in the list.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// An empty dead-band list.
    #[error("dead_band needs at least one value")]
    NoDeadBand,
    /// Welch settings that do not fit the run.
    #[error("{0}")]
    Spectrum(String),
    /// The study would take more steps than the caller allows.
    #[error("the study needs {} steps (runs * dead-band values * (burn_in + duration) / dt), more than the limit of {limit}", readable(*.steps))]
    TooManySteps {
        /// The number of steps, as a float because it may not fit an integer.
        steps: f64,
        /// The limit.
        limit: u64,
    },
    /// A feedback delay shorter than the grid step: the delayed noisy propagator takes the
    /// delayed term from the stored grid history, which needs τ ≥ dt.
    #[error("controller.delay = {} s is shorter than dt = {} s: noise studies with a delay need delay >= dt (use a smaller dt)", readable(*.delay), readable(*.dt))]
    DelayBelowStep {
        /// τ, s.
        delay: f64,
        /// The grid step, s.
        dt: f64,
    },
    /// The (α_BS, α̇_BS, α̂_BS) subsystem is not asymptotically stable, so the sway has no
    /// stationary distribution.
    #[error("the model is not asymptotically stable (apart from the platform-tilt state): the sway has no stationary distribution")]
    NotStable,
    /// The Lyapunov equation could not be solved (singular Kronecker system).
    #[error("the stationary covariance could not be computed: the Lyapunov system is singular")]
    Lyapunov,
    /// The simulation went non-finite.
    #[error("run {run} at dead band {dead_band} rad/s became non-finite")]
    NonFinite {
        /// The run index.
        run: u64,
        /// θ, rad/s.
        dead_band: f64,
    },
    /// An error of the deterministic part (step size, input, x0, parameters).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Parameters that a dead-band value makes invalid.
    #[error("{0}")]
    Params(String),
}
