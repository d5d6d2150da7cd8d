//! `dec stability`: snapshot reports and exit codes on good and bad input.

mod support;

use support::independent::{close, Plant};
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

/// The numbers of a delay-free report that the closed forms of docs/derivation.md §4 give
/// from the parameter file alone (tests/support/independent.rs): the leak root −c_L and
/// the quadratic factor's coefficients, to the 12 digits the snapshot keeps.
fn pin_factorisation(r: &serde_json::Value, path: &str) {
    let plant = Plant::from_file(path);
    let f = &r["characteristic_polynomial"]["factorisation"];
    let (c1, c0) = plant.quadratic();
    let got = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("{path}: {k}"));
    assert!(
        close(got("leak_root"), -plant.leak, 1e-11),
        "{path}: leak root"
    );
    assert!(
        close(got("quadratic_c1"), c1, 1e-11),
        "{path}: c1 {} vs {c1}",
        got("quadratic_c1")
    );
    assert!(
        close(got("quadratic_c0"), c0, 1e-11),
        "{path}: c0 {} vs {c0}",
        got("quadratic_c0")
    );
}

#[test]
fn human_preset_is_the_default() {
    let default = report(&["stability"]);
    let explicit = report(&["stability", "--params", "params/human.json"]);
    assert_eq!(default, explicit);
    assert_eq!(default["verdict"], "lyapunov_stable");
    pin_factorisation(&default, "params/human.json");
    // The eigenvalues other than 0 and −c_L are the quadratic formula's roots, and the
    // delay analysis's crossings the closed form of |P(iω)| = |R(iω)| and arg(P/R).
    let plant = Plant::from_file("params/human.json");
    let roots = plant.quadratic_roots();
    let eigen = default["eigenvalues"].as_array().expect("eigenvalues");
    for root in roots {
        assert!(
            eigen
                .iter()
                .any(|e| close(e["re"].as_f64().unwrap(), root.re, 1e-11)
                    && close(e["im"].as_f64().unwrap(), root.im, 1e-11)),
            "{root} not among {eigen:?}"
        );
    }
    let omegas = plant.crossing_frequencies();
    assert_eq!(omegas.len(), 1, "{omegas:?}");
    let crossings = default["delay_analysis"]["crossings"]
        .as_array()
        .expect("crossings");
    let delays = plant.crossing_delays(omegas[0], crossings.len());
    for (c, tau) in crossings.iter().zip(&delays) {
        assert!(
            close(c["frequency"].as_f64().unwrap(), omegas[0], 1e-11),
            "{c}"
        );
        assert!(
            close(c["delay"].as_f64().unwrap(), *tau, 1e-11),
            "{c} vs {tau}"
        );
    }
    insta::assert_json_snapshot!("stability_human", default);
}

#[test]
fn paper_literal_reading_is_unstable() {
    let r = report(&["stability", "--params", "params/paper-literal.json"]);
    assert_eq!(r["verdict"], "unstable");
    assert_eq!(r["lemma1"]["ineq3"]["holds"], false);
    let top = r["eigenvalues"][0]["re"].as_f64().unwrap();
    assert!((top - 0.37385).abs() < 1e-4, "{top}");
    pin_factorisation(&r, "params/paper-literal.json");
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
    pin_factorisation(&r, "tests/fixtures/lemma1-counterexample.json");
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
    pin_factorisation(&r, "tests/fixtures/leak-rate-zero.json");
    insta::assert_json_snapshot!("stability_leak_rate_zero", r);
}

/// m g h = 80·9.8125·1.75 = 1373.75, K_G = 1099, K_p^p = 157.25 and K_p^a = -432 are
/// exact binary fractions, so K_p^a + K_p^p + m g h - K_G = 0 exactly while
/// m g h - K_G = 274.75 ≠ 0: rank A = 3, a defective double zero.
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
    pin_factorisation(&r, "tests/fixtures/defective-double-zero.json");
    insta::assert_json_snapshot!("stability_defective_double_zero", r);
}

