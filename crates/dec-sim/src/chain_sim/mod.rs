//! Simulation of an N-link chain from its component-level nonlinear model
//! (`docs/multilink.md`, "Simulation"): every module's dead band ρ_k (module 1's on the tilt
//! speed, an input; module k ≥ 2's on φ′_{k−1}, a state, so the regime switches at the state
//! events σ′_k = ±θ_k), the leaks, gravity compensation, passive torques and the feedback
//! delays (one per chain or per joint), by the method of steps with exponential
//! propagation on each piece ([`ChainSimulation`], `run.rs`).
//!
//! - [`ChainScenario`]: the scenario (`x0` named per segment and joint, the inputs of
//!   [`crate::Input`], `t_end`, `dt`); [`parse_chain_scenario_document`] reads one with a
//!   samples CSV as [`crate::scenario_file`] does.
//! - [`chain_columns`] and [`chain_column_values`]: the output columns (states, joint
//!   angles and torques, the whole-body COM angle) for every front end.

mod columns;
mod history;
pub(crate) mod kernels;
pub(crate) mod maps;
mod run;

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use dec_model::chain::{ChainError, ChainParams};

use crate::scenario_file::{parse_scenario_document, ScenarioDocument, ScenarioDocumentError};
use crate::{Input, SimError, DEFAULT_DT, DEFAULT_T_END};

pub use columns::{chain_column_values, chain_columns, ChainColumns};
pub use run::{
    ChainEvent, ChainRow, ChainSimulation, MAX_CHAIN_BREAKPOINT_LEVEL, MAX_CHAIN_HISTORY,
    MAX_CHAIN_RUN_SUBSTEPS, MAX_CHAIN_SUBSTEPS, MAX_EVENT_LOG,
};

/// Why a chain run cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainSimError {
    /// The chain's parameters are invalid.
    #[error("{0}")]
    Chain(#[from] ChainError),
    /// The input or a scenario field is invalid (as for the single link).
    #[error("{0}")]
    Scenario(#[from] SimError),
    /// A field of the chain scenario (named by its path).
    #[error("{field} {message}")]
    Field {
        /// The field, e.g. `x0.phi`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// dt is not a positive finite number.
    #[error("dt must be a positive finite number of seconds, got {0}")]
    StepSize(f64),
    /// The step needs too many substeps (a delay far below dt, or a very stiff chain).
    #[error(
        "dt needs {substeps} internal substeps (at most the shortest delay and ‖A‖₁·h ≤ 1/2), \
         more than the limit of {limit}; use a smaller dt"
    )]
    TooManySubsteps {
        /// The substeps needed per output step.
        substeps: f64,
        /// [`MAX_CHAIN_SUBSTEPS`].
        limit: u32,
    },
    /// The run needs too many substeps in all.
    #[error("the run needs {substeps} internal substeps, more than the limit of {limit}")]
    TooMuchWork {
        /// Output steps × substeps.
        substeps: f64,
        /// [`MAX_CHAIN_RUN_SUBSTEPS`].
        limit: u64,
    },
    /// The history of the longest delay would hold too many pieces.
    #[error("the longest delay spans {pieces} substeps, more than the limit of {limit}; use a larger dt")]
    HistoryTooLong {
        /// τ_max / h.
        pieces: f64,
        /// [`MAX_CHAIN_HISTORY`] scaled by 7 / (3N + 1).
        limit: f64,
    },
}

/// The initial state of a chain, named: `{"phi": [..N], "phi_dot": [..N],
/// "support_estimate": [..N], "alpha_fs": 0}` (each absent list is zeros). With a delay the
/// history before t = 0 is this state with u = 0.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainInitialState {
    /// φ_k(0), in-space segment angles, rad.
    #[serde(default)]
    pub phi: Vec<f64>,
    /// φ′_k(0), rad/s.
    #[serde(default)]
    pub phi_dot: Vec<f64>,
    /// σ̂_k(0), each module's support estimate, rad.
    #[serde(default)]
    pub support_estimate: Vec<f64>,
    /// α_FS(0) = φ_0(0), the platform tilt, rad.
    #[serde(default)]
    pub alpha_fs: f64,
}

impl ChainInitialState {
    /// The augmented state X(0) = (φ, φ′, σ̂, α_FS) of an `n`-segment chain; an empty list
    /// is zeros, any other length than n is refused naming the field.
    pub fn augmented(&self, n: usize) -> Result<Vec<f64>, ChainSimError> {
        let mut x = Vec::with_capacity(3 * n + 1);
        for (name, values) in [
            ("phi", &self.phi),
            ("phi_dot", &self.phi_dot),
            ("support_estimate", &self.support_estimate),
        ] {
            if values.is_empty() {
                x.extend(std::iter::repeat_n(0.0, n));
                continue;
            }
            if values.len() != n {
                return Err(ChainSimError::Field {
                    field: format!("x0.{name}"),
                    message: format!("needs {n} numbers (one per segment), got {}", values.len()),
                });
            }
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(ChainSimError::Field {
                    field: format!("x0.{name}[{i}]"),
                    message: "must be a finite number".into(),
                });
            }
            x.extend_from_slice(values);
        }
        if !self.alpha_fs.is_finite() {
            return Err(ChainSimError::Field {
                field: "x0.alpha_fs".into(),
                message: "must be a finite number".into(),
            });
        }
        x.push(self.alpha_fs);
        Ok(x)
    }
}

