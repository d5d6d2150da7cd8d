//! The parameter file: body, passive joint, gravity compensation, sensory
//! processing and controller gains, in SI units (kg, m, s, rad, N·m).

use serde::{Deserialize, Serialize};

use crate::error::ParamsError;

/// Standard gravity, m/s², the default of [`Body::gravity`].
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The embedded human preset, `params/human.json` (K_G as a fraction 0.8 of m·g·h).
pub const HUMAN_PRESET_JSON: &str = include_str!("../../../params/human.json");

/// The embedded literal reading of the paper's table, `params/paper-literal.json`
/// (K_G = 0.8 N·m/rad; unstable with the paper's gains).
pub const PAPER_LITERAL_PRESET_JSON: &str = include_str!("../../../params/paper-literal.json");

/// A complete parameter set of the DEC model.
///
/// Construct it from JSON with [`Params::from_json_str`], from a preset with
/// [`Params::human`] / [`Params::paper_literal`], or in code; check it with
/// [`Params::validate`] (a [`crate::Model`] does so on construction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Inverted-pendulum body.
    pub body: Body,
    /// Passive ankle stiffness and damping.
    pub passive: Passive,
    /// Gravity compensation gain K_G.
    pub gravity_compensation: GravityCompensation,
    /// Tilt-estimate processing: leaky integrator and dead band.
    pub sensory: Sensory,
    /// Active PD servo gains.
    pub controller: Controller,
}

/// The body as a single inverted pendulum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// m_B, body mass in kg (> 0).
    pub mass: f64,
    /// h_B, height of the centre of mass above the ankle in m (> 0).
    pub com_height: f64,
    /// J_B, moment of inertia about the ankle in kg·m² (> 0).
    pub inertia: f64,
    /// g, gravitational acceleration in m/s² (> 0, default 9.81).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
}

fn default_gravity() -> f64 {
    STANDARD_GRAVITY
}

/// Passive ankle torque T_p = K_p^p α_BF + K_d^p α̇_BF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Passive {
    /// K_p^p, passive stiffness in N·m/rad.
    pub stiffness: f64,
    /// K_d^p, passive damping in N·m·s/rad.
    pub damping: f64,
}

/// Gravity compensation T_a^G = K_G α̌_BS, given as exactly one of two forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityCompensation {
    /// K_G directly, in N·m/rad (the paper's equations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain: Option<f64>,
    /// K_G as a fraction of m_B g h_B (dimensionless; 1 compensates gravity exactly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
}

/// Processing of the support-surface tilt estimate α̂_FS, paper eq. (leakyInt).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensory {
    /// c_L, leak rate of the integrator in 1/s (>= 0; the paper assumes > 0).
    pub leak_rate: f64,
    /// θ, dead-band threshold on the tilt speed in rad/s (>= 0; the paper assumes > 0).
    pub dead_band: f64,
}

/// Active PD servo T_a^a = K_p^a ε + K_d^a ε̇, paper eq. (active).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// K_p^a, active proportional gain in N·m/rad.
    pub kp: f64,
    /// K_d^a, active derivative gain in N·m·s/rad.
    pub kd: f64,
    /// τ, the lumped sensorimotor feedback delay in s (>= 0, at most [`MAX_DELAY`]; default 0).
    ///
    /// It delays the whole active torque T_a = -T_a^G + T_a^a (sensing, neural and motor
    /// delay lumped); passive torque and gravity act at once, and the estimator runs on the
    /// current sensor signals. Omitted from serialised files when 0, so that delay-free
    /// files and reports are unchanged.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub delay: f64,
}

/// The largest accepted feedback delay τ, in s. Human and robot delays are 0.05-0.3 s;
/// anything beyond 1000 s is a unit mistake, not a balance model.
pub const MAX_DELAY: f64 = 1000.0;

fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

impl Params {
    /// The human preset (`params/human.json`): the paper's table with K_G read
    /// as 0.8·m·g·h, and the paper's gains K_p^a = -1200, K_d^a = -1000.
    pub fn human() -> Self {
        Self::from_json_str(HUMAN_PRESET_JSON).expect("the embedded human preset is valid")
    }

