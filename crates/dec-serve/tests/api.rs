//! The request layer without sockets: bad input gets 4xx naming the field (never a panic
//! or a 500), the page carries the state's verdict, and the views agree with the library
//! calls they stand for.

use dec_model::Params;
use dec_serve::{handle, Explorer, Reply, Request};
use serde_json::Value;

fn explorer() -> Explorer {
    Explorer::new(Params::human(), "the human preset", None)
}

fn call(explorer: &Explorer, method: &str, path: &str, query: &str, body: &[u8]) -> Reply {
    handle(
        explorer,
        &Request {
            method,
            path,
            query,
            body,
        },
    )
}

fn json(reply: &Reply) -> Value {
    serde_json::from_slice(&reply.body).expect("JSON reply")
}

#[test]
fn a_ten_megabyte_body_is_refused() {
    let body = vec![b'{'; 10 * 1024 * 1024];
    let reply = call(&explorer(), "POST", "/api/chart", "", &body);
    assert_eq!(reply.status, 413);
    assert_eq!(json(&reply)["field"], "body");
}

/// A small deterministic generator (64-bit LCG) for the adversarial loop.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[(self.next() as usize) % items.len()]
    }
}

#[test]
fn a_thousand_adversarial_requests_get_answers_naming_their_field() {
    let explorer = explorer();
    let names = [
        "kp",
        "kd",
        "delay",
        "dead_band",
        "mass",
        "inertia",
        "fraction",
        "chart_n",
        "t_end",
        "stimulus",
        "kp_min",
        "bogus",
        "",
        "%00",
        "kp%5B%5D",
    ];
    let values = [
        "NaN",
        "nan",
        "inf",
        "-inf",
        "1e308",
        "-1e308",
        "1e-320",
        "0",
        "-0",
        "",
        "abc",
        "0x10",
        "1e6",
        "1000001",
        "-3",
        "2.5",
        "%ff",
        "prts",
        "1;2",
        "9999999999999999999999",
    ];
    let mut rng = Lcg(7);
    for i in 0..1000 {
        let pairs: Vec<String> = (0..1 + rng.next() % 3)
            .map(|_| format!("{}={}", rng.pick(&names), rng.pick(&values)))
            .collect();
        let query = pairs.join("&");
        // Only the cheap routes in the loop; every route's parsing is the same.
        let path = if i % 2 == 0 {
            "/api/params"
        } else {
            "/api/fields"
        };
        let reply = call(&explorer, "GET", path, &query, b"");
        match reply.status {
            200 => {}
            400 => {
                let v = json(&reply);
                let field = v["field"].as_str().unwrap();
                let error = v["error"].as_str().unwrap();
                assert!(error.starts_with(&format!("{field}: ")), "{query}: {error}");
                let named: Vec<String> = form_urlencoded::parse(query.as_bytes())
                    .map(|(k, _)| match k.is_empty() {
                        true => "\"\"".to_string(),
                        false => k
                            .chars()
                            .take(40)
                            .collect::<String>()
                            .escape_debug()
                            .to_string(),
                    })
                    .collect();
                assert!(
                    field == "query" || named.iter().any(|n| n == field),
                    "{query}: the error names {field:?}"
                );
            }
            other => panic!(
                "{query}: HTTP {other}: {}",
                String::from_utf8_lossy(&reply.body)
            ),
        }
    }
}

#[test]
fn out_of_range_values_name_the_field_and_its_range() {
    let explorer = explorer();
    for (query, field) in [
        ("kp=NaN", "kp"),
        ("delay=1e300", "delay"),
        ("inertia=0", "inertia"),
        ("dead_band=-1", "dead_band"),
        ("kp_min=0&kp_max=-10", "kp_min"),
        ("unknown_field=1", "unknown_field"),
    ] {
        let reply = call(&explorer, "GET", "/api/chart", query, b"");
        assert_eq!(reply.status, 400, "{query}");
        assert_eq!(json(&reply)["field"], field, "{query}");
    }
    let reply = call(
        &explorer,
        "POST",
        "/api/stability",
        "",
        br#"{"delay": 0.1, "extra": 1}"#,
    );
    assert_eq!(reply.status, 400);
    assert_eq!(json(&reply)["field"], "extra");
    let reply = call(&explorer, "POST", "/api/stability", "delay=0.1", b"{}");
    assert_eq!(reply.status, 400);
    assert_eq!(json(&reply)["field"], "query");
}

