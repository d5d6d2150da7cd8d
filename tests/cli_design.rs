//! The `dec design`, `dec region` and `dec robust` commands, end to end.
//!
//! The binary comes from `support::dec` (these tests are targets of dec-cli,
//! so cargo builds it first and passes CARGO_BIN_EXE_dec); it runs from the
//! workspace root.

mod support;

use std::process::Output;

use serde_json::Value;

fn dec(args: &[&str]) -> Output {
    support::dec(args)
}

fn json_ok(args: &[&str]) -> Value {
    let out = dec(args);
    assert!(
        out.status.success(),
        "dec {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty());
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Asserts exit 2, nothing on stdout, one line on stderr that mentions `needle`.
fn bad_input(args: &[&str], needle: &str) {
    let out = dec(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "dec {args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "dec {args:?} printed to stdout");
    assert!(
        stderr.contains(needle),
        "dec {args:?}: `{stderr}` lacks `{needle}`"
    );
}

/// Rounds to 12 significant digits, and sets |x| < 1e-12 to 0: faer's
/// eigenvalues differ between platforms (SIMD paths) by a few ulps of ‖A‖,
/// which is ~1e-15 here, so 12 digits are stable and nothing more is hidden.
fn round(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        return 0.0;
    }
    let digits = 11 - x.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits);
    (x * scale).round() / scale
}

/// Rounds the numbers inside a sentence the same way (verdict reasons print floats).
fn round_text(s: &str) -> String {
    let mut out = String::new();
    let mut token = String::new();
    let flush = |token: &mut String, out: &mut String| {
        match token.parse::<f64>() {
            Ok(x) if token.contains('.') => out.push_str(&format!("{}", round(x))),
            _ => out.push_str(token),
        }
        token.clear();
    };
    for ch in s.chars() {
        if ch.is_ascii_digit()
            || ch == '.'
            || (ch == 'e' && !token.is_empty())
            || ((ch == '-' || ch == '+') && token.ends_with('e'))
        {
            token.push(ch);
        } else {
            flush(&mut token, &mut out);
            out.push(ch);
        }
    }
    flush(&mut token, &mut out);
    out
}

fn rounded(v: &Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => serde_json::json!(round(n.as_f64().unwrap_or(0.0))),
        Value::String(s) => Value::String(round_text(s)),
        Value::Array(a) => Value::Array(a.iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), rounded(v))).collect()),
        other => other.clone(),
    }
}

fn counterexample_params() -> tempfile::NamedTempFile {
    let mut params: Value = serde_json::from_str(dec_model::HUMAN_PRESET_JSON).unwrap();
    params["controller"]["kd"] = serde_json::json!(-39.0);
    let file = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(file.path(), params.to_string()).unwrap();
    file
}

fn write_temp(text: &str) -> tempfile::NamedTempFile {
    let file = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(file.path(), text).unwrap();
    file
}

#[test]
fn design_human_preset_snapshot() {
    let v = json_ok(&["design", "--natural-frequency", "3", "--damping", "0.7"]);
    // Hand check: K_d^a = -2·0.7·3·71.55 - 39.32, K_p^a = -9·71.55 - 157.31 - 1412.64 + 1130.112.
    let kd = v["gains"]["kd"].as_f64().unwrap();
    let kp = v["gains"]["kp"].as_f64().unwrap();
    assert!((kd - (-300.51 - 39.32)).abs() < 1e-9);
    assert!((kp - (-643.95 - 157.31 - 1412.64 + 1130.112)).abs() < 1e-9);
    assert!(v["placement_error"].as_f64().unwrap() < 1e-10);
    insta::assert_json_snapshot!("design_human_w3_z07", rounded(&v));
}

