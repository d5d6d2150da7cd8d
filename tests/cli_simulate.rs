//! `dec simulate` end to end: the real binary, its output formats, atomic
//! `--out`, and exit 2 with a message naming the field for every bad input.
//!
//! The binary comes from `support::dec_binary` (these tests are targets of
//! dec-cli, so cargo builds it first and passes CARGO_BIN_EXE_dec).

mod support;

use std::path::Path;
use std::process::{Command, Output};

use dec_model::Model;
use dec_sim::{Propagator, Scenario, Simulation};

fn dec(args: &[&str]) -> Output {
    Command::new(support::dec_binary())
        .args(args)
        .output()
        .expect("run dec")
}

fn stdout(output: &Output) -> String {
    String::from_utf8(output.stdout.clone()).expect("utf-8 stdout")
}

fn stderr(output: &Output) -> String {
    String::from_utf8(output.stderr.clone()).expect("utf-8 stderr")
}

/// Asserts exit 2, empty stdout and a one-line message containing `needle`.
fn assert_input_error(args: &[&str], needle: &str) {
    let output = dec(args);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
    assert!(output.stdout.is_empty(), "{args:?} wrote to stdout");
    assert!(
        message.contains(needle),
        "{args:?}: {message:?} lacks {needle:?}"
    );
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

const HEADER: &str =
    "t,u,alpha_bs,alpha_bs_dot,alpha_bs_hat,alpha_fs,alpha_bf,alpha_fs_hat,ankle_torque";

/// Rounds every number of a CSV to 12 significant digits, and to 0 below
/// 1e-13: the last bits of e^{Ah} may differ between platforms' float
/// libraries, and quantities that are zero in exact arithmetic (α̂_FS in
/// Condition 1, a difference of two states) show rounding residue of ~1e-16.
fn rounded_csv(text: &str) -> String {
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap_or_default());
    for line in lines {
        let row: Vec<String> = line
            .split(',')
            .map(|v| {
                let v = v.parse::<f64>().expect("number");
                format!("{:.11e}", if v.abs() < 1e-13 { 0.0 } else { v })
            })
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

#[test]
fn condition1_csv_snapshot() {
    let output = dec(&["simulate", "--condition", "1", "--t-end", "0.01"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.starts_with(&format!("{HEADER}\n")));
    assert_eq!(text.lines().count(), 1 + 11);
    // Each row against classical RK4 of the component equations (docs/derivation.md §1,
    // tests/support/independent.rs) from Condition 1's x(0) = [π/10, 0.1, π/10, 0].
    let plant = support::independent::Plant::from_file("params/human.json");
    let x0 = [
        std::f64::consts::PI / 10.0,
        0.1,
        std::f64::consts::PI / 10.0,
        0.0,
    ];
    for line in text.lines().skip(1) {
        let row: Vec<f64> = line
            .split(',')
            .map(|v| v.parse().expect("number"))
            .collect();
        let want = plant.free_response(x0, row[0], 2000);
        for (i, w) in want.iter().enumerate() {
            assert!(
                (row[2 + i] - w).abs() <= 1e-12 * w.abs().max(1.0),
                "t = {}: {line}",
                row[0]
            );
        }
    }
    insta::assert_snapshot!("condition1_csv", rounded_csv(&text));
}

/// The printed numbers read back to exactly the library's values.
#[test]
fn csv_reads_back_to_the_library_values_exactly() {
    let output = dec(&["simulate", "--condition", "3", "--t-end", "0.5"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let (header, rows) = parse_csv(&stdout(&output));
    assert_eq!(header.join(","), HEADER);
    let model = Model::human();
    let scenario = Scenario::condition3();
    let propagator = Propagator::new(&model, scenario.dt).unwrap();
    let run = Simulation::new(
        &propagator,
        &scenario.input,
        scenario.initial_state(),
        0.0,
        500,
    )
    .unwrap();
    let mut count = 0;
    for (row, printed) in run.zip(&rows) {
        assert_eq!(printed[0].to_bits(), row.t.to_bits());
        assert_eq!(printed[1].to_bits(), row.u.to_bits());
        for i in 0..4 {
            assert_eq!(
                printed[2 + i].to_bits(),
                row.state[i].to_bits(),
                "t={}",
                row.t
            );
        }
        // Derived columns: α_BF = α_BS - α_FS and α̂_FS = α̂_BS - α_BF.
        assert_eq!(printed[6], row.state[0] - row.state[3]);
        assert_eq!(printed[7], row.state[2] - (row.state[0] - row.state[3]));
        count += 1;
    }
    assert_eq!(count, 501);
    assert_eq!(rows.len(), 501);
}

#[test]
fn json_holds_one_array_per_column_equal_to_the_csv() {
    let csv = dec(&[
        "simulate",
        "--condition",
        "2",
        "--t-end",
        "0.2",
        "--dt",
        "0.01",
    ]);
    let json = dec(&[
        "simulate",
        "--condition",
        "2",
        "--t-end",
        "0.2",
        "--dt",
        "0.01",
        "--format",
        "json",
    ]);
    assert_eq!(json.status.code(), Some(0), "{}", stderr(&json));
    let (header, rows) = parse_csv(&stdout(&csv));
    let value: serde_json::Value = serde_json::from_str(&stdout(&json)).expect("valid JSON");
    let object = value.as_object().expect("one object");
    assert_eq!(object.len(), header.len());
    for (c, name) in header.iter().enumerate() {
        let column = object[name].as_array().expect("array per column");
        assert_eq!(column.len(), 21);
        for (k, v) in column.iter().enumerate() {
            assert_eq!(
                v.as_f64().unwrap().to_bits(),
                rows[k][c].to_bits(),
                "{name}[{k}]"
            );
        }
    }
}

#[test]
fn scenario_file_flags_override_and_samples_file() {
    let dir = tempfile::tempdir().unwrap();
    let inline = dir.path().join("inline.json");
    std::fs::write(
        &inline,
        r#"{"x0":[0.01,0,0,0],"input":{"kind":"samples","t":[0,0.05,0.2],"u":[0,0.01,-0.004]},"t_end":1,"dt":0.1}"#,
    )
    .unwrap();
    let from_file = dir.path().join("from_file.json");
    std::fs::write(
        &from_file,
        r#"{"x0":[0.01,0,0,0],"input":{"kind":"samples","file":"u.csv"},"t_end":1,"dt":0.1}"#,
    )
    .unwrap();
    std::fs::write(
        dir.path().join("u.csv"),
        "t,u\n0,0\n0.05,0.01\n\n0.2,-0.004\n",
    )
    .unwrap();
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let args = |p: &Path| {
        vec![
            "simulate".to_string(),
            "--scenario".into(),
            path(p),
            "--t-end".into(),
            "0.2".into(),
            "--dt".into(),
            "0.005".into(),
        ]
    };
    let run = |p: &Path| {
        let a = args(p);
        dec(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let a = run(&inline);
    let b = run(&from_file);
    assert_eq!(a.status.code(), Some(0), "{}", stderr(&a));
    assert_eq!(b.status.code(), Some(0), "{}", stderr(&b));
    assert_eq!(a.stdout, b.stdout);
    let (_, rows) = parse_csv(&stdout(&a));
    // The flags win over the file's t_end = 1 and dt = 0.1.
    assert_eq!(rows.len(), 41);
    assert_eq!(rows[1][0], 0.005);
    // u interpolates the samples: at t = 0.025, half way to 0.01.
    assert!((rows[5][1] - 0.005).abs() < 1e-15);
}

#[test]
fn out_writes_atomically_and_leaves_nothing_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("run.csv");
    let target_str = target.to_str().unwrap();
    let ok = dec(&[
        "simulate",
        "--condition",
        "3",
        "--t-end",
        "0.1",
        "--out",
        target_str,
    ]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    assert!(ok.stdout.is_empty());
    let written = std::fs::read_to_string(&target).unwrap();
    assert!(written.starts_with(HEADER));
    assert_eq!(written.lines().count(), 102);

    // The paper's literal K_G = 0.8 N·m/rad is unstable: a long run overflows.
    let params = dir.path().join("literal.json");
    std::fs::write(&params, dec_model::PAPER_LITERAL_PRESET_JSON).unwrap();
    let failed_target = dir.path().join("failed.csv");
    let failed = dec(&[
        "simulate",
        "--params",
        params.to_str().unwrap(),
        "--condition",
        "1",
        "--t-end",
        "5000",
        "--dt",
        "0.01",
        "--out",
        failed_target.to_str().unwrap(),
    ]);
    assert_eq!(failed.status.code(), Some(3), "{}", stderr(&failed));
    assert!(
        stderr(&failed).contains("no longer finite"),
        "{}",
        stderr(&failed)
    );
    assert!(!failed_target.exists());
    let mut left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["literal.json", "run.csv"]);
    // And the earlier file is untouched by a failed run over it.
    let over = dec(&[
        "simulate",
        "--params",
        params.to_str().unwrap(),
        "--condition",
        "1",
        "--t-end",
        "5000",
        "--dt",
        "0.01",
        "--out",
        target_str,
    ]);
    assert_eq!(over.status.code(), Some(3));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), written);
}

#[test]
fn step_limit_is_enforced_and_overridable() {
    assert_input_error(
        &["simulate", "--condition", "1", "--t-end", "1e6"],
        "--max-steps",
    );
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "0.011",
            "--max-steps",
            "10",
        ],
        "limit of 10",
    );
    let ok = dec(&[
        "simulate",
        "--condition",
        "1",
        "--t-end",
        "0.01",
        "--max-steps",
        "10",
    ]);
    assert_eq!(ok.status.code(), Some(0));
    assert_eq!(stdout(&ok).lines().count(), 12);
}

fn scenario_file(dir: &Path, name: &str, json: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, json).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    assert_input_error(&["simulate", "--condition", "1", "--dt", "0"], "dt");
    assert_input_error(&["simulate", "--condition", "1", "--dt", "-0.001"], "dt");
    assert_input_error(&["simulate", "--condition", "1", "--dt", "nan"], "dt");
    assert_input_error(&["simulate", "--condition", "1", "--t-end", "-1"], "t_end");
    assert_input_error(&["simulate", "--condition", "4"], "condition");
    assert_input_error(&["simulate"], "--scenario");
    assert_input_error(
        &["simulate", "--condition", "1", "--scenario", "x.json"],
        "cannot be used with",
    );
    assert_input_error(
        &["simulate", "--condition", "1", "--format", "xml"],
        "format",
    );
    assert_input_error(
        &["simulate", "--scenario", "/nonexistent/s.json"],
        "scenario",
    );
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--out",
            "/nonexistent/dir/out.csv",
        ],
        "--out",
    );

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (r#"{"x0":[0,0,0],"input":{"kind":"zero"}}"#, "x0"),
        (r#"{"x0":[0,0,"a",0],"input":{"kind":"zero"}}"#, "x0"),
        (r#"{"x0":[0,0,0,1e999],"input":{"kind":"zero"}}"#, "x0"),
        (r#"{"input":{"kind":"zero"}}"#, "x0"),
        (r#"{"x0":[0,0,0,0],"input":{"kind":"ramp"}}"#, "input.kind"),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"cosine","amplitude":0.1}}"#,
            "frequency",
        ),
        (r#"{"x0":[0,0,0,0],"input":{"kind":"zero"},"dt":0}"#, "dt"),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"zero"},"t_end":-2}"#,
            "t_end",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"zero"},"extra":1}"#,
            "extra",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"samples","t":[0,2,1,30],"u":[0,0,0,0]}}"#,
            "strictly increasing",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"samples","t":[0],"u":[0]}}"#,
            "at least 2",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"samples","t":[0,30],"u":[0]}}"#,
            "input.t has 2 entries but input.u has 1",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"samples","t":[0,10],"u":[0,0]}}"#,
            "cover",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"samples","file":"missing.csv"}}"#,
            "missing.csv",
        ),
        (
            r#"{"x0":[0,0,0,0],"input":{"kind":"cosine","amplitude":0.1,"frequency":1e5}}"#,
            "input.frequency",
        ),
        (r#"{"x0":[0,0,0,0],"input":{"kind":"zero"},"dt":100}"#, "dt"),
        ("not json", "JSON"),
    ];
    for (i, (json, needle)) in cases.iter().enumerate() {
        let path = scenario_file(d, &format!("s{i}.json"), json);
        assert_input_error(&["simulate", "--scenario", &path], needle);
    }

    std::fs::write(d.join("bad_header.csv"), "time,u\n0,0\n").unwrap();
    std::fs::write(d.join("bad_number.csv"), "t,u\n0,0\n1,x\n").unwrap();
    let bad_header = scenario_file(
        d,
        "bh.json",
        r#"{"x0":[0,0,0,0],"input":{"kind":"samples","file":"bad_header.csv"}}"#,
    );
    assert_input_error(&["simulate", "--scenario", &bad_header], "header t,u");
    let bad_number = scenario_file(
        d,
        "bn.json",
        r#"{"x0":[0,0,0,0],"input":{"kind":"samples","file":"bad_number.csv"}}"#,
    );
    assert_input_error(&["simulate", "--scenario", &bad_number], "bad_number.csv:3");
}

