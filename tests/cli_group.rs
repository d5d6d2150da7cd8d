//! `dec group` end to end: the group FRF is the mean of the subjects' complex FRFs
//! (recomputed here), its intervals contain it, the long format has one row per subject ×
//! bin × quantity, and bad input exits 2 naming the file or flag.

mod support;

use std::path::Path;

use serde_json::{json, Value};

fn write_subject(dir: &Path, name: &str, bins: &[(f64, f64, f64)]) -> String {
    let doc = json!({
        "bins": bins
            .iter()
            .map(|&(f, re, im)| json!({"frequency_hz": f, "re": re, "im": im}))
            .collect::<Vec<_>>()
    });
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).expect("write");
    path.to_str().expect("UTF-8").to_string()
}

fn subjects(dir: &Path) -> Vec<String> {
    // Three subjects, two bins; subject 2's phase at 0.15 Hz is near ±180°.
    vec![
        write_subject(dir, "s1.json", &[(0.05, 1.0, -0.2), (0.15, -0.5, 0.1)]),
        write_subject(dir, "s2.json", &[(0.05, 0.8, -0.4), (0.15, -0.6, -0.05)]),
        write_subject(dir, "s3.json", &[(0.05, 1.2, -0.3), (0.15, -0.4, 0.02)]),
    ]
}

#[test]
fn the_group_is_the_complex_mean_with_intervals_around_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = subjects(dir.path());
    let mut args = vec!["group", "--frf"];
    args.extend(files.iter().map(String::as_str));
    let out = support::dec(&args);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // Files without an amplitude: one condition, with none.
    let conditions = report["conditions"].as_array().expect("conditions");
    assert_eq!(conditions.len(), 1);
    assert_eq!(conditions[0]["peak_to_peak"], Value::Null);
    assert_eq!(conditions[0]["n"], 3);
    let bins = conditions[0]["bins"].as_array().expect("bins");
    assert_eq!(bins.len(), 2);
    // By hand: the means of (re, im), their gain and phase, the sample SDs.
    let expected = [
        ((1.0 + 0.8 + 1.2) / 3.0, (-0.2 - 0.4 - 0.3) / 3.0),
        ((-0.5 - 0.6 - 0.4) / 3.0, (0.1 - 0.05 + 0.02) / 3.0),
    ];
    for (bin, (re, im)) in bins.iter().zip(expected) {
        let got = |k: &str| bin[k].as_f64().expect(k);
        assert!((got("re") - re).abs() < 1e-15 && (got("im") - im).abs() < 1e-15);
        let gain = (re * re + im * im).sqrt();
        assert!((got("gain") - gain).abs() < 1e-15);
        let phase = im.atan2(re).to_degrees();
        assert!((got("phase_deg") - phase).abs() < 1e-12);
        let [lo, hi] = [
            bin["gain_interval"][0].as_f64().expect("lo"),
            bin["gain_interval"][1].as_f64().expect("hi"),
        ];
        assert!(lo < gain && gain < hi, "{lo} < {gain} < {hi}");
        let [plo, phi] = [
            bin["phase_interval_deg"][0].as_f64().expect("lo"),
            bin["phase_interval_deg"][1].as_f64().expect("hi"),
        ];
        // On the branch of the mean's phase, even where a subject's phase wraps past 180°.
        assert!(
            plo < phase && phase < phi && phi - plo < 90.0,
            "{plo} < {phase} < {phi}"
        );
        assert_eq!(bin["n"], 3);
    }
    let sd_re_first = {
        let m = (1.0 + 0.8 + 1.2) / 3.0;
        (((1.0f64 - m).powi(2) + (0.8f64 - m).powi(2) + (1.2f64 - m).powi(2)) / 2.0).sqrt()
    };
    assert!((bins[0]["sd_re"].as_f64().expect("sd") - sd_re_first).abs() < 1e-15);
    // The same seed gives the same intervals; another seed other draws.
    let again = support::dec(&args);
    assert_eq!(again.stdout, out.stdout);
}

#[test]
fn the_long_format_has_one_row_per_subject_bin_and_quantity() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = subjects(dir.path());
    let mut args = vec!["group", "--format", "long", "--frf"];
    args.extend(files.iter().map(String::as_str));
    let out = support::dec(&args);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
    let text = support::stdout(&out);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("subject,peak_to_peak_deg,frequency_hz,quantity,value")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 3 subjects × 2 bins × 4 quantities, then the group's 12 quantities × 2 bins.
    assert_eq!(rows.len(), 3 * 2 * 4 + 2 * 12);
    // No amplitude in these files: the condition's field is empty.
    assert!(rows
        .iter()
        .all(|r| r.len() == 5 && r[1].is_empty() && r[4].parse::<f64>().is_ok()));
    let s2_gain = rows
        .iter()
        .find(|r| r[0].ends_with("s2.json") && r[2] == "0.15" && r[3] == "gain")
        .expect("s2's gain at 0.15 Hz");
    let want = (0.6f64 * 0.6 + 0.05 * 0.05).sqrt();
    assert!((s2_gain[4].parse::<f64>().expect("number") - want).abs() < 1e-15);
}

