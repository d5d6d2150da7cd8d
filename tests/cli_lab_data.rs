//! `dec frf --measured` on the files labs write: one recording in every text layout
//! (delimiters, decimal comma, metadata lines, headerless by position, time units, a rate
//! instead of a time column) gives the closed-form FRF of a scaled, delayed copy; a
//! protocol's sway-only recording with its tilt in a headerless platform file, a wrong
//! time column, a start and a platform lag; the skipped cycles; and exit 2 naming the
//! file, line, column or flag for what cannot be read.

mod support;

use std::f64::consts::TAU;
use std::path::Path;

use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use support::{dec, stderr, stdout};

fn run(args: &[&str]) -> (serde_json::Value, String) {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "{args:?}: {}", stderr(&out));
    let value = serde_json::from_str(&stdout(&out)).expect("stdout is one JSON object");
    (value, stderr(&out))
}

fn bad(args: &[&str], needle: &str) {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    assert!(out.stdout.is_empty(), "{args:?}");
    let message = stderr(&out);
    assert!(message.contains(needle), "{args:?}: {message}");
    assert_eq!(message.lines().count(), 1, "{message}");
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("writes");
    path.to_str().expect("UTF-8 path").to_string()
}

/// Rate, cycle, cycles, gain and delay (samples) of the synthetic recording.
const RATE: f64 = 50.0;
const CYCLE: f64 = 4.0;
const CYCLES: usize = 4;
const GAIN: f64 = 0.5;
const DELAY_SAMPLES: f64 = 2.0;

/// Odd harmonics 1 and 3 of the 4 s cycle.
fn tilt_at(t: f64) -> f64 {
    0.02 * (TAU * t / CYCLE).sin() + 0.01 * (3.0 * TAU * t / CYCLE + 0.3).sin()
}

/// (time in s, tilt, sway) rows: the sway is the tilt halved and delayed by two samples,
/// so H_k = 0.5 e^{−iω_k · 2/rate} at every harmonic (closed form).
fn rows() -> Vec<(f64, f64, f64)> {
    (0..(RATE * CYCLE) as usize * CYCLES)
        .map(|i| {
            let t = i as f64 / RATE;
            (t, tilt_at(t), GAIN * tilt_at(t - DELAY_SAMPLES / RATE))
        })
        .collect()
}

fn check_closed_form(value: &serde_json::Value, what: &str) {
    let harmonics = value["harmonics"].as_array().expect("harmonics");
    assert_eq!(harmonics.len(), 2, "{what}");
    for (h, k) in harmonics.iter().zip([1.0, 3.0]) {
        let gain = h["gain"].as_f64().expect("gain");
        let phase = h["phase_deg"].as_f64().expect("phase");
        let expected_phase = -360.0 * k / CYCLE * DELAY_SAMPLES / RATE;
        assert!((gain - GAIN).abs() < 1e-12, "{what}: gain {gain}");
        assert!(
            (phase - expected_phase).abs() < 1e-9,
            "{what}: phase {phase}"
        );
    }
}

