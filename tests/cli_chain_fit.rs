//! `dec fit --params chain.json --frf FILE...`: a chain's module gains from the FRFs of
//! several outputs. The data come from `dec frf --params chain.json` (dec-sim's resolvent,
//! code independent of the fit's model in dec-fit): noiseless, the gains are recovered to
//! 1e-6 relative; with harmonic noise of a known size the 95% intervals cover the truth at
//! about their level over seeds; too few bins for the free parameters is flagged as not
//! identifiable, without intervals.

mod support;

use std::path::{Path, PathBuf};

use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use serde_json::Value;
use support::{dec, round_json, stderr, stdout};

fn ok(args: &[&str]) -> String {
    let out = dec(args);
    assert!(out.status.success(), "dec {args:?}: {}", stderr(&out));
    stdout(&out)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// In the report's order (`--free kp,kd`: K_p of every joint, then K_d).
const TRUTH: [(&str, f64); 4] = [
    ("kp[ankle]", -131.6),
    ("kp[hip]", -42.0),
    ("kd[ankle]", -216.3),
    ("kd[hip]", -23.7),
];

/// The two-link preset, hip dead band 0, with the gains scaled by `scale`.
fn chain(dir: &Path, name: &str, scale: f64) -> PathBuf {
    let mut params: Value = serde_json::from_str(
        &std::fs::read_to_string(support::root().join("params/two-link.json")).expect("preset"),
    )
    .expect("JSON");
    params["joints"][1]["sensory"]["dead_band"] = 0.0.into();
    for (k, (kp, kd)) in [(0, (-131.6, -216.3)), (1, (-42.0, -23.7))] {
        params["joints"][k]["controller"]["kp"] = (kp * scale).into();
        params["joints"][k]["controller"]["kd"] = (kd * scale).into();
    }
    let path = dir.join(name);
    std::fs::write(&path, params.to_string()).expect("write params");
    path
}

/// `dec frf` of the truth at 1° and 4°.
fn model_frf(dir: &Path) -> Value {
    model_frf_with(dir, &["--peak-to-peak", "1deg,4deg"])
}

fn model_frf_with(dir: &Path, extra: &[&str]) -> Value {
    let truth = chain(dir, "truth.json", 1.0);
    let mut args = vec![
        "frf",
        "--params",
        s(&truth),
        "--stimulus",
        "prts:prts80:0.25",
    ];
    args.extend(extra);
    serde_json::from_str(&ok(&args)).expect("FRF JSON")
}

fn fit(dir: &Path, frf: &Value, extra: &[&str]) -> Value {
    let start = chain(dir, "start.json", 1.25);
    let file = dir.join("frf.json");
    std::fs::write(&file, frf.to_string()).expect("write FRF");
    let mut args = vec![
        "fit",
        "--params",
        s(&start),
        "--frf",
        s(&file),
        "--weight",
        "none",
        "--free",
        "kp,kd",
    ];
    args.extend(extra);
    serde_json::from_str(&ok(&args)).expect("report JSON")
}

#[test]
fn noiseless_chain_frf_returns_the_gains() {
    let dir = tempfile::tempdir().expect("tempdir");
    let frf = model_frf(dir.path());
    let mut report = fit(dir.path(), &frf, &["--starts", "8"]);
    assert_eq!(report["model"], "dec_chain");
    assert_eq!(report["identifiable"], true);
    assert_eq!(report["fitted_regime"], "stable");
    let outputs: Vec<&str> = report["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // Per amplitude, the outputs in the order of the file's JSON object (by name).
    assert_eq!(outputs, ["com", "legs", "trunk", "com", "legs", "trunk"]);
    for (p, (name, truth)) in report["parameters"].as_array().unwrap().iter().zip(TRUTH) {
        assert_eq!(p["name"], name);
        let value = p["value"].as_f64().unwrap();
        assert!(
            (value - truth).abs() <= 1e-6 * truth.abs(),
            "{name}: {value} vs {truth}"
        );
    }
    round_json(&mut report, 6, 1e-9);
    insta::assert_json_snapshot!("chain_fit_noiseless", report);
}

/// Harmonic k's noise is circular with standard deviation σ|H_k| (the relative error the
/// fit's noise model assumes without a coherence); bins are recomputed as the stimulus-
/// power weighted means of the noisy harmonics (Peterka 2002).
fn noisy(frf: &Value, sigma: f64, seed: u64) -> Value {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut normal = move || {
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    };
    let mut out = frf.clone();
    let cycle = frf["stimulus"]["cycle"].as_f64().unwrap();
    for a in out["amplitudes"].as_array_mut().unwrap() {
        let stimulus = PrtsStimulus {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
            peak_to_peak: a["peak_to_peak"].as_f64().unwrap(),
        };
        for (_, output) in a["outputs"].as_object_mut().unwrap() {
            let mut values = Vec::new();
            let mut power = Vec::new();
            for h in output["harmonics"].as_array_mut().unwrap() {
                let k = (h["frequency_hz"].as_f64().unwrap() * cycle).round() as usize;
                let (re, im) = (h["re"].as_f64().unwrap(), h["im"].as_f64().unwrap());
                let scale = sigma * re.hypot(im) / std::f64::consts::SQRT_2;
                let (re, im) = (re + scale * normal(), im + scale * normal());
                h["re"] = re.into();
                h["im"] = im.into();
                values.push((re, im));
                power.push(stimulus.tilt_coefficient(k).norm_sqr());
            }
            for bin in output["bins"].as_array_mut().unwrap() {
                let (first, last) = (
                    bin["first"].as_u64().unwrap() as usize - 1,
                    bin["last"].as_u64().unwrap() as usize - 1,
                );
                let total: f64 = power[first..=last].iter().sum();
                let (mut re, mut im) = (0.0, 0.0);
                for j in first..=last {
                    re += power[j] * values[j].0 / total;
                    im += power[j] * values[j].1 / total;
                }
                bin["re"] = re.into();
                bin["im"] = im.into();
                bin["gain"] = re.hypot(im).into();
                bin["phase_deg"] = im.atan2(re).to_degrees().into();
            }
        }
    }
    out
}

#[test]
fn noisy_intervals_cover_the_truth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let frf = model_frf(dir.path());
    let (mut covered, mut total) = (0, 0);
    for seed in 1..=10 {
        let report = fit(
            dir.path(),
            &noisy(&frf, 0.05, seed),
            &["--starts", "4", "--confirmations", "2"],
        );
        assert_eq!(report["identifiable"], true, "seed {seed}");
        for (p, (name, truth)) in report["parameters"].as_array().unwrap().iter().zip(TRUTH) {
            let ci = p["ci95"].as_array().expect("an interval");
            let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
            total += 1;
            if lo <= truth && truth <= hi {
                covered += 1;
            } else {
                eprintln!("seed {seed}: {name} = {truth} outside [{lo}, {hi}]");
            }
        }
    }
    eprintln!("covered {covered} of {total}");
    // 40 intervals at 95%: fewer than 34 covered has probability 0.6% under the model.
    assert!(covered >= 34, "covered {covered} of {total}");
}

#[test]
fn too_few_bins_is_not_identifiable() {
    let dir = tempfile::tempdir().expect("tempdir");
    // One bin of the COM at one amplitude: 2 residuals for 4 gains.
    let mut frf = model_frf_with(dir.path(), &["--peak-to-peak", "2deg", "--bins", "1"]);
    let com = frf["amplitudes"][0]["outputs"]["com"].clone();
    frf["amplitudes"][0]["outputs"] = serde_json::json!({ "com": com });
    let report = fit(dir.path(), &frf, &["--starts", "4", "--confirmations", "2"]);
    assert_eq!(report["identifiable"], false);
    assert_eq!(report["flat_direction"], true);
    for p in report["parameters"].as_array().unwrap() {
        assert!(p["ci95"].is_null(), "{p}");
    }
}

#[test]
fn bad_chain_fit_input_is_refused_naming_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let frf = model_frf(dir.path());
    let start = chain(dir.path(), "start.json", 1.0);
    let file = dir.path().join("frf.json");
    std::fs::write(&file, frf.to_string()).expect("write");
    for (extra, needle) in [
        (vec!["--free", "kp[knee]"], "--free"),
        (vec!["--free", "kp", "--bounds", "kd=-1:0"], "--bounds"),
        (vec!["--plot", "x.txt"], "--plot"),
    ] {
        let mut args = vec![
            "fit",
            "--params",
            s(&start),
            "--frf",
            s(&file),
            "--weight",
            "none",
        ];
        args.extend(extra.iter().copied());
        let out = dec(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{}", stderr(&out));
        assert!(stdout(&out).is_empty());
    }
    // A single-sway measured file has no outputs.
    let single = dir.path().join("single.json");
    std::fs::write(&single, r#"{"stimulus": {"kind": "prts"}, "bins": []}"#).expect("write");
    let out = dec(&["fit", "--params", s(&start), "--frf", s(&single)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("outputs"), "{}", stderr(&out));
}

/// The whole route: `dec simulate` of the hip-linear two-link chain under a 2° prts80 from
/// rest (7 cycles at 500 Hz), `dec frf --measured --columns t,alpha_fs,phi_legs,phi_trunk`
/// with 4 cycles dropped, then `dec fit`. The measured bins carry the sampling's aliasing,
/// at most 1 − sinc²(π·49/10 000) = 7.9e-5 relative (the top harmonic); the gains come
/// back within that (measured: 6e-6 at most, kd[ankle]). Their intervals describe the
/// residuals' scatter, not this deterministic bias, so they are not asked to cover.
#[test]
fn a_simulated_chain_recording_returns_the_gains() {
    let dir = tempfile::tempdir().expect("tempdir");
    let truth = chain(dir.path(), "truth.json", 1.0);
    let start = chain(dir.path(), "start.json", 1.25);
    let scenario = dir.path().join("prts.json");
    std::fs::write(
        &scenario,
        r#"{"x0": {"phi": [0, 0], "phi_dot": [0, 0], "support_estimate": [0, 0], "alpha_fs": 0},
            "input": {"kind": "prts", "sequence": "prts80", "state_duration": 0.25,
                      "peak_to_peak": 0.03490658503988659},
            "t_end": 140, "dt": 0.002}"#,
    )
    .expect("write scenario");
    let csv = dir.path().join("run.csv");
    ok(&[
        "simulate",
        "--params",
        s(&truth),
        "--scenario",
        s(&scenario),
        "--out",
        s(&csv),
    ]);
    let measured = dir.path().join("measured.json");
    ok(&[
        "frf",
        "--measured",
        s(&csv),
        "--columns",
        "t,alpha_fs,phi_legs,phi_trunk",
        "--stimulus",
        "prts:prts80:0.25",
        "--skip-cycles",
        "4",
        "--out",
        s(&measured),
    ]);
    let report: Value = serde_json::from_str(&ok(&[
        "fit",
        "--params",
        s(&start),
        "--frf",
        s(&measured),
        "--weight",
        "none",
        "--free",
        "kp,kd",
        "--starts",
        "8",
        "--plot",
        s(&dir.path().join("fit.svg")),
    ]))
    .expect("report");
    assert_eq!(report["identifiable"], true);
    assert_eq!(
        report["outputs"],
        serde_json::json!(["phi_legs", "phi_trunk"])
    );
    // The figure: both outputs measured (black, with the output's marker) and fitted (in
    // its colour), with the measured coherence.
    let svg = std::fs::read_to_string(dir.path().join("fit.svg")).expect("the figure");
    for text in [
        "legs φ",
        "trunk φ",
        ", measured, 95% interval",
        ", fit",
        "coherence γ",
        "chain fit (SI units): kp[ankle] = ",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    for (p, (name, truth)) in report["parameters"].as_array().unwrap().iter().zip(TRUTH) {
        assert_eq!(p["name"], name);
        let value = p["value"].as_f64().unwrap();
        assert!(
            (value - truth).abs() <= 7.9e-5 * truth.abs(),
            "{name}: {value} vs {truth}"
        );
    }
}
