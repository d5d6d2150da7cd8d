//! The chain parameter file: gravity, the common delay, the segments from the feet up and
//! one joint (one DEC module) per segment. A parameter document with a top-level
//! `segments` key is a chain ([`is_chain_document`]).

use serde::{Deserialize, Serialize};

use super::error::ChainError;
use crate::params::{GravityCompensation, Passive, Sensory, MAX_DELAY, STANDARD_GRAVITY};

/// The most segments a chain may have (a 3N-state system; 12 segments are 36 states).
pub const MAX_SEGMENTS: usize = 12;

/// The two-link human preset, `params/two-link.json` (legs and trunk, Winter's anthropometry).
pub const TWO_LINK_PRESET_JSON: &str = include_str!("../../../../params/two-link.json");

/// The small humanoid robot preset, `params/humanoid-robot.json` (legs and trunk).
pub const HUMANOID_ROBOT_PRESET_JSON: &str = include_str!("../../../../params/humanoid-robot.json");

/// A chain of N rigid segments on the platform, one DEC module per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainParams {
    /// g in m/s² (> 0, default 9.81).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// τ, the feedback delay of every module that does not give its own, s (>= 0, default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub delay: f64,
    /// The segments k = 1..N from the feet up.
    pub segments: Vec<Segment>,
    /// The joints k = 1..N (joint k below segment k; joint 1 the ankle on the platform's axis).
    pub joints: Vec<Joint>,
}

fn default_gravity() -> f64 {
    STANDARD_GRAVITY
}

fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

/// One rigid segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// A name for reports (`legs`, `trunk`).
    pub name: String,
    /// m_k, kg (> 0).
    pub mass: f64,
    /// l_k, the distance from joint k to joint k + 1, m (> 0).
    pub length: f64,
    /// c_k, the distance of the segment's centre of mass from joint k, m (> 0).
    pub com: f64,
    /// I_k, the moment of inertia about the segment's own centre of mass, kg·m² (>= 0).
    pub inertia: f64,
}

/// One joint and its DEC module.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// A name for reports and `--joint` (`ankle`, `hip`).
    pub name: String,
    /// Passive joint torque T_p = K_p^p θ_k + K_d^p θ̇_k (the single-link sign convention).
    pub passive: Passive,
    /// K_G,k: a `gain` in N·m/rad or a `fraction` of g Σ_{i≥k} b_i.
    pub gravity_compensation: GravityCompensation,
    /// The module's support estimate: its leak c_L,k and dead band θ_k.
    pub sensory: Sensory,
    /// The module's PD gains on its COM-angle estimate.
    pub controller: JointController,
    /// This module's own delay τ_k in s, replacing the chain's `delay`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
}

/// The active PD gains of one module, T_a = −K_G ψ + K_p ψ̂ + K_d ψ̂′.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointController {
    /// K_p,k, N·m/rad.
    pub kp: f64,
    /// K_d,k, N·m·s/rad.
    pub kd: f64,
}

/// Whether a JSON parameter document describes a chain: an object with a top-level
/// `segments` key. `false` for text that is not a JSON object (the single-link reader then
/// reports the error).
pub fn is_chain_document(text: &str) -> bool {
    serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(text)
        .map(|map| map.contains_key("segments"))
        .unwrap_or(false)
}

