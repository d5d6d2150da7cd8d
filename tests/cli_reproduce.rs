//! `dec reproduce` end to end: every expected file is written, each claim's verdict is the
//! one expected from the analysis of the paper (docs/derivation.md, docs/sweep.md), the
//! numbers that have an independent reference match it, and the committed copy in
//! `docs/reproduction/` is byte-for-byte what the command writes now.
//!
//! The binary: this file is a `[[test]]` target of `dec-cli` (see its Cargo.toml), so cargo
//! builds `dec` before running it and passes its path in CARGO_BIN_EXE_dec (tests/support).

mod support;

use std::collections::BTreeMap;
use std::path::Path;

use support::{dec, root, stderr, stdout};

const REGENERATE: &str =
    "regenerate with `cargo run --release -p dec-cli -- reproduce --out docs/reproduction`";

/// Every file `dec reproduce` writes.
const FILES: [&str; 17] = [
    "parameters.md",
    "report.json",
    "report.md",
    "nonlinearities.svg",
    "condition1.svg",
    "condition2.svg",
    "condition2-first-5s.svg",
    "condition3.svg",
    "condition3-last-2s.svg",
    "gain.svg",
    "gain.csv",
    "prts-gain.svg",
    "chain-coordination.svg",
    "counterexample.svg",
    "counterexample-scenario.json",
    "no-dead-band.json",
    "region.svg",
];

/// The verdict each claim must get, keyed by its stable key. "holds_under_reading" stands
/// for any `holds under reading X`.
const EXPECTED: [(&str, &str); 32] = [
    // The fraction reading of K_G satisfies Lemma 1; the literal 0.8 N·m/rad violates (ineq3).
    ("designed_gains_lemma1", "holds_under_reading"),
    // The last row of A is zero.
    ("spectrum_split", "structural"),
    // -c_L is a root for every gain pair.
    ("gains_place_three_eigenvalues", "fails"),
    // K_d^a = -39 satisfies (ineq1)-(ineq3) and has Re λ = +0.00224.
    ("lemma1_sufficiency", "fails"),
    ("theorem_lyapunov_stable", "fails"),
    ("erratum_a4", "fails"),
    ("erratum_f", "fails"),
    // The leak is -c_L x3, and the dead band acts on u, not on u̇.
    ("erratum_x3_numeric", "fails"),
    ("reduced_system_rest", "holds"),
    ("lemma1_counterexample_simulated", "fails"),
    ("lemma2_variation_of_constants", "holds"),
    ("condition1_second_order", "holds"),
    ("condition1_estimate_equals_sway", "holds"),
    ("condition2_tilt_constant", "structural"),
    ("condition2_residual_lean", "holds"),
    ("condition3_partial_rejection", "holds"),
    ("condition3_estimate_difference", "holds"),
    ("gain_plateau", "holds"),
    ("gain_fall", "holds"),
    ("gain_asymptote", "holds"),
    // The dip at A ≈ 0.01 rad lies below the asymptote.
    ("gain_smaller_tilts_larger_gains", "fails"),
    // The delay margin of the paper's gains is 0.108 s: unstable at a human 0.15 s.
    ("paper_design_human_delay", "fails"),
    // "The free response dies out": 2 roots of q in the right half-plane (certified count),
    // and the response grows at the rightmost root's rate (1.66 1/s).
    ("paper_design_delay_free_response", "fails"),
    // The stabilising share of a gain grid shrinks with τ and is empty beyond 0.2779 s.
    ("delay_limits_feedback_gain", "holds"),
    // Under a PRTS the gain falls in every bin from 0.5 to 4 deg peak-to-peak, but from 4 to
    // 8 deg it rises in the bins at 0.05, 0.15 and 0.3 Hz (the criterion of the sinusoidal
    // claim: a strict fall at every step).
    ("prts_gain_falls_with_amplitude", "fails"),
    // At the paper's dead band the quiet-stance sway is 18 % lower (prediction and Monte Carlo).
    ("dead_band_cuts_vestibular_noise", "holds"),
    // The two-link preset's trunk turns to anti-phase with the legs at about 0.17-0.19 Hz,
    // not about 1 Hz: the bins at 0.3 and 0.4 Hz are anti-phase at every amplitude.
    ("two_link_hip_ankle_coordination", "fails"),
    // Its gains rise from 4 to 8 deg in some bins (legs at 0.3 Hz, trunk at 0.05 and 0.3 Hz)
    // and the legs' from 2 to 4 deg at 0.15 Hz.
    ("two_link_gains_fall_with_amplitude", "fails"),
    // Margins 0.1557 s (inside) < 0.1651 s (outside); at 0.16 s `locally_unstable` with a
    // stable 1.069 s cycle.
    ("two_link_locally_unstable_band", "holds"),
    // The humanoid robot is in phase below about 1.2-1.3 Hz and anti-phase above, but at
    // 8 deg the 1.75 Hz bin is back in phase (−62°).
    ("humanoid_robot_hip_ankle_coordination", "fails"),
    ("humanoid_robot_gains_fall_with_amplitude", "holds"),
    // Margins 0.0238 s < 0.0307 s; at 0.027 s a stable 0.113 s cycle.
    ("humanoid_robot_locally_unstable_band", "holds"),
];

