//! # dec-model
//!
//! Parameters and equations of the DEC (Disturbance Estimate and Compensation)
//! model of balance on a tilting platform (Lippi & Molinari): a single inverted
//! pendulum, passive ankle stiffness and damping, gravity compensation K_G, a
//! PD servo on the sensor-fused body-sway estimate α̂_BS, and a dead band plus
//! leaky integrator in the platform-tilt estimate α̂_FS.
//!
//! - [`Params`]: the JSON parameter file (SI units), validated with typed errors.
//! - [`Model`]: the reduced system ẋ = A x + B(u) with state
//!   x = [α_BS, α̇_BS, α̂_BS, α_FS] and input u = α̇_FS.
//! - [`components`]: the component equations the reduced form is derived from.
//! - [`SwayLoop`]: the torque constants of the scalar delayed loop q(λ).
//! - [`chain`]: the DEC on an N-link chain, one module per joint, and its delayed linear
//!   system per regime.
//!
//! ```
//! use dec_model::{Model, Params};
//!
//! let model = Model::new(Params::human())?;
//! let a = model.a_matrix();
//! // The fourth row is zero: x4 integrates u, so 0 is always an eigenvalue.
//! assert!(a.row(3).iter().all(|&v| v == 0.0));
//! // Inside the dead band the tilt estimate misses all of u: g(u) = -u.
//! assert_eq!(model.g(0.001), -0.001);
//! # Ok::<(), dec_model::ParamsError>(())
//! ```

pub mod cancel;
pub mod chain;
pub mod components;
mod error;
pub mod json_text;
mod model;
mod noise;
mod nonlinearity;
mod params;
mod sway_loop;
pub mod text_file;

pub use error::ParamsError;
pub use model::{Coefficients, DelayedForm, Model, StateResponse};
pub use noise::NoiseDirections;
pub use nonlinearity::{dead_band, g_of_u};
pub use params::{
    Body, Controller, GravityCompensation, Params, Passive, Sensory, HUMAN_PRESET_JSON, MAX_DELAY,
    PAPER_LITERAL_PRESET_JSON, STANDARD_GRAVITY,
};
pub use sway_loop::SwayLoop;
