//! `dec stimulus` end to end: PRTS, sine and sum-of-sines CSV/JSON, their defining
//! properties, a JSON snapshot, files, and exit 2 naming the flag for bad input.

mod support;

use support::{dec, round_json, stderr, stdout};

fn ok(args: &[&str]) -> String {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    assert!(out.stderr.is_empty(), "stderr: {}", stderr(&out));
    stdout(&out)
}

fn rows(csv: &str) -> Vec<[f64; 3]> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,tilt,tilt_speed"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The example: 242 states of 0.25 s, 2° peak-to-peak, 100 Hz, 6 cycles. The tilt
/// speed takes only −v, 0, +v, the tilt's peak-to-peak is 2° and each cycle ends where it began.
#[test]
fn prts_csv_has_three_speed_levels_and_the_requested_peak_to_peak() {
    let csv = ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "peterka242",
        "--state-duration",
        "0.25",
        "--peak-to-peak",
        "2deg",
        "--rate",
        "100",
        "--cycles",
        "6",
    ]);
    let rows = rows(&csv);
    assert_eq!(rows.len(), 6 * 6050 + 1);
    let v = 2f64.to_radians() / (17.0 * 0.25);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in &rows {
        assert!(
            [-v, 0.0, v].iter().any(|l| (r[2] - l).abs() < 1e-15),
            "speed {}",
            r[2]
        );
        lo = lo.min(r[1]);
        hi = hi.max(r[1]);
    }
    assert!((hi - lo - 2f64.to_radians()).abs() < 1e-14);
    for c in 0..=6 {
        assert!(
            rows[c * 6050][1].abs() < 1e-13,
            "cycle {c} starts at {}",
            rows[c * 6050][1]
        );
    }
    assert!((rows[6050][0] - 60.5).abs() < 1e-12);
}

#[test]
fn prts80_json_snapshot() {
    let text = ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "prts80",
        "--peak-to-peak",
        "0.02",
        "--rate",
        "4",
        "--cycles",
        "1",
        "--format",
        "json",
    ]);
    let mut value: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(value["t"].as_array().expect("t").len(), 81);
    assert_eq!(value["stimulus"]["kind"], "prts");
    round_json(&mut value, 10, 1e-15);
    insta::assert_json_snapshot!("stimulus_prts80", value);
}

#[test]
fn sine_and_sum_of_sines() {
    let csv = ok(&[
        "stimulus",
        "sine",
        "--frequency",
        "0.5",
        "--peak-to-peak",
        "4deg",
        "--rate",
        "50",
        "--cycles",
        "2",
    ]);
    let rows = rows(&csv);
    assert_eq!(rows.len(), 201);
    for r in &rows {
        let expected = 2f64.to_radians() * (std::f64::consts::PI * r[0]).sin();
        assert!((r[1] - expected).abs() < 1e-15);
    }
    let args = [
        "stimulus",
        "sum-of-sines",
        "--frequencies",
        "0.1,0.3",
        "--amplitudes",
        "1deg,0.5deg",
        "--seed",
        "7",
        "--duration",
        "10",
        "--format",
        "json",
    ];
    let a = ok(&args);
    assert_eq!(a, ok(&args), "a seed gives the same stimulus");
    let value: serde_json::Value = serde_json::from_str(&a).expect("JSON");
    let phases = value["stimulus"]["phases"].as_array().expect("phases");
    assert_eq!(phases.len(), 2);
    assert!(phases.iter().all(|p| p
        .as_f64()
        .is_some_and(|p| (0.0..std::f64::consts::TAU).contains(&p))));
}

#[test]
fn out_and_plot_files() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("tilt.csv");
    let svg = dir.path().join("tilt.svg");
    let printed = ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "prts80",
        "--peak-to-peak",
        "1deg",
        "--cycles",
        "1",
        "--out",
        out.to_str().expect("utf-8"),
        "--plot",
        svg.to_str().expect("utf-8"),
    ]);
    assert!(printed.is_empty());
    assert_eq!(
        std::fs::read_to_string(&out).expect("csv").lines().count(),
        2002
    );
    assert!(std::fs::read_to_string(&svg)
        .expect("svg")
        .starts_with("<svg"));
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let cases: [(&[&str], &str); 8] = [
        (
            &[
                "stimulus",
                "prts",
                "--sequence",
                "prts81",
                "--peak-to-peak",
                "1deg",
            ],
            "--sequence 'prts81'",
        ),
        (
            &["stimulus", "prts", "--peak-to-peak", "2furlong"],
            "--peak-to-peak '2furlong'",
        ),
        (
            &["stimulus", "prts", "--peak-to-peak", "-1deg"],
            "peak_to_peak",
        ),
        (
            &[
                "stimulus",
                "prts",
                "--peak-to-peak",
                "1deg",
                "--state-duration",
                "0",
            ],
            "state_duration",
        ),
        (
            &["stimulus", "prts", "--peak-to-peak", "1deg", "--rate", "0"],
            "--rate",
        ),
        (
            &[
                "stimulus",
                "prts",
                "--peak-to-peak",
                "1deg",
                "--rate",
                "1e9",
            ],
            "--rate",
        ),
        (
            &[
                "stimulus",
                "sum-of-sines",
                "--frequencies",
                "0.1,0.2",
                "--amplitudes",
                "1deg",
                "--duration",
                "5",
            ],
            "amplitudes",
        ),
        (
            &[
                "stimulus",
                "sine",
                "--frequency",
                "-1",
                "--peak-to-peak",
                "1deg",
            ],
            "frequencies_hz[0]",
        ),
    ];
    for (args, needle) in cases {
        let out = dec(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let message = stderr(&out);
        assert!(message.contains(needle), "{args:?}: {message}");
        assert_eq!(message.lines().count(), 1, "{message}");
    }
}

/// prts80, Δ = 0.2 s, 50 Hz, 3 cycles: every state starts on its own sample (sample 10 m is
/// the first of state m; t = 0.6 s used to compute as state 2.9999999999999996), so the file's
/// speed is the sequence state for state, and the second half-cycle negates the first.
#[test]
fn prts_file_is_the_sequence_state_for_state() {
    let csv = ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "prts80",
        "--state-duration",
        "0.2",
        "--peak-to-peak",
        "0.03rad",
        "--rate",
        "50",
        "--cycles",
        "3",
    ]);
    let rows = rows(&csv);
    assert_eq!(rows.len(), 3 * 80 * 10 + 1);
    let values = dec_signal::prts::PrtsSequence::Prts80.values();
    let v = 0.03 / (0.2 * 9.0);
    for (i, row) in rows.iter().enumerate() {
        let state = (i / 10) % 80;
        assert_eq!(row[2], v * f64::from(values[state]), "sample {i}");
    }
    for i in 0..400 {
        assert_eq!(rows[i + 400][2], -rows[i][2], "sample {i}");
    }
}

/// A stimulus whose tilt speed would overflow exits 2 naming the argument; no file gets
/// `NaN` or `inf`.
#[test]
fn a_stimulus_that_would_overflow_exits_2() {
    for (duration, peak) in [("5e-324", "0.03"), ("1e-10", "1e308")] {
        let out = dec(&[
            "stimulus",
            "prts",
            "--state-duration",
            duration,
            "--peak-to-peak",
            peak,
        ]);
        let message = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{duration} {peak}: {message}");
        assert!(out.stdout.is_empty());
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(message.contains("state_duration"), "{message}");
        assert!(message.contains(duration), "{message}");
    }
}