/// One recording written in seven layouts: every one reads to the same samples, and the
/// FRF is the closed form of the scaled delayed copy.
#[test]
fn one_recording_in_every_layout_gives_the_same_frf() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = rows();
    let text = |header: &str, sep: &str, time: &dyn Fn(f64) -> String, comma: bool| {
        let mut out = String::from(header);
        for &(t, a, b) in &data {
            let number = |v: f64| {
                let s = format!("{v:?}");
                if comma {
                    s.replace('.', ",")
                } else {
                    s
                }
            };
            out.push_str(&format!(
                "{}{sep}{}{sep}{}\n",
                time(t),
                number(a),
                number(b)
            ));
        }
        out
    };
    let seconds = |t: f64| format!("{t:?}");
    // i × 20 ms, exact integers.
    let millis = |t: f64| format!("{}", (t * 1000.0).round() as i64);
    let micros = |t: f64| format!("{}", (t * 1e6).round() as i64);
    let layouts: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "comma.csv",
            text("t,tilt,sway\n", ",", &seconds, false),
            vec![],
        ),
        (
            "semicolon.csv",
            text("t;tilt;sway\n", ";", &seconds, true),
            vec!["--decimal", ","],
        ),
        (
            "tab.tsv",
            text("time[ms]\ttilt\tsway\n", "\t", &millis, false),
            vec!["--columns", "time,tilt,sway"],
        ),
        (
            "blank.txt",
            text("", "   ", &seconds, false),
            vec!["--columns", "1,2,3"],
        ),
        (
            "metadata.csv",
            format!(
                "Subject: A\nDate: 2026-12-24\nRate: 50 Hz\n# exported\n{}",
                text("t,tilt,sway\n", ",", &seconds, false)
            ),
            vec!["--skip-lines", "3"],
        ),
        (
            "micro.csv",
            text("t,tilt,sway\n", ",", &micros, false),
            vec!["--time-unit", "us"],
        ),
        (
            "rate.csv",
            text("x,tilt,sway\n", ",", &|_| "9".to_string(), false),
            vec!["--columns", ",tilt,sway", "--rate", "50"],
        ),
    ];
    let mut reference: Option<serde_json::Value> = None;
    for (name, body, extra) in &layouts {
        let path = write(dir.path(), name, body);
        let mut args = vec![
            "frf",
            "--measured",
            &path,
            "--cycle",
            "4",
            "--max-frequency",
            "1",
        ];
        args.extend(extra.iter().copied());
        let (value, warnings) = run(&args);
        assert!(warnings.is_empty(), "{name}: {warnings}");
        check_closed_form(&value, name);
        assert_eq!(value["recording"]["rows"], data.len(), "{name}");
        match &reference {
            None => reference = Some(value["harmonics"].clone()),
            // The same samples: the same FRF to the last bit.
            Some(r) => assert_eq!(&value["harmonics"], r, "{name}"),
        }
    }
}

/// The millisecond file that used to be read as seconds: refused without a unit (exit 2,
/// not a wrong FRF), read with the flag or the header's unit.
#[test]
fn milliseconds_need_their_unit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut body = String::from("t,tilt,sway\n");
    for (t, a, b) in rows() {
        body.push_str(&format!("{},{a:?},{b:?}\n", (t * 1000.0).round() as i64));
    }
    let path = write(dir.path(), "ms.csv", &body);
    let base = [
        "frf",
        "--measured",
        &path,
        "--cycle",
        "4",
        "--max-frequency",
        "1",
    ];
    bad(&base, "ms.csv: the 4 s cycle is 0.2 samples");
    let mut with_unit = base.to_vec();
    with_unit.extend(["--time-unit", "ms"]);
    let (value, _) = run(&with_unit);
    check_closed_form(&value, "ms");
    assert_eq!(value["recording"]["layout"]["time_unit"], "ms");
    let header = write(
        dir.path(),
        "ms-header.csv",
        &body.replacen("t,", "t[ms],", 1),
    );
    let (value, _) = run(&[
        "frf",
        "--measured",
        &header,
        "--cycle",
        "4",
        "--max-frequency",
        "1",
    ]);
    check_closed_form(&value, "t[ms]");
    let mut conflict = vec!["frf", "--measured", &header, "--cycle", "4"];
    conflict.extend(["--time-unit", "s"]);
    bad(&conflict, "contradicts the header 't[ms]'");
}

#[test]
fn duplicate_columns_are_refused_naming_the_column() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut body = String::from("t,tilt,tilt,sway\n");
    for (t, a, b) in rows() {
        body.push_str(&format!("{t:?},{a:?},{a:?},{b:?}\n"));
    }
    let twice = write(dir.path(), "twice.csv", &body);
    bad(
        &["frf", "--measured", &twice, "--cycle", "4"],
        "twice.csv: recording has 2 columns named 'tilt' (columns 2 and 3)",
    );
    // Naming the one meant by position reads it.
    run(&[
        "frf",
        "--measured",
        &twice,
        "--cycle",
        "4",
        "--columns",
        "t,3,sway",
    ]);
    bad(
        &[
            "frf",
            "--measured",
            &twice,
            "--cycle",
            "4",
            "--columns",
            "t,t,t",
        ],
        "column 't' is given for both the time and the tilt",
    );
    bad(
        &[
            "frf",
            "--measured",
            &twice,
            "--cycle",
            "4",
            "--columns",
            "t,sway,4",
        ],
        "column 'sway' is given for both the tilt and the sway",
    );
    bad(
        &[
            "frf",
            "--measured",
            &twice,
            "--cycle",
            "4",
            "--columns",
            "t,tilt",
        ],
        "--columns 't,tilt': expected three entries",
    );
    bad(
        &[
            "frf",
            "--measured",
            &twice,
            "--cycle",
            "4",
            "--columns",
            "t,,sway",
        ],
        "no tilt column is read",
    );
}

