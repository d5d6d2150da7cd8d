//! # dec-sim
//!
//! Simulation of the reduced DEC model ẋ = A x + B(u) (paper eq. (system_mat))
//! by the variation-of-constants formula of the paper's Lemma 2, eq. (sol):
//!
//! x(t+h) = e^{Ah} x(t) + ∫_0^h e^{A(h-s)} B(u(t+s)) ds.
//!
//! - [`Propagator`]: e^{Ah} once per step size h, and the integral by 4-point
//!   Gauss–Legendre quadrature with precomputed weight matrices, each step split
//!   where |u| crosses the dead band θ or the input has a corner or jump, so the
//!   quadrature only sees smooth pieces (order 8; errors near rounding at h = 1 ms).
//! - [`Input`]: zero, constant, cosine, sine, step and sampled tilt speeds u(t).
//! - [`Simulation`]: a run over a grid, as an iterator of [`Row`]s (flat memory),
//!   sampled at chosen times, or straight to the end.
//! - [`HarmonicOrbit`]: the periodic steady state with the feedback delay, as a harmonic
//!   series with a rigorous truncation bound ([`PeriodicOrbit`] is the delay-free period map).
//! - [`measure_free_growth`]: the growth rate and frequency of a free response past the
//!   delay margin ([`paper_free_growth`]: the paper's gains at τ = 0.15 s).
//! - [`Scenario`]: the JSON scenario and the paper's Conditions 1–3.
//! - [`noise`]: vestibular and motor noise, Monte Carlo sway statistics and their
//!   Lyapunov / statistical-linearisation predictions.
//!
//! ```
//! use dec_model::Model;
//! use dec_sim::{Scenario, Simulation};
//!
//! let model = Model::human();
//! let scenario = Scenario::condition3();
//! let propagator = scenario.propagator(&model)?;
//! let mut run = scenario.simulation(&propagator, 1_000_000)?;
//! let end = run.run_to_end();
//! assert_eq!(run.steps_done(), 20_000);
//! assert!(end.state.iter().all(|v| v.is_finite()));
//! # Ok::<(), dec_sim::SimError>(())
//! ```

mod bode;
mod bode_phase;
pub mod chain_frf;
pub mod chain_limit_cycle;
pub mod chain_noise;
pub mod chain_periodic;
pub mod chain_sim;
mod columns;
mod delayed;
mod delayed_orbit;
mod error;
mod exp_table;
pub mod frf;
pub mod frf_request;
mod growth;
mod harmonic;
mod input;
mod kinks;
pub mod likeness;
pub mod noise;
mod periodic;
mod propagator;
mod prts_gain;
mod prts_start;
mod quadrature;
mod scenario;
pub mod scenario_file;
mod simulation;
mod sweep;

pub use bode::{
    bode, bode_report, log_spaced, BodeError, BodePoint, BodeReport, FrequencyUnit, MAX_FREQUENCIES,
};
pub use columns::{noisy_output_columns, output_columns, NOISY_OUTPUT_COLUMNS, OUTPUT_COLUMNS};
pub use delayed::{
    DelayedPropagator, DelayedSimulation, ModelPropagator, ModelSimulation, MAX_BREAKPOINT_LEVEL,
    MAX_DELAY_SUBSTEPS, MAX_HISTORY_STEPS, MAX_RUN_SUBSTEPS,
};
pub use delayed_orbit::{
    check_delayed_stable, HarmonicOrbit, MAX_HARMONICS, SERIES_GAIN_TOLERANCE,
};
pub use error::{SimError, DELAY_FIELD};
pub use growth::{
    measure_free_growth, paper_free_growth, FreeGrowth, FreeGrowthOptions, GrowthError,
    PAPER_GROWTH_DELAY,
};
pub use harmonic::{
    dead_band_describing_function, describing_function_gain, linear_gain, tilt_to_sway_response,
};
pub use input::Input;
pub use periodic::{
    check_subsystem_stable, slowest_decay_rate, Extremum, PeriodicError, PeriodicOrbit,
    SinusoidalTilt, MAX_SCALED_PERIOD_STEP, MAX_STEPS_PER_PERIOD, MAX_TILT_AMPLITUDE,
    MAX_TILT_FREQUENCY, MIN_STEPS_PER_PERIOD, MIN_TILT_AMPLITUDE,
};
pub use propagator::{Propagator, MAX_SCALED_STEP, MAX_SCALED_SUBSTEP};
pub use prts_gain::{gain_against_amplitude, GainAgainstAmplitude, GainAtAmplitude};
pub use prts_start::{
    periodic_run, prts_periodic_start, DelayedPeriodicRun, DelayedStartError, PeriodicStartError,
    MAX_WARM_UP_CYCLES, WARM_UP_TOLERANCE,
};
pub use scenario::{Scenario, DEFAULT_DT, DEFAULT_T_END};
pub use simulation::{Row, Simulation};
pub use sweep::{
    check_sweep_size, simulated_delayed_sway_peak_to_peak, simulated_sway_peak_to_peak, sweep,
    sweep_point, sweep_summary, Sweep, SweepMethod, SweepPoint, CLEAN_SPREAD,
    MAX_SIMULATE_AMPLITUDES, MAX_SIMULATE_STEPS, MAX_SWEEP_AMPLITUDES, SETTLE_FLOOR, SETTLE_RATIOS,
    SETTLE_TOLERANCE, SIMULATE_STEPS_PER_PERIOD,
};
