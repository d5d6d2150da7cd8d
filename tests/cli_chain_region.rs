//! `dec region --params chain.json --joint NAME` and `dec design --params chain.json
//! --fastest`: the chain's chart against `dec stability` of the same chain at sampled cells,
//! the one-segment chain's chart against the single link's `dec region --delay`, the design
//! certified by `dec stability`, snapshots and bad input (docs/multilink.md).

mod support;

use support::{dec, round_json, stderr, stdout};

fn json(args: &[&str]) -> serde_json::Value {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    serde_json::from_str(&stdout(&out)).expect("stdout is one JSON object")
}

fn bad(args: &[&str]) -> String {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", stdout(&out));
    assert!(stdout(&out).is_empty());
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

fn two_link() -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(support::root().join("params/two-link.json")).unwrap(),
    )
    .unwrap()
}

/// Every cell of a 5 × 4 hip chart has the regimes' verdicts and counts and the combined
/// verdict that `dec stability` gives for the chain file with those gains written in.
#[test]
fn chart_cells_are_the_stability_reports_of_their_gains() {
    let chart = json(&[
        "region",
        "--params",
        "params/two-link.json",
        "--joint",
        "hip",
        "--kp",
        "-100:0:5",
        "--kd",
        "-60:0:4",
    ]);
    assert_eq!(chart["joint"], "hip");
    let kp: Vec<f64> = serde_json::from_value(chart["kp_values"].clone()).unwrap();
    let kd: Vec<f64> = serde_json::from_value(chart["kd_values"].clone()).unwrap();
    assert_eq!((kp.len(), kd.len()), (5, 4));
    let dir = tempfile::tempdir().unwrap();
    let mut seen = std::collections::BTreeSet::new();
    // Sampled cells: the four corners, the centre and the one next to the file's gains.
    for (r, c) in [(0, 0), (0, 4), (3, 0), (3, 4), (1, 2), (2, 2)] {
        let mut file = two_link();
        file["joints"][1]["controller"]["kp"] = kp[c].into();
        file["joints"][1]["controller"]["kd"] = kd[r].into();
        let path = dir.path().join(format!("cell_{r}_{c}.json"));
        std::fs::write(&path, file.to_string()).unwrap();
        let report = json(&["stability", "--params", path.to_str().unwrap()]);
        assert_eq!(chart["verdict"][r][c], report["verdict"], "cell {r},{c}");
        for regime in ["inside", "outside"] {
            assert_eq!(
                chart[format!("{regime}_verdict")][r][c],
                report["regimes"][regime]["verdict"],
                "cell {r},{c} {regime}"
            );
            assert_eq!(
                chart[format!("{regime}_unstable_root_count")][r][c],
                report["regimes"][regime]["unstable_root_count"],
                "cell {r},{c} {regime}"
            );
        }
        seen.insert(report["verdict"].as_str().unwrap().to_string());
    }
    // The sample crosses the stability boundary.
    assert!(
        seen.contains("stable") && seen.contains("unstable"),
        "{seen:?}"
    );
    let s = &chart["summary"];
    let total: u64 = [
        "stable_points",
        "locally_stable_points",
        "locally_unstable_points",
        "unstable_points",
        "undecided_points",
    ]
    .iter()
    .map(|k| s[k].as_u64().unwrap())
    .sum();
    assert_eq!(total, 20);
    let mut rounded = chart.clone();
    round_json(&mut rounded, 12, 1e-12);
    insta::assert_json_snapshot!("chain_region_hip", rounded);
}

