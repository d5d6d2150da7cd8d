//! `dec fit` on the files `dec frf --measured` writes: the whole experiment through the
//! command line (`dec stimulus prts` -> `dec simulate` -> `dec frf --measured` at three
//! amplitudes -> `dec fit`) returns the simulating parameters; a `dec frf` model file
//! fits too; files that are neither layout, or whose stimuli contradict each other, exit 2
//! naming the file and the field.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

fn dec(args: &[&str]) -> Output {
    support::dec(args)
}

fn ok(args: &[&str]) -> String {
    let out = dec(args);
    assert!(
        out.status.success(),
        "dec {args:?}: {}",
        support::stderr(&out)
    );
    support::stdout(&out)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The simulating parameters: the human preset with a faster leak, c_L = 0.3 /s (so the
/// fit sees the leak within the 20 s cycle), delay-free.
const TRUTH: &str = r#"{
  "body": { "mass": 80.0, "com_height": 1.80, "inertia": 71.55, "gravity": 9.81 },
  "passive": { "stiffness": 157.31, "damping": 39.32 },
  "gravity_compensation": { "fraction": 0.8 },
  "sensory": { "leak_rate": 0.3, "dead_band": 0.0028 },
  "controller": { "kp": -1200.0, "kd": -1000.0 }
}"#;

const FREE: &str = "kp,kd,dead_band,leak_rate,fraction";
const TRUE_VALUES: [(&str, f64); 5] = [
    ("kp", -1200.0),
    ("kd", -1000.0),
    ("dead_band", 0.0028),
    ("leak_rate", 0.3),
    ("fraction", 0.8),
];

/// `dec simulate` of `prts80` at `degrees` peak-to-peak from the periodic steady state,
/// 3 cycles (60 s) at 1 kHz, then `dec frf --measured` of it (with `extra` flags).
fn measured_file(dir: &Path, params: &Path, degrees: f64, extra: &[&str]) -> PathBuf {
    let scenario = dir.join(format!("prts{degrees}.json"));
    std::fs::write(
        &scenario,
        format!(
            r#"{{"x0": [0, 0, 0, 0], "input": {{"kind": "prts", "sequence": "prts80",
                "state_duration": 0.25, "peak_to_peak": {:?}}}, "t_end": 60, "dt": 0.001}}"#,
            degrees.to_radians()
        ),
    )
    .expect("write scenario");
    let csv = dir.join(format!("run{degrees}.csv"));
    ok(&[
        "simulate",
        "--params",
        s(params),
        "--scenario",
        s(&scenario),
        "--periodic-start",
        "--out",
        s(&csv),
    ]);
    let json = dir.join(format!("measured{degrees}{}.json", extra.len()));
    let mut args = vec![
        "frf",
        "--measured",
        s(&csv),
        "--columns",
        "t,alpha_fs,alpha_bs",
        "--stimulus",
        "prts:prts80:0.25",
        "--out",
        s(&json),
    ];
    args.extend(extra);
    ok(&args);
    json
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("read")).expect("JSON")
}

fn write(dir: &Path, name: &str, value: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, value.to_string()).expect("write");
    path
}

/// The largest relative error of the fitted values against [`TRUE_VALUES`].
fn worst_error(report: &Value) -> f64 {
    let parameters = report["parameters"].as_array().expect("parameters");
    assert_eq!(parameters.len(), TRUE_VALUES.len());
    parameters
        .iter()
        .zip(TRUE_VALUES)
        .map(|(p, (name, truth))| {
            assert_eq!(p["name"], name);
            (p["value"].as_f64().expect("value") - truth).abs() / truth.abs()
        })
        .fold(0.0, f64::max)
}