impl ChainParams {
    /// Parses and validates a chain document; unknown fields are refused and every error
    /// names the field by its JSON path (`segments[1].mass`).
    pub fn from_json_str(text: &str) -> Result<Self, ChainError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let params: ChainParams = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            ChainError::Parse {
                path,
                message: e.into_inner().to_string(),
            }
        })?;
        de.end().map_err(|e| ChainError::Parse {
            path: ".".to_string(),
            message: e.to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// The two-link human preset ([`TWO_LINK_PRESET_JSON`]).
    pub fn two_link() -> Self {
        Self::from_json_str(TWO_LINK_PRESET_JSON).expect("the embedded two-link preset is valid")
    }

    /// The small humanoid robot preset ([`HUMANOID_ROBOT_PRESET_JSON`]).
    pub fn humanoid_robot() -> Self {
        Self::from_json_str(HUMANOID_ROBOT_PRESET_JSON)
            .expect("the embedded humanoid robot preset is valid")
    }

    /// N, the number of segments.
    pub fn len(&self) -> usize {
        self.segments.len()
    }

    /// Whether the chain has no segment (never true for a validated chain).
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// τ_k of joint k (0-based): its own `delay`, else the chain's.
    pub fn joint_delay(&self, k: usize) -> f64 {
        self.joints
            .get(k)
            .and_then(|j| j.delay)
            .unwrap_or(self.delay)
    }

    /// Whether every module has the same delay.
    pub fn uniform_delay(&self) -> bool {
        (0..self.len()).all(|k| self.joint_delay(k) == self.joint_delay(0))
    }

    /// This chain with every module's delay replaced by `delay` (s), validated.
    pub fn with_delay(&self, delay: f64) -> Result<Self, ChainError> {
        let mut params = self.clone();
        params.delay = delay;
        for joint in &mut params.joints {
            joint.delay = None;
        }
        params.validate()?;
        Ok(params)
    }

    /// Whether a joint above the first has a non-zero dead band: the chain is then
    /// nonlinear (that band acts on the state φ′ of the segment below, docs/multilink.md),
    /// and its forced response is no resolvent formula.
    pub fn has_upper_dead_band(&self) -> bool {
        self.joints
            .iter()
            .skip(1)
            .any(|j| j.sensory.dead_band != 0.0)
    }

    /// The index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Checks every field: 1 to [`MAX_SEGMENTS`] segments and as many joints, finite
    /// numbers, positive mass, length and COM distance, non-negative inertia, leak rates,
    /// dead bands and delays (at most [`MAX_DELAY`]), exactly one form of each gravity
    /// compensation, positive g.
    pub fn validate(&self) -> Result<(), ChainError> {
        let n = self.segments.len();
        if n == 0 || n > MAX_SEGMENTS {
            return Err(ChainError::SegmentCount {
                count: n,
                limit: MAX_SEGMENTS,
            });
        }
        if self.joints.len() != n {
            return Err(ChainError::JointCount {
                joints: self.joints.len(),
                segments: n,
            });
        }
        check("gravity", self.gravity, Bound::Positive)?;
        check("delay", self.delay, Bound::NonNegative)?;
        at_most("delay", self.delay, MAX_DELAY)?;
        for (k, s) in self.segments.iter().enumerate() {
            let f = |name: &str| format!("segments[{k}].{name}");
            check(&f("mass"), s.mass, Bound::Positive)?;
            check(&f("length"), s.length, Bound::Positive)?;
            check(&f("com"), s.com, Bound::Positive)?;
            check(&f("inertia"), s.inertia, Bound::NonNegative)?;
        }
        for (k, j) in self.joints.iter().enumerate() {
            let f = |name: &str| format!("joints[{k}].{name}");
            check(&f("passive.stiffness"), j.passive.stiffness, Bound::Finite)?;
            check(&f("passive.damping"), j.passive.damping, Bound::Finite)?;
            if let Some(v) = j.gravity_compensation.gain {
                check(&f("gravity_compensation.gain"), v, Bound::Finite)?;
            }
            if let Some(v) = j.gravity_compensation.fraction {
                check(&f("gravity_compensation.fraction"), v, Bound::Finite)?;
            }
            check(
                &f("sensory.leak_rate"),
                j.sensory.leak_rate,
                Bound::NonNegative,
            )?;
            check(
                &f("sensory.dead_band"),
                j.sensory.dead_band,
                Bound::NonNegative,
            )?;
            check(&f("controller.kp"), j.controller.kp, Bound::Finite)?;
            check(&f("controller.kd"), j.controller.kd, Bound::Finite)?;
            if let Some(v) = j.delay {
                check(&f("delay"), v, Bound::NonNegative)?;
                at_most(&f("delay"), v, MAX_DELAY)?;
            }
            match (j.gravity_compensation.gain, j.gravity_compensation.fraction) {
                (Some(_), Some(_)) => {
                    return Err(ChainError::GravityCompensation {
                        field: f("gravity_compensation"),
                        found: "got both",
                    })
                }
                (None, None) => {
                    return Err(ChainError::GravityCompensation {
                        field: f("gravity_compensation"),
                        found: "got neither",
                    })
                }
                _ => {}
            }
        }
        Ok(())
    }
}

enum Bound {
    Finite,
    Positive,
    NonNegative,
}

fn check(field: &str, value: f64, bound: Bound) -> Result<(), ChainError> {
    if !value.is_finite() {
        return Err(ChainError::NonFinite {
            field: field.to_string(),
            value,
        });
    }
    match bound {
        Bound::Positive if value <= 0.0 => Err(ChainError::NotPositive {
            field: field.to_string(),
            value,
        }),
        Bound::NonNegative if value < 0.0 => Err(ChainError::Negative {
            field: field.to_string(),
            value,
        }),
        _ => Ok(()),
    }
}

fn at_most(field: &str, value: f64, limit: f64) -> Result<(), ChainError> {
    if value > limit {
        return Err(ChainError::TooLarge {
            field: field.to_string(),
            value,
            limit,
        });
    }
    Ok(())
}
