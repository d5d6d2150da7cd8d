//! The state of a chain's explorer (`dec serve --params chain.json`): one gain pair, dead
//! band, leak rate and gravity-compensation fraction per joint, named `FIELD.JOINT` in the
//! URL and in JSON bodies (`/?kp.hip=-50&kd.hip=-20&delay=0.12`), the common delay (every
//! module's), the stimulus and the chart's fields as for the single link, and `joint`, the
//! joint whose gains the chart spans.
//!
//! Every value is checked by the single link's field of the same name ([`crate::state`]),
//! so the ranges and messages are the same; a per-joint field without a joint (`kp`), a
//! joint the chain does not have, or a single-link field a chain has no use for (`mass`:
//! the segments are the file's) is an [`InputError`] naming the field.

use std::collections::BTreeMap;

use crate::state::{
    check, field, shown_name, InputError, State, Value, MAX_FIELDS, MAX_QUERY_BYTES,
};

/// The fields given once per joint, as `NAME.JOINT`.
pub const JOINT_FIELDS: &[&str] = &["kp", "kd", "dead_band", "leak_rate", "fraction"];

/// The single-link fields a chain's state takes as they are.
pub const COMMON_FIELDS: &[&str] = &[
    "delay",
    "stimulus",
    "sequence",
    "state_duration",
    "ptp_deg",
    "sine_deg",
    "sine_hz",
    "step_deg_s",
    "t_end",
    "frf_deg",
    "chart_n",
    "kp_min",
    "kp_max",
    "kd_min",
    "kd_max",
];

/// A chain's state: the common fields, the per-joint values and the chart's joint.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainState {
    /// The common fields ([`COMMON_FIELDS`]).
    pub common: State,
    /// `(field, joint index) → value` of the per-joint fields set.
    pub joints: BTreeMap<(&'static str, usize), f64>,
    /// The joint whose gains the chart spans, when set.
    pub joint: Option<usize>,
}

impl ChainState {
    /// The value of per-joint field `name` of joint `k`, when set.
    pub fn joint_number(&self, name: &str, k: usize) -> Option<f64> {
        self.joints
            .iter()
            .find(|((n, j), _)| *n == name && *j == k)
            .map(|(_, v)| *v)
    }

    fn count(&self) -> usize {
        self.common.pairs().len() + self.joints.len() + usize::from(self.joint.is_some())
    }

    /// Sets `name` from its text for a chain with these `joints`, checking it.
    pub fn set(&mut self, name: &str, text: &str, joints: &[String]) -> Result<(), InputError> {
        if self.count() >= MAX_FIELDS {
            return Err(InputError::new(
                "query",
                format!("more than {MAX_FIELDS} fields"),
            ));
        }
        let list = || joints.join(", ");
        if name == "joint" {
            if self.joint.is_some() {
                return Err(InputError::new("joint", "given twice"));
            }
            let k = joints.iter().position(|j| j == text).ok_or_else(|| {
                let shown: String = text.chars().take(40).collect();
                InputError::new(
                    "joint",
                    format!(
                        "`{shown}` is not a joint of the chain; the joints are {}",
                        list()
                    ),
                )
            })?;
            self.joint = Some(k);
            return Ok(());
        }
        if let Some((base, joint)) = name.split_once('.') {
            let Some(spec) = JOINT_FIELDS
                .iter()
                .find(|f| **f == base)
                .and_then(|f| field(f))
            else {
                return Err(InputError::new(
                    shown_name(name),
                    format!(
                        "unknown field; the fields per joint are {} (as NAME.JOINT)",
                        JOINT_FIELDS.join(", ")
                    ),
                ));
            };
            let Some(k) = joints.iter().position(|j| j == joint) else {
                return Err(InputError::new(
                    shown_name(name),
                    format!(
                        "no joint named `{}`; the joints are {}",
                        shown_name(joint),
                        list()
                    ),
                ));
            };
            let field_name = format!("{}.{}", spec.name, joints[k]);
            let Value::Number(v) =
                check(spec, text).map_err(|e| InputError::new(field_name.clone(), e.message))?
            else {
                return Err(InputError::new(field_name, "must be a number"));
            };
            if self.joints.insert((spec.name, k), v).is_some() {
                return Err(InputError::new(field_name, "given twice"));
            }
            return Ok(());
        }
        if JOINT_FIELDS.contains(&name) {
            let examples: Vec<String> = joints.iter().map(|j| format!("{name}.{j}")).collect();
            return Err(InputError::new(
                name,
                format!("a chain has one per joint: give {}", examples.join(" or ")),
            ));
        }
        if !COMMON_FIELDS.contains(&name) {
            let known = field(name).is_some();
            return Err(InputError::new(
                shown_name(name),
                if known {
                    "not a field of a chain (its segments are the parameter file's)".to_string()
                } else {
                    format!(
                        "unknown field; a chain's fields are {}, joint and {} (as NAME.JOINT)",
                        COMMON_FIELDS.join(", "),
                        JOINT_FIELDS.join(", ")
                    )
                },
            ));
        }
        self.common.set(name, text)
    }

    /// Parses a URL query string for a chain with these `joints`.
    pub fn from_query(query: &str, joints: &[String]) -> Result<Self, InputError> {
        if query.len() > MAX_QUERY_BYTES {
            return Err(InputError::new(
                "query",
                format!("longer than {MAX_QUERY_BYTES} bytes"),
            ));
        }
        let mut state = Self::default();
        for (name, value) in form_urlencoded::parse(query.as_bytes()) {
            state.set(&name, &value, joints)?;
        }
        Ok(state)
    }

    /// Parses a JSON object of fields (`{"kp.hip": -50, "joint": "hip"}`).
    pub fn from_json(body: &[u8], joints: &[String]) -> Result<Self, InputError> {
        let value: serde_json::Value = serde_json::from_slice(body)
            .map_err(|e| InputError::new("body", format!("not valid JSON: {e}")))?;
        let serde_json::Value::Object(map) = value else {
            return Err(InputError::new("body", "must be a JSON object of fields"));
        };
        let mut state = Self::default();
        for (name, value) in &map {
            let text = match value {
                serde_json::Value::Number(n) => n.to_string(),
                serde_json::Value::String(s) => s.clone(),
                other => {
                    return Err(InputError::new(
                        shown_name(name),
                        format!("must be a number or a string, got {other}"),
                    ))
                }
            };
            state.set(name, &text, joints)?;
        }
        Ok(state)
    }
}