/// `--plot` writes a deterministic SVG beside the CSV; unplottable requests are
/// refused before anything is written.
#[test]
fn plot_is_written_deterministically_and_bad_targets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("c1.svg");
    let second = dir.path().join("c1-again.svg");
    for path in [&first, &second] {
        let out = dec(&[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "2",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        assert!(stdout(&out).starts_with("t,u,alpha_bs"));
    }
    let svg = std::fs::read_to_string(&first).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
    assert!(svg.contains("Condition 1"));
    assert_eq!(svg, std::fs::read_to_string(&second).unwrap());

    let missing = dir.path().join("no/such/folder/x.svg");
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--plot",
            missing.to_str().unwrap(),
        ],
        "--plot",
    );
    let single = dir.path().join("single.svg");
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "0",
            "--plot",
            single.to_str().unwrap(),
        ],
        "at least two rows",
    );
}

/// `--out` writes through a symbolic link, refuses special files and folders up
/// front (stdout empty), and gives the new file ordinary permissions.
#[test]
fn out_targets_links_and_special_files() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("target.csv");
    std::fs::write(&target, "old").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let out = dec(&[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "0.01",
            "--out",
            link.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("t,u,alpha_bs"));
        let fresh = dir.path().join("fresh.csv");
        let out = dec(&[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "0.01",
            "--out",
            fresh.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let mode = std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
    }
    let folder = dir.path().join("a-folder");
    std::fs::create_dir(&folder).unwrap();
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--out",
            folder.to_str().unwrap(),
        ],
        "not a regular file",
    );
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--plot",
            folder.to_str().unwrap(),
        ],
        "not a regular file",
    );
}