/// Every refusal about a recording names its file, the constant tilt too.
#[test]
fn errors_about_a_recording_name_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut body = String::from("t,tilt,sway\n");
    for i in 0..600 {
        body.push_str(&format!("{},0,{}\n", i as f64 / 10.0, (i % 7) as f64));
    }
    let flat = write(dir.path(), "flat.csv", &body);
    bad(
        &["frf", "--measured", &flat, "--stimulus", "prts:prts80:0.25"],
        "flat.csv: the recorded tilt is constant",
    );
    let comma = write(dir.path(), "comma.csv", "t;tilt;sway\n0;1,5;2\n1;2;3\n");
    bad(
        &["frf", "--measured", &comma, "--cycle", "1"],
        "comma.csv: recording line 2, column 'tilt': '1,5' is not a number with a decimal point",
    );
}

/// The protocol's layout: a sway-only recording (`time,COM_x` in degrees, its time column
/// stepping 0.02 s on 100 Hz data) and the ideal tilt in a headerless platform file
/// (`   0.010 ,   0.00223`), the first state at 1.97 s, the platform 0.04 s behind its
/// command. The sway is the platform's motion times 0.8: with the lag the FRF is 0.8 at
/// every bin; without it, the 4-sample delay e^{−iω·0.04} (closed forms).
#[test]
fn a_sway_recording_with_its_tilt_in_a_platform_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let stimulus = PrtsStimulus {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
        peak_to_peak: 2.0,
    };
    let (first, lag, rows) = (197usize, 4usize, 6_300usize);
    let mut platform = String::new();
    let mut command = Vec::with_capacity(rows);
    for i in 0..rows {
        let tilt = if i < first {
            0.0
        } else {
            stimulus.tilt((i - first) as f64 / 100.0)
        };
        let written = format!("{tilt:10.5}");
        command.push(written.trim().parse::<f64>().expect("number"));
        platform.push_str(&format!("{:8.3} ,{written}\n", (i + 1) as f64 / 100.0));
    }
    let mut sway = String::from("time,COM_x\n");
    for i in 0..rows {
        let moved = if i >= lag { command[i - lag] } else { 0.0 };
        sway.push_str(&format!("{:?},{:?}\n", (i + 1) as f64 * 0.02, 0.8 * moved));
    }
    let sway = write(dir.path(), "com_sway.csv", &sway);
    let stim = write(dir.path(), "stim.csv", &platform);
    let args = [
        "frf",
        "--measured",
        &sway,
        "--columns",
        "time,,COM_x",
        "--units",
        "deg",
        "--rate",
        "100",
        "--tilt-file",
        &stim,
        "--stimulus",
        "prts:prts80:0.25",
        "--start",
        "1.97",
    ];
    let mut with_lag = args.to_vec();
    with_lag.extend(["--platform-lag", "0.04"]);
    let (value, warnings) = run(&with_lag);
    assert_eq!(warnings.lines().count(), 1, "{warnings}");
    assert!(
        warnings.contains("com_sway.csv: the time column 'time' steps 0.02 s"),
        "{warnings}"
    );
    assert_eq!(value["window"]["start_s"], 1.97);
    assert_eq!(value["window"]["tilt_start_sample"], 197);
    assert_eq!(value["window"]["sway_start_sample"], 201);
    // (6300 − 201) / 2000 = 3 whole cycles, the first skipped.
    assert_eq!(value["cycles_recorded"], 3);
    assert_eq!(value["cycles_used"], 2);
    assert_eq!(value["recording"]["layout"]["time_from"], "rate");
    let bins = value["bins"].as_array().expect("bins");
    assert_eq!(bins.len(), 11);
    for b in bins {
        assert!(
            (b["gain"].as_f64().expect("gain") - 0.8).abs() < 1e-12,
            "{b}"
        );
        assert!(b["phase_deg"].as_f64().expect("phase").abs() < 1e-9, "{b}");
    }
    // Without the lag: the platform's 4-sample delay at every harmonic.
    let (value, _) = run(&args);
    for h in value["harmonics"].as_array().expect("harmonics") {
        let f = h["frequency_hz"].as_f64().expect("f");
        let phase = h["phase_deg"].as_f64().expect("phase");
        assert!((phase + 360.0 * f * 0.04).abs() < 1e-9, "{h}");
    }
    // A start between samples, a lag that is not whole, a start past the end.
    let mut off = args.to_vec();
    let last = off.len() - 1;
    off[last] = "1.975";
    bad(&off, "--start 1.975 s: not on the 100 Hz sample grid");
    let mut late = args.to_vec();
    let last = late.len() - 1;
    late[last] = "100";
    bad(&late, "--start 100 s: outside the recording");
    let mut lag_off = args.to_vec();
    lag_off.extend(["--platform-lag", "0.045"]);
    bad(
        &lag_off,
        "--platform-lag 0.045 s: not a whole number of samples",
    );
    // The tilt both in the recording and in a file; an error in the tilt file names it.
    let mut both = args.to_vec();
    both[4] = "time,COM_x,COM_x";
    bad(
        &both,
        "--columns 'time,COM_x,COM_x': the tilt comes from the tilt file",
    );
    let broken = write(dir.path(), "broken.csv", "0.01, 1\n0.02, x\n");
    let mut bad_tilt = args.to_vec();
    bad_tilt[10] = &broken;
    bad(
        &bad_tilt,
        "broken.csv: recording line 2, column 'column 2': 'x' is not a number",
    );
}

