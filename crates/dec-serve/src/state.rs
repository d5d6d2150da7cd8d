//! The explorer's state: the fields a page (or a URL, or a JSON body) may set, each with
//! its unit and its range, applied as overrides on the base parameter file.
//!
//! The state is the same in the URL (`/?kp=-1200&kd=-1000&delay=0.15`) and in a request
//! body (`{"kp": -1200, "delay": 0.15}`): a field absent keeps the base file's value (or
//! the stimulus default). Every field is checked here, naming it: a value that does not
//! parse, is not finite, lies outside the explorer's range or names no field is an
//! [`InputError`]. The ranges are the explorer's caps, wider than any body or controller
//! studied and narrow enough that every view stays a bounded computation; the parameter
//! file's own rules (`Params::validate`) apply on top.

use std::collections::BTreeMap;

use serde::Serialize;

/// Longest query string or number of fields accepted.
pub const MAX_QUERY_BYTES: usize = 4096;
/// Most fields in one state.
pub const MAX_FIELDS: usize = 64;
/// Most numbers in a list field (the FRF's amplitudes: `dec frf`'s five defaults).
pub const MAX_LIST_ITEMS: usize = 5;

/// What a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FieldKind {
    /// A number from `min` to `max` (`min` excluded when `min_open`).
    Number {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// Whether `min` itself is refused (body quantities must be positive).
        min_open: bool,
    },
    /// A whole number from `min` to `max`.
    Count {
        /// Smallest value.
        min: u32,
        /// Largest value.
        max: u32,
    },
    /// A comma-separated list of 1 to `max_items` numbers, each above `min` and at most
    /// `max` (`0.5,1,2`).
    List {
        /// Most numbers in the list.
        max_items: usize,
        /// Each number is above this.
        min: f64,
        /// Each number is at most this.
        max: f64,
    },
    /// One of a list of names.
    Choice {
        /// The names.
        options: &'static [&'static str],
    },
}

/// One field of the state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldSpec {
    /// The name in the URL and in JSON bodies.
    pub name: &'static str,
    /// The label the page shows (plain text).
    pub label: &'static str,
    /// The unit, SI (`deg` where the page shows degrees).
    pub unit: &'static str,
    /// What it holds.
    #[serde(flatten)]
    pub kind: FieldKind,
}

const fn number(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    min: f64,
    max: f64,
    min_open: bool,
) -> FieldSpec {
    FieldSpec {
        name,
        label,
        unit,
        kind: FieldKind::Number { min, max, min_open },
    }
}

/// Every field, in the page's order.
pub const FIELDS: &[FieldSpec] = &[
    number("kp", "K_p^a", "N·m/rad", -1e6, 1e6, false),
    number("kd", "K_d^a", "N·m·s/rad", -1e6, 1e6, false),
    number("delay", "delay τ", "s", 0.0, 2.0, false),
    number("dead_band", "dead band θ", "rad/s", 0.0, 1.0, false),
    number("leak_rate", "leak rate c_L", "1/s", 0.0, 100.0, false),
    number(
        "fraction",
        "gravity compensation K_G / (m g h)",
        "",
        0.0,
        10.0,
        false,
    ),
    number("mass", "body mass m", "kg", 0.0, 1e4, true),
    number("com_height", "COM height h", "m", 0.0, 100.0, true),
    number("inertia", "inertia J", "kg·m²", 0.0, 1e6, true),
    FieldSpec {
        name: "stimulus",
        label: "stimulus",
        unit: "",
        kind: FieldKind::Choice {
            options: &["prts", "sine", "step"],
        },
    },
    FieldSpec {
        name: "sequence",
        label: "PRTS sequence",
        unit: "",
        kind: FieldKind::Choice {
            options: &["peterka242", "prts80"],
        },
    },
    number(
        "state_duration",
        "PRTS state duration Δ",
        "s",
        0.05,
        2.0,
        false,
    ),
    number("ptp_deg", "PRTS tilt peak-to-peak", "deg", 0.0, 45.0, true),
    number("sine_deg", "sine tilt amplitude", "deg", 0.0, 45.0, true),
    number("sine_hz", "sine frequency", "Hz", 0.0, 5.0, true),
    number(
        "step_deg_s",
        "step in tilt speed",
        "deg/s",
        -100.0,
        100.0,
        false,
    ),
    number("t_end", "response duration", "s", 0.0, 300.0, true),
    FieldSpec {
        name: "frf_deg",
        label: "FRF tilt peak-to-peak amplitudes",
        unit: "deg",
        kind: FieldKind::List {
            max_items: MAX_LIST_ITEMS,
            min: 0.0,
            max: 45.0,
        },
    },
    FieldSpec {
        name: "chart_n",
        label: "chart points per axis",
        unit: "",
        kind: FieldKind::Count { min: 10, max: 300 },
    },
    number("kp_min", "chart K_p^a from", "N·m/rad", -1e6, 1e6, false),
    number("kp_max", "chart K_p^a to", "N·m/rad", -1e6, 1e6, false),
    number("kd_min", "chart K_d^a from", "N·m·s/rad", -1e6, 1e6, false),
    number("kd_max", "chart K_d^a to", "N·m·s/rad", -1e6, 1e6, false),
];