#[test]
fn an_unstable_model_warns_once_and_fail_unstable_exits_1_after_the_output() {
    let literal = support::root().join("params/paper-literal.json");
    let literal = literal.to_str().unwrap();
    let args = [
        "simulate",
        "--condition",
        "1",
        "--t-end",
        "0.1",
        "--params",
        literal,
    ];
    let output = dec(&args);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let warning = stderr(&output);
    assert_eq!(warning.lines().count(), 1, "{warning}");
    assert!(
        warning.starts_with("warning: ") && warning.contains("unstable"),
        "{warning}"
    );
    let mut failing = args.to_vec();
    failing.push("--fail-unstable");
    let failed = dec(&failing);
    assert_eq!(failed.status.code(), Some(1));
    assert_eq!(
        failed.stdout, output.stdout,
        "the output is written in full first"
    );
    // A stable model: no warning, and --fail-unstable passes.
    let stable = dec(&[
        "simulate",
        "--condition",
        "1",
        "--t-end",
        "0.1",
        "--fail-unstable",
    ]);
    assert_eq!(stable.status.code(), Some(0));
    assert!(stable.stderr.is_empty(), "{}", stderr(&stable));
}

/// With a delay, `--fail-unstable` follows the certified delayed verdict, not the
/// delay-free one: the human preset is stable at τ = 0 and its delay margin is
/// τ* = 0.10823706539454597… s (mpmath, the closed form of docs/delay.md), so it is stable
/// at 0.1 s and unstable at 0.15 s (where the delay-free analysis still says stable).
#[test]
fn fail_unstable_uses_the_delayed_verdict() {
    let run = |delay: &str| {
        dec(&[
            "simulate",
            "--condition",
            "1",
            "--t-end",
            "0.3",
            "--delay",
            delay,
            "--fail-unstable",
        ])
    };
    let below = run("0.1");
    assert_eq!(below.status.code(), Some(0), "{}", stderr(&below));
    assert!(below.stderr.is_empty(), "{}", stderr(&below));
    let above = run("0.15");
    assert_eq!(above.status.code(), Some(1), "{}", stderr(&above));
    assert!(stderr(&above).contains("is unstable"), "{}", stderr(&above));
    assert!(
        !above.stdout.is_empty(),
        "the output is written in full first"
    );
}