/// A chain scenario: x(0) named, the tilt speed u(t), the end time and the output step.
///
/// ```json
/// { "x0": {"phi": [0.01, 0.0], "phi_dot": [0.0, 0.02]},
///   "input": { "kind": "cosine", "amplitude": 0.05, "frequency": 2.0 },
///   "t_end": 5.0, "dt": 0.001 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainScenario {
    /// The initial state (zeros if absent).
    #[serde(default)]
    pub x0: ChainInitialState,
    /// The platform tilt speed u(t).
    pub input: Input,
    /// End time, s (>= 0).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Output step, s (> 0).
    #[serde(default = "default_dt")]
    pub dt: f64,
}

fn default_t_end() -> f64 {
    DEFAULT_T_END
}

fn default_dt() -> f64 {
    DEFAULT_DT
}

impl ChainScenario {
    /// round(t_end / dt), if at most `limit` (checks dt, t_end and the input).
    pub fn steps(&self, limit: u64) -> Result<u64, ChainSimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(ChainSimError::StepSize(self.dt));
        }
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return Err(SimError::EndTime(self.t_end).into());
        }
        self.input.validate()?;
        let steps = (self.t_end / self.dt).round();
        if steps.is_nan() || steps > limit as f64 || (steps as u64) > limit {
            return Err(SimError::TooManySteps { steps, limit }.into());
        }
        Ok(steps as u64)
    }

    /// The run of this scenario on `params` from t = 0 (at most `limit` steps).
    pub fn simulation<'a>(
        &'a self,
        params: &ChainParams,
        limit: u64,
    ) -> Result<ChainSimulation<'a>, ChainSimError> {
        let steps = self.steps(limit)?;
        let x0 = self.x0.augmented(params.len())?;
        ChainSimulation::new(params, &self.input, x0, 0.0, self.dt, steps)
    }
}

/// A chain scenario document: its initial state and the rest as a single-link scenario
/// document (so a `samples` input may name a CSV file, read by
/// [`ScenarioDocument::into_scenario`], exactly as for the single link).
#[derive(Debug, Clone)]
pub struct ChainScenarioDocument {
    /// The named initial state.
    pub x0: ChainInitialState,
    /// The input, t_end and dt (its `x0` is unused zeros).
    pub rest: ScenarioDocument,
}

impl ChainScenarioDocument {
    /// The scenario, with a samples CSV read if it names one.
    pub fn into_scenario(self) -> Result<ChainScenario, crate::scenario_file::SamplesFileError> {
        let rest = self.rest.into_scenario()?;
        Ok(ChainScenario {
            x0: self.x0,
            input: rest.input,
            t_end: rest.t_end,
            dt: rest.dt,
        })
    }
}

/// Parses a chain scenario document (errors name the JSON path: `x0.phi[1]`, `input.kind`);
/// `noise` is refused (a chain run is noise-free).
pub fn parse_chain_scenario_document(
    text: &str,
    base_dir: &Path,
) -> Result<ChainScenarioDocument, ScenarioDocumentError> {
    let parse = |path: String, message: String| {
        ScenarioDocumentError::Scenario(SimError::Parse { path, message })
    };
    let mut value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| parse(".".into(), format!("not valid JSON: {e}")))?;
    let Some(object) = value.as_object_mut() else {
        return Err(parse(".".into(), "a scenario must be a JSON object".into()));
    };
    if object.contains_key("noise") {
        return Err(parse(
            "noise".into(),
            "a chain simulation has no noise; remove the field".into(),
        ));
    }
    let x0 = match object.remove("x0") {
        None => ChainInitialState::default(),
        Some(v) => {
            let text = v.to_string();
            let mut de = serde_json::Deserializer::from_str(&text);
            serde_path_to_error::deserialize::<_, ChainInitialState>(&mut de).map_err(|e| {
                let path = e.path().to_string();
                let path = if path == "." { "x0".to_string() } else { format!("x0.{path}") };
                let inner = e.into_inner().to_string();
                let inner = if inner.starts_with("invalid type") {
                    format!("{inner} (a chain's x0 is {{\"phi\": [..], \"phi_dot\": [..], \"support_estimate\": [..], \"alpha_fs\": 0}})")
                } else {
                    inner
                };
                parse(path, inner)
            })?
        }
    };
    object.insert("x0".into(), serde_json::json!([0.0, 0.0, 0.0, 0.0]));
    let rest = parse_scenario_document(&value.to_string(), base_dir)?;
    Ok(ChainScenarioDocument { x0, rest })
}

/// [`ChainScenario`] from JSON text with no samples file (for tests and embedding).
pub fn chain_scenario_from_json_str(text: &str) -> Result<ChainScenario, ChainSimError> {
    let document = parse_chain_scenario_document(text, Path::new(".")).map_err(|e| match e {
        ScenarioDocumentError::Scenario(s) => ChainSimError::Scenario(s),
        other => ChainSimError::Field {
            field: "input".into(),
            message: other.to_string(),
        },
    })?;
    match document.rest {
        ScenarioDocument::Complete(s) => Ok(ChainScenario {
            x0: document.x0,
            input: s.input,
            t_end: s.t_end,
            dt: s.dt,
        }),
        ScenarioDocument::SamplesFile { .. } => Err(ChainSimError::Field {
            field: "input.file".into(),
            message: "names a file; read the document with parse_chain_scenario_document".into(),
        }),
    }
}
