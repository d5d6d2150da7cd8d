//! `dec serve`: the explorer's JSON against the CLI commands it stands beside (the same
//! library calls, so the same numbers after parsing), and the server under bad input over
//! a real socket (4xx naming the field, a 10 MB body refused, a loop of 1000 requests).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::Value;

const DEC: &str = env!("CARGO_BIN_EXE_dec");

/// `dec ARGS` and its stdout as JSON (exit status 0 asserted).
fn cli_json(args: &[&str]) -> Value {
    let out = Command::new(DEC).args(args).output().expect("dec runs");
    assert!(
        out.status.success(),
        "dec {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn cli_text(args: &[&str]) -> String {
    let out = Command::new(DEC).args(args).output().expect("dec runs");
    assert!(
        out.status.success(),
        "dec {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

fn explorer() -> dec_serve::Explorer {
    dec_serve::Explorer::new(dec_model::Params::human(), "the human preset", None)
}

fn explorer_without_reference() -> dec_serve::Explorer {
    explorer()
}

fn json_any(reply: &dec_serve::Reply) -> Value {
    serde_json::from_slice(&reply.body).expect("JSON reply")
}

fn get(explorer: &dec_serve::Explorer, path: &str, query: &str) -> dec_serve::Reply {
    dec_serve::handle(
        explorer,
        &dec_serve::Request {
            method: "GET",
            path,
            query,
            body: b"",
        },
    )
}

fn json(reply: &dec_serve::Reply) -> Value {
    assert_eq!(
        reply.status,
        200,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    serde_json::from_slice(&reply.body).expect("JSON reply")
}

/// The human preset with some fields replaced, as a parameter file.
fn params_file(dir: &tempfile::TempDir, edits: &[(&str, &str, f64)]) -> String {
    let mut params: Value = serde_json::from_str(dec_model::HUMAN_PRESET_JSON).unwrap();
    for (group, field, value) in edits {
        params[*group][*field] = serde_json::json!(value);
    }
    let path = dir.path().join(format!("params{}.json", edits.len()));
    std::fs::write(&path, params.to_string()).unwrap();
    path.display().to_string()
}

#[test]
fn the_stability_endpoint_is_dec_stability() {
    let explorer = explorer();
    let dir = tempfile::tempdir().unwrap();
    // The same state through the URL and through the CLI's own flags and files.
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("", vec![]),
        ("delay=0.15", vec!["--delay".into(), "0.15".into()]),
        (
            "kp=-1200&kd=-1000&delay=0.15&dead_band=0.0028",
            vec!["--delay".into(), "0.15".into()],
        ),
        (
            "kd=-600&delay=0.15",
            vec![
                "--params".into(),
                params_file(&dir, &[("controller", "kd", -600.0)]),
                "--delay".into(),
                "0.15".into(),
            ],
        ),
        (
            "kp=-900&leak_rate=0.05&mass=70&com_height=1.7&inertia=60&fraction=0.7&dead_band=0.001",
            vec![
                "--params".into(),
                params_file(
                    &dir,
                    &[
                        ("controller", "kp", -900.0),
                        ("sensory", "leak_rate", 0.05),
                        ("body", "mass", 70.0),
                        ("body", "com_height", 1.7),
                        ("body", "inertia", 60.0),
                        ("gravity_compensation", "fraction", 0.7),
                        ("sensory", "dead_band", 0.001),
                    ],
                ),
            ],
        ),
    ];
    for (query, args) in cases {
        let mut cli_args = vec!["stability".to_string()];
        cli_args.extend(args);
        let args: Vec<&str> = cli_args.iter().map(String::as_str).collect();
        let expected = cli_json(&args);
        let got = json(&get(&explorer, "/api/stability", query));
        assert_eq!(got, expected, "/api/stability?{query} against dec {args:?}");
        // POST with the state as JSON gives the same report.
        let body: serde_json::Map<String, Value> = form_pairs(query)
            .into_iter()
            .map(|(k, v)| (k, serde_json::json!(v.parse::<f64>().unwrap())))
            .collect();
        let body = Value::Object(body).to_string();
        let posted = dec_serve::handle(
            &explorer,
            &dec_serve::Request {
                method: "POST",
                path: "/api/stability",
                query: "",
                body: body.as_bytes(),
            },
        );
        assert_eq!(json(&posted), expected, "POST {body}");
    }
}

fn form_pairs(query: &str) -> Vec<(String, String)> {
    query
        .split('&')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').unwrap();
            (k.to_string(), v.to_string())
        })
        .collect()
}

#[test]
fn the_response_csv_is_dec_simulate_and_the_frf_is_dec_frf() {
    let explorer = explorer();
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("scenario.json");
    std::fs::write(
        &scenario,
        r#"{"x0": [0, 0, 0, 0], "input": {"kind": "prts", "sequence": "peterka242",
            "state_duration": 0.25, "peak_to_peak": 0.017453292519943295}, "t_end": 20, "dt": 0.01}"#,
    )
    .unwrap();
    let expected = cli_text(&[
        "simulate",
        "--scenario",
        &scenario.display().to_string(),
        "--delay",
        "0.1",
    ]);
    let reply = get(&explorer, "/download/response.csv", "delay=0.1&t_end=20");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.download, Some("response.csv"));
    assert_eq!(String::from_utf8(reply.body).unwrap(), expected);

    let expected = cli_json(&["frf", "--delay", "0.05"]);
    let got = json(&get(&explorer, "/api/frf", "delay=0.05"));
    assert_eq!(got["frf"], expected);
    assert!(got["svg"].as_str().unwrap().starts_with("<svg"));
    // `frf_deg` is `--peak-to-peak` in degrees.
    let expected = cli_json(&[
        "frf",
        "--delay",
        "0.05",
        "--peak-to-peak",
        "0.5deg,3deg",
        "--stimulus",
        "prts:prts80:0.15",
    ]);
    let got = json(&get(
        &explorer,
        "/api/frf",
        "delay=0.05&frf_deg=0.5,3&sequence=prts80&state_duration=0.15",
    ));
    assert_eq!(got["frf"], expected);
}