/// The CSV lists the JSON's cells, K_d rows outer, K_p inner.
#[test]
fn chart_csv_matches_the_json() {
    let args = [
        "region",
        "--params",
        "params/two-link.json",
        "--joint",
        "ankle",
        "--kp",
        "-400:0:3",
        "--kd",
        "-300:-100:2",
    ];
    let chart = json(&args);
    let mut csv_args = args.to_vec();
    csv_args.extend(["--format", "csv"]);
    let out = dec(&csv_args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "kp,kd,verdict,inside_verdict,outside_verdict,inside_unstable_root_count,\
             outside_unstable_root_count"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    for (i, row) in rows.iter().enumerate() {
        let (r, c) = (i / 3, i % 3);
        assert_eq!(row[0].parse::<f64>().unwrap(), chart["kp_values"][c]);
        assert_eq!(row[1].parse::<f64>().unwrap(), chart["kd_values"][r]);
        assert_eq!(row[2], chart["verdict"][r][c]);
        assert_eq!(row[3], chart["inside_verdict"][r][c]);
        assert_eq!(row[4], chart["outside_verdict"][r][c]);
        assert_eq!(
            row[5],
            chart["inside_unstable_root_count"][r][c].to_string()
        );
    }
}

/// The one-segment chain equivalent to `params/adult.json` (J_B = I_1 + m c², the same
/// passive, compensation, leak and delay; docs/multilink.md): its chart's verdicts are the
/// single link's `dec region --delay 0.15` verdicts wherever both decide (stable is
/// `lyapunov_stable` or `asymptotically_stable`: the single link's platform state adds the
/// mode 0).
#[test]
fn one_segment_chart_is_the_single_link_chart() {
    let (m, h, jb) = (77.68, 1.0105, 91.39);
    let chain = serde_json::json!({
        "gravity": 9.81,
        "delay": 0.15,
        "segments": [{ "name": "body", "mass": m, "length": 1.8, "com": h,
                       "inertia": jb - m * h * h }],
        "joints": [{ "name": "ankle",
                     "passive": { "stiffness": 157.31, "damping": 39.32 },
                     "gravity_compensation": { "fraction": 0.8 },
                     "sensory": { "leak_rate": 0.3, "dead_band": 0.0028 },
                     "controller": { "kp": -497.036, "kd": -373.805 } }]
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.json");
    std::fs::write(&path, chain.to_string()).unwrap();
    let (kp, kd) = ("-1200:0:9", "-700:100:9");
    let chain_chart = json(&[
        "region",
        "--params",
        path.to_str().unwrap(),
        "--joint",
        "ankle",
        "--kp",
        kp,
        "--kd",
        kd,
    ]);
    let single = json(&[
        "region",
        "--params",
        "params/adult.json",
        "--delay",
        "0.15",
        "--kp",
        kp,
        "--kd",
        kd,
    ]);
    assert_eq!(chain_chart["kp_values"], single["kp_values"]);
    let (mut compared, mut stable, mut unstable) = (0, 0, 0);
    for r in 0..9 {
        for c in 0..9 {
            let a = chain_chart["verdict"][r][c].as_str().unwrap();
            let b = single["verdict"][r][c].as_str().unwrap();
            let b = match b {
                "lyapunov_stable" | "asymptotically_stable" => "stable",
                other => other,
            };
            if a == "undecided" || b == "undecided" {
                continue;
            }
            assert_eq!(a, b, "cell kp {c}, kd {r}");
            // Both regimes of one segment are the same system.
            assert_eq!(
                chain_chart["inside_unstable_root_count"][r][c],
                chain_chart["outside_unstable_root_count"][r][c]
            );
            compared += 1;
            if a == "stable" {
                stable += 1;
            } else {
                unstable += 1;
            }
        }
    }
    assert!(compared >= 75, "{compared}");
    assert!(stable > 5 && unstable > 5, "{stable} {unstable}");
}

#[test]
fn chart_refusals_name_the_flag() {
    let err = bad(&[
        "region",
        "--params",
        "params/two-link.json",
        "--joint",
        "knee",
        "--kp",
        "-1:0:2",
        "--kd",
        "-1:0:2",
    ]);
    assert!(
        err.contains("--joint") && err.contains("ankle, hip"),
        "{err}"
    );
    let err = bad(&[
        "region",
        "--params",
        "params/two-link.json",
        "--kp",
        "-1:0:2",
        "--kd",
        "-1:0:2",
    ]);
    assert!(
        err.contains("--joint") && err.contains("ankle, hip"),
        "{err}"
    );
    let err = bad(&[
        "region",
        "--params",
        "params/two-link.json",
        "--joint",
        "hip",
        "--kp",
        "-1:0:1000",
        "--kd",
        "-1:0:1000",
    ]);
    assert!(
        err.contains("--kp, --kd") && err.contains("250000"),
        "{err}"
    );
    let err = bad(&[
        "region",
        "--params",
        "params/adult.json",
        "--joint",
        "hip",
        "--kp",
        "-1:0:2",
        "--kd",
        "-1:0:2",
    ]);
    assert!(
        err.contains("--joint: applies to a chain file only"),
        "{err}"
    );
    let err = bad(&[
        "region",
        "--params",
        "params/two-link.json",
        "--delay-range",
        "0:0.2:3",
        "--kd",
        "-1:0:2",
    ]);
    assert!(err.starts_with("error: --delay-range"), "{err}");
    for (flags, needle) in [
        (
            &["--max-pieces", "0"][..],
            "--max-pieces: 0 is outside 1..=100000000",
        ),
        (
            &["--max-pieces", "100000001"][..],
            "--max-pieces: 100000001 is outside",
        ),
    ] {
        let mut args = vec![
            "region",
            "--params",
            "params/two-link.json",
            "--joint",
            "hip",
            "--kp=-1:0:2",
            "--kd=-1:0:2",
        ];
        args.extend_from_slice(flags);
        let err = bad(&args);
        assert!(err.contains(needle), "{err}");
    }
    for flag in [&["--verdict-only"][..], &["--max-pieces", "1000"][..]] {
        let mut args = vec![
            "region",
            "--params",
            "params/adult.json",
            "--kp=-1:0:2",
            "--kd=-1:0:2",
        ];
        args.extend_from_slice(flag);
        let err = bad(&args);
        assert!(
            err.contains(&format!("{}: applies to a chain file only", flag[0])),
            "{err}"
        );
    }
}

/// `--verdict-only` keeps every verdict of the full chart and marks its lower bounds (each
/// at most the full count); `--max-pieces` leaves cells undecided naming the cap, never a
/// verdict the full chart contradicts, its pieces within the cap. The CSV writes a lower
/// bound as `>=N`.
#[test]
fn verdict_only_and_capped_charts_keep_the_full_verdicts() {
    let base = [
        "region",
        "--params",
        "params/two-link.json",
        "--joint",
        "hip",
        "--kp=-3e4:0:3",
        "--kd=-3e3:0:2",
    ];
    let full = json(&base);
    let mut quick_args = base.to_vec();
    quick_args.push("--verdict-only");
    let quick = json(&quick_args);
    assert_eq!(quick["verdict"], full["verdict"]);
    assert_eq!(quick["counting"]["verdict_only"], true);
    let mut marked = 0;
    for regime in ["inside", "outside"] {
        let q = quick[format!("{regime}_unstable_root_count")]
            .as_array()
            .unwrap();
        let f = full[format!("{regime}_unstable_root_count")]
            .as_array()
            .unwrap();
        let lower = quick[format!("{regime}_count_is_lower_bound")]
            .as_array()
            .unwrap();
        for ((qr, fr), lr) in q.iter().zip(f).zip(lower) {
            for ((qc, fc), lc) in qr
                .as_array()
                .unwrap()
                .iter()
                .zip(fr.as_array().unwrap())
                .zip(lr.as_array().unwrap())
            {
                let (qc, fc) = (qc.as_u64().unwrap(), fc.as_u64().unwrap());
                if lc.as_bool().unwrap() {
                    marked += 1;
                    assert!(qc >= 1 && qc <= fc, "{qc} vs {fc}");
                } else {
                    assert_eq!(qc, fc);
                }
            }
        }
    }
    assert!(marked > 0);
    let mut csv_args = quick_args.clone();
    csv_args.extend(["--format", "csv"]);
    let out = dec(&csv_args);
    assert!(stdout(&out).contains(",>="), "{}", stdout(&out));
    let mut capped_args = quick_args.clone();
    capped_args.extend(["--max-pieces", "3000"]);
    let capped = json(&capped_args);
    assert!(capped["counting"]["pieces"].as_u64().unwrap() <= 3000);
    assert!(capped["summary"]["undecided_points"].as_u64().unwrap() > 0);
    let cells = capped["verdict"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().clone());
    let truth = full["verdict"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().clone());
    for (c, t) in cells.zip(truth) {
        assert!(c == "undecided" || c == t, "{c} vs {t}");
    }
    for cell in capped["undecided"].as_array().unwrap() {
        let reason = cell["reason"].as_str().unwrap();
        assert!(
            reason.contains("certified contour pieces allotted")
                || reason.contains("the chart's cap of certified pieces"),
            "{reason}"
        );
    }
}

/// The design of the two-link preset at its delay: certified stable by `dec stability` of
/// the written file, faster than the file's gains, deterministic.
#[test]
fn two_link_fastest_design_is_certified() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("designed.json");
    let args = [
        "design",
        "--params",
        "params/two-link.json",
        "--fastest",
        "--restarts",
        "0",
        "--evaluations",
        "120",
        "--write-params",
        out_path.to_str().unwrap(),
    ];
    let first = dec(&args);
    assert_eq!(first.status.code(), Some(0), "stderr: {}", stderr(&first));
    let design: serde_json::Value = serde_json::from_str(&stdout(&first)).unwrap();
    assert_eq!(design["verdict"], "stable");
    for regime in ["inside", "outside"] {
        assert_eq!(design["regimes"][regime]["unstable_root_count"], 0);
    }
    let rate = design["decay_rate"].as_f64().unwrap();
    let file_rate = design["search"]["file_decay_rate"].as_f64().unwrap();
    assert!(rate >= file_rate, "{rate} < {file_rate}");
    // The preset's slower regime is the inside one, its rightmost pair at -0.1964 (docs/multilink.md).
    assert!((file_rate - 0.19639).abs() < 1e-5, "{file_rate}");
    let report = json(&["stability", "--params", out_path.to_str().unwrap()]);
    assert_eq!(report["verdict"], "stable");
    for regime in ["inside", "outside"] {
        let abscissa = report["regimes"][regime]["rightmost_roots"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r.get("structural").is_none())
            .map(|r| r["re"].as_f64().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        let designed = design["regimes"][regime]["decay_rate"].as_f64().unwrap();
        assert!((abscissa + designed).abs() < 1e-9, "{regime}");
    }
    // The same command gives the same bytes.
    let again = dec(&args);
    assert_eq!(stdout(&again), stdout(&first));
    let mut rounded = design.clone();
    round_json(&mut rounded, 6, 1e-9);
    insta::assert_json_snapshot!("chain_design_two_link", rounded);
}

#[test]
fn design_refusals_name_the_flag() {
    let err = bad(&[
        "design",
        "--params",
        "params/two-link.json",
        "--natural-frequency",
        "2",
        "--damping",
        "0.7",
    ]);
    assert!(
        err.contains("--natural-frequency, --damping: not available for a chain file"),
        "{err}"
    );
    let err = bad(&[
        "design",
        "--params",
        "params/two-link.json",
        "--fastest",
        "--allow-not-dominant",
    ]);
    assert!(err.contains("--allow-not-dominant"), "{err}");
    let err = bad(&[
        "design",
        "--fastest",
        "--delay",
        "0.15",
        "--search-seed",
        "3",
    ]);
    assert!(
        err.contains("--search-seed: applies to the search of a chain file"),
        "{err}"
    );
}

/// `--box` sets one module's search box: the designed hip gains lie in it, the report
/// lists it, the other module keeps the default box, and a bad box is refused naming the
/// flag and the text.
#[test]
fn design_box_bounds_one_module() {
    let design = json(&[
        "design",
        "--params",
        "params/two-link.json",
        "--fastest",
        "--restarts",
        "0",
        "--evaluations",
        "80",
        "--box",
        "hip:-45:-40:-25:-22",
    ]);
    let hip = design["gains"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["joint"] == "hip")
        .expect("hip gains");
    let (kp, kd) = (hip["kp"].as_f64().unwrap(), hip["kd"].as_f64().unwrap());
    assert!((-45.0..=-40.0).contains(&kp), "{kp}");
    assert!((-25.0..=-22.0).contains(&kd), "{kd}");
    let boxes = design["bounds"].as_array().expect("bounds");
    let hip_box = boxes.iter().find(|b| b["joint"] == "hip").expect("hip box");
    assert_eq!(hip_box["kp"], serde_json::json!([-45.0, -40.0]));
    assert_eq!(hip_box["kd"], serde_json::json!([-25.0, -22.0]));
    let ankle_box = boxes
        .iter()
        .find(|b| b["joint"] == "ankle")
        .expect("ankle box");
    assert_eq!(ankle_box["kp"][1], 0.0);
    for (text, want) in [
        ("knee:-1:0:-1:0", "no joint named `knee`"),
        ("hip:-1:0:-1", "expected JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX"),
        ("hip:0:-1:-1:0", "each min must be at most its max"),
        ("hip:-1:0:nan:0", "'nan' is not a finite number"),
    ] {
        let err = bad(&[
            "design",
            "--params",
            "params/two-link.json",
            "--fastest",
            "--box",
            text,
        ]);
        assert!(err.contains("--box '"), "{err}");
        assert!(err.contains(want), "{text}: {err}");
    }
}
