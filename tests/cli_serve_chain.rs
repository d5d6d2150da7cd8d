//! `dec serve --params chain.json`: a chain's explorer against `dec stability`, `dec region`,
//! `dec simulate` and `dec frf` for the same chain file (the same library calls, so the
//! same numbers after parsing), and a running computation stopped by a newer request.

use super::*;

const TWO_LINK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../params/two-link.json");

fn two_link() -> Value {
    serde_json::from_str(&std::fs::read_to_string(TWO_LINK).unwrap()).unwrap()
}

fn chain_explorer() -> dec_serve::Explorer {
    let text = std::fs::read_to_string(TWO_LINK).unwrap();
    let params = dec_model::chain::ChainParams::from_json_str(&text).unwrap();
    dec_serve::Explorer::new_chain(params, "params/two-link.json")
}

/// The two-link file with `joints[k].group.field = value` edits and the common delay.
fn chain_file(
    dir: &tempfile::TempDir,
    name: &str,
    edits: &[(usize, &str, &str, f64)],
    delay: Option<f64>,
) -> String {
    let mut params = two_link();
    for (k, group, field, value) in edits {
        params["joints"][*k][*group][*field] = serde_json::json!(value);
    }
    if let Some(delay) = delay {
        params["delay"] = serde_json::json!(delay);
    }
    let path = dir.path().join(name);
    std::fs::write(&path, params.to_string()).unwrap();
    path.display().to_string()
}

#[test]
fn the_chain_stability_endpoint_is_dec_stability() {
    let explorer = chain_explorer();
    let expected = cli_json(&["stability", "--params", TWO_LINK]);
    let got = json(&get(&explorer, "/api/stability", ""));
    assert_eq!(got, expected);
    assert_eq!(got["verdict"], "stable");

    // Every per-joint field and the common delay, against a file edited the same way.
    let dir = tempfile::tempdir().unwrap();
    let file = chain_file(
        &dir,
        "edited.json",
        &[
            (1, "controller", "kp", -50.0),
            (1, "controller", "kd", -20.0),
            (0, "controller", "kd", -230.0),
            (0, "sensory", "dead_band", 0.001),
            (1, "sensory", "leak_rate", 0.5),
            (1, "gravity_compensation", "fraction", 0.7),
        ],
        Some(0.12),
    );
    let query = "kp.hip=-50&kd.hip=-20&kd.ankle=-230&dead_band.ankle=0.001&leak_rate.hip=0.5\
                 &fraction.hip=0.7&delay=0.12";
    let expected = cli_json(&["stability", "--params", &file]);
    assert_eq!(json(&get(&explorer, "/api/stability", query)), expected);
    // The parameter download is that file, after parsing.
    let reply = get(&explorer, "/download/params.json", query);
    assert_eq!(reply.download, Some("params.json"));
    let text = std::fs::read_to_string(&file).unwrap();
    let file_params = dec_model::chain::ChainParams::from_json_str(&text).unwrap();
    assert_eq!(
        json(&reply),
        serde_json::to_value(&file_params).unwrap(),
        "the state's parameter file"
    );
    // The page carries the verdict and both margins before any script runs.
    let page = String::from_utf8(get(&explorer, "/", query).body).unwrap();
    let sig = |v: &Value| {
        v["delay"].as_f64().map_or("none".to_string(), |d| {
            format!("{} s", dec_plot::reproduce::sig(d))
        })
    };
    let margin = format!(
        "inside {}, outside {}",
        sig(&expected["delay_margin"]["inside"]),
        sig(&expected["delay_margin"]["outside"])
    );
    assert!(page.contains(&format!(
        ">{}</strong>",
        expected["verdict"].as_str().unwrap()
    )));
    assert!(
        page.contains(&format!("id=\"margin\">{margin}<")),
        "{margin}"
    );
}

#[test]
fn the_chain_chart_is_dec_region_and_the_response_dec_simulate() {
    let explorer = chain_explorer();
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("chart.svg");
    let query = "joint=hip&delay=0.14&kp_min=-80&kp_max=-20&kd_min=-50&kd_max=-5&chart_n=10";
    // chart_n is one count for both axes.
    let expected = cli_json(&[
        "region",
        "--params",
        TWO_LINK,
        "--joint",
        "hip",
        "--kp",
        "-80:-20:10",
        "--kd",
        "-50:-5:10",
        "--delay",
        "0.14",
        "--plot",
        &svg.display().to_string(),
    ]);
    let got = json(&get(&explorer, "/api/chart", query));
    assert_eq!(got["summary"], expected["summary"]);
    assert_eq!(got["joint"], "hip");
    assert_eq!(got["marker"], serde_json::json!([-42.0, -23.7]));
    assert_eq!(
        got["svg"].as_str().unwrap(),
        std::fs::read_to_string(&svg).unwrap(),
        "the figure is dec region --plot's"
    );
    // The ankle's chart marks the ankle's gains of the state.
    let ankle = json(&get(
        &explorer,
        "/api/chart",
        "joint=ankle&kp.ankle=-140&chart_n=10",
    ));
    assert_eq!(ankle["marker"], serde_json::json!([-140.0, -216.3]));

    let scenario = dir.path().join("scenario.json");
    std::fs::write(
        &scenario,
        r#"{"input": {"kind": "prts", "sequence": "peterka242",
            "state_duration": 0.25, "peak_to_peak": 0.017453292519943295}, "t_end": 8, "dt": 0.01}"#,
    )
    .unwrap();
    let expected = cli_text(&[
        "simulate",
        "--params",
        TWO_LINK,
        "--scenario",
        &scenario.display().to_string(),
        "--delay",
        "0.1",
    ]);
    let reply = get(&explorer, "/download/response.csv", "delay=0.1&t_end=8");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.download, Some("response.csv"));
    assert_eq!(String::from_utf8(reply.body).unwrap(), expected);
}