/// Aligned by time (no rate): the platform file's own clock, the tilt interpolated at the
/// recording's times; rows outside its range dropped with a warning.
#[test]
fn a_tilt_file_aligned_by_time() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = rows();
    let mut recording = String::from("t,sway\n");
    let mut platform = String::from("time,tilt\n");
    for &(t, a, b) in &data {
        recording.push_str(&format!("{t:?},{b:?}\n"));
        platform.push_str(&format!("{t:?},{a:?}\n"));
    }
    // Ten more recording rows past the platform file's end.
    for i in 0..10 {
        let t = (data.len() + i) as f64 / RATE;
        recording.push_str(&format!("{t:?},0\n"));
    }
    let rec = write(dir.path(), "rec.csv", &recording);
    let stim = write(dir.path(), "tilt.csv", &platform);
    let (value, warnings) = run(&[
        "frf",
        "--measured",
        &rec,
        "--columns",
        "t,,sway",
        "--tilt-file",
        &stim,
        "--tilt-columns",
        "time,tilt",
        "--cycle",
        "4",
        "--max-frequency",
        "1",
    ]);
    assert!(
        warnings.contains("10 recording rows lie outside"),
        "{warnings}"
    );
    check_closed_form(&value, "aligned by time");
}

/// --skip-cycles and --skip drop whole cycles; the FRF of a steady recording does not
/// change.
#[test]
fn skipped_cycles() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut body = String::from("t,tilt,sway\n");
    for (t, a, b) in rows() {
        body.push_str(&format!("{t:?},{a:?},{b:?}\n"));
    }
    let path = write(dir.path(), "steady.csv", &body);
    let base = [
        "frf",
        "--measured",
        &path,
        "--cycle",
        "4",
        "--max-frequency",
        "1",
    ];
    for (extra, skipped) in [
        (vec![], 1),
        (vec!["--skip-cycles", "0"], 0),
        (vec!["--skip-cycles", "2"], 2),
        (vec!["--skip", "4"], 1),
        (vec!["--skip", "4.5"], 2),
    ] {
        let mut args = base.to_vec();
        args.extend(extra.iter().copied());
        let (value, _) = run(&args);
        assert_eq!(value["window"]["cycles_skipped"], skipped, "{extra:?}");
        assert_eq!(value["cycles_used"], CYCLES - skipped, "{extra:?}");
        check_closed_form(&value, "skipped");
    }
    let mut too_many = base.to_vec();
    too_many.extend(["--skip-cycles", "3"]);
    bad(
        &too_many,
        "at least 5 are needed (3 skipped as transient, at least 2 averaged)",
    );
    let mut both = base.to_vec();
    both.extend(["--skip-cycles", "1", "--skip", "3"]);
    let out = dec(&both);
    assert_eq!(out.status.code(), Some(2));
}