/// The field named `name`, if any.
pub fn field(name: &str) -> Option<&'static FieldSpec> {
    FIELDS.iter().find(|f| f.name == name)
}

/// Bad input: the field at fault and why. Shown as `field: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct InputError {
    /// The field (or `body`, `query`, `reference`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// An error naming `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A checked value of one field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A number (also a whole number, held exactly as f64).
    Number(f64),
    /// One of the field's options.
    Choice(&'static str),
    /// A list of numbers: the first `len` of `values`.
    List {
        /// The numbers (those past `len` are 0).
        values: [f64; MAX_LIST_ITEMS],
        /// How many there are.
        len: usize,
    },
}

/// The fields a request set, each checked against its [`FieldSpec`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct State {
    values: BTreeMap<&'static str, Value>,
}

impl State {
    /// The number `name` was set to, if it was.
    pub fn number(&self, name: &str) -> Option<f64> {
        match self.values.get(name) {
            Some(Value::Number(v)) => Some(*v),
            _ => None,
        }
    }

    /// The option `name` was set to, if it was.
    pub fn choice(&self, name: &str) -> Option<&'static str> {
        match self.values.get(name) {
            Some(Value::Choice(v)) => Some(v),
            _ => None,
        }
    }

    /// The numbers list field `name` was set to, if it was.
    pub fn list(&self, name: &str) -> Option<Vec<f64>> {
        match self.values.get(name) {
            Some(Value::List { values, len }) => Some(values[..*len].to_vec()),
            _ => None,
        }
    }

    /// The fields set, with their values as text (for the page's URL).
    pub fn pairs(&self) -> Vec<(&'static str, String)> {
        self.values
            .iter()
            .map(|(k, v)| {
                let text = match v {
                    Value::Number(x) => format!("{x}"),
                    Value::Choice(c) => (*c).to_string(),
                    Value::List { values, len } => values[..*len]
                        .iter()
                        .map(|x| format!("{x}"))
                        .collect::<Vec<_>>()
                        .join(","),
                };
                (*k, text)
            })
            .collect()
    }

    /// Sets `name` from its text, checking it.
    pub fn set(&mut self, name: &str, text: &str) -> Result<(), InputError> {
        if self.values.len() >= MAX_FIELDS {
            return Err(InputError::new(
                "query",
                format!("more than {MAX_FIELDS} fields"),
            ));
        }
        let spec = field(name).ok_or_else(|| {
            let shown = shown_name(name);
            InputError::new(
                shown,
                format!(
                    "unknown field; the fields are {}",
                    FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        if self.values.contains_key(spec.name) {
            return Err(InputError::new(spec.name, "given twice"));
        }
        let value = check(spec, text)?;
        self.values.insert(spec.name, value);
        Ok(())
    }

    /// Parses a URL query string (`kp=-1200&delay=0.15`; `+` and `%xx` decoded).
    pub fn from_query(query: &str) -> Result<Self, InputError> {
        if query.len() > MAX_QUERY_BYTES {
            return Err(InputError::new(
                "query",
                format!("longer than {MAX_QUERY_BYTES} bytes"),
            ));
        }
        let mut state = State::default();
        for (name, value) in form_urlencoded::parse(query.as_bytes()) {
            state.set(&name, &value)?;
        }
        Ok(state)
    }

    /// Parses a JSON object of fields (`{"kp": -1200, "stimulus": "sine"}`): numbers as
    /// numbers (or strings that parse as numbers), options as strings.
    pub fn from_json(body: &[u8]) -> Result<Self, InputError> {
        let value: serde_json::Value = serde_json::from_slice(body)
            .map_err(|e| InputError::new("body", format!("not valid JSON: {e}")))?;
        let serde_json::Value::Object(map) = value else {
            return Err(InputError::new("body", "must be a JSON object of fields"));
        };
        let mut state = State::default();
        for (name, value) in &map {
            let text = match value {
                serde_json::Value::Number(n) => n.to_string(),
                serde_json::Value::String(s) => s.clone(),
                other => {
                    let spec = field(name);
                    return Err(InputError::new(
                        spec.map_or_else(
                            || name.chars().take(40).collect::<String>(),
                            |s| s.name.to_string(),
                        ),
                        match spec {
                            Some(_) => format!("must be a number or a string, got {other}"),
                            None => "unknown field".to_string(),
                        },
                    ));
                }
            };
            state.set(name, &text)?;
        }
        Ok(state)
    }
}

/// A field name as an error shows it: at most 40 characters, control characters escaped.
pub(crate) fn shown_name(name: &str) -> String {
    if name.is_empty() {
        return "\"\"".to_string();
    }
    name.chars()
        .take(40)
        .collect::<String>()
        .escape_debug()
        .to_string()
}

/// Checks `text` against `spec`.
pub(crate) fn check(spec: &FieldSpec, text: &str) -> Result<Value, InputError> {
    let err = |message: String| InputError::new(spec.name, message);
    let shown: String = text.chars().take(40).collect();
    match spec.kind {
        FieldKind::Number { min, max, min_open } => {
            let v: f64 = text
                .trim()
                .parse()
                .map_err(|_| err(format!("`{shown}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(format!("must be a finite number, got {shown}")));
            }
            let unit = if spec.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", spec.unit)
            };
            if v > max || v < min || (min_open && v == min) {
                let low = if min_open { "above" } else { "from" };
                return Err(err(format!(
                    "{v}{unit} is outside the explorer's range ({low} {min} to {max}{unit})"
                )));
            }
            Ok(Value::Number(v + 0.0))
        }
        FieldKind::Count { min, max } => {
            let v: u32 = text
                .trim()
                .parse()
                .map_err(|_| err(format!("`{shown}` is not a whole number")))?;
            if v < min || v > max {
                return Err(err(format!("{v} is outside {min} to {max}")));
            }
            Ok(Value::Number(f64::from(v)))
        }
        FieldKind::List {
            max_items,
            min,
            max,
        } => {
            let mut values = [0.0; MAX_LIST_ITEMS];
            let mut len = 0;
            for item in text.split(',') {
                if len == max_items.min(MAX_LIST_ITEMS) {
                    return Err(err(format!("more than {max_items} numbers")));
                }
                let item = item.trim();
                let shown: String = item.chars().take(40).collect();
                let v: f64 = item
                    .parse()
                    .map_err(|_| err(format!("`{shown}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(format!("must be finite numbers, got {shown}")));
                }
                if v <= min || v > max {
                    return Err(err(format!(
                        "{v} {} is outside the explorer's range (above {min} to {max} {})",
                        spec.unit, spec.unit
                    )));
                }
                values[len] = v + 0.0;
                len += 1;
            }
            Ok(Value::List { values, len })
        }
        FieldKind::Choice { options } => options
            .iter()
            .find(|o| **o == text)
            .map(|o| Value::Choice(o))
            .ok_or_else(|| err(format!("`{shown}` is not one of {}", options.join(", ")))),
    }
}
