//! A simulation request: initial state, input, duration and step, as in the
//! scenario JSON file; and the paper's Conditions 1–3 (section Simulation).

use std::f64::consts::PI;

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

use dec_model::Model;

use crate::error::{finite, SimError};
use crate::input::Input;
use crate::noise::NoiseSpec;
use crate::propagator::Propagator;
use crate::simulation::Simulation;

/// Default run length, s: the paper's figures span 20 s.
pub const DEFAULT_T_END: f64 = 20.0;
/// Default step, s.
pub const DEFAULT_DT: f64 = 0.001;

/// A scenario: x(0), u(t), the end time and the output step.
///
/// ```json
/// { "x0": [0.0, 0.0, 0.0, 0.0],
///   "input": { "kind": "cosine", "amplitude": 0.1, "frequency": 10.0 },
///   "t_end": 20.0, "dt": 0.001 }
/// ```
/// `t_end` and `dt` default to [`DEFAULT_T_END`] and [`DEFAULT_DT`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// x(0) = [α_BS, α̇_BS, α̂_BS, α_FS] (rad, rad/s, rad, rad).
    #[serde(deserialize_with = "four_numbers")]
    pub x0: [f64; 4],
    /// The platform tilt speed u(t).
    pub input: Input,
    /// End time, s (>= 0). Rows are written at t = k·dt, k = 0..=round(t_end/dt).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Step and output interval, s (> 0).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Optional sensor and motor noise (used by noise studies, `crate::noise`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSpec>,
}

/// The parser's message, saying so when the text is not JSON at all.
fn describe(e: &serde_json::Error) -> String {
    use serde_json::error::Category;
    match e.classify() {
        Category::Syntax | Category::Eof => format!("not valid JSON: {e}"),
        Category::Data | Category::Io => e.to_string(),
    }
}

/// x0 as exactly four numbers; any other length is named as such (serde's fixed-size
/// arrays report a fifth entry as "trailing characters").
fn four_numbers<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<[f64; 4], D::Error> {
    let values = Vec::<f64>::deserialize(deserializer)?;
    <[f64; 4]>::try_from(values.as_slice()).map_err(|_| {
        serde::de::Error::custom(format_args!(
            "x0 needs 4 numbers [alpha_bs, alpha_bs_dot, alpha_bs_hat, alpha_fs], got {}",
            values.len()
        ))
    })
}

fn default_t_end() -> f64 {
    DEFAULT_T_END
}

fn default_dt() -> f64 {
    DEFAULT_DT
}

impl Scenario {
    /// Paper Condition 1: free response from x(0) = [π/10, 0.1, π/10, 0].
    pub fn condition1() -> Self {
        Self::free([PI / 10.0, 0.1, PI / 10.0, 0.0])
    }

    /// Paper Condition 2: free response from x(0) = [π/10, 0.1, π/10, π/15].
    pub fn condition2() -> Self {
        Self::free([PI / 10.0, 0.1, PI / 10.0, PI / 15.0])
    }

    /// Paper Condition 3: forced response from x(0) = 0 with u(t) = 0.1 cos(10 t).
    pub fn condition3() -> Self {
        Self {
            x0: [0.0; 4],
            input: Input::Cosine {
                amplitude: 0.1,
                frequency: 10.0,
                phase: 0.0,
                offset: 0.0,
            },
            t_end: DEFAULT_T_END,
            dt: DEFAULT_DT,
            noise: None,
        }
    }

    /// Condition `number` (1, 2 or 3).
    pub fn condition(number: u32) -> Result<Self, SimError> {
        match number {
            1 => Ok(Self::condition1()),
            2 => Ok(Self::condition2()),
            3 => Ok(Self::condition3()),
            other => Err(SimError::UnknownCondition(other)),
        }
    }

    fn free(x0: [f64; 4]) -> Self {
        Self {
            x0,
            input: Input::Zero {},
            t_end: DEFAULT_T_END,
            dt: DEFAULT_DT,
            noise: None,
        }
    }

    /// Parses a scenario document; errors name the JSON path of the field at fault.
    /// Does not validate values: see [`Scenario::validate`].
    pub fn from_json_str(text: &str) -> Result<Self, SimError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            SimError::Parse {
                path,
                message: describe(&e.into_inner()),
            }
        })?;
        de.end().map_err(|e| SimError::Parse {
            path: ".".to_string(),
            message: describe(&e),
        })?;
        Ok(scenario)
    }

    /// x(0) as a vector.
    pub fn initial_state(&self) -> Vector4<f64> {
        Vector4::from(self.x0)
    }

    /// Checks t_end, dt, x0 and the input, naming the field at fault.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SimError::StepSize(self.dt));
        }
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return Err(SimError::EndTime(self.t_end));
        }
        for (i, v) in self.x0.iter().enumerate() {
            finite(&format!("x0[{i}]"), *v)?;
        }
        self.input.validate()
    }

    /// round(t_end / dt), the number of steps, if at most `limit`.
    pub fn steps(&self, limit: u64) -> Result<u64, SimError> {
        self.validate()?;
        let steps = (self.t_end / self.dt).round();
        // `limit as f64` may round up for limits above 2^53; the extra check on
        // the integer keeps the comparison exact.
        if steps.is_nan() || steps > limit as f64 || (steps as u64) > limit {
            return Err(SimError::TooManySteps { steps, limit });
        }
        Ok(steps as u64)
    }

    /// Validates and builds the propagator and the run (at most `limit` steps).
    ///
    /// The propagator is returned to the caller, who lends it to [`Simulation::new`]:
    /// `let p = scenario.propagator(&model)?; let run = scenario.simulation(&p, limit)?;`.
    pub fn propagator(&self, model: &Model) -> Result<Propagator, SimError> {
        self.validate()?;
        Propagator::new(model, self.dt)
    }

    /// The run of this scenario on `propagator` (whose dt should be this scenario's).
    pub fn simulation<'a>(
        &'a self,
        propagator: &'a Propagator,
        limit: u64,
    ) -> Result<Simulation<'a>, SimError> {
        let steps = self.steps(limit)?;
        Simulation::new(propagator, &self.input, self.initial_state(), 0.0, steps)
    }
}