#[test]
fn bad_input_exits_2_naming_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = subjects(dir.path());
    let odd = write_subject(dir.path(), "odd.json", &[(0.05, 1.0, 0.0), (0.3, 1.0, 0.0)]);
    for (extra, needle) in [
        (vec!["--draws", "0"], "--draws"),
        (vec!["--confidence", "1.5"], "--confidence"),
        (vec!["--frf", odd.as_str()], "odd.json"),
    ] {
        let mut args = vec!["group", "--frf"];
        args.extend(files.iter().map(String::as_str));
        args.extend(extra.iter());
        let out = support::dec(&args);
        let message = support::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {message}");
        assert!(out.stdout.is_empty());
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(
            message.contains(needle),
            "{args:?}: `{message}` lacks `{needle}`"
        );
    }
}

#[test]
fn the_plot_draws_subjects_mean_and_band_and_leaves_stdout_alone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = subjects(dir.path());
    let mut args = vec!["group", "--frf"];
    args.extend(files.iter().map(String::as_str));
    let plain = support::dec(&args);
    let figure = dir.path().join("group.svg");
    let figure_arg = figure.to_str().expect("UTF-8").to_string();
    let mut with_plot = args.clone();
    with_plot.extend(["--plot", figure_arg.as_str()]);
    let out = support::dec(&with_plot);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
    assert_eq!(
        out.stdout, plain.stdout,
        "the report does not depend on --plot"
    );
    let svg = std::fs::read_to_string(&figure).expect("the figure is written");
    assert_eq!(dec_plot::lint::lint(&svg), Vec::<String>::new());
    assert!(svg.contains("subjects (n = 3)") && svg.contains("on the branch ("));
    assert!(svg.contains("class=\"area\""), "the bootstrap band");
    // A format the name does not say, or an input as the target: exit 2, nothing written.
    for target in [
        dir.path().join("group.txt").to_str().expect("UTF-8"),
        files[0].as_str(),
    ] {
        let mut bad = args.clone();
        bad.extend(["--plot", target]);
        let out = support::dec(&bad);
        assert_eq!(out.status.code(), Some(2), "{target}");
        assert!(out.stdout.is_empty());
        assert!(support::stderr(&out).contains("--plot"));
    }
    assert!(!dir.path().join("group.txt").exists());
}

/// Bins as (Hz, Re H, Im H).
type Bins<'a> = &'a [(f64, f64, f64)];

/// A model document of `dec frf` with one entry per (peak-to-peak rad, bins).
fn write_model(dir: &Path, name: &str, amplitudes: &[(f64, Bins<'_>)]) -> String {
    let doc = json!({
        "amplitudes": amplitudes
            .iter()
            .map(|(a, bins)| json!({
                "peak_to_peak": a,
                "bins": bins
                    .iter()
                    .map(|&(f, re, im)| json!({"frequency_hz": f, "re": re, "im": im}))
                    .collect::<Vec<_>>()
            }))
            .collect::<Vec<_>>()
    });
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).expect("write");
    path.to_str().expect("UTF-8").to_string()
}

/// A measured document at one amplitude, with coherence.
fn write_measured(dir: &Path, name: &str, a: f64, bins: &[(f64, f64, f64, f64)]) -> String {
    let doc = json!({
        "amplitude": {"peak_to_peak": a, "speed": 0.01, "source": "estimated", "recorded_peak_to_peak": a},
        "bins": bins
            .iter()
            .map(|&(f, re, im, c)| json!({"frequency_hz": f, "re": re, "im": im, "coherence": c}))
            .collect::<Vec<_>>()
    });
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).expect("write");
    path.to_str().expect("UTF-8").to_string()
}

const DEG: f64 = std::f64::consts::PI / 180.0;

