//! # dec
//!
//! Facade over the DEC toolkit's library crates, for programs that want one
//! dependency. Each crate has one job:
//!
//! - [`model`] (`dec-model`): parameters, the matrix A and the input B(u), and the
//!   component equations they are derived from;
//! - [`stability`] (`dec-stability`): eigenvalues, Lemma 1, the exact conditions, and
//!   the design API (pole placement, region scans, robustness);
//! - [`sim`] (`dec-sim`): the variation-of-constants propagator, runs and scenarios,
//!   the periodic steady state and the amplitude sweep.
//!
//! ```
//! use dec::model::{Model, Params};
//! use dec::sim::Scenario;
//! use dec::stability::analyse;
//!
//! let mut params = Params::human();
//! params.controller.kd = -39.0;
//! let model = Model::new(params)?;
//! let report = analyse(&model)?;
//! assert!(report.lemma1.all_hold && !report.exact_conditions.reduced_matrix_stable);
//!
//! let scenario = Scenario::condition3();
//! let propagator = scenario.propagator(&model)?;
//! let end = scenario.simulation(&propagator, 1_000_000)?.run_to_end();
//! assert_eq!(end.t, 20.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use dec_model as model;
pub use dec_sim as sim;
pub use dec_stability as stability;
