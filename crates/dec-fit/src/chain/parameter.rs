//! The parameters a chain fit may free: each module's gains K_p,k and K_d,k, its
//! gravity-compensation fraction, and the chain's one delay τ (every module's).

use dec_model::chain::ChainParams;
use serde::{Serialize, Serializer};

use crate::error::FitError;
use crate::frf_model::ParameterName;

/// A free parameter of a chain fit; the joint is its index (0 = the ankle, from the feet
/// up).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ChainParameter {
    /// K_p,k, `joints[k].controller.kp`, N·m/rad.
    Kp {
        /// Joint index.
        joint: usize,
        /// Joint name.
        name: String,
    },
    /// K_d,k, `joints[k].controller.kd`, N·m·s/rad.
    Kd {
        /// Joint index.
        joint: usize,
        /// Joint name.
        name: String,
    },
    /// K_G,k / (g B_k), `joints[k].gravity_compensation.fraction`.
    Fraction {
        /// Joint index.
        joint: usize,
        /// Joint name.
        name: String,
    },
    /// τ, the chain's `delay` (every module's: no joint has its own).
    Delay,
}

impl ChainParameter {
    /// `kp[ankle]`, `kd[hip]`, `fraction[ankle]`, `delay`.
    pub fn label(&self) -> String {
        match self {
            Self::Kp { name, .. } => format!("kp[{name}]"),
            Self::Kd { name, .. } => format!("kd[{name}]"),
            Self::Fraction { name, .. } => format!("fraction[{name}]"),
            Self::Delay => "delay".to_string(),
        }
    }

    /// The chain file's field.
    pub fn field(&self) -> String {
        match self {
            Self::Kp { joint, .. } => format!("joints[{joint}].controller.kp"),
            Self::Kd { joint, .. } => format!("joints[{joint}].controller.kd"),
            Self::Fraction { joint, .. } => {
                format!("joints[{joint}].gravity_compensation.fraction")
            }
            Self::Delay => "delay".to_string(),
        }
    }

    /// The default bounds: K_p,k ∈ [−3 g B_k, 0] N·m/rad and K_d,k ∈ [−g B_k · 1 s, 0]
    /// (the box of the chain's fastest design, `docs/multilink.md` §7; g B_k the gravity
    /// torque per radian of ψ_k), the fraction in [0, 1.5] and τ in [0, 0.5] s (the single
    /// link's).
    pub fn default_bounds(&self, params: &ChainParams) -> [f64; 2] {
        let gravity_torque =
            |k: usize| params.gravity * dec_model::chain::mechanics::upper_moment::<f64>(params, k);
        match self {
            Self::Kp { joint, .. } => [-3.0 * gravity_torque(*joint), 0.0],
            Self::Kd { joint, .. } => [-gravity_torque(*joint), 0.0],
            Self::Fraction { .. } => [0.0, 1.5],
            Self::Delay => [0.0, 0.5],
        }
    }

    /// The value in `params` (`None`: a fraction of a joint whose compensation is a gain).
    pub fn get(&self, params: &ChainParams) -> Option<f64> {
        match self {
            Self::Kp { joint, .. } => Some(params.joints[*joint].controller.kp),
            Self::Kd { joint, .. } => Some(params.joints[*joint].controller.kd),
            Self::Fraction { joint, .. } => params.joints[*joint].gravity_compensation.fraction,
            Self::Delay => Some(params.delay),
        }
    }

    /// Sets the value in `params`.
    pub fn set(&self, params: &mut ChainParams, value: f64) {
        match self {
            Self::Kp { joint, .. } => params.joints[*joint].controller.kp = value,
            Self::Kd { joint, .. } => params.joints[*joint].controller.kd = value,
            Self::Fraction { joint, .. } => {
                params.joints[*joint].gravity_compensation.fraction = Some(value)
            }
            Self::Delay => params.delay = value,
        }
    }

