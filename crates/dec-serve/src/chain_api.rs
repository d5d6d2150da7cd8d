//! The routes of a chain's explorer (`dec serve --params chain.json`): the single link's
//! routes with a [`ChainState`] (`/?kp.hip=-50&joint=hip`) and the chain's views
//! ([`crate::chain_views`]):
//!
//! | route | reply |
//! | --- | --- |
//! | `GET /` | the page, the chain's combined verdict and delay margins already in it |
//! | `/api/fields` | `mode: "chain"`, the joints, the fields (per joint `NAME.JOINT`) and their groups |
//! | `/api/stability` | `dec stability --params chain.json`'s JSON report |
//! | `/api/chart` | `{svg, joint, axes, marker, delays, summary, counting, message}` |
//! | `/api/response` | `{svg, stimulus, rows, dt, max_angle}` |
//! | `/api/frf` | `dec frf --params chain.json`'s JSON (closed form or period map), or 4xx with the reason |
//! | `/api/score` | 422: the score is of the single link's FRF |
//! | `/api/params` | the chain parameter file of the state |
//! | `/download/params.json`, `response.csv`, `chart.svg`, `response.svg`, `frf.json` | files |

use serde::Serialize;

use dec_model::cancel::Cancel;

use crate::api::{not_found, Reply, Request, SVG};
use crate::chain_state::{ChainState, COMMON_FIELDS, JOINT_FIELDS};
use crate::chain_views::{ChainExplorer, DEFAULT_CHAIN_CHART_N};
use crate::state::{field, FieldSpec};
use crate::views::{Explorer, ViewError};

fn json<T: Serialize>(r: Result<T, ViewError>) -> Reply {
    r.map_or_else(Reply::from, |v| Reply::json(&v))
}

fn state_of(chain: &ChainExplorer, request: &Request) -> Result<ChainState, Reply> {
    let joints = chain.joints();
    crate::api::request_fields(
        request,
        |query| ChainState::from_query(query, &joints),
        |body| ChainState::from_json(body, &joints),
    )
}

/// The reply of a chain explorer's request, `None` for the files every page shares.
pub fn handle(
    explorer: &Explorer,
    chain: &ChainExplorer,
    request: &Request,
    cancel: &Cancel,
) -> Option<Reply> {
    let path = request.path;
    if matches!(path, "/app.js" | "/style.css" | "/favicon.ico") {
        return None;
    }
    if matches!(path, "/" | "/index.html") {
        if !matches!(request.method, "GET" | "HEAD") {
            return Some(Reply::error(405, "method", "the page is served to GET"));
        }
        return Some(page(explorer, chain, request.query));
    }
    let Some(view) = path
        .strip_prefix("/api/")
        .or_else(|| path.strip_prefix("/download/"))
    else {
        return Some(not_found(path));
    };
    let download = path.starts_with("/download/");
    let state = match state_of(chain, request) {
        Ok(state) => state,
        Err(reply) => return Some(reply),
    };
    Some(match (download, view) {
        (false, "fields") => fields(explorer, chain),
        (false, "stability") => json(chain.stability(&state)),
        (false, "chart") => json(chain.chart(&state, cancel)),
        (false, "response") => json(chain.response(explorer, &state, cancel)),
        (false, "frf") => json(chain.frf(explorer, &state, cancel)),
        (true, "frf.json") => json(chain.frf(explorer, &state, cancel)).download("frf.json"),
        (false, "score") => Reply::error(
            422,
            "",
            "the human-likeness score compares a single link's FRF with a reference; a chain \
             has one FRF per segment",
        ),
        (false, "params") => json(chain.params(&state).map_err(ViewError::from)),
        (true, "params.json") => {
            json(chain.params(&state).map_err(ViewError::from)).download("params.json")
        }
        (true, "chart.svg") => chain
            .chart(&state, cancel)
            .map_or_else(Reply::from, |v| Reply::ok(SVG, v.svg))
            .download("chart.svg"),
        (true, "response.svg") => chain
            .response(explorer, &state, cancel)
            .map_or_else(Reply::from, |v| Reply::ok(SVG, v.svg))
            .download("response.svg"),
        (true, "response.csv") => chain
            .response(explorer, &state, cancel)
            .map_or_else(Reply::from, |v| Reply::ok("text/csv; charset=utf-8", v.csv))
            .download("response.csv"),
        _ => not_found(path),
    })
}

/// A field of a chain's page.
#[derive(Serialize)]
struct ChainField {
    name: String,
    label: String,
    unit: &'static str,
    /// The single-link field it is checked as (`kp` for `kp.hip`).
    base: &'static str,
    /// The joint, for a per-joint field.
    #[serde(skip_serializing_if = "Option::is_none")]
    joint: Option<String>,
    #[serde(flatten)]
    kind: serde_json::Value,
    default: Option<serde_json::Value>,
}