#[test]
fn design_reproduces_the_kd_minus_39_counterexample() {
    // The dominant pair of K_p^a = -1200, K_d^a = -39: λ² - a2 λ - (a1 + a3) with
    // a2 = 0.32/71.55 and -(a1 + a3) = 760.162/71.55.
    let a2: f64 = 0.32 / 71.55;
    let q0: f64 = 760.162 / 71.55;
    let re = a2 / 2.0;
    let im = (q0 - re * re).sqrt();
    let poles = format!("{re}+{im}i,{re}-{im}i");
    bad_input(&["design", "--poles", &poles], "--allow-unstable");
    let v = json_ok(&["design", "--poles", &poles, "--allow-unstable"]);
    assert!((v["gains"]["kd"].as_f64().unwrap() + 39.0).abs() < 1e-9);
    assert!((v["gains"]["kp"].as_f64().unwrap() + 1200.0).abs() < 1e-9);
    assert_eq!(v["lemma1"]["all_hold"], true);
    assert_eq!(v["verdict"], "unstable");
    insta::assert_json_snapshot!("design_counterexample_kd_minus_39", rounded(&v));
}

/// ζ = 0: K_d^a = -K_d^p exactly, the pair ±3i on the imaginary axis. Lyapunov stable,
/// and no warning may call the designed matrix unstable: the Lemma 1 warning says the
/// reduced matrix is on the stability boundary.
#[test]
fn design_with_zero_damping_is_on_the_boundary() {
    let v = json_ok(&["design", "--natural-frequency", "3", "--damping", "0"]);
    assert_eq!(v["verdict"], "lyapunov_stable");
    assert_eq!(v["gains"]["kd"], -39.32);
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings.iter().all(|w| !w.contains("not stable")),
        "{warnings:?}"
    );
    assert!(
        warnings.iter().any(|w| w.contains("stability boundary")),
        "{warnings:?}"
    );
    // Sorted like the eigenvalues, by real part first: the pair (re 0) precedes -c_L.
    let roots = v["exact_conditions"]["closed_form_eigenvalues"]
        .as_array()
        .unwrap();
    assert_eq!(roots[0]["re"], 0.0);
    assert!(roots[0]["im"].as_f64().unwrap() > 0.0);
    assert_eq!(roots[2]["re"], -0.0125);
    insta::assert_json_snapshot!("design_human_w3_z0", rounded(&v));
}

#[test]
fn design_writes_a_parameter_file_that_dec_stability_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("designed.json");
    let out_text = out.to_str().unwrap();
    let v = json_ok(&["design", "--poles", "-1,-4", "--write-params", out_text]);
    let written: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(written["controller"]["kp"], v["gains"]["kp"]);
    assert_eq!(written["controller"]["kd"], v["gains"]["kd"]);
    // Independent check: the stability command on the written file sees the poles.
    let report = json_ok(&["stability", "--params", out_text]);
    let eig: Vec<(f64, f64)> = report["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e["re"].as_f64().unwrap(), e["im"].as_f64().unwrap()))
        .collect();
    for pole in [-1.0, -4.0] {
        assert!(
            eig.iter()
                .any(|&(re, im)| (re - pole).abs() < 1e-10 && im.abs() < 1e-10),
            "{eig:?}"
        );
    }
}

#[test]
fn design_rejects_bad_requests() {
    bad_input(
        &["design", "--natural-frequency", "0", "--damping", "0.7"],
        "--natural-frequency",
    );
    bad_input(
        &["design", "--natural-frequency", "2", "--damping", "-0.2"],
        "--damping",
    );
    bad_input(
        &["design", "--natural-frequency", "nan", "--damping", "0.2"],
        "--natural-frequency",
    );
    bad_input(&["design", "--poles", "-1+2i,-1+2i"], "--poles");
    bad_input(&["design", "--poles", "-1+2i"], "--poles");
    bad_input(&["design", "--poles", "-1,abc"], "--poles");
    bad_input(&["design", "--poles", "2,-1"], "--allow-unstable");
    bad_input(&["design", "--natural-frequency", "2"], "--damping");
    bad_input(&["design"], "--natural-frequency");
    bad_input(
        &[
            "design",
            "--poles",
            "-1,-2",
            "--natural-frequency",
            "2",
            "--damping",
            "1",
        ],
        "--poles",
    );
    bad_input(
        &[
            "design",
            "--params",
            "/nonexistent/p.json",
            "--poles",
            "-1,-2",
        ],
        "/nonexistent/p.json",
    );
}