/// `dec frf --params FILE ARGS`'s one-line error, without `error: FILE: `.
fn cli_refusal(file: &str, args: &[&str]) -> String {
    let out = Command::new(DEC)
        .args(["frf", "--params", file])
        .args(args)
        .output()
        .expect("dec runs");
    assert_eq!(out.status.code(), Some(2), "dec frf {args:?}");
    let text = String::from_utf8_lossy(&out.stderr);
    text.trim_end()
        .strip_prefix(&format!("error: {file}: "))
        .unwrap_or_else(|| panic!("{text}"))
        .to_string()
}

#[test]
fn the_chain_frf_is_dec_frf_or_its_reason() {
    let explorer = chain_explorer();
    // The preset's hip has a dead band: dec frf's period map, at the page's one default
    // amplitude (1°). Prts80 at Δ = 0.05 s (a 4 s cycle) keeps a debug build at seconds.
    let got = json(&get(
        &explorer,
        "/api/frf",
        "sequence=prts80&state_duration=0.05",
    ));
    let expected = cli_json(&[
        "frf",
        "--params",
        TWO_LINK,
        "--stimulus",
        "prts:prts80:0.05",
        "--peak-to-peak",
        "1deg",
    ]);
    assert_eq!(got, expected);
    assert_eq!(got["method"], "period_map");
    assert_eq!(got["amplitudes"].as_array().map(Vec::len), Some(1));
    // With the hip's dead band 0 it is dec frf's closed form, at dec frf's five amplitudes
    // by default or at those of `frf_deg`.
    let dir = tempfile::tempdir().unwrap();
    let file = chain_file(
        &dir,
        "linear.json",
        &[(1, "sensory", "dead_band", 0.0)],
        None,
    );
    let expected = cli_json(&["frf", "--params", &file]);
    assert_eq!(expected["method"], "closed_form");
    assert_eq!(
        json(&get(&explorer, "/api/frf", "dead_band.hip=0")),
        expected
    );
    let expected = cli_json(&["frf", "--params", &file, "--peak-to-peak", "0.5deg,3deg"]);
    assert_eq!(
        json(&get(&explorer, "/api/frf", "dead_band.hip=0&frf_deg=0.5,3")),
        expected
    );
    // No periodic steady state: dec frf's reason, as a 422. At τ = 0.16 s the upright
    // (inside regime) is unstable, at 0.2 s the linear regime too.
    for delay in ["0.16", "0.2"] {
        let reply = get(&explorer, "/api/frf", &format!("delay={delay}"));
        assert_eq!(reply.status, 422, "{delay}");
        let (_, message) = error_of(&String::from_utf8_lossy(&reply.body));
        assert_eq!(message, cli_refusal(TWO_LINK, &["--delay", delay]));
    }
    // The period map's work is capped: amplitudes times the 60.5 s cycle of the default
    // PRTS, or a longer cycle, are refused naming the field (dec frf computes them).
    for (query, field, needle) in [
        (
            "frf_deg=1,2,4",
            "frf_deg",
            "3 amplitude(s) of a 60.5 s cycle",
        ),
        ("state_duration=1", "state_duration", "of a 242 s cycle"),
        ("frf_deg=1,2,3,4,5,6", "frf_deg", "more than 5 numbers"),
        ("frf_deg=1,,2", "frf_deg", "`` is not a number"),
        ("frf_deg=0", "frf_deg", "outside the explorer's range"),
    ] {
        let reply = get(&explorer, "/api/frf", query);
        assert_eq!(reply.status, 400, "{query}");
        let (f, message) = error_of(&String::from_utf8_lossy(&reply.body));
        assert_eq!(f, field, "{query}: {message}");
        assert!(message.contains(needle), "{query}: {message}");
    }
    // The period maps of one request are capped: 40 s of stimulus are 10 maps of the
    // 4 s cycle, fewer than the 25 its orbit takes (the convergence record above).
    let orbit = &got["amplitudes"][0]["orbit"];
    let needed =
        2 + orbit["newton_steps"].as_u64().unwrap() + orbit["gmres_iterations"].as_u64().unwrap();
    assert!(needed > 10, "{orbit}");
    let chain = explorer.chain.as_ref().unwrap();
    let state =
        dec_serve::ChainState::from_query("sequence=prts80&state_duration=0.05", &chain.joints())
            .unwrap();
    let token = dec_serve::Cancel::new();
    let refused = chain
        .frf_within(&explorer, &state, &token, 40.0)
        .unwrap_err();
    assert!(
        matches!(&refused, dec_serve::ViewError::Unprocessable(m) if m.contains("cap of 10 period maps")),
        "{refused}"
    );
    assert_eq!(token.units_done(), 10);
    assert!(!token.is_cancelled());
    // The score is of a single link: a 422 that says so, not a blank.
    let reply = get(&explorer, "/api/score", "");
    assert_eq!(reply.status, 422);
    assert!(String::from_utf8_lossy(&reply.body).contains("single link"));
}