fn reproduce_into(dir: &Path) -> String {
    let out = dec(&["reproduce", "--out", dir.to_str().expect("UTF-8 temp path")]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    assert!(out.stderr.is_empty(), "stderr: {}", stderr(&out));
    stdout(&out)
}

fn verdict_name(verdict: &serde_json::Value) -> String {
    match verdict {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Object(map) if map.len() == 1 => {
            let (name, reading) = map.iter().next().expect("one entry");
            assert!(reading.as_str().is_some_and(|r| !r.is_empty()), "{verdict}");
            name.clone()
        }
        other => panic!("unexpected verdict {other}"),
    }
}

/// One run checks everything, so the (opt-level 1) test pays for the command once.
#[test]
fn reproduce_writes_the_report_with_the_expected_verdicts_and_matches_the_committed_copy() {
    let dir = tempfile::tempdir().expect("temp dir");
    let printed = reproduce_into(dir.path());

    // Every file exists, is non-empty, and is named on stdout.
    for file in FILES {
        let path = dir.path().join(file);
        let size = std::fs::metadata(&path)
            .unwrap_or_else(|e| panic!("{file} missing: {e}"))
            .len();
        assert!(size > 0, "{file} is empty");
        assert!(
            printed.lines().any(|l| l == path.display().to_string()),
            "{file} not listed on stdout:\n{printed}"
        );
    }
    assert_eq!(printed.lines().count(), FILES.len(), "{printed}");

    // The claims: numbered 1..n, unique keys, each verdict as expected.
    let text = std::fs::read_to_string(dir.path().join("report.json")).expect("report.json");
    let report: serde_json::Value = serde_json::from_str(&text).expect("report.json parses");
    let claims = report["claims"].as_array().expect("claims array");
    let mut verdicts = BTreeMap::new();
    for (i, claim) in claims.iter().enumerate() {
        assert_eq!(claim["id"], i + 1, "{claim}");
        for field in ["title", "source", "statement", "command", "result"] {
            assert!(
                claim[field].as_str().is_some_and(|s| !s.is_empty()),
                "{field} of {claim}"
            );
        }
        let key = claim["key"].as_str().expect("key").to_string();
        let previous = verdicts.insert(key.clone(), verdict_name(&claim["verdict"]));
        assert!(previous.is_none(), "duplicate key {key}");
    }
    let expected: BTreeMap<String, String> = EXPECTED
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    assert_eq!(verdicts, expected);
    // The fraction reading is the one under which the designed gains satisfy Lemma 1.
    let reading = &claims[0]["verdict"]["holds_under_reading"];
    assert!(
        reading.as_str().is_some_and(|r| r.contains("fraction")),
        "{reading}"
    );

    // Figures are listed in report.json and report.md.
    let report_md = std::fs::read_to_string(dir.path().join("report.md")).expect("report.md");
    let listed: Vec<&str> = report["figures"]
        .as_array()
        .expect("figures")
        .iter()
        .map(|f| f["file"].as_str().expect("file"))
        .collect();
    for file in &FILES[3..] {
        assert!(listed.contains(file), "{file} not in report.json figures");
        assert!(
            report_md.contains(&format!("]({file})")),
            "{file} not in report.md"
        );
    }

    // The gain figure's data against the independent reference values (six decimals).
    let csv = std::fs::read_to_string(dir.path().join("gain.csv")).expect("gain.csv");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 17);
    for (index, reference) in [
        (0, 0.837327),
        (4, 0.282792),
        (8, 0.010532),
        (12, 0.033461),
        (16, 0.036130),
    ] {
        assert!(
            (rows[index][2] - reference).abs() <= 0.5e-6 + 1e-12,
            "A = {}: gain {} vs {reference}",
            rows[index][0],
            rows[index][2]
        );
    }

    // The committed copy is current, byte for byte.
    let committed = root().join("docs/reproduction");
    let mut stale = Vec::new();
    for file in FILES {
        let fresh = std::fs::read(dir.path().join(file)).expect("fresh file");
        match std::fs::read(committed.join(file)) {
            Ok(old) if old == fresh => {}
            Ok(_) => stale.push(format!("{file} differs")),
            Err(e) => stale.push(format!("{file} missing ({e})")),
        }
    }
    let extra: Vec<String> = std::fs::read_dir(&committed)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|name| !FILES.contains(&name.as_str()))
                .collect()
        })
        .unwrap_or_default();
    stale.extend(
        extra
            .into_iter()
            .map(|f| format!("{f} is not written by dec reproduce")),
    );
    assert!(
        stale.is_empty(),
        "docs/reproduction/ is out of date ({}); {REGENERATE}",
        stale.join(", ")
    );
}

/// A folder that cannot be created is reported on stderr with exit 2, nothing on stdout.
#[test]
fn unwritable_output_folder_is_an_input_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "not a folder").expect("write");
    let target = blocker.join("out");
    let out = dec(&["reproduce", "--out", target.to_str().expect("UTF-8")]);
    assert_eq!(out.status.code(), Some(2), "stderr: {}", stderr(&out));
    assert!(out.stdout.is_empty());
    let message = stderr(&out);
    assert!(message.contains("--out"), "{message}");
    assert_eq!(message.trim().lines().count(), 1, "{message}");
}