#[test]
fn negative_counts_get_the_range_message() {
    assert_input_error(
        &["simulate", "--condition", "1", "--max-steps", "-1"],
        "must be a whole number of steps",
    );
    assert_input_error(&["simulate", "--condition", "-1"], "-1 is not in 1..=3");
}

#[test]
fn x0_of_the_wrong_length_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    std::fs::write(&path, r#"{"x0":[0,0,0,0,0],"input":{"kind":"zero"}}"#).unwrap();
    let path = path.to_str().unwrap();
    assert_input_error(&["simulate", "--scenario", path], "x0 needs 4 numbers");
    let output = dec(&["simulate", "--scenario", path]);
    assert!(!stderr(&output).contains("trailing"));
}

#[test]
fn samples_spanning_all_of_f64_are_interpolated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    std::fs::write(
        &path,
        r#"{"x0":[0,0,0,0],"input":{"kind":"samples","t":[-1e308,1e308],"u":[0,0.01]},
            "t_end":0.01,"dt":0.005}"#,
    )
    .unwrap();
    let output = dec(&["simulate", "--scenario", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    // u(t) = 0.005 + t / 2e310 is 0.005 in f64 for every t of the run.
    for line in stdout(&output).lines().skip(1) {
        assert_eq!(line.split(',').nth(1), Some("0.005"), "{line}");
    }
}

#[test]
fn every_example_scenario_parses_and_runs() {
    let dir = support::root().join("examples/scenarios");
    let mut ran = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let scenario: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let rows = (scenario["t_end"].as_f64().unwrap() / scenario["dt"].as_f64().unwrap()).round()
            as usize
            + 1;
        // A chain scenario (named x0) runs on the two-link preset.
        let chain = support::root().join("params/two-link.json");
        let output = if scenario["x0"].is_object() {
            dec(&[
                "simulate",
                "--params",
                chain.to_str().unwrap(),
                "--scenario",
                path.to_str().unwrap(),
            ])
        } else {
            dec(&[
                "simulate",
                "--scenario",
                path.to_str().unwrap(),
                "--fail-unstable",
            ])
        };
        assert_eq!(
            output.status.code(),
            Some(0),
            "{}: {}",
            path.display(),
            stderr(&output)
        );
        assert!(
            output.stderr.is_empty(),
            "{}: {}",
            path.display(),
            stderr(&output)
        );
        assert_eq!(
            stdout(&output).lines().count(),
            rows + 1,
            "{}",
            path.display()
        );
        ran += 1;
    }
    assert!(ran >= 4, "only {ran} example scenarios");
}