/// The human plant with K_p^a = -439.838, the decimal K_G - m g h - K_p^p: in f64 the
/// products 0.8·m·g·h leave S = K_p^a + K_p^p + m g h - K_G = -6.1e-14, not 0, so 0 is
/// simple and a real eigenvalue sits at about S/(J_B a2) ≈ -6e-17, far below what faer
/// resolves. The exact verdict is Lyapunov stable, with a cross-check warning.
#[test]
fn nearly_defective_double_zero_is_decided_exactly() {
    let r = report(&[
        "stability",
        "--params",
        "tests/fixtures/nearly-defective-double-zero.json",
    ]);
    assert_eq!(r["zero_eigenvalue"]["algebraic_multiplicity"], 1);
    assert_eq!(r["verdict"], "lyapunov_stable");
    assert_eq!(r["decided_by"][2]["sign"], "negative");
    let warnings = r["warnings"].as_array().unwrap();
    assert!(warnings
        .iter()
        .any(|w| w.as_str().unwrap().contains("floating-point cross-check")));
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
    pin_factorisation(&r, "tests/fixtures/imaginary-pair.json");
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

/// An endless device is refused before a byte is read (inputs are regular files or pipes
/// being written; a huge one is refused by its size, `dec_model::text_file`).
#[test]
#[cfg(unix)]
fn endless_input_is_refused() {
    assert_bad_input(
        &["stability", "--params", "/dev/zero"],
        "/dev/zero: it is a terminal or character device",
    );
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

/// The adversarial cases: parameters where floating-point clustering and rank
/// thresholds decided wrongly. Each is a fixture with its expected exact verdict
/// (worked out by hand from the signs of c_L, D = K_d^a + K_d^p and
/// S = K_p^a + K_p^p + m g h - K_G, see docs/derivation.md) and a snapshot report.
const ADVERSARIAL: &[(&str, &str)] = &[
    // c_L = 1e-8 > 0: -c_L is a separate simple eigenvalue, not a second zero.
    ("leak-rate-1e-8", "lyapunov_stable"),
    // S = K_p^a + 282.528 + 157.31 < 0 and D < 0 whatever the size of K_p^a.
    ("kp-minus-1e9", "lyapunov_stable"),
    ("kp-minus-3e9", "lyapunov_stable"),
    ("kp-minus-1e13", "lyapunov_stable"),
    // D = 0 exactly and S < 0: the simple pair ±i√(-S/J_B) on the axis.
    ("kd-minus-39.32-kp-minus-1e20", "lyapunov_stable"),
    // D = 39.32 - 39.319999999 > 0 exactly: a2 > 0.
    ("kd-minus-39.319999999", "unstable"),
    // S > 0: m g h (1 - 0.8), K_p^p or K_p^a of 2^64 outweighs the rest.
    ("mass-2pow64", "unstable"),
    ("com-height-2pow64", "unstable"),
    ("stiffness-2pow64", "unstable"),
    ("kp-2pow64", "unstable"),
    // K_G = 2^64 m g h: S < 0 by far, D < 0.
    ("fraction-2pow64", "lyapunov_stable"),
];

fn fixture(name: &str) -> String {
    format!("tests/fixtures/{name}.json")
}

#[test]
fn adversarial_fixtures_get_the_exact_verdict() {
    for (name, verdict) in ADVERSARIAL {
        let path = fixture(name);
        let r = report(&["stability", "--params", &path]);
        assert_eq!(r["verdict"], *verdict, "{name}");
        let zero = &r["zero_eigenvalue"];
        assert!(
            zero["geometric_multiplicity"].as_u64() <= zero["algebraic_multiplicity"].as_u64(),
            "{name}"
        );
        // c_L > 0 and S != 0 in every case: 0 is simple.
        assert_eq!(zero["algebraic_multiplicity"], 1, "{name}");
        assert_eq!(zero["geometric_multiplicity"], 1, "{name}");
        pin_factorisation(&r, &path);
        insta::assert_json_snapshot!(format!("stability_{name}"), r);
    }
}

#[test]
fn imaginary_pair_survives_a_huge_stiffness_gain() {
    let r = report(&[
        "stability",
        "--params",
        &fixture("kd-minus-39.32-kp-minus-1e20"),
    ]);
    let axis = r["imaginary_axis"].as_array().unwrap();
    assert_eq!(axis.len(), 3, "zero and the pair ±iω");
    // ω² = -S/J_B = (1e20 - 439.838)/71.55 (the 439.838 is below the rounding of 1e20).
    let w = axis[1]["value"]["im"].as_f64().unwrap();
    assert!((w - (1e20f64 / 71.55).sqrt()).abs() <= 1e-9 * w, "{w}");
    assert_eq!(r["decided_by"][1]["sign"], "zero");
}

/// The 2^64 cases: faer's eigenvalues are far from the closed forms, and the report says so.
#[test]
fn inaccurate_float_eigenvalues_are_a_warning() {
    for name in ["mass-2pow64", "kp-2pow64"] {
        let r = report(&["stability", "--params", &fixture(name)]);
        let warnings = r["warnings"].as_array().unwrap();
        assert!(
            warnings
                .iter()
                .any(|w| w.as_str().unwrap().contains("floating-point cross-check")),
            "{name}: {warnings:?}"
        );
    }
}

#[test]
fn lemma1_sufficiency_is_not_vacuous() {
    // The literal preset violates (ineq3): Lemma 1 claims nothing, so neither "sufficient"
    // nor "necessary" applies... necessary does not apply because Ã is not stable.
    let r = report(&["stability", "--params", "params/paper-literal.json"]);
    assert_eq!(r["lemma1"]["all_hold"], false);
    assert_eq!(
        r["exact_conditions"]["lemma1_sufficient_here"],
        serde_json::Value::Null
    );
    assert_eq!(
        r["exact_conditions"]["lemma1_necessary_here"],
        serde_json::Value::Null
    );
    // The human preset: Lemma 1 holds and Ã is stable.
    let r = report(&["stability"]);
    assert_eq!(r["exact_conditions"]["lemma1_sufficient_here"], true);
    assert_eq!(r["exact_conditions"]["lemma1_necessary_here"], true);
}

#[test]
fn closed_form_eigenvalues_are_sorted_like_the_eigenvalues() {
    for path in ["params/human.json", "params/paper-literal.json"] {
        let r = report(&["stability", "--params", path]);
        let roots = r["exact_conditions"]["closed_form_eigenvalues"]
            .as_array()
            .unwrap();
        let key = |z: &serde_json::Value| (z["re"].as_f64().unwrap(), z["im"].as_f64().unwrap());
        for w in roots.windows(2) {
            let (a, b) = (key(&w[0]), key(&w[1]));
            assert!(a.0 > b.0 || (a.0 == b.0 && a.1 >= b.1), "{path}: {roots:?}");
        }
    }
}

/// `region` at one grid point and `robust` with an empty box give the stability verdict
/// at the same parameters, for every fixture.
#[test]
fn region_and_robust_agree_with_stability() {
    let empty = write_temp("empty-box.json", "{}");
    let mut names: Vec<&str> = ADVERSARIAL.iter().map(|(n, _)| *n).collect();
    names.extend([
        "defective-double-zero",
        "imaginary-pair",
        "leak-rate-zero",
        "lemma1-counterexample",
        "semisimple-double-zero",
    ]);
    for name in names {
        let path = fixture(name);
        let r = report(&["stability", "--params", &path]);
        let verdict = r["verdict"].as_str().unwrap().to_string();
        let params: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(support::root().join(&path)).unwrap())
                .unwrap();
        // Grid values print through ryu; the axis takes the same f64 back.
        let (kp, kd) = (
            params["controller"]["kp"].as_f64().unwrap(),
            params["controller"]["kd"].as_f64().unwrap(),
        );
        let axis = |v: f64| format!("{v:e}:{v:e}:1");
        let out = dec(&[
            "region",
            "--params",
            &path,
            "--kp",
            &axis(kp),
            "--kd",
            &axis(kd),
            "--format",
            "csv",
        ]);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", stderr(&out));
        let text = stdout(&out);
        let row = text.lines().nth(1).unwrap();
        assert_eq!(
            row.split(',').nth(2),
            Some(verdict.as_str()),
            "{name}: {row}"
        );
        let out = dec(&[
            "robust",
            "--params",
            &path,
            "--uncertainty",
            empty.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", stderr(&out));
        let robust: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        for c in ["leak_rate_positive", "damping", "stiffness"] {
            assert_eq!(
                robust["exact_conditions"][c]["verdict_at_vertex"], verdict,
                "{name} {c}"
            );
        }
        let reduced_stable = r["exact_conditions"]["reduced_matrix_stable"] == true;
        match robust["verdict"].as_str().unwrap() {
            "robustly_stable" => assert!(reduced_stable, "{name}"),
            "not_robust" => assert_eq!(verdict, "unstable", "{name}"),
            _ => assert!(!reduced_stable, "{name}"),
        }
    }
}

/// No warning contradicts the verdict or its reason: scanned over every fixture and
/// preset. A stable verdict never meets a warning claiming an eigenvalue with positive
/// real part, a defective eigenvalue or instability; an unstable one never meets a
/// claim of stability. A chain's mixed verdict (`locally_stable`, `locally_unstable`)
/// gives the regimes in the order of the verdict.
#[test]
fn warnings_never_contradict_the_verdict() {
    let mut paths: Vec<String> = std::fs::read_dir(support::root().join("tests/fixtures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    paths.extend([
        "params/human.json".into(),
        "params/paper-literal.json".into(),
    ]);
    for path in &paths {
        let r = report(&["stability", "--params", path]);
        assert_consistent(&r, path);
    }
    let out = dec(&["design", "--natural-frequency", "3", "--damping", "0"]);
    let d: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_consistent(&d, "design w=3 z=0");
}

/// The contradiction rules of [`warnings_never_contradict_the_verdict`].
pub fn assert_consistent(r: &serde_json::Value, what: &str) {
    let verdict = r["verdict"].as_str().unwrap();
    let reason = r["verdict_reason"].as_str().unwrap();
    let warnings: Vec<&str> = r["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let claims_unstable = |t: &str| {
        t.contains("positive real part") && !t.contains("no eigenvalue has positive real part")
            || t.contains("defective")
            || t.contains("not stable")
            || t.contains(" unstable")
    };
    let claims_stable = |t: &str| {
        t.contains("no eigenvalue has positive real part")
            || t.contains("Lyapunov stable")
            || t.contains("is stable")
    };
    // A chain's mixed verdict names both regimes, one stable and one not: its reason
    // must say which is which, the inside one (small sway) as the verdict says.
    if let Some(inside) = verdict.strip_prefix("locally_") {
        let expected = format!("the inside regime is {inside} and the outside one ");
        assert!(reason.starts_with(&expected), "{what}: reason {reason}");
        return;
    }
    if verdict == "unstable" {
        assert!(claims_unstable(reason), "{what}: reason {reason}");
        for w in &warnings {
            assert!(!claims_stable(w), "{what}: {w} beside {verdict}");
        }
    } else {
        assert!(!claims_unstable(reason), "{what}: reason {reason}");
        for w in &warnings {
            assert!(!claims_unstable(w), "{what}: {w} beside {verdict}");
        }
    }
}

/// `dec robust` with a delay decides the delayed loop over the box, never by the delay-free
/// vertex rule: the README's design (ω = 3, ζ = 0.7) is robustly stable over its body box
/// at τ = 0 and not robust at `--delay 0.15`, where `dec stability` finds the worst point
/// unstable (the certified count and, independently, a rightmost root with Re > 0 by
/// collocation).
#[test]
fn robust_with_a_delay_checks_the_delayed_loop() {
    let dir = std::env::temp_dir().join(format!("dec-cli-robust-delay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let designed = dir.join("designed.json");
    let out = dec(&[
        "design",
        "--natural-frequency",
        "3",
        "--damping",
        "0.7",
        "--write-params",
        designed.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let body = write_temp(
        "readme-box.json",
        r#"{"body": {"mass": [70, 90], "com_height": [1.7, 1.9]}}"#,
    );
    let robust = |extra: &[&str]| {
        let mut args = vec![
            "robust",
            "--params",
            designed.to_str().unwrap(),
            "--uncertainty",
            body.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = dec(&args);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        serde_json::from_str::<serde_json::Value>(&stdout(&out)).unwrap()
    };
    let free = robust(&[]);
    assert_eq!(free["verdict"], "robustly_stable");
    assert!(free.get("delayed").is_none());
    let delayed = robust(&["--delay", "0.15"]);
    assert_eq!(delayed["verdict"], "not_robust", "{delayed}");
    assert!(delayed.get("exact_conditions").is_none() && delayed.get("lemma1").is_none());
    let d = &delayed["delayed"];
    assert_eq!(d["delay"], 0.15);
    assert!(d["method"].as_str().unwrap().contains("zero exclusion"));
    assert!(
        d["worst_point_classification"]["unstable"].is_number(),
        "{d}"
    );
    // The worst point through `dec stability`: unstable, rightmost root in the right half-plane.
    let w = &d["worst_point"];
    let mut params: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&designed).unwrap()).unwrap();
    params["body"]["mass"] = w["mass"].clone();
    params["body"]["com_height"] = w["com_height"].clone();
    // K_G stays the box's (nominal) gain, not a fraction of the changed body.
    params["gravity_compensation"] = serde_json::json!({"gain": w["gravity_compensation_gain"]});
    let at_worst = write_temp("worst.json", &params.to_string());
    let r = report(&[
        "stability",
        "--params",
        at_worst.to_str().unwrap(),
        "--delay",
        "0.15",
    ]);
    assert_eq!(r["verdict"], "unstable");
    assert!(
        r["delay_analysis"]["rightmost_roots"][0]["re"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // A bad --delay is bad input naming the flag.
    assert_bad_input(
        &[
            "robust",
            "--uncertainty",
            body.to_str().unwrap(),
            "--delay",
            "-1",
        ],
        "--delay",
    );
}