/// `dec frf --measured` with the recording on stdin through a pipe (the whole-text route):
/// exit status, stdout and stderr.
fn through_pipe(text: &str, args: &[&str]) -> std::process::Output {
    use std::io::Write;
    let mut child = std::process::Command::new(support::dec_binary())
        .args(args)
        .current_dir(support::root())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the dec binary runs");
    let mut stdin = child.stdin.take().expect("stdin");
    let bytes = text.as_bytes().to_vec();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes));
    let out = child.wait_with_output().expect("dec ends");
    writer.join().expect("writer").expect("written");
    out
}

/// A recording long enough (over 8 MiB) to be read by two threads, each its half: the FRF
/// is the closed form and the same bytes as the whole-text route's (the recording through
/// a pipe); a time that steps back at the row after the cut between the halves is refused
/// naming its line, as the whole-text reader refuses it.
#[test]
fn a_long_recording_read_by_two_threads_is_read_as_by_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cycles = 1000;
    let samples = (RATE * CYCLE) as usize * cycles;
    let mut text = String::from("t,tilt,sway\n");
    let mut starts = Vec::with_capacity(samples);
    for i in 0..samples {
        starts.push(text.len());
        let t = i as f64 / RATE;
        let (a, b) = (tilt_at(t), GAIN * tilt_at(t - DELAY_SAMPLES / RATE));
        text.push_str(&format!("{t:?},{a:?},{b:?}\n"));
    }
    assert!(text.len() > 9 << 20, "{} bytes", text.len());
    let path = write(dir.path(), "long.csv", &text);
    let args = |file: &str| {
        vec![
            "frf".to_string(),
            "--measured".to_string(),
            file.to_string(),
            "--cycle".to_string(),
            "4".to_string(),
            "--max-frequency".to_string(),
            "1".to_string(),
        ]
    };
    let file_args = args(&path);
    let file_args: Vec<&str> = file_args.iter().map(String::as_str).collect();
    let (value, _) = run(&file_args);
    check_closed_form(&value, "long.csv");
    let pipe_args = args("/dev/stdin");
    let pipe_args: Vec<&str> = pipe_args.iter().map(String::as_str).collect();
    let piped = through_pipe(&text, &pipe_args);
    assert_eq!(piped.status.code(), Some(0), "{}", stderr(&piped));
    let by_file = stdout(&dec(&file_args));
    assert_eq!(
        stdout(&piped).replace("\"/dev/stdin\"", &format!("{path:?}")),
        by_file
    );

    // The cut: the first line start at or after the middle of the body.
    let body = "t,tilt,sway\n".len();
    let middle = body + (text.len() - body) / 2;
    let row = starts.partition_point(|&s| s < middle);
    let mut back = text.clone();
    let line_end = back[starts[row]..].find('\n').expect("a line") + starts[row];
    back.replace_range(starts[row]..line_end, "0.0,0.0,0.0");
    let path = write(dir.path(), "back.csv", &back);
    // File line: the header is line 1, row i is line i + 2.
    let line = format!("line {}", row + 2);
    bad(
        &[
            "frf",
            "--measured",
            &path,
            "--cycle",
            "4",
            "--max-frequency",
            "1",
        ],
        &line,
    );
    let piped = through_pipe(&back, &pipe_args);
    assert_eq!(piped.status.code(), Some(2));
    assert!(stderr(&piped).contains(&line), "{}", stderr(&piped));
}