/// Noise in `dec simulate`: the flags or the scenario's `noise` object add the columns
/// `vestibular_noise` and `motor_noise`; the same seed gives the same bytes, another seed
/// another run; with σ = 0 the free response is the noise-free one (Condition 1 has no
/// input kinks, so the first-order hold is exact), and the ankle torque is the component
/// equations' with the printed noise (tests/support/independent.rs has no noise: checked
/// here through T_a = −K_G α_BS + K_p^a α̂_BS + K_d^a α̂̇_BS + m, whose α̂̇_BS under
/// vestibular noise is ρ(u + n) − c_L α̂_FS + α̇_BF with θ's dead band).
#[test]
fn noise_flags_and_the_scenario_noise_object() {
    let run = |extra: &[&str]| -> String {
        let mut args = vec!["simulate", "--condition", "1", "--t-end", "0.05"];
        args.extend_from_slice(extra);
        let out = dec(&args);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        stdout(&out)
    };
    let noisy = run(&[
        "--vestibular-noise",
        "0.0124",
        "--motor-noise",
        "2",
        "--seed",
        "4",
    ]);
    let (header, rows) = parse_csv(&noisy);
    assert_eq!(
        header.join(","),
        format!("{HEADER},vestibular_noise,motor_noise")
    );
    assert_eq!(rows.len(), 51);
    assert_eq!(
        noisy,
        run(&[
            "--vestibular-noise",
            "0.0124",
            "--motor-noise",
            "2",
            "--seed",
            "4"
        ])
    );
    assert_ne!(
        noisy,
        run(&[
            "--vestibular-noise",
            "0.0124",
            "--motor-noise",
            "2",
            "--seed",
            "5"
        ])
    );
    let plant = support::independent::Plant::from_file("params/human.json");
    for row in &rows {
        let [_, u, bs, bs_dot, bs_hat, fs, bf, fs_hat, torque, n, m] = row[..] else {
            panic!("11 columns")
        };
        assert_eq!(u, 0.0);
        assert!((bf - (bs - fs)).abs() <= 1e-15 && (fs_hat - (bs_hat - bf)).abs() <= 1e-15);
        let fused = bs_dot + n - (bs_dot - u);
        let rho = fused.signum() * (fused.abs() - plant.dead_band).max(0.0);
        let bs_hat_dot = rho - plant.leak * fs_hat + (bs_dot - u);
        let want = -plant.k_g * bs + plant.kp * bs_hat + plant.kd * bs_hat_dot + m;
        assert!(
            (torque - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{torque} vs {want}"
        );
    }
    // σ = 0: the noise-free free response, to rounding.
    let quiet = run(&["--vestibular-noise", "0", "--motor-noise", "0"]);
    let (_, quiet) = parse_csv(&quiet);
    let (_, exact) = parse_csv(&run(&[]));
    for (a, b) in quiet.iter().zip(&exact) {
        for i in 0..9 {
            assert!(
                (a[i] - b[i]).abs() <= 1e-12 * b[i].abs().max(1.0),
                "{a:?} vs {b:?}"
            );
        }
    }
    // The scenario's noise object is the flags' equivalent.
    let dir = tempfile::tempdir().expect("temp dir");
    let path = scenario_file(
        dir.path(),
        "noisy.json",
        r#"{"x0": [0.3141592653589793, 0.1, 0.3141592653589793, 0], "input": {"kind": "zero"},
            "t_end": 0.05, "dt": 0.001,
            "noise": {"vestibular": {"sd": 0.0124, "correlation_time": 0.1},
                      "motor": {"sd": 2, "correlation_time": 0.1}, "seed": 4}}"#,
    );
    let out = dec(&["simulate", "--scenario", &path]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(stdout(&out), noisy);
    // Refusals name the flag or the file's field.
    assert_input_error(&["simulate", "--condition", "1", "--seed", "3"], "--seed");
    assert_input_error(
        &["simulate", "--condition", "1", "--motor-noise", "-1"],
        "--motor-noise",
    );
    assert_input_error(
        &[
            "simulate",
            "--condition",
            "1",
            "--motor-noise",
            "1",
            "--noise-correlation-time",
            "0",
        ],
        "--noise-correlation-time",
    );
    let bad = scenario_file(
        dir.path(),
        "bad.json",
        r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero"}, "t_end": 1, "dt": 0.01,
            "noise": {"vestibular": {"sd": -1, "correlation_time": 0.1}}}"#,
    );
    assert_input_error(&["simulate", "--scenario", &bad], "noise.vestibular.sd");
}