#[test]
fn chain_fields_are_checked_naming_the_field() {
    let explorer = chain_explorer();
    for (query, field, needle) in [
        ("kp=-40", "kp", "kp.ankle or kp.hip"),
        ("kp.knee=-40", "kp.knee", "no joint named `knee`"),
        ("kd.hip=NaN", "kd.hip", "must be a finite number"),
        ("kd.hip=abc", "kd.hip", "is not a number"),
        (
            "leak_rate.hip=-1",
            "leak_rate.hip",
            "outside the explorer's range",
        ),
        ("mass=80", "mass", "not a field of a chain"),
        ("joint=knee", "joint", "not a joint of the chain"),
        ("kp.hip=1&kp.hip=2", "kp.hip", "given twice"),
        ("speed.hip=1", "speed.hip", "unknown field"),
    ] {
        let reply = get(&explorer, "/api/stability", query);
        assert_eq!(reply.status, 400, "{query}");
        let (f, message) = error_of(&String::from_utf8_lossy(&reply.body));
        assert_eq!(f, field, "{query}: {message}");
        assert!(message.contains(needle), "{query}: {message}");
    }
}

/// A 60 × 60 chart of the hip over gains of ±10⁵ (3,600 cells in two regimes: 7,200
/// units of work whose counts spend the explorer's whole cap of certified pieces, about
/// 6 s in a debug build here; charts of the preset's own range end within 2 s, which a
/// faster machine could finish before the newer request) superseded by a small one from
/// the same page: the first ends with 409 having done fewer units than the whole chart
/// (the server's `X-Dec-Work` count), the second is answered.
#[test]
fn a_newer_request_stops_the_running_chain_chart() {
    let server = Server::start_with(&["--params", TWO_LINK]);
    let port = server.port;
    let client = "X-Dec-Client: cancel-test\r\n";
    let slow = std::thread::spawn(move || {
        request_on(
            port,
            "GET",
            "/api/chart?joint=hip&chart_n=60&kp_min=-1e5&kp_max=1e5&kd_min=-1e5&kd_max=1e5",
            b"",
            client,
        )
    });
    // Let the slow chart start (the result holds however long it ran).
    std::thread::sleep(Duration::from_millis(500));
    let (status, _, body) = request_on(port, "GET", "/api/chart?chart_n=10", b"", client);
    assert_eq!(status, 200, "{body}");
    let (status, head, body) = slow.join().unwrap();
    assert_eq!(status, 409, "{body}");
    assert!(body.contains("superseded"), "{body}");
    let work: u64 = head
        .lines()
        .find_map(|l| l.strip_prefix("x-dec-work: "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no x-dec-work in {head}"));
    assert!(work < 7_200, "the cancelled chart did {work} units");
}

/// A period-map FRF of the preset at the page's default stimulus (Peterka's PRTS at
/// Δ = 0.25 s: a 60.5 s cycle) at two amplitudes (11 period maps of 60,500 grid steps,
/// about 5 s in a debug build here, so that a faster machine cannot finish it before the
/// newer request) superseded by a newer FRF request of the same page (the closed form,
/// instant): the first ends with 409 within a few seconds of the newer request, having
/// run fewer of its period maps than its orbit takes (the server's `X-Dec-Work` count),
/// and the second is answered.
#[test]
fn a_newer_request_stops_a_running_period_map_frf() {
    let server = Server::start_with(&["--params", TWO_LINK]);
    let port = server.port;
    let client = "X-Dec-Client: frf-cancel-test\r\n";
    let slow = std::thread::spawn(move || {
        let reply = request_on(port, "GET", "/api/frf?frf_deg=1,2", b"", client);
        (reply, std::time::Instant::now())
    });
    // Let the period map start (the result holds however far it got, and a request
    // superseded before it started is answered 409 as well).
    std::thread::sleep(Duration::from_millis(500));
    let newer = std::time::Instant::now();
    let (status, _, body) = request_on(port, "GET", "/api/frf?dead_band.hip=0", b"", client);
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("closed_form"));
    let ((status, head, body), ended) = slow.join().unwrap();
    assert_eq!(status, 409, "{body}");
    assert!(body.contains("superseded"), "{body}");
    let late = ended.saturating_duration_since(newer);
    assert!(
        late < Duration::from_secs(3),
        "the FRF ended {late:?} after"
    );
    let work: u64 = head
        .lines()
        .find_map(|l| l.strip_prefix("x-dec-work: "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no x-dec-work in {head}"));
    assert!(work < 11, "the cancelled FRF ran {work} period maps");
}