fn kind_of(spec: &FieldSpec) -> serde_json::Value {
    serde_json::to_value(spec.kind).unwrap_or(serde_json::Value::Null)
}

/// The chain's fields with their base values, in the page's groups.
fn fields(explorer: &Explorer, chain: &ChainExplorer) -> Reply {
    let joints = chain.joints();
    let mut out = Vec::new();
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    let labels = [
        ("kp", "K_p"),
        ("kd", "K_d"),
        ("dead_band", "dead band θ"),
        ("leak_rate", "leak rate c_L"),
        ("fraction", "gravity compensation K_G / (g Σ b)"),
    ];
    for (k, joint) in joints.iter().enumerate() {
        let mut names = Vec::new();
        for (base, label) in labels {
            let Some(spec) = field(base) else { continue };
            let name = format!("{base}.{joint}");
            names.push(name.clone());
            out.push(ChainField {
                name,
                label: format!("{label} ({joint})"),
                unit: spec.unit,
                base: spec.name,
                joint: Some(joint.clone()),
                kind: kind_of(spec),
                default: chain.joint_default(base, k).map(|v| serde_json::json!(v)),
            });
        }
        groups.push((format!("Joint {joint}"), names));
    }
    let common_default = |name: &str| -> Option<serde_json::Value> {
        match name {
            "delay" => chain
                .base
                .uniform_delay()
                .then(|| serde_json::json!(chain.base.joint_delay(0))),
            "chart_n" => Some(serde_json::json!(DEFAULT_CHAIN_CHART_N)),
            "frf_deg" => Some(serde_json::json!(crate::views::amplitudes_text(
                chain.default_frf_deg(chain.base.has_upper_dead_band())
            ))),
            _ => explorer.default_value(name),
        }
    };
    for name in COMMON_FIELDS {
        let Some(spec) = field(name) else { continue };
        let label = match *name {
            "delay" => "delay τ (every module)",
            "kp_min" => "chart K_p from",
            "kp_max" => "chart K_p to",
            "kd_min" => "chart K_d from",
            "kd_max" => "chart K_d to",
            _ => spec.label,
        };
        out.push(ChainField {
            name: (*name).to_string(),
            label: label.to_string(),
            unit: spec.unit,
            base: spec.name,
            joint: None,
            kind: kind_of(spec),
            default: common_default(name),
        });
    }
    let last = joints.last().cloned().unwrap_or_default();
    out.push(ChainField {
        name: "joint".into(),
        label: "chart over the gains of".into(),
        unit: "",
        base: "joint",
        joint: None,
        kind: serde_json::json!({"kind": "choice", "options": joints}),
        default: Some(serde_json::json!(last)),
    });
    groups.insert(0, ("Delay".into(), vec!["delay".into()]));
    groups.push((
        "Stimulus".into(),
        [
            "stimulus",
            "sequence",
            "state_duration",
            "ptp_deg",
            "sine_deg",
            "sine_hz",
            "step_deg_s",
            "t_end",
            "frf_deg",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
    ));
    groups.push((
        "Chart".into(),
        ["joint", "chart_n", "kp_min", "kp_max", "kd_min", "kd_max"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
    ));
    #[derive(Serialize)]
    struct Fields<'a> {
        mode: &'static str,
        source: &'a str,
        reference: bool,
        joints: Vec<String>,
        segments: Vec<String>,
        per_joint: &'static [&'static str],
        groups: Vec<(String, Vec<String>)>,
        fields: Vec<ChainField>,
    }
    Reply::json(&Fields {
        mode: "chain",
        source: &explorer.source,
        reference: false,
        joints,
        segments: chain.base.segments.iter().map(|s| s.name.clone()).collect(),
        per_joint: JOINT_FIELDS,
        groups,
        fields: out,
    })
}

/// The page's summary of a chain report: the combined verdict, its reason and the delay
/// margin of each regime.
pub fn chain_summary(report: &dec_stability::chain::ChainReport) -> crate::api::Summary {
    let margin = |m: &Option<dec_stability::delay_system::SystemMargin>| match m {
        Some(m) => format!("{} s", dec_plot::reproduce::sig(m.delay)),
        None => "none".to_string(),
    };
    crate::api::Summary {
        verdict: report.verdict.as_str().to_string(),
        reason: report.verdict_reason.clone(),
        margin: format!(
            "inside {}, outside {}",
            margin(&report.delay_margin.inside),
            margin(&report.delay_margin.outside)
        ),
    }
}

fn page(explorer: &Explorer, chain: &ChainExplorer, query: &str) -> Reply {
    let summary = ChainState::from_query(query, &chain.joints())
        .map_err(ViewError::from)
        .and_then(|state| chain.stability(&state))
        .map(|report| chain_summary(&report));
    crate::api::page_of(explorer, summary)
}
