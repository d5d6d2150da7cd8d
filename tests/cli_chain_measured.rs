//! `dec frf --measured --columns t,tilt,A,B,...`: several sway columns of one recording,
//! each under `outputs.<name>`. A recording `dec simulate --params chain.json` writes
//! under a PRTS (the two-link preset with its hip dead band 0, so the chain is linear)
//! gives, segment by segment, the closed-form FRF of `dec frf --params chain.json` up to
//! the sampling's aliasing (docs/posturography.md, "Checks").

mod support;

use std::path::Path;

use serde_json::Value;
use support::{dec, stderr, stdout};

fn ok(args: &[&str]) -> String {
    let out = dec(args);
    assert!(out.status.success(), "dec {args:?}: {}", stderr(&out));
    stdout(&out)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The two-link preset with the hip's dead band 0: linear at every PRTS amplitude.
fn linear_two_link(dir: &Path) -> std::path::PathBuf {
    let mut params: Value = serde_json::from_str(
        &std::fs::read_to_string(support::root().join("params/two-link.json")).expect("preset"),
    )
    .expect("JSON");
    params["joints"][1]["sensory"]["dead_band"] = 0.0.into();
    let path = dir.join("linear.json");
    std::fs::write(&path, params.to_string()).expect("write params");
    path
}

const PEAK_TO_PEAK: f64 = 0.034_906_585_039_886_59; // 2°
const DT: f64 = 0.005;

/// 7 cycles of prts80 (Δ = 0.25 s) from rest at 200 Hz, then the measured FRF of the leg,
/// trunk and COM columns with 4 cycles dropped (the slowest mode, −0.198 1/s, has decayed
/// by e^{−15.8} ≈ 1.4e-7).
fn measured_and_model(dir: &Path) -> (Value, Value) {
    let params = linear_two_link(dir);
    let scenario = dir.join("prts.json");
    std::fs::write(
        &scenario,
        format!(
            r#"{{"x0": {{"phi": [0, 0], "phi_dot": [0, 0], "support_estimate": [0, 0], "alpha_fs": 0}},
                "input": {{"kind": "prts", "sequence": "prts80", "state_duration": 0.25,
                           "peak_to_peak": {PEAK_TO_PEAK:?}}},
                "t_end": 140, "dt": {DT:?}}}"#
        ),
    )
    .expect("write scenario");
    let csv = dir.join("run.csv");
    ok(&[
        "simulate",
        "--params",
        s(&params),
        "--scenario",
        s(&scenario),
        "--out",
        s(&csv),
    ]);
    let measured: Value = serde_json::from_str(&ok(&[
        "frf",
        "--measured",
        s(&csv),
        "--columns",
        "t,alpha_fs,phi_legs,phi_trunk,com_angle",
        "--stimulus",
        "prts:prts80:0.25",
        "--skip-cycles",
        "4",
    ]))
    .expect("measured JSON");
    let model: Value = serde_json::from_str(&ok(&[
        "frf",
        "--params",
        s(&params),
        "--stimulus",
        "prts:prts80:0.25",
        "--peak-to-peak",
        &format!("{PEAK_TO_PEAK:?}"),
    ]))
    .expect("model JSON");
    (measured, model)
}

fn complex(p: &Value) -> (f64, f64) {
    (p["re"].as_f64().expect("re"), p["im"].as_f64().expect("im"))
}