#[test]
fn the_page_carries_the_states_verdict_and_margin() {
    let explorer = explorer();
    let reply = call(&explorer, "GET", "/", "delay=0.15", b"");
    assert_eq!(reply.status, 200);
    let page = String::from_utf8(reply.body).unwrap();
    let model = dec_model::Model::new(Params::human().with_delay(0.15).unwrap()).unwrap();
    let report = dec_stability::delay::analyse_delayed(&model).unwrap();
    assert_eq!(report.verdict.as_str(), "unstable");
    let margin = report.delay_analysis.unwrap().margin.unwrap().delay;
    assert!(page.contains(r#"<strong id="verdict" class="unstable">unstable</strong>"#));
    assert!(page.contains(&format!(
        r#"<strong id="margin">{} s</strong>"#,
        dec_plot::reproduce::sig(margin)
    )));
    // A bad state: 400, the page still served with the error, escaped.
    let reply = call(&explorer, "GET", "/", "%3Cscript%3E=1", b"");
    assert_eq!(reply.status, 400);
    let page = String::from_utf8(reply.body).unwrap();
    assert!(page.contains("&lt;script&gt;: unknown field"));
    assert!(!page.contains("<script>:"));
}

#[test]
fn the_chart_marks_the_current_gains_inside_its_axes() {
    let explorer = explorer();
    for query in [
        "kd=-600&delay=0.15&chart_n=40",
        "kp=-5000&kd=300&chart_n=30",
        "chart_n=20",
    ] {
        let view = json(&call(&explorer, "GET", "/api/chart", query, b""));
        let state = dec_serve::State::from_query(query).unwrap();
        let params = explorer.params(&state).unwrap();
        let (kp, kd) = (params.controller.kp, params.controller.kd);
        assert_eq!(view["marker"], serde_json::json!([kp, kd]), "{query}");
        let axis = |name: &str| {
            let a = view["axes"][name].as_array().unwrap().clone();
            (
                a[0].as_f64().unwrap(),
                a[1].as_f64().unwrap(),
                a[2].as_u64().unwrap(),
            )
        };
        let (p, d) = (axis("kp"), axis("kd"));
        assert!(
            p.0 <= kp && kp <= p.1 && d.0 <= kd && kd <= d.1,
            "{query}: {view}"
        );
        let counts = view["counts"].as_array().unwrap();
        let total: u64 = counts.iter().map(|c| c.as_u64().unwrap()).sum();
        assert_eq!(total, p.2 * d.2, "{query}");
        assert!(view["svg"].as_str().unwrap().starts_with("<svg"));
    }
}

#[test]
fn the_parameter_download_is_a_parameter_file_of_the_state() {
    let explorer = explorer();
    let reply = call(
        &explorer,
        "GET",
        "/download/params.json",
        "kp=-900&fraction=0.75",
        b"",
    );
    assert_eq!(reply.download, Some("params.json"));
    let params = Params::from_json_str(std::str::from_utf8(&reply.body).unwrap()).unwrap();
    assert_eq!(params.controller.kp, -900.0);
    assert_eq!(params.gravity_compensation.fraction, Some(0.75));
    assert_eq!(params.body, Params::human().body);
}

#[test]
fn every_stimulus_gives_a_response_from_rest() {
    let explorer = explorer();
    for query in [
        "stimulus=sine&sine_deg=2&sine_hz=0.5&t_end=10",
        "stimulus=step&step_deg_s=1&t_end=5",
        "stimulus=prts&sequence=prts80&t_end=20",
        "t_end=300",
    ] {
        let view = json(&call(&explorer, "GET", "/api/response", query, b""));
        let rows = view["rows"].as_u64().unwrap();
        assert!((2..=6001).contains(&rows), "{query}: {rows}");
        assert!(view["max_sway"].as_f64().unwrap() > 0.0, "{query}");
    }
    // Before the step at t = 1 s the body is at rest.
    let csv = call(
        &explorer,
        "GET",
        "/download/response.csv",
        "stimulus=step&t_end=2",
        b"",
    );
    let text = String::from_utf8(csv.body).unwrap();
    for line in text.lines().skip(1).take(100) {
        let sway: f64 = line.split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(sway, 0.0, "{line}");
    }
}