/// Noise-free recovery through the command line. The measured bins are not the exact
/// model bins the fit computes: sampling at 1 kHz aliases the tilt, which lowers a
/// harmonic's measured FRF by 1 − sinc²(πk/N) (N = 20 000 samples a cycle), at most
/// 1.97e-5 at the top harmonic k = 49 (docs/posturography.md, "Checks"). That bias, spread
/// over five parameters of which three correlate at 0.97-0.99, moves the optimum: measured
/// 2.4e-6 relative at most (kd), so 1e-5 is asserted; exact model bins (`dec frf`) are
/// recovered to the optimiser's 1e-6.
#[test]
fn measured_files_of_a_simulated_experiment_return_the_parameters() {
    let dir = tempfile::tempdir().expect("tempdir");
    let params = dir.path().join("truth.json");
    std::fs::write(&params, TRUTH).expect("write params");
    // The stimulus file's tilt is the tilt the simulation applies (the same PRTS).
    let stimulus = dir.path().join("tilt.csv");
    ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "prts80",
        "--state-duration",
        "0.25",
        "--peak-to-peak",
        "2deg",
        "--rate",
        "1000",
        "--cycles",
        "1",
        "--out",
        s(&stimulus),
    ]);
    let tilt: Vec<f64> = std::fs::read_to_string(&stimulus)
        .expect("stimulus")
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).expect("tilt").parse().expect("number"))
        .collect();
    assert_eq!(tilt.len(), 20_001, "one cycle and its end point");
    let stimulus_peak_to_peak = tilt.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - tilt.iter().cloned().fold(f64::INFINITY, f64::min);

    let files: Vec<PathBuf> = [1.0, 2.0, 4.0]
        .iter()
        .map(|&d| measured_file(dir.path(), &params, d, &[]))
        .collect();
    // The amplitude is estimated from the recorded tilt and said to be.
    for (file, degrees) in files.iter().zip([1.0f64, 2.0, 4.0]) {
        let amplitude = &read(file)["amplitude"];
        assert_eq!(amplitude["source"], "estimated");
        let a = amplitude["peak_to_peak"].as_f64().expect("peak_to_peak");
        assert!((a - degrees.to_radians()).abs() < 1e-12 * a, "{amplitude}");
        let v = amplitude["speed"].as_f64().expect("speed");
        assert!(
            (v - a / (0.25 * 9.0)).abs() < 1e-15,
            "v = A_pp/(Δ R), R = 9"
        );
    }
    let two = read(&files[1])["amplitude"]["peak_to_peak"]
        .as_f64()
        .expect("2 deg");
    assert!((two - stimulus_peak_to_peak).abs() < 1e-12 * two);
    // Given on the command line instead.
    let given = measured_file(dir.path(), &params, 2.0, &["--peak-to-peak", "2deg"]);
    let amplitude = &read(&given)["amplitude"];
    assert_eq!(amplitude["source"], "given");
    assert_eq!(amplitude["peak_to_peak"], 2f64.to_radians());

    let mut args = vec!["fit", "--params", s(&params), "--free", FREE];
    for f in &files {
        args.extend(["--frf", s(f)]);
    }
    let report: Value = serde_json::from_str(&ok(&args)).expect("report");
    let worst = worst_error(&report);
    assert!(worst < 1e-5, "worst relative error {worst:e}");
    assert_eq!(
        report["amplitudes"].as_array().expect("amplitudes").len(),
        3
    );

    // The model route's file, at the same amplitudes, is read too (exact bins).
    let model = dir.path().join("model.json");
    ok(&[
        "frf",
        "--params",
        s(&params),
        "--stimulus",
        "prts:prts80:0.25",
        "--peak-to-peak",
        "1deg,2deg,4deg",
        "--out",
        s(&model),
    ]);
    let report: Value = serde_json::from_str(&ok(&[
        "fit",
        "--params",
        s(&params),
        "--free",
        FREE,
        "--frf",
        s(&model),
        "--weight",
        "none",
    ]))
    .expect("report");
    let worst = worst_error(&report);
    assert!(worst < 1e-6, "model file: worst relative error {worst:e}");

    // Bad input: exit 2, stdout empty, one line naming the file and the field.
    let bad = |frf: &[&Path], needles: &[&str]| {
        let mut args = vec!["fit", "--params", s(&params), "--free", "kp"];
        for f in frf {
            args.extend(["--frf", s(f)]);
        }
        let out = dec(&args);
        let stderr = support::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "dec {args:?}: {stderr}");
        assert!(out.stdout.is_empty());
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "`{stderr}` lacks `{needle}`");
        }
    };
    let measured = read(&files[0]);
    let neither = write(dir.path(), "neither.json", &serde_json::json!({"frf": []}));
    bad(&[&neither], &["neither.json", "amplitudes", "bins"]);
    let mut no_amplitude = measured.clone();
    no_amplitude
        .as_object_mut()
        .expect("object")
        .remove("amplitude");
    let no_amplitude = write(dir.path(), "noamp.json", &no_amplitude);
    bad(&[&no_amplitude], &["noamp.json", "amplitude"]);
    let mut cycle = measured.clone();
    cycle["stimulus"] = serde_json::json!({"kind": "cycle", "cycle": 20.0});
    let cycle = write(dir.path(), "cycle.json", &cycle);
    bad(&[&cycle], &["cycle.json", "stimulus.kind"]);
    let mut speed = measured.clone();
    speed["amplitude"]["speed"] = Value::from(0.5);
    let speed = write(dir.path(), "speed.json", &speed);
    bad(&[&speed], &["speed.json", "amplitude.speed"]);
    let mut long = measured.clone();
    long["stimulus"]["cycle"] = Value::from(40.0);
    let long = write(dir.path(), "long.json", &long);
    bad(&[&long], &["long.json", "stimulus.cycle"]);
    let mut coherence = measured.clone();
    coherence["bins"][3]["coherence"] = Value::from(1.5);
    let coherence = write(dir.path(), "coherence.json", &coherence);
    bad(&[&coherence], &["coherence.json", "bins[3].coherence"]);
    // Contradictory stimuli across files: another sequence, another state duration.
    let mut other = read(&model);
    other["stimulus"]["sequence"] = Value::from("peterka242");
    other["stimulus"]
        .as_object_mut()
        .expect("object")
        .remove("cycle");
    let other = write(dir.path(), "other.json", &other);
    bad(
        &[&files[0], &other],
        &["contradictory stimuli", "other.json", "stimulus.sequence"],
    );
    let mut slower = measured;
    slower["stimulus"]["state_duration"] = Value::from(0.5);
    slower["stimulus"]["cycle"] = Value::from(40.0);
    let slower = write(dir.path(), "slower.json", &slower);
    bad(
        &[&files[1], &slower],
        &[
            "contradictory stimuli",
            "slower.json",
            "stimulus.state_duration",
        ],
    );
}