#[test]
fn measured_segments_equal_the_closed_form_to_the_sampling_bound() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (measured, model) = measured_and_model(dir.path());
    assert_eq!(measured["cycles_used"], 3);
    let samples = measured["samples_per_cycle"].as_f64().expect("samples");
    assert_eq!(samples, 4000.0);
    let outputs = measured["outputs"].as_object().expect("outputs");
    // (serde_json's map lists the keys sorted; the report keeps the columns' order.)
    assert_eq!(
        outputs.keys().collect::<Vec<_>>(),
        ["com_angle", "phi_legs", "phi_trunk"]
    );
    assert!(measured.get("harmonics").is_none() && measured.get("bins").is_none());
    let cycle = 20.0;
    let mut worst_excess: f64 = 0.0;
    let mut worst_corrected: f64 = 0.0;
    for (column, name) in [
        ("phi_legs", "legs"),
        ("phi_trunk", "trunk"),
        ("com_angle", "com"),
    ] {
        let m = &measured["outputs"][column];
        let e = &model["amplitudes"][0]["outputs"][name];
        for kind in ["harmonics", "bins"] {
            let (mp, ep) = (m[kind].as_array().unwrap(), e[kind].as_array().unwrap());
            assert_eq!(mp.len(), ep.len(), "{column} {kind}");
            for (a, b) in mp.iter().zip(ep) {
                let f = b["frequency_hz"].as_f64().unwrap();
                assert!(
                    (a["frequency_hz"].as_f64().unwrap() - f).abs() < 1e-12,
                    "{column}"
                );
                // The tilt's aliasing lowers harmonic k's FRF by 1 − sinc²(πk/N); a bin
                // averages harmonics up to its top one (at most 1.05 × its centre).
                let k = match kind {
                    "harmonics" => f * cycle,
                    _ => 1.6 * f * cycle,
                };
                let x = std::f64::consts::PI * k / samples;
                let bound = 1.0 - (x.sin() / x).powi(2);
                let ((ar, ai), (br, bi)) = (complex(a), complex(b));
                let error = (ar - br).hypot(ai - bi) / br.hypot(bi);
                assert!(
                    error <= 1.1 * bound + 1e-6,
                    "{column} {kind} at {f} Hz: relative error {error:e}, sampling bound {bound:e}"
                );
                worst_excess = worst_excess.max(error / bound);
                if kind == "harmonics" {
                    // The difference is that aliasing: H_meas = H sinc²(πk/N) (the sway's
                    // own aliases are smaller by the plant's roll-off).
                    let s2 = 1.0 - bound;
                    let corrected = (ar - s2 * br).hypot(ai - s2 * bi) / br.hypot(bi);
                    worst_corrected = worst_corrected.max(corrected / bound);
                    assert!(
                        corrected <= 0.05 * bound + 1e-7,
                        "{column} at {f} Hz: {corrected:e} after the aliasing factor, bound {bound:e}"
                    );
                }
            }
        }
    }
    eprintln!(
        "largest error / sampling bound: {worst_excess:.3}; after the aliasing factor: {worst_corrected:.3e}"
    );
}

#[test]
fn csv_has_an_output_column_and_one_sway_stays_as_it_was() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("rec.csv");
    let mut text = String::from("t,tilt,a,b\n");
    for i in 0..(3 * 2000) {
        let t = i as f64 / 100.0;
        let w = 2.0 * std::f64::consts::PI * t / 20.0;
        text.push_str(&format!(
            "{t},{},{},{}\n",
            w.sin(),
            0.5 * w.sin(),
            (w - 0.2).sin()
        ));
    }
    std::fs::write(&path, text).expect("write");
    let csv = ok(&[
        "frf",
        "--measured",
        s(&path),
        "--columns",
        "t,tilt,a,b",
        "--cycle",
        "20",
        "--format",
        "csv",
    ]);
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("output,kind,"));
    assert!(csv.lines().filter(|l| l.starts_with("a,")).count() > 0);
    assert_eq!(
        csv.lines().filter(|l| l.starts_with("a,")).count(),
        csv.lines().filter(|l| l.starts_with("b,")).count()
    );
    // One sway column: the single report, unchanged in layout.
    let single: Value = serde_json::from_str(&ok(&[
        "frf",
        "--measured",
        s(&path),
        "--columns",
        "t,tilt,b",
        "--cycle",
        "20",
    ]))
    .unwrap();
    let multi: Value = serde_json::from_str(&ok(&[
        "frf",
        "--measured",
        s(&path),
        "--columns",
        "t,tilt,a,b",
        "--cycle",
        "20",
    ]))
    .unwrap();
    assert!(single.get("outputs").is_none());
    assert_eq!(single["harmonics"], multi["outputs"]["b"]["harmonics"]);
    assert_eq!(single["bins"], multi["outputs"]["b"]["bins"]);
    // Bad input: exit 2, one line naming the flag.
    for (columns, needle) in [("t,tilt,a,a", "named twice"), ("t,tilt,a,", "is empty")] {
        let out = dec(&[
            "frf",
            "--measured",
            s(&path),
            "--columns",
            columns,
            "--cycle",
            "20",
        ]);
        assert_eq!(out.status.code(), Some(2));
        let e = stderr(&out);
        assert!(e.contains("--columns") && e.contains(needle), "{e}");
        assert!(stdout(&out).is_empty());
    }
    let out = dec(&[
        "frf",
        "--measured",
        s(&path),
        "--columns",
        "t,tilt,a,nope",
        "--cycle",
        "20",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("nope"), "{}", stderr(&out));
}
