//! `dec stability`: snapshot reports and exit codes on good and bad input.

mod support;

use support::{dec, round_json, stderr, stdout};

/// The report as JSON, rounded to 12 significant digits (magnitudes below
/// 1e-12 to zero): eigenvalue solvers differ in the last bits between platforms.
fn report(args: &[&str]) -> serde_json::Value {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let mut value: serde_json::Value =
        serde_json::from_str(&stdout(&out)).expect("stdout is one JSON object");
    round_json(&mut value, 12, 1e-12);
    value
}

#[test]
fn human_preset_is_the_default() {
    let default = report(&["stability"]);
    let explicit = report(&["stability", "--params", "params/human.json"]);
    assert_eq!(default, explicit);
    assert_eq!(default["verdict"], "lyapunov_stable");
    insta::assert_json_snapshot!("stability_human", default);
}

#[test]
fn paper_literal_reading_is_unstable() {
    let r = report(&["stability", "--params", "params/paper-literal.json"]);
    assert_eq!(r["verdict"], "unstable");
    assert_eq!(r["lemma1"]["ineq3"]["holds"], false);
    let top = r["eigenvalues"][0]["re"].as_f64().unwrap();
    assert!((top - 0.37385).abs() < 1e-4, "{top}");
    insta::assert_json_snapshot!("stability_paper_literal", r);
}

#[test]
fn lemma1_counterexample() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/lemma1-counterexample.json",
    ]);
    assert_eq!(r["lemma1"]["all_hold"], true);
    assert_eq!(r["verdict"], "unstable");
    assert_eq!(r["exact_conditions"]["lemma1_sufficient_here"], false);
    let e = &r["eigenvalues"][0];
    assert!((e["re"].as_f64().unwrap() - 0.00224).abs() < 1e-5);
    assert!((e["im"].as_f64().unwrap().abs() - 3.259).abs() < 1e-3);
    insta::assert_json_snapshot!("stability_lemma1_counterexample", r);
}

#[test]
fn leak_rate_zero_gives_semisimple_double_zero() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/leak-rate-zero.json",
    ]);
    assert_eq!(r["zero_eigenvalue"]["algebraic_multiplicity"], 2);
    assert_eq!(r["zero_eigenvalue"]["geometric_multiplicity"], 2);
    assert_eq!(r["zero_eigenvalue"]["semisimple"], true);
    assert_eq!(r["verdict"], "lyapunov_stable");
    assert!(!r["warnings"].as_array().unwrap().is_empty());
    insta::assert_json_snapshot!("stability_leak_rate_zero", r);
}

#[test]
fn defective_double_zero() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/defective-double-zero.json",
    ]);
    assert_eq!(r["zero_eigenvalue"]["algebraic_multiplicity"], 2);
    assert_eq!(r["zero_eigenvalue"]["geometric_multiplicity"], 1);
    assert_eq!(r["zero_eigenvalue"]["semisimple"], false);
    assert_eq!(r["verdict"], "unstable");
    insta::assert_json_snapshot!("stability_defective_double_zero", r);
}

#[test]
fn double_zero_is_semisimple_when_gravity_is_fully_compensated() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/semisimple-double-zero.json",
    ]);
    assert_eq!(r["zero_eigenvalue"]["algebraic_multiplicity"], 2);
    assert_eq!(r["zero_eigenvalue"]["geometric_multiplicity"], 2);
    assert_eq!(r["verdict"], "lyapunov_stable");
}

#[test]
fn pair_on_the_imaginary_axis() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/imaginary-pair.json",
    ]);
    assert_eq!(r["verdict"], "lyapunov_stable");
    let axis = r["imaginary_axis"].as_array().unwrap();
    assert_eq!(axis.len(), 3, "zero and the pair ±iω");
    for entry in &axis[1..] {
        assert_eq!(entry["semisimple"], true);
        assert_eq!(entry["value"]["re"], 0.0);
    }
    insta::assert_json_snapshot!("stability_imaginary_pair", r);
}

