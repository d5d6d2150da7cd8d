//! The request → reply layer: every route of the explorer as a pure function of the
//! method, path, query and body ([`handle`]), so tests call it without a socket and the
//! server (`crate::server`) only moves bytes.
//!
//! Routes (state = the fields of `crate::state`, in the query of a GET or as a JSON
//! object in the body of a POST):
//!
//! | route | reply |
//! | --- | --- |
//! | `GET /` | the page, the state's verdict and delay margin already in it |
//! | `GET /app.js`, `GET /style.css` | the page's script and style |
//! | `/api/fields` | the fields, their units, ranges and base values |
//! | `/api/stability` | `dec stability`'s JSON report |
//! | `/api/chart` | `{svg, axes, marker, delay, counts}` |
//! | `/api/response` | `{svg, stimulus, rows, dt, max_sway}` |
//! | `/api/frf` | `{svg, frf}` (`frf`: `dec frf`'s JSON) |
//! | `/api/score` | `dec likeness`'s JSON score (POST: `reference` in the body too) |
//! | `/api/params` | the parameter file of the state |
//! | `/download/params.json`, `response.csv`, `chart.svg`, `response.svg`, `frf.svg` | files |
//!
//! Errors are JSON `{"error": "field: message", "field": "…"}` with 400 (a bad field),
//! 404, 405, 413 (a body over [`MAX_BODY_BYTES`]), 422 (no answer for this state, e.g. an
//! FRF above the delay margin) or 500.

use serde::Serialize;

use dec_model::cancel::Cancel;

use crate::state::{InputError, State, FIELDS};
use crate::views::{Explorer, ViewError};

/// Largest request body, bytes.
pub const MAX_BODY_BYTES: usize = 64 * 1024;

pub(crate) const PAGE: &str = include_str!("../page/index.html");
const SCRIPT: &str = include_str!("../page/app.js");
const STYLE: &str = include_str!("../page/style.css");

/// A request, as the server received it.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// `GET`, `POST`, …
    pub method: &'a str,
    /// The path, without the query.
    pub path: &'a str,
    /// The query string, without `?` (empty when none).
    pub query: &'a str,
    /// The body.
    pub body: &'a [u8],
}

/// A reply.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    /// HTTP status.
    pub status: u16,
    /// Content-Type.
    pub content_type: &'static str,
    /// Body.
    pub body: Vec<u8>,
    /// A download's file name (Content-Disposition: attachment).
    pub download: Option<&'static str>,
}

pub(crate) const JSON: &str = "application/json";
pub(crate) const SVG: &str = "image/svg+xml";

impl Reply {
    pub(crate) fn ok(content_type: &'static str, body: impl Into<Vec<u8>>) -> Self {
        Self {
            status: 200,
            content_type,
            body: body.into(),
            download: None,
        }
    }

    pub(crate) fn json(value: &impl Serialize) -> Self {
        match dec_model::json_text::pretty_json(value) {
            Ok(text) => Self::ok(JSON, text),
            Err(e) => Self::error(500, "reply", &format!("cannot serialise the reply: {e}")),
        }
    }

    /// A JSON error reply naming `field`.
    pub fn error(status: u16, field: &str, message: &str) -> Self {
        let text = if field.is_empty() {
            message.to_string()
        } else {
            format!("{field}: {message}")
        };
        let body = serde_json::json!({ "error": text, "field": field });
        Self {
            status,
            content_type: JSON,
            body: format!("{body}\n").into_bytes(),
            download: None,
        }
    }

    pub(crate) fn download(mut self, name: &'static str) -> Self {
        if self.status == 200 {
            self.download = Some(name);
        }
        self
    }
}

impl From<InputError> for Reply {
    fn from(e: InputError) -> Self {
        Reply::error(400, &e.field, &e.message)
    }
}

impl From<ViewError> for Reply {
    fn from(e: ViewError) -> Self {
        match e {
            ViewError::Input(e) => e.into(),
            ViewError::Unprocessable(m) => Reply::error(422, "", &m),
            ViewError::Failure(m) => Reply::error(500, "", &m),
            ViewError::Cancelled => Reply::error(409, "", &ViewError::Cancelled.to_string()),
        }
    }
}

/// The state of a request: the query of a GET, the JSON body of a POST.
pub fn request_state(request: &Request) -> Result<State, Reply> {
    request_fields(request, State::from_query, State::from_json)
}

