//! # dec
//!
//! Facade over the DEC toolkit's library crates, for programs that want one
//! dependency. Each crate has one job:
//!
//! - [`model`] (`dec-model`): parameters, the matrix A and the input B(u);
//! - [`stability`] (`dec-stability`): eigenvalues, Lemma 1, exact conditions;
//! - [`sim`] (`dec-sim`): the Lemma 2 propagator, inputs, scenarios, runs.
//!
//! ```
//! let report = dec::stability::analyse(&dec::model::Model::human())?;
//! assert_eq!(report.verdict.as_str(), "lyapunov_stable");
//! # Ok::<(), dec::stability::StabilityError>(())
//! ```

pub use dec_model as model;
pub use dec_sim as sim;
pub use dec_stability as stability;