    /// The literal reading of the paper's table (`params/paper-literal.json`):
    /// K_G = 0.8 N·m/rad. With the paper's gains this violates Lemma 1 (3).
    pub fn paper_literal() -> Self {
        Self::from_json_str(PAPER_LITERAL_PRESET_JSON)
            .expect("the embedded paper-literal preset is valid")
    }

    /// Parses and validates a JSON parameter document.
    ///
    /// Unknown fields are rejected; errors name the JSON path of the field at fault.
    pub fn from_json_str(text: &str) -> Result<Self, ParamsError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let params: Params = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            ParamsError::Parse {
                path,
                message: inner.to_string(),
            }
        })?;
        de.end().map_err(|e| ParamsError::Parse {
            path: ".".to_string(),
            message: e.to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// K_G in N·m/rad, resolved from whichever form the file gave.
    ///
    /// Returns `None` when the gravity compensation is not exactly one of the two forms.
    pub fn gravity_compensation_gain(&self) -> Option<f64> {
        match (
            self.gravity_compensation.gain,
            self.gravity_compensation.fraction,
        ) {
            (Some(gain), None) => Some(gain),
            (None, Some(fraction)) => Some(fraction * self.gravity_torque_gain()),
            _ => None,
        }
    }

    /// This parameter set with the feedback delay τ replaced by `delay` (s), validated.
    ///
    /// Used by the `--delay` flags that override the file's `controller.delay`.
    pub fn with_delay(&self, delay: f64) -> Result<Self, ParamsError> {
        let mut params = self.clone();
        params.controller.delay = delay;
        params.validate()?;
        Ok(params)
    }

    /// m_B g h_B in N·m/rad: the linearised gravity torque per radian of sway, paper eq. (gravity).
    pub fn gravity_torque_gain(&self) -> f64 {
        self.body.mass * self.body.gravity * self.body.com_height
    }

    /// Checks every field: finite numbers, positive body quantities, non-negative
    /// leak rate, dead band and delay (the delay at most [`MAX_DELAY`]), exactly one form
    /// of gravity compensation.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let finite: [(&'static str, Option<f64>); 11] = [
            ("body.mass", Some(self.body.mass)),
            ("body.com_height", Some(self.body.com_height)),
            ("body.inertia", Some(self.body.inertia)),
            ("body.gravity", Some(self.body.gravity)),
            ("passive.stiffness", Some(self.passive.stiffness)),
            ("passive.damping", Some(self.passive.damping)),
            ("gravity_compensation.gain", self.gravity_compensation.gain),
            (
                "gravity_compensation.fraction",
                self.gravity_compensation.fraction,
            ),
            ("sensory.leak_rate", Some(self.sensory.leak_rate)),
            ("sensory.dead_band", Some(self.sensory.dead_band)),
            ("controller.kp", Some(self.controller.kp)),
        ];
        for (field, value) in finite.into_iter().chain([
            ("controller.kd", Some(self.controller.kd)),
            ("controller.delay", Some(self.controller.delay)),
        ]) {
            if let Some(value) = value {
                if !value.is_finite() {
                    return Err(ParamsError::NonFinite { field, value });
                }
            }
        }
        for (field, value) in [
            ("body.mass", self.body.mass),
            ("body.com_height", self.body.com_height),
            ("body.inertia", self.body.inertia),
            ("body.gravity", self.body.gravity),
        ] {
            if value <= 0.0 {
                return Err(ParamsError::NotPositive { field, value });
            }
        }
        for (field, value) in [
            ("sensory.leak_rate", self.sensory.leak_rate),
            ("sensory.dead_band", self.sensory.dead_band),
            ("controller.delay", self.controller.delay),
        ] {
            if value < 0.0 {
                return Err(ParamsError::Negative { field, value });
            }
        }
        if self.controller.delay > MAX_DELAY {
            return Err(ParamsError::TooLarge {
                field: "controller.delay",
                value: self.controller.delay,
                limit: MAX_DELAY,
            });
        }
        match (
            self.gravity_compensation.gain,
            self.gravity_compensation.fraction,
        ) {
            (Some(_), Some(_)) => Err(ParamsError::GravityCompensation { found: "got both" }),
            (None, None) => Err(ParamsError::GravityCompensation {
                found: "got neither",
            }),
            _ => Ok(()),
        }
    }
}