/// The fields of a request, single link or chain: a GET's query parsed by `query` (a body
/// refused), a POST's JSON body by `json` (the query refused, the size capped, an empty
/// body the default state); another method is a 405.
pub(crate) fn request_fields<T: Default>(
    request: &Request,
    query: impl FnOnce(&str) -> Result<T, crate::state::InputError>,
    json: impl FnOnce(&[u8]) -> Result<T, crate::state::InputError>,
) -> Result<T, Reply> {
    match request.method {
        "GET" | "HEAD" => {
            if !request.body.is_empty() {
                return Err(Reply::error(400, "body", "a GET request has no body"));
            }
            Ok(query(request.query)?)
        }
        "POST" => {
            if request.body.len() > MAX_BODY_BYTES {
                return Err(body_too_large());
            }
            if !request.query.is_empty() {
                return Err(Reply::error(
                    400,
                    "query",
                    "a POST request gives its state in the body, not the query",
                ));
            }
            if request.body.is_empty() {
                return Ok(T::default());
            }
            Ok(json(request.body)?)
        }
        other => Err(Reply::error(
            405,
            "method",
            &format!(
                "{} is not served; use GET or POST",
                other.chars().take(16).collect::<String>()
            ),
        )),
    }
}

/// The 413 reply.
pub fn body_too_large() -> Reply {
    Reply::error(
        413,
        "body",
        &format!("larger than the {MAX_BODY_BYTES} bytes a request may have"),
    )
}

/// Answers one request.
pub fn handle(explorer: &Explorer, request: &Request) -> Reply {
    handle_with_cancel(explorer, request, &Cancel::never())
}

/// Answers one request; the long views (the chart, the response) stop when `cancel` is
/// cancelled, with 409.
pub fn handle_with_cancel(explorer: &Explorer, request: &Request, cancel: &Cancel) -> Reply {
    if let Some(chain) = &explorer.chain {
        if let Some(reply) = crate::chain_api::handle(explorer, chain, request, cancel) {
            return reply;
        }
    }
    match request.path {
        "/" | "/index.html" => {
            if !matches!(request.method, "GET" | "HEAD") {
                return Reply::error(405, "method", "the page is served to GET");
            }
            page(explorer, request.query)
        }
        "/app.js" => Reply::ok("text/javascript; charset=utf-8", SCRIPT),
        "/style.css" => Reply::ok("text/css; charset=utf-8", STYLE),
        "/favicon.ico" => Reply {
            status: 204,
            content_type: "image/x-icon",
            body: Vec::new(),
            download: None,
        },
        path => {
            let Some(view) = path
                .strip_prefix("/api/")
                .or_else(|| path.strip_prefix("/download/"))
            else {
                return not_found(path);
            };
            if path == "/api/score" && request.method == "POST" {
                return score_with_reference(explorer, request);
            }
            let state = match request_state(request) {
                Ok(state) => state,
                Err(reply) => return reply,
            };
            let download = path.starts_with("/download/");
            match (download, view) {
                (false, "fields") => fields(explorer),
                (false, "stability") => match explorer.stability(&state) {
                    Ok(report) => Reply::json(&report),
                    Err(e) => e.into(),
                },
                (false, "chart") => explorer
                    .chart_with_cancel(&state, cancel)
                    .map_or_else(Reply::from, |v| Reply::json(&v)),
                (false, "response") => explorer
                    .response_with_cancel(&state, cancel)
                    .map_or_else(Reply::from, |v| Reply::json(&v)),
                (false, "frf") => explorer
                    .frf(&state)
                    .map_or_else(Reply::from, |v| Reply::json(&v)),
                (false, "score") => explorer
                    .score(&state)
                    .map_or_else(Reply::from, |v| Reply::json(&v)),
                (false, "params") | (true, "params.json") => explorer
                    .params(&state)
                    .map_or_else(Reply::from, |p| Reply::json(&p))
                    .download_if(download, "params.json"),
                (true, "chart.svg") => explorer
                    .chart(&state)
                    .map_or_else(Reply::from, |v| Reply::ok(SVG, v.svg))
                    .download("chart.svg"),
                (true, "response.svg") => explorer
                    .response(&state)
                    .map_or_else(Reply::from, |v| Reply::ok(SVG, v.svg))
                    .download("response.svg"),
                (true, "response.csv") => explorer
                    .response(&state)
                    .map_or_else(Reply::from, |v| Reply::ok("text/csv; charset=utf-8", v.csv))
                    .download("response.csv"),
                (true, "frf.svg") => explorer
                    .frf(&state)
                    .map_or_else(Reply::from, |v| Reply::ok(SVG, v.svg))
                    .download("frf.svg"),
                _ => not_found(path),
            }
        }
    }
}