    /// Parses one name of `--free` for `params`: `kp[JOINT]`, `kd[JOINT]`,
    /// `fraction[JOINT]` (JOINT a joint's name or its number from 1) or `delay`; `kp`,
    /// `kd` and `fraction` alone free that parameter of every joint.
    pub fn parse(text: &str, params: &ChainParams) -> Result<Vec<Self>, FitError> {
        let text = text.trim();
        let known = || {
            let joints: Vec<&str> = params.joints.iter().map(|j| j.name.as_str()).collect();
            format!(
                "kp, kd, fraction (every joint) or kp[J], kd[J], fraction[J] with J one of {} \
                 (or its number from 1), and delay",
                joints.join(", ")
            )
        };
        let unknown = || FitError::UnknownParameter {
            name: text.to_string(),
            known: known(),
        };
        if text == "delay" {
            return Ok(vec![Self::Delay]);
        }
        let (kind, joints): (&str, Vec<usize>) = match text.split_once('[') {
            None => (text, (0..params.joints.len()).collect()),
            Some((kind, rest)) => {
                let joint = rest.strip_suffix(']').ok_or_else(unknown)?.trim();
                let index = params
                    .joints
                    .iter()
                    .position(|j| j.name == joint)
                    .or_else(|| {
                        joint
                            .parse::<usize>()
                            .ok()
                            .filter(|&k| (1..=params.joints.len()).contains(&k))
                            .map(|k| k - 1)
                    })
                    .ok_or_else(unknown)?;
                (kind, vec![index])
            }
        };
        let make = |joint: usize| {
            let name = params.joints[joint].name.clone();
            match kind {
                "kp" => Ok(Self::Kp { joint, name }),
                "kd" => Ok(Self::Kd { joint, name }),
                "fraction" => Ok(Self::Fraction { joint, name }),
                _ => Err(unknown()),
            }
        };
        joints.into_iter().map(make).collect()
    }
}

impl Serialize for ChainParameter {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.label())
    }
}

impl ParameterName for ChainParameter {
    fn label(&self) -> String {
        ChainParameter::label(self)
    }

    fn field(&self) -> String {
        ChainParameter::field(self)
    }
}

/// Parses a whole `--free` list for `params` (each parameter once).
pub fn parse_chain_free(text: &str, params: &ChainParams) -> Result<Vec<ChainParameter>, FitError> {
    let mut free: Vec<ChainParameter> = Vec::new();
    for item in text.split(',') {
        for p in ChainParameter::parse(item, params)? {
            if free.contains(&p) {
                return Err(FitError::ParameterUnavailable {
                    name: p.label(),
                    why: "named twice".to_string(),
                });
            }
            free.push(p);
        }
    }
    if free.is_empty() {
        return Err(FitError::Options("no free parameter".to_string()));
    }
    Ok(free)
}

/// Parses a `--bounds` list for a chain: `kp[hip]=-80:0,delay=0.1:0.2`.
pub fn parse_chain_bounds(
    text: &str,
    params: &ChainParams,
) -> Result<Vec<(ChainParameter, [f64; 2])>, FitError> {
    let mut out: Vec<(ChainParameter, [f64; 2])> = Vec::new();
    for item in text.split(',').map(str::trim) {
        let bad = |why: &str| FitError::Bounds {
            name: item.to_string(),
            why: why.to_string(),
        };
        let (name, range) = item
            .split_once('=')
            .ok_or_else(|| bad("expected NAME=LOWER:UPPER"))?;
        let (lo, hi) = range
            .split_once(':')
            .ok_or_else(|| bad("expected NAME=LOWER:UPPER"))?;
        let lower: f64 = lo
            .trim()
            .parse()
            .map_err(|_| bad("the lower bound is not a number"))?;
        let upper: f64 = hi
            .trim()
            .parse()
            .map_err(|_| bad("the upper bound is not a number"))?;
        for p in ChainParameter::parse(name, params)? {
            if out.iter().any(|(q, _)| *q == p) {
                return Err(FitError::Bounds {
                    name: p.label(),
                    why: "given twice".to_string(),
                });
            }
            out.push((p, [lower, upper]));
        }
    }
    Ok(out)
}