#[test]
fn fail_unstable_sets_exit_status() {
    let out = dec(&[
        "stability",
        "--params",
        "params/paper-literal.json",
        "--fail-unstable",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!stdout(&out).is_empty(), "the report is still printed");
    let out = dec(&["stability", "--fail-unstable"]);
    assert_eq!(out.status.code(), Some(0));
    let out = dec(&["stability", "--params", "params/paper-literal.json"]);
    assert_eq!(out.status.code(), Some(0));
}

fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dec-cli-stability-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Exit 2, nothing on stdout, one line on stderr that contains `needle`.
fn assert_bad_input(args: &[&str], needle: &str) {
    let out = dec(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "args {args:?}, stderr {err}");
    assert!(stdout(&out).is_empty(), "stdout must stay empty");
    assert!(err.contains(needle), "stderr {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_exits_2_naming_the_fault() {
    assert_bad_input(
        &["stability", "--params", "no/such/file.json"],
        "no/such/file.json",
    );
    let cases: &[(&str, &str, &str)] = &[
        ("empty.json", "", "EOF"),
        ("malformed.json", "{\"body\": {", "EOF"),
        ("array.json", "[1, 2]", "invalid type"),
        (
            "unknown.json",
            &human_with(r#""kd": -1000.0"#, r#""kd": -1000.0, "ki": 1"#),
            "unknown field `ki`",
        ),
        (
            "string.json",
            &human_with(r#""mass": 80.0"#, r#""mass": "heavy""#),
            "body.mass",
        ),
        (
            "zero-mass.json",
            &human_with(r#""mass": 80.0"#, r#""mass": 0"#),
            "body.mass: must be greater than 0",
        ),
        (
            "negative-dead-band.json",
            &human_with(r#""dead_band": 0.0028"#, r#""dead_band": -1"#),
            "sensory.dead_band",
        ),
        (
            "huge.json",
            &human_with(r#""kp": -1200.0"#, r#""kp": 1e400"#),
            "controller.kp",
        ),
        (
            "both.json",
            &human_with(r#""fraction": 0.8"#, r#""fraction": 0.8, "gain": 1"#),
            "exactly one of",
        ),
        (
            "missing.json",
            &human_with(r#""inertia": 71.55,"#, ""),
            "missing field `inertia`",
        ),
    ];
    for (name, text, needle) in cases {
        let path = write_temp(name, text);
        assert_bad_input(&["stability", "--params", path.to_str().unwrap()], needle);
    }
    assert_bad_input(&["stability", "--bogus"], "--bogus");
}

/// Parameters whose coefficients overflow are refused, not crashed on.
#[test]
fn overflowing_parameters_are_refused() {
    let text = human_with(r#""inertia": 71.55"#, r#""inertia": 1e-300"#)
        .replace(r#""kp": -1200.0"#, r#""kp": -1e300"#);
    let path = write_temp("overflow.json", &text);
    assert_bad_input(
        &["stability", "--params", path.to_str().unwrap()],
        "makes a3 = (K_p^a - c_L K_d^a) / J_B overflow",
    );
    // Finite but absurd: refused before the factorisations lose all accuracy.
    let text = human_with(r#""kp": -1200.0"#, r#""kp": 1e160"#);
    let path = write_temp("absurd.json", &text);
    assert_bad_input(&["stability", "--params", path.to_str().unwrap()], "a3");
}

fn human_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(support::root().join("params/human.json")).unwrap();
    assert!(text.contains(from), "{from}");
    text.replace(from, to)
}

/// A huge or endless input is refused without reading it all into memory.
#[test]
#[cfg(unix)]
fn endless_input_is_refused() {
    assert_bad_input(&["stability", "--params", "/dev/zero"], "larger than");
}

/// A closed pipe ends the command quietly.
#[test]
#[cfg(unix)]
fn closed_pipe_is_not_an_error() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(support::dec_binary())
        .args(["stability"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stderr(&out).is_empty());
}

/// A UTF-8 byte-order mark before the JSON is accepted.
#[test]
fn byte_order_mark_is_accepted() {
    let text = format!(
        "\u{feff}{}",
        human_with(r#""kp": -1200.0"#, r#""kp": -1200.0"#)
    );
    let path = write_temp("bom.json", &text);
    let out = dec(&["stability", "--params", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}