/// `POST /api/score` with `{"reference": {…}, fields…}`: the score against a reference
/// the page loaded (the body's cap, [`MAX_BODY_BYTES`], bounds it), the other keys the
/// state. Without `reference`, the explorer's own.
fn score_with_reference(explorer: &Explorer, request: &Request) -> Reply {
    if request.body.len() > MAX_BODY_BYTES {
        return body_too_large();
    }
    if !request.query.is_empty() {
        return Reply::error(
            400,
            "query",
            "a POST request gives its state in the body, not the query",
        );
    }
    let mut object = match serde_json::from_slice::<serde_json::Value>(request.body) {
        Ok(serde_json::Value::Object(map)) => map,
        Ok(_) => return Reply::error(400, "body", "must be a JSON object of fields"),
        Err(e) => return Reply::error(400, "body", &format!("not valid JSON: {e}")),
    };
    let reference = match object.remove("reference") {
        Some(value) => match dec_signal::likeness::Reference::from_json_str(&value.to_string()) {
            Ok(reference) => Some(reference),
            Err(e) => return Reply::error(400, "reference", &e.to_string()),
        },
        None => None,
    };
    let rest = serde_json::Value::Object(object).to_string();
    let state = match State::from_json(rest.as_bytes()) {
        Ok(state) => state,
        Err(e) => return e.into(),
    };
    explorer
        .score_against(&state, reference.as_ref())
        .map_or_else(Reply::from, |v| Reply::json(&v))
}

trait DownloadIf {
    fn download_if(self, yes: bool, name: &'static str) -> Self;
}

impl DownloadIf for Reply {
    fn download_if(self, yes: bool, name: &'static str) -> Self {
        if yes {
            self.download(name)
        } else {
            self
        }
    }
}

pub(crate) fn not_found(path: &str) -> Reply {
    let shown: String = path.chars().take(80).collect();
    Reply::error(404, "path", &format!("{shown} is not served"))
}

/// The fields with their base values.
fn fields(explorer: &Explorer) -> Reply {
    #[derive(Serialize)]
    struct Field<'a> {
        #[serde(flatten)]
        spec: &'a crate::state::FieldSpec,
        default: Option<serde_json::Value>,
    }
    #[derive(Serialize)]
    struct Fields<'a> {
        source: &'a str,
        reference: bool,
        fields: Vec<Field<'a>>,
    }
    Reply::json(&Fields {
        source: &explorer.source,
        reference: explorer.reference.is_some(),
        fields: FIELDS
            .iter()
            .map(|spec| Field {
                spec,
                default: explorer.default_value(spec.name),
            })
            .collect(),
    })
}

/// Text safe inside HTML.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The verdict, its reason and the delay margin as the page shows them.
pub struct Summary {
    /// `lyapunov_stable`, `unstable`, …
    pub verdict: String,
    /// The report's reason.
    pub reason: String,
    /// The delay margin, e.g. `0.108237 s`, or why there is none.
    pub margin: String,
}

/// The page's summary of `dec stability`'s report.
pub fn summary(report: &dec_stability::StabilityReport) -> Summary {
    let margin = match report.delay_analysis.as_ref() {
        Some(d) => match &d.margin {
            Some(m) => format!("{} s", dec_plot::reproduce::sig(m.delay)),
            None => format!("none ({})", d.margin_note),
        },
        None => "none".to_string(),
    };
    Summary {
        verdict: report.verdict.as_str().to_string(),
        reason: report.verdict_reason.clone(),
        margin,
    }
}

/// The page with the state's verdict and margin rendered in (so a page loaded as
/// `/?delay=0.15` shows them before any script runs), or the error of a bad state.
fn page(explorer: &Explorer, query: &str) -> Reply {
    let summary = State::from_query(query)
        .map_err(ViewError::from)
        .and_then(|state| explorer.stability(&state))
        .map(|report| summary(&report));
    page_of(explorer, summary)
}

/// The page with a summary rendered in, or the error that stopped it (its status and
/// message); the single link's page and the chain's share it.
pub(crate) fn page_of(explorer: &Explorer, summary: Result<Summary, ViewError>) -> Reply {
    let (status, verdict, reason, margin, error) = match summary {
        Ok(s) => (200, s.verdict, s.reason, s.margin, String::new()),
        Err(e) => {
            let status = Reply::from(e.clone()).status;
            (status, "—".into(), String::new(), "—".into(), e.to_string())
        }
    };
    let html = PAGE
        .replace("{{verdict}}", &escape(&verdict))
        .replace("{{verdict_class}}", &escape(&verdict))
        .replace("{{reason}}", &escape(&reason))
        .replace("{{margin}}", &escape(&margin))
        .replace("{{error}}", &escape(&error))
        .replace("{{source}}", &escape(&explorer.source));
    Reply {
        status,
        content_type: "text/html; charset=utf-8",
        body: html.into_bytes(),
        download: None,
    }
}