#[test]
fn region_json_has_the_band_and_agrees_with_dec_stability() {
    let v = json_ok(&["region", "--kp", "-3000:0:31", "--kd", "-40:-38:21"]);
    assert_eq!(v["boundaries"]["damping_kd"], -39.32);
    let band = &v["counterexample_band"];
    assert!(band["kd_min"].as_f64().unwrap() < -39.0 && -39.0 < band["kd_max"].as_f64().unwrap());
    // Row K_d^a = -39 (index 10), column K_p^a = -1200 (index 18).
    assert_eq!(v["kd_values"][10], -39.0);
    assert_eq!(v["kp_values"][18], -1200.0);
    assert_eq!(v["verdict"][10][18], "unstable");
    assert_eq!(v["lemma1_claims_stable"][10][18], true);
    // dec stability on the same gains says the same.
    let params = counterexample_params();
    let report = json_ok(&["stability", "--params", params.path().to_str().unwrap()]);
    assert_eq!(report["verdict"], "unstable");
    let faer_max = report["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["re"].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    let abscissa = v["spectral_abscissa"][10][18].as_f64().unwrap();
    assert!(
        (abscissa - faer_max).abs() < 1e-12,
        "{abscissa} vs {faer_max}"
    );
    assert!(
        v["summary"]["lemma1_counterexample_points"]
            .as_u64()
            .unwrap()
            > 0
    );
}

#[test]
fn region_csv_matches_json_and_plot_is_deterministic() {
    let j = json_ok(&["region", "--kp", "-2000:0:5", "--kd", "-100:0:4"]);
    let out = dec(&[
        "region",
        "--kp",
        "-2000:0:5",
        "--kd",
        "-100:0:4",
        "--format",
        "csv",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "kp,kd,verdict,spectral_abscissa,lemma1_claims_stable"
    );
    assert_eq!(lines.len(), 1 + 20);
    for (k, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let (r, c) = (k / 5, k % 5);
        assert_eq!(
            serde_json::from_str::<f64>(f[0]).unwrap(),
            j["kp_values"][c].as_f64().unwrap()
        );
        assert_eq!(
            serde_json::from_str::<f64>(f[1]).unwrap(),
            j["kd_values"][r].as_f64().unwrap()
        );
        assert_eq!(f[2], j["verdict"][r][c].as_str().unwrap());
        // The same parser on both sides: serde_json's default float parsing is not
        // correctly rounded, so equal digits must go through it both times.
        let csv_value: f64 = serde_json::from_str(f[3]).unwrap();
        assert_eq!(csv_value, j["spectral_abscissa"][r][c].as_f64().unwrap());
        assert_eq!(f[4], j["lemma1_claims_stable"][r][c].to_string());
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.svg"), dir.path().join("b.svg"));
    for path in [&a, &b] {
        let out = dec(&[
            "region",
            "--kp",
            "-3000:0:120",
            "--kd",
            "-60:-20:90",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert!(out.status.success());
    }
    let svg_a = std::fs::read(&a).unwrap();
    assert_eq!(svg_a, std::fs::read(&b).unwrap());
    let svg = String::from_utf8(svg_a).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("counterexample band"));
    // K_p^a typeset with its indices, and the figure meets the checked rules of
    // docs/figures.md.
    assert!(svg.contains(r#"K<tspan baseline-shift="sub" font-size="70%">p</tspan>"#));
    assert_eq!(dec_plot::lint::lint(&svg), Vec::<String>::new());
}

#[test]
fn region_rejects_bad_axes() {
    bad_input(&["region", "--kp", "-3000:0", "--kd", "-1:0:2"], "--kp");
    bad_input(&["region", "--kp", "-3000:0:x", "--kd", "-1:0:2"], "--kp");
    bad_input(&["region", "--kp", "-3000:0:10", "--kd", "0:-1:2"], "--kd");
    bad_input(&["region", "--kp", "-3000:0:10", "--kd", "0:inf:2"], "--kd");
    bad_input(&["region", "--kp", "-3000:0:0", "--kd", "-1:0:2"], "--kp");
    bad_input(
        &["region", "--kp", "0:1:100000", "--kd", "0:1:100000"],
        "limit",
    );
    bad_input(
        &[
            "region", "--kp", "0:1:2", "--kd", "0:1:2", "--format", "xml",
        ],
        "--format",
    );
}

/// Axes whose span MAX - MIN overflows used to hang the plot and print `null` abscissas
/// without it; they are refused (exit 2) with the flag named and the bounds readable.
#[test]
fn region_refuses_axes_whose_span_overflows() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("r.svg");
    let plot = plot.to_str().unwrap();
    for (kp, kd, flag) in [
        ("-1e308:1e308:3", "0:1:2", "--kp"),
        ("0:1:2", "-1e308:1e308:3", "--kd"),
    ] {
        for with_plot in [false, true] {
            let mut args = vec!["region", "--kp", kp, "--kd", kd];
            if with_plot {
                args.extend(["--plot", plot]);
            }
            bad_input(&args, flag);
            let err = String::from_utf8_lossy(&dec(&args).stderr).to_string();
            assert!(err.contains("-1e308:1e308:3"), "{err}");
            assert!(err.len() < 200, "readable message: {err}");
        }
    }
    assert!(!std::path::Path::new(plot).exists());
    // Extreme but finite spans and single points: finite JSON, and the plot is drawn.
    for (kp, kd) in [
        ("0:1e308:3", "-1e308:0:3"),
        ("1.7e308:1.7e308:1", "-1.7e308:-1.7e308:1"),
        ("0:1e-300:3", "0:5e-324:2"),
    ] {
        let v = json_ok(&["region", "--kp", kp, "--kd", kd, "--plot", plot]);
        let rows = v["spectral_abscissa"].as_array().expect("rows");
        let finite = rows
            .iter()
            .flat_map(|r| r.as_array().expect("row"))
            .all(|a| a.as_f64().is_some_and(f64::is_finite));
        assert!(finite, "{kp} {kd}: {rows:?}");
        assert!(std::fs::read_to_string(plot).unwrap().starts_with("<svg"));
        std::fs::remove_file(plot).unwrap();
    }
}

/// `dec region | head -1`: the reader closing the pipe is a normal end (exit 0, silent).
#[test]
fn region_into_a_closed_pipe_exits_0() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(support::dec_binary())
        .args([
            "region",
            "--kp",
            "-3000:0:300",
            "--kd",
            "-2000:0:300",
            "--format",
            "csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end at once: the ~5 MB of CSV cannot all fit in the pipe buffer.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A `--plot` whose folder is missing or that is a directory is refused before any work.
#[test]
fn region_refuses_bad_plot_targets_first() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nodir/x.svg");
    let here = dir.path().to_str().unwrap();
    for target in [missing.to_str().unwrap(), here] {
        bad_input(
            &[
                "region",
                "--kp",
                "-3000:0:10",
                "--kd",
                "-100:0:10",
                "--plot",
                target,
            ],
            "--plot",
        );
    }
}

const HUMAN_BOX: &str = r#"{
  "body": { "mass": [70, 90], "com_height": [1.7, 1.9], "inertia": [60, 80] },
  "passive": { "stiffness": [140, 175], "damping": [30, 50] },
  "gravity_compensation": { "fraction": [0.75, 0.85] },
  "sensory": { "leak_rate": [0.01, 0.02] }
}"#;

#[test]
fn robust_human_preset_snapshot() {
    let u = write_temp(HUMAN_BOX);
    let v = json_ok(&["robust", "--uncertainty", u.path().to_str().unwrap()]);
    // Seven parameters vary (gravity does not): 2^7 vertices.
    assert_eq!(v["vertex_count"], 128);
    // Hand check of the stiffness worst case: K_G = 0.75·m₀gh₀, m = 90, h = 1.9, K_p^p = 175:
    // 0.75·1412.64 - 90·9.81·1.9 - 175 + 1200.
    let worst = v["exact_conditions"]["stiffness"]["worst_margin"]
        .as_f64()
        .unwrap();
    assert!((worst - (0.75 * 1412.64 - 90.0 * 9.81 * 1.9 - 175.0 + 1200.0)).abs() < 1e-9);
    assert_eq!(v["verdict"], "robustly_stable");
    insta::assert_json_snapshot!("robust_human_box", rounded(&v));
}

#[test]
fn robust_counterexample_snapshot() {
    let params = counterexample_params();
    let u = write_temp(r#"{"body": {"mass": [75, 85]}, "passive": {"damping": [39.1, 39.5]}}"#);
    let v = json_ok(&[
        "robust",
        "--params",
        params.path().to_str().unwrap(),
        "--uncertainty",
        u.path().to_str().unwrap(),
    ]);
    assert_eq!(v["verdict"], "not_robust");
    assert_eq!(v["lemma1"]["claims_stable_on_box"], true);
    insta::assert_json_snapshot!("robust_counterexample_kd_minus_39", rounded(&v));
}

/// `{}` is a valid box of one point, the nominal parameters: one vertex, nothing varies,
/// and every worst margin is the nominal one.
#[test]
fn robust_empty_object_is_the_nominal_point() {
    let u = write_temp("{}");
    let v = json_ok(&["robust", "--uncertainty", u.path().to_str().unwrap()]);
    assert_eq!(v["vertex_count"], 1);
    let stiffness = &v["exact_conditions"]["stiffness"];
    assert_eq!(stiffness["worst_margin"], stiffness["nominal_margin"]);
}

#[test]
fn robust_rejects_bad_files() {
    for (text, needle) in [
        (r#"{"body": {"mass": [90, 70]}}"#, "body.mass"),
        (r#"{"body": {"mass": 80}}"#, "body.mass"),
        (r#"{"body": {"height": [1, 2]}}"#, "height"),
        (
            r#"{"sensory": {"leak_rate": [-1, 1]}}"#,
            "sensory.leak_rate",
        ),
        (
            r#"{"gravity_compensation": {"gain": [1, 2], "fraction": [0.5, 0.6]}}"#,
            "gravity_compensation",
        ),
        ("{", "."),
        // Intervals that make A overflow name the field (were exit 3 from the analysis).
        (r#"{"body": {"mass": [1, 1e308]}}"#, "body.mass"),
        (
            r#"{"body": {"mass": [70, 90]}, "passive": {"damping": [1, 1e308]}}"#,
            "passive.damping",
        ),
        // serde reads structs from arrays too; the file and its sections must be objects.
        ("[]", "expected an object"),
        (r#"{"body": []}"#, "body: expected an object"),
        // An empty file names the document, not a blank field.
        ("", "uncertainty: the file is empty"),
        ("  \n", "uncertainty: the file is empty"),
    ] {
        let u = write_temp(text);
        bad_input(
            &["robust", "--uncertainty", u.path().to_str().unwrap()],
            needle,
        );
    }
    bad_input(
        &["robust", "--uncertainty", "/nonexistent/u.json"],
        "/nonexistent/u.json",
    );
    bad_input(&["robust"], "--uncertainty");
}