#[test]
fn the_score_is_dec_likeness() {
    let dir = tempfile::tempdir().unwrap();
    // A reference whose mean is the human preset's own FRF (1° p-p, peterka242, Δ = 0.25 s)
    // and Σ⁻¹ = I / 0.1²: D = 0 at the preset, |z − m| / 0.1 elsewhere.
    let frf = cli_json(&["frf", "--peak-to-peak", "1deg"]);
    let bins = frf["amplitudes"][0]["bins"].as_array().unwrap().clone();
    let n = bins.len();
    let mut inverse = vec![vec![0.0; 2 * n]; 2 * n];
    for (i, row) in inverse.iter_mut().enumerate() {
        row[i] = 100.0;
    }
    let reference = serde_json::json!({
        "frequencies_hz": bins.iter().map(|b| b["frequency_hz"].clone()).collect::<Vec<_>>(),
        "mean": {
            "re": bins.iter().map(|b| b["re"].clone()).collect::<Vec<_>>(),
            "im": bins.iter().map(|b| b["im"].clone()).collect::<Vec<_>>(),
        },
        "inverse_covariance": inverse,
    });
    let path = dir.path().join("reference.json");
    std::fs::write(&path, reference.to_string()).unwrap();
    let reference_json = reference.clone();
    let reference = dec_signal::likeness::Reference::from_json_str(&reference.to_string()).unwrap();
    let explorer = dec_serve::Explorer::new(
        dec_model::Params::human(),
        "the human preset",
        Some(reference),
    );
    let at_preset = json(&get(&explorer, "/api/score", ""));
    assert!(
        at_preset["score"].as_f64().unwrap().abs() < 1e-9,
        "{at_preset}"
    );
    let params = params_file(&dir, &[("controller", "kd", -900.0)]);
    let expected = cli_json(&[
        "likeness",
        "--params",
        &params,
        "--reference",
        &path.display().to_string(),
        "--stimulus",
        "prts:peterka242:0.25",
        "--peak-to-peak",
        "1deg",
    ]);
    let got = json(&get(&explorer, "/api/score", "kd=-900"));
    assert_eq!(got, expected);
    // A reference the page loaded: POSTed beside the state, to an explorer without one.
    let bare = explorer_without_reference();
    let body = serde_json::json!({ "kd": -900, "reference": reference_json }).to_string();
    let posted = dec_serve::handle(
        &bare,
        &dec_serve::Request {
            method: "POST",
            path: "/api/score",
            query: "",
            body: body.as_bytes(),
        },
    );
    assert_eq!(json(&posted), expected);
    let no_reference = get(&bare, "/api/score", "kd=-900");
    assert_eq!(no_reference.status, 422);
    let body = serde_json::json!({ "reference": { "frequencies_hz": [0.1] } }).to_string();
    let bad = dec_serve::handle(
        &bare,
        &dec_serve::Request {
            method: "POST",
            path: "/api/score",
            query: "",
            body: body.as_bytes(),
        },
    );
    assert_eq!(bad.status, 400);
    assert_eq!(json_any(&bad)["field"], "reference");
    // The distance by hand from the two FRFs.
    let moved = cli_json(&["frf", "--params", &params, "--peak-to-peak", "1deg"]);
    let squared: f64 = moved["amplitudes"][0]["bins"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&bins)
        .map(|(a, b)| {
            let d = |k: &str| a[k].as_f64().unwrap() - b[k].as_f64().unwrap();
            (d("re").powi(2) + d("im").powi(2)) * 100.0
        })
        .sum();
    let score = got["score"].as_f64().unwrap();
    assert!(
        (score - squared.sqrt()).abs() < 1e-9 * score.max(1.0),
        "{score} vs {}",
        squared.sqrt()
    );
}