#[test]
fn every_condition_the_files_carry_is_pooled_on_its_own() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Two model files with 1° and 2°, a third with 2° only.
    let files = [
        write_model(
            dir.path(),
            "m1.json",
            &[
                (DEG, &[(0.1, 1.0, -0.2), (0.3, 0.5, -0.5)]),
                (2.0 * DEG, &[(0.1, 0.6, -0.1), (0.3, 0.3, -0.3)]),
            ],
        ),
        write_model(
            dir.path(),
            "m2.json",
            &[
                (DEG, &[(0.1, 0.8, -0.4), (0.3, 0.7, -0.3)]),
                (2.0 * DEG, &[(0.1, 0.5, -0.2), (0.3, 0.4, -0.1)]),
            ],
        ),
        write_model(
            dir.path(),
            "m3.json",
            &[(2.0 * DEG, &[(0.1, 0.7, 0.0), (0.3, 0.2, -0.2)])],
        ),
    ];
    let mut args = vec!["group", "--draws", "400", "--frf"];
    args.extend(files.iter().map(String::as_str));
    let out = support::dec(&args);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let conditions = report["conditions"].as_array().expect("conditions");
    assert_eq!(conditions.len(), 2);
    assert_eq!(conditions[0]["n"], 2);
    assert_eq!(conditions[1]["n"], 3);
    assert!(conditions[0]["missing"][0]
        .as_str()
        .expect("name")
        .ends_with("m3.json"));
    assert!((conditions[1]["peak_to_peak_deg"].as_f64().expect("deg") - 2.0).abs() < 1e-12);
    // By hand: the 2° mean at 0.3 Hz.
    let bin = &conditions[1]["bins"][1];
    assert!((bin["re"].as_f64().expect("re") - 0.3).abs() < 1e-15);
    assert!((bin["im"].as_f64().expect("im") - (-0.6 / 3.0)).abs() < 1e-15);
    // Each block is the group of that condition alone (--peak-to-peak), bit for bit.
    for (k, angle) in ["1deg", "2deg"].iter().enumerate() {
        let mut one = args.clone();
        one.extend(["--peak-to-peak", angle]);
        let alone = support::dec(&one);
        assert_eq!(alone.status.code(), Some(0), "{}", support::stderr(&alone));
        let alone: Value = serde_json::from_slice(&alone.stdout).expect("JSON");
        assert_eq!(alone["conditions"][0], conditions[k]);
    }
    // A condition no file has, and two of one file's amplitudes in one condition.
    let mut none = args.clone();
    none.extend(["--peak-to-peak", "4deg"]);
    let out = support::dec(&none);
    assert_eq!(out.status.code(), Some(2));
    let message = support::stderr(&out);
    assert!(
        message.starts_with("error: --peak-to-peak: no condition") && message.contains("(2°)"),
        "{message}"
    );
    let close = write_model(
        dir.path(),
        "close.json",
        &[
            (DEG, &[(0.1, 1.0, 0.0), (0.3, 1.0, 0.0)]),
            (1.02 * DEG, &[(0.1, 1.0, 0.0), (0.3, 1.0, 0.0)]),
        ],
    );
    let mut bad = args.clone();
    bad.push(close.as_str());
    let out = support::dec(&bad);
    assert_eq!(out.status.code(), Some(2));
    assert!(support::stderr(&out).contains("close.json: its amplitudes"));
    bad.extend(["--condition-tolerance", "0.01"]);
    let out = support::dec(&bad);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
}

/// The report of a group at two conditions, measured files with coherence and estimated
/// amplitudes 1 % apart: one block per condition with its files, the mean coherence and
/// its interval (rounded for the snapshot).
#[test]
fn the_report_of_measured_files_at_two_amplitudes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut files = Vec::new();
    for (s, scale) in [1.0, 1.2, 0.9].iter().enumerate() {
        for (a, gain) in [(DEG, 1.0), (4.0 * DEG * (1.0 + 0.005 * s as f64), 0.4)] {
            let name = format!("s{s}_{:.0}deg.json", a / DEG);
            files.push(write_measured(
                dir.path(),
                &name,
                a,
                &[
                    (
                        0.1,
                        gain * scale,
                        -0.1 - 0.05 * s as f64,
                        0.9 - 0.1 * s as f64,
                    ),
                    (0.3, 0.5 * gain * scale, -0.3, 0.7 + 0.05 * s as f64),
                ],
            ));
        }
    }
    let mut args = vec!["group", "--draws", "500", "--frf"];
    args.extend(files.iter().map(String::as_str));
    let out = support::dec(&args);
    assert_eq!(out.status.code(), Some(0), "{}", support::stderr(&out));
    let mut report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let base = format!("{}/", dir.path().display());
    let text = serde_json::to_string(&report)
        .expect("JSON")
        .replace(&base, "");
    report = serde_json::from_str(&text).expect("JSON");
    // One file per subject and amplitude: each condition pools its three files, none
    // listed as missing; the 4° amplitudes (1 % apart) are one condition.
    for c in report["conditions"].as_array().expect("conditions") {
        assert_eq!(c["n"], 3);
        assert!(c.get("missing").is_none());
    }
    // The mean coherence at 1°, 0.1 Hz, by hand.
    let bin = &report["conditions"][0]["bins"][0];
    assert!((bin["coherence"].as_f64().expect("coherence") - 0.8).abs() < 1e-15);
    support::round_json(&mut report, 6, 1e-12);
    insta::assert_json_snapshot!("group_two_conditions", report);
}