/// A running `dec serve --port 0` and its port; killed on drop.
struct Server {
    child: Child,
    port: u16,
}

impl Server {
    fn start() -> Self {
        Self::start_with(&[])
    }

    /// `dec serve --port 0 ARGS`.
    fn start_with(args: &[&str]) -> Self {
        let mut child = Command::new(DEC)
            .args(["serve", "--port", "0"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("dec serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let port = line
            .split("http://127.0.0.1:")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no address in {line:?}"));
        Server { child, port }
    }

    /// One request (`Connection: close`): the status and the body.
    fn request(&self, method: &str, target: &str, body: &[u8]) -> (u16, String) {
        self.request_with(method, target, body, "")
    }

    /// [`Server::request`] with extra header lines (each ending in `\r\n`).
    fn request_with(&self, method: &str, target: &str, body: &[u8], extra: &str) -> (u16, String) {
        let (status, _, body) = request_on(self.port, method, target, body, extra);
        (status, body)
    }
}

/// One request to the server on `port`: the status, the head and the body.
fn request_on(
    port: u16,
    method: &str,
    target: &str,
    body: &[u8],
    extra: &str,
) -> (u16, String, String) {
    {
        let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("connects");
        stream
            .set_read_timeout(Some(Duration::from_secs(120)))
            .unwrap();
        let head = format!(
            "{method} {target} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\
             Content-Type: application/json\r\nContent-Length: {}\r\n{extra}\r\n",
            body.len()
        );
        stream.write_all(head.as_bytes()).unwrap();
        // A refused body may be cut off by the server: write what it takes.
        let mut writer = stream.try_clone().unwrap();
        let body = body.to_vec();
        let sender = std::thread::spawn(move || {
            let _ = writer.write_all(&body);
        });
        let mut reply = Vec::new();
        let _ = stream.read_to_end(&mut reply);
        let _ = sender.join();
        let text = String::from_utf8_lossy(&reply).to_string();
        let status = text
            .split(' ')
            .nth(1)
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no status line in {text:?}"));
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        (status, head.to_string(), body.to_string())
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn error_of(body: &str) -> (String, String) {
    let v: Value = serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"));
    (
        v["field"].as_str().unwrap_or_default().to_string(),
        v["error"].as_str().unwrap_or_default().to_string(),
    )
}

#[test]
fn the_server_refuses_bad_input_naming_the_field_and_survives_a_flood() {
    let server = Server::start();
    let (status, body) = server.request("GET", "/api/stability?delay=0.15", b"");
    assert_eq!(status, 200);
    let expected = cli_json(&["stability", "--delay", "0.15"]);
    assert_eq!(serde_json::from_str::<Value>(&body).unwrap(), expected);

    for (method, target, body, code, field) in [
        ("GET", "/api/stability?kp=NaN", &b""[..], 400, "kp"),
        ("GET", "/api/chart?delay=1e308", b"", 400, "delay"),
        ("GET", "/api/response?mass=-80", b"", 400, "mass"),
        ("GET", "/api/stability?colour=red", b"", 400, "colour"),
        (
            "POST",
            "/api/stability",
            br#"{"kp": -1200, "gain": 3}"#,
            400,
            "gain",
        ),
        ("POST", "/api/stability", br#"{"kd": "fast"}"#, 400, "kd"),
        ("POST", "/api/stability", b"{not json", 400, "body"),
        ("GET", "/api/chart?chart_n=100000", b"", 400, "chart_n"),
        ("GET", "/api/response?t_end=1e9", b"", 400, "t_end"),
        ("DELETE", "/api/stability", b"", 405, "method"),
        ("GET", "/nothing/here", b"", 404, "path"),
    ] {
        let (status, reply) = server.request(method, target, body);
        assert_eq!(status, code, "{method} {target}: {reply}");
        let (named, message) = error_of(&reply);
        assert_eq!(named, field, "{method} {target}: {message}");
        assert!(message.starts_with(&format!("{field}: ")), "{message}");
    }

    // 10 MB body: refused from its length, before any work.
    let big = vec![b' '; 10 * 1024 * 1024];
    let (status, reply) = server.request("POST", "/api/stability", &big);
    assert_eq!(status, 413, "{reply}");
    assert_eq!(error_of(&reply).0, "body");

    // A loop of 1000 requests: every one answered, none crashes the server.
    let targets = [
        "/api/fields",
        "/api/stability?kp=oops",
        "/api/stability?delay=-1",
        "/style.css",
        "/api/chart?kp_min=5&kp_max=1",
        "/api/stability?%ff%fe=1",
    ];
    for i in 0..1000 {
        let target = targets[i % targets.len()];
        let (status, _) = server.request("GET", target, b"");
        assert!(
            (200..500).contains(&status) && status != 500,
            "{target}: {status}"
        );
    }
    let (status, body) = server.request("GET", "/api/stability?delay=0.15", b"");
    assert_eq!(status, 200);
    assert_eq!(serde_json::from_str::<Value>(&body).unwrap(), expected);
}

#[test]
fn a_pages_waiting_request_is_superseded_by_its_newer_one() {
    use std::sync::Arc;
    use std::time::Instant;
    let server = Arc::new(Server::start());
    let expected = cli_json(&["stability", "--delay", "0.12"]);
    let page = "X-Dec-Client: page-1\r\n";
    // Two slow charts (no client id: never superseded) hold both computation slots while
    // the page sends two requests for one view; the test is conclusive only when the
    // slots were still held as the newer request was sent (else it tries again).
    for slow in [
        "/api/chart?delay=2&chart_n=300",
        "/api/chart?delay=2&chart_n=300&kp_min=-1000000&kd_min=-1000000",
    ] {
        let holders: Vec<_> = (0..2)
            .map(|_| {
                let server = Arc::clone(&server);
                std::thread::spawn(move || {
                    let status = server.request("GET", slow, b"").0;
                    (status, Instant::now())
                })
            })
            .collect();
        std::thread::sleep(Duration::from_millis(40));
        let older = {
            let server = Arc::clone(&server);
            std::thread::spawn(move || {
                server.request_with("GET", "/api/stability?delay=0.1", b"", page)
            })
        };
        std::thread::sleep(Duration::from_millis(40));
        let sent = Instant::now();
        let (status, newer) = server.request_with("GET", "/api/stability?delay=0.12", b"", page);
        let (older_status, older_reply) = older.join().unwrap();
        let done: Vec<_> = holders.into_iter().map(|h| h.join().unwrap()).collect();
        assert!(done.iter().all(|(s, _)| *s == 200));
        assert_eq!(status, 200, "{newer}");
        assert_eq!(serde_json::from_str::<Value>(&newer).unwrap(), expected);
        if done.iter().all(|(_, at)| *at > sent) {
            assert_eq!(older_status, 409, "{older_reply}");
            assert!(older_reply.contains("superseded"), "{older_reply}");
            return;
        }
    }
    panic!("the slow charts never held the slots long enough to test superseding");
}

#[test]
fn a_chain_with_a_reference_or_a_taken_port_is_bad_input() {
    // The score is of a single link's FRF: a chain with --reference is refused.
    let chain = format!("{}/../../params/two-link.json", env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference.json");
    std::fs::write(
        &reference,
        r#"{"frequencies_hz": [0.1], "mean": {"re": [1.0], "im": [0.0]}, "inverse_covariance": [[1, 0], [0, 1]]}"#,
    )
    .unwrap();
    let out = Command::new(DEC)
        .args(["serve", "--port", "0", "--params", &chain, "--reference"])
        .arg(&reference)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--reference") && err.contains("chain"),
        "{err}"
    );

    let server = Server::start();
    let out = Command::new(DEC)
        .args(["serve", "--port", &server.port.to_string()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--port") && err.contains("cannot listen"),
        "{err}"
    );
}

#[path = "cli_serve_chain.rs"]
mod chain;
