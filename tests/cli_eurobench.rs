//! `dec eurobench prts` end to end on a trial in the protocol's own layouts: a sway file
//! `time,COM_x` in degrees whose time column steps 0.02 s on 100 Hz data, a headerless
//! platform command file `time, tilt` whose first state starts at 1.97 s. The subject is a
//! pure gain and delay, so the FRF of the first bin (one harmonic) is known in closed form;
//! the YAML files agree with `dec frf --measured` followed by `dec likeness --frf`.

#[path = "support/c3d_writer.rs"]
mod c3d_writer;
mod support;

use std::fmt::Write as _;
use std::path::Path;

use support::{dec, stderr, stdout};

fn ok(args: &[&str]) -> String {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    stdout(&out)
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).expect("JSON")
}

const RATE: usize = 100;
const LEAD_SAMPLES: usize = 197; // the protocol's first state at 1.97 s
const SUBJECT_GAIN: f64 = 0.5;
const SUBJECT_DELAY_SAMPLES: usize = 10; // 0.1 s
const PLATFORM_LAG: f64 = 0.04; // the protocol's default

/// Writes the trial (sway file, tilt file) and a reference with mean 0, covariance I and
/// weights 1 (so D is the Euclidean norm of the FRF's 22-vector); returns their paths.
fn trial(dir: &Path) -> (String, String, String) {
    trial_of(dir, false)
}

/// The protocol's ideal tilt: its generator runs prts80 from 12 samples into state 60
/// (sample 1512 of `dec stimulus`'s cycle), normalised to a peak-to-peak of
/// 0.5 · 225/112 degrees, offset to start at 0.
const IDEAL_PHASE_SAMPLES: usize = 1512;

/// The trial with the protocol's ideal tilt (`ideal`), or 1° prts80 from state 0, over
/// five cycles; the tilt file is written to the last bit when `ideal`.
fn trial_of(dir: &Path, ideal: bool) -> (String, String, String) {
    // prts80 (0.25 s states) at 100 Hz, in rad.
    let peak_to_peak = if ideal {
        format!("{:?}deg", 0.5 * 225.0 / 112.0)
    } else {
        "1deg".to_string()
    };
    let csv = ok(&[
        "stimulus",
        "prts",
        "--sequence",
        "prts80",
        "--state-duration",
        "0.25",
        "--peak-to-peak",
        &peak_to_peak,
        "--rate",
        "100",
        "--cycles",
        "6",
        "--format",
        "csv",
    ]);
    let full: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|line| {
            line.split(',')
                .nth(1)
                .expect("tilt")
                .parse()
                .expect("number")
        })
        .collect();
    let first = if ideal { IDEAL_PHASE_SAMPLES } else { 0 };
    let stimulus: Vec<f64> = full[first..first + 5 * 2000]
        .iter()
        .map(|v| v - full[first])
        .collect();
    let tilt: Vec<f64> = std::iter::repeat_n(0.0, LEAD_SAMPLES)
        .chain(stimulus.iter().copied())
        .collect();
    let (mut tilt_file, mut sway_file) = (String::new(), String::from("time,COM_x\n"));
    for (i, &angle) in tilt.iter().enumerate() {
        // The platform command file: headerless, padded, comma-separated, in degrees.
        let t = i as f64 / RATE as f64;
        if ideal {
            writeln!(tilt_file, "{t:8.3} , {:?}", angle.to_degrees())
        } else {
            writeln!(tilt_file, "{t:8.3} , {:10.7}", angle.to_degrees())
        }
        .expect("write");
        let sway = if i >= SUBJECT_DELAY_SAMPLES {
            SUBJECT_GAIN * tilt[i - SUBJECT_DELAY_SAMPLES]
        } else {
            0.0
        };
        // The protocol's wrong time column: 0.02 s steps on 100 Hz data.
        writeln!(sway_file, "{},{:?}", i as f64 * 0.02, sway.to_degrees()).expect("write");
    }
    let zeros = ["0.0"; 11].join(",");
    let identity: Vec<String> = (0..22)
        .map(|r| {
            let row: Vec<&str> = (0..22)
                .map(|c| if r == c { "1.0" } else { "0.0" })
                .collect();
            format!("[{}]", row.join(","))
        })
        .collect();
    let reference = format!(
        r#"{{"frequencies_hz": [0.05,0.15,0.3,0.4,0.55,0.7,0.9,1.1,1.35,1.75,2.2],
             "mean": {{"re": [{zeros}], "im": [{zeros}]}},
             "covariance": [{}], "weights": [1,1,1,1,1,1,1,1,1,1,1],
             "source": "identity, for the test"}}"#,
        identity.join(",")
    );
    let paths = ["sway.csv", "stim.csv", "reference.json"]
        .map(|name| dir.join(name).to_str().expect("UTF-8 path").to_string());
    std::fs::write(&paths[0], sway_file).expect("write the sway file");
    std::fs::write(&paths[1], tilt_file).expect("write the tilt file");
    std::fs::write(&paths[2], reference).expect("write the reference");
    let [sway, stim, reference] = paths;
    (sway, stim, reference)
}

/// `re+imj` / `re-imj` as a pair.
fn complex(text: &str) -> (f64, f64) {
    let body = text.trim().strip_suffix('j').expect("ends in j");
    let split = body
        .char_indices()
        .skip(1)
        .filter(|&(i, c)| (c == '+' || c == '-') && !body[..i].ends_with('e'))
        .map(|(i, _)| i)
        .last()
        .expect("two parts");
    let (re, im) = body.split_at(split);
    (re.parse().expect("re"), im.parse().expect("im"))
}

#[test]
fn prts_indicators_in_the_protocols_layout() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (sway, stim, reference) = trial(dir.path());
    let out = dir.path().join("pi");
    let out = out.to_str().expect("UTF-8");
    let summary = json(&ok(&[
        "eurobench",
        "prts",
        "--sway",
        &sway,
        "--tilt-file",
        &stim,
        "--reference",
        &reference,
        "--out",
        out,
        "--start",
        "1.97",
    ]));
    // Five cycles are recorded, but the platform lag starts the window 0.04 s late, so the
    // fifth ends after the last sample: four whole cycles, the first skipped as transient.
    assert_eq!(
        summary["cycles_used"], 3,
        "four whole cycles, the first skipped"
    );

    let frf_yaml =
        std::fs::read_to_string(Path::new(out).join("pi_prts_frf.yaml")).expect("FRF PI");
    let sway_yaml =
        std::fs::read_to_string(Path::new(out).join("pi_prts_sway.yaml")).expect("score PI");
    let mut lines = frf_yaml.lines();
    assert_eq!(lines.next(), Some("type: 'vector'"));
    assert_eq!(lines.next(), Some("label: [FRF]"));
    let values = lines
        .next()
        .and_then(|l| l.strip_prefix("value: ["))
        .and_then(|l| l.strip_suffix(']'))
        .expect("value line");
    let frf: Vec<(f64, f64)> = values.split(", ").map(complex).collect();
    assert_eq!(frf.len(), 11, "the 11 standard prts80 bins");

    // Bin 1 is the first harmonic alone (0.05 Hz): the subject's H = g e^{-iω(d - lag)},
    // the platform lag taken out of the subject's delay. The tilt file carries 7 decimals
    // of a degree, which bounds the agreement.
    let omega = 2.0 * std::f64::consts::PI * 0.05;
    let delay = SUBJECT_DELAY_SAMPLES as f64 / RATE as f64 - PLATFORM_LAG;
    let (re, im) = frf[0];
    let (want_re, want_im) = (
        SUBJECT_GAIN * (omega * delay).cos(),
        -SUBJECT_GAIN * (omega * delay).sin(),
    );
    assert!(
        (re - want_re).abs() < 1e-5 && (im - want_im).abs() < 1e-5,
        "bin 1: {re}{im:+}i, closed form {want_re}{want_im:+}i"
    );

    // D with mean 0, Σ = I, weights 1: the Euclidean norm of (Re H, Im H).
    let norm = frf.iter().map(|(a, b)| a * a + b * b).sum::<f64>().sqrt();
    let score: f64 = sway_yaml
        .lines()
        .nth(2)
        .and_then(|l| l.strip_prefix("value: ["))
        .and_then(|l| l.strip_suffix(']'))
        .and_then(|v| v.parse().ok())
        .expect("score value");
    assert!(
        sway_yaml.starts_with("type: 'scalar'\nlabel: [score]\n"),
        "{sway_yaml}"
    );
    assert!(
        (score - norm).abs() <= 1e-12 * norm,
        "D {score}, |z| {norm}"
    );

    // The same numbers in two steps: dec frf --measured, then dec likeness --frf.
    let frf_file = dir.path().join("frf.json");
    let frf_file = frf_file.to_str().expect("UTF-8");
    ok(&[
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
        "--platform-lag",
        "0.04",
        "--out",
        frf_file,
    ]);
    let two_step = json(&ok(&[
        "likeness",
        "--frf",
        frf_file,
        "--reference",
        &reference,
    ]));
    assert_eq!(two_step["score"].as_f64(), Some(score));
    let measured = json(&std::fs::read_to_string(frf_file).expect("FRF file"));
    for (bin, (re, im)) in measured["bins"].as_array().expect("bins").iter().zip(&frf) {
        assert_eq!(bin["re"].as_f64(), Some(*re));
        assert_eq!(bin["im"].as_f64(), Some(*im));
    }
}

#[test]
fn prts_refuses_bad_input_naming_it() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (sway, stim, reference) = trial(dir.path());
    let out = dir.path().join("pi");
    let out = out.to_str().expect("UTF-8");
    for (args, needle) in [
        (vec!["--reference", &sway], "sway.csv"),
        (
            vec!["--reference", &reference, "--stimulus", "prts:prts80:-1"],
            "--stimulus",
        ),
        (
            vec!["--reference", &reference, "--columns", "time,,nope"],
            "nope",
        ),
    ] {
        let mut full = vec![
            "eurobench",
            "prts",
            "--sway",
            &sway,
            "--tilt-file",
            &stim,
            "--out",
            out,
        ];
        full.extend(args);
        let result = dec(&full);
        let message = stderr(&result);
        assert_eq!(result.status.code(), Some(2), "{full:?}: {message}");
        assert!(result.stdout.is_empty());
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(
            message.contains(needle),
            "{full:?}: `{message}` lacks `{needle}`"
        );
    }
    // An output that is an input is refused before anything is written.
    let clash = dir.path().join("clash");
    std::fs::create_dir(&clash).expect("folder");
    let frf_in_clash = clash.join("pi_prts_frf.yaml");
    std::fs::copy(&sway, &frf_in_clash).expect("copy");
    let frf_in_clash = frf_in_clash.to_str().expect("UTF-8");
    let result = dec(&[
        "eurobench",
        "prts",
        "--sway",
        frf_in_clash,
        "--tilt-file",
        &stim,
        "--reference",
        &reference,
        "--out",
        clash.to_str().expect("UTF-8"),
    ]);
    assert_eq!(result.status.code(), Some(2), "{}", stderr(&result));
    assert!(stderr(&result).contains("refusing to overwrite an input"));
}

/// Without a tilt record the protocol's ideal tilt is used: the same FRF as the tilt file
/// that holds it (made here from `dec stimulus`, whose samples decide each state exactly),
/// and the first bin is the gain-and-delay subject's closed form.
#[test]
fn the_ideal_tilt_stands_in_for_a_missing_tilt_record() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (sway, stim, reference) = trial_of(dir.path(), true);
    let run = |extra: &[&str], out: &str| {
        let out = dir.path().join(out);
        let out = out.to_str().expect("UTF-8").to_string();
        let mut args = vec![
            "eurobench",
            "prts",
            "--sway",
            &sway,
            "--reference",
            &reference,
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        json(&ok(&args))
    };
    // --start defaults to the protocol's 1.97 s.
    let ideal = run(&[], "ideal");
    let with_file = run(&["--tilt-file", &stim], "file");
    assert_eq!(ideal["cycles_used"], 3);
    let bins = |v: &serde_json::Value| -> Vec<(f64, f64)> {
        v["indicators"]["frf"]
            .as_array()
            .expect("frf")
            .iter()
            .map(|b| (b["re"].as_f64().expect("re"), b["im"].as_f64().expect("im")))
            .collect()
    };
    let (a, b) = (bins(&ideal), bins(&with_file));
    assert_eq!(a.len(), 11);
    for (k, ((re_a, im_a), (re_b, im_b))) in a.iter().zip(&b).enumerate() {
        assert!(
            (re_a - re_b).abs() < 1e-12 && (im_a - im_b).abs() < 1e-12,
            "bin {k}: ideal {re_a}{im_a:+}i, tilt file {re_b}{im_b:+}i"
        );
    }
    let omega = 2.0 * std::f64::consts::PI * 0.05;
    let delay = SUBJECT_DELAY_SAMPLES as f64 / RATE as f64 - PLATFORM_LAG;
    let (re, im) = a[0];
    assert!(
        (re - SUBJECT_GAIN * (omega * delay).cos()).abs() < 1e-9
            && (im + SUBJECT_GAIN * (omega * delay).sin()).abs() < 1e-9,
        "bin 1: {re}{im:+}i"
    );
    // The ideal tilt's amplitude applies only without a tilt record.
    let x = dir.path().join("x");
    let out = dec(&[
        "eurobench",
        "prts",
        "--sway",
        &sway,
        "--tilt-file",
        &stim,
        "--reference",
        &reference,
        "--out",
        x.to_str().expect("UTF-8"),
        "--ideal-peak-to-peak",
        "1deg",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("--ideal-peak-to-peak"),
        "{}",
        stderr(&out)
    );
}

/// A trial in a C3D file (analog Tilt and Sway channels at the file's 100 Hz, in degrees)
/// gives the YAML files of the same numbers in a text file read at --rate 100, bit for
/// bit; both summaries carry the sync block (the start detected at the protocol's 1.97 s,
/// a full match, no even-harmonic energy); --rate for the C3D file is refused, naming it.
#[test]
fn a_c3d_trial_gives_the_indicators_of_the_same_numbers_as_text() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (sway, stim, reference) = trial(dir.path());
    // The trial's tilt (from the platform file) and sway, as f32 (the C3D's storage).
    let tilt: Vec<f64> = std::fs::read_to_string(&stim)
        .expect("tilt file")
        .lines()
        .map(|l| {
            l.split(',')
                .nth(1)
                .expect("tilt")
                .trim()
                .parse::<f64>()
                .expect("number")
        })
        .map(|v| v as f32 as f64)
        .collect();
    let sway_deg: Vec<f64> = std::fs::read_to_string(&sway)
        .expect("sway file")
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(1)
                .expect("sway")
                .parse::<f64>()
                .expect("number")
        })
        .map(|v| v as f32 as f64)
        .collect();
    let c3d = c3d_writer::Trial {
        point_rate: 100.0,
        per_frame: 1,
        markers: vec![],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Tilt".into(), "deg".into(), tilt.clone()),
            ("Sway".into(), "deg".into(), sway_deg.clone()),
        ],
    };
    let c3d_path = dir.path().join("trial.c3d");
    std::fs::write(&c3d_path, c3d.bytes()).expect("write the C3D file");
    let mut text = String::from("tilt,sway\n");
    for (a, b) in tilt.iter().zip(&sway_deg) {
        writeln!(text, "{a:?},{b:?}").expect("write");
    }
    let text_path = dir.path().join("trial.csv");
    std::fs::write(&text_path, text).expect("write the text trial");
    let run = |trial: &Path, out: &str| {
        let out = dir.path().join(out);
        let args = [
            "eurobench",
            "prts",
            "--sway",
            trial.to_str().expect("UTF-8"),
            "--reference",
            &reference,
            "--out",
            out.to_str().expect("UTF-8"),
            "--columns",
            ",tilt,sway",
        ];
        let summary = json(&ok(&args));
        let yaml = |name: &str| std::fs::read_to_string(out.join(name)).expect("a YAML file");
        (summary, yaml("pi_prts_frf.yaml"), yaml("pi_prts_sway.yaml"))
    };
    // The C3D channels by label, the text columns by name.
    let (from_c3d, frf_c3d, sway_c3d) = {
        let out = dir.path().join("pi-c3d");
        let summary = json(&ok(&[
            "eurobench",
            "prts",
            "--sway",
            c3d_path.to_str().expect("UTF-8"),
            "--reference",
            &reference,
            "--out",
            out.to_str().expect("UTF-8"),
            "--columns",
            ",Tilt,Sway",
        ]));
        let yaml = |name: &str| std::fs::read_to_string(out.join(name)).expect("a YAML file");
        (summary, yaml("pi_prts_frf.yaml"), yaml("pi_prts_sway.yaml"))
    };
    let (from_text, frf_text, sway_text) = run(&text_path, "pi-text");
    assert_eq!(frf_c3d, frf_text);
    assert_eq!(sway_c3d, sway_text);
    assert_eq!(from_c3d["window"], from_text["window"]);
    for summary in [&from_c3d, &from_text] {
        let sync = &summary["sync"];
        assert_eq!(sync["sequence"], "prts80", "{summary}");
        assert!(
            (sync["detected_start_s"].as_f64().expect("start") - 1.97).abs() < 1e-9,
            "{sync}"
        );
        assert!(
            sync["correlation"].as_f64().expect("correlation") > 0.999,
            "{sync}"
        );
        assert!(
            sync["even_harmonic_share"].as_f64().expect("share") < 1e-3,
            "{sync}"
        );
    }
    // The summary, the folder's path taken out.
    let base = format!("{}/", dir.path().display());
    let mut summary: serde_json::Value = serde_json::from_str(
        &serde_json::to_string(&from_c3d)
            .expect("JSON")
            .replace(&base, ""),
    )
    .expect("JSON");
    support::round_json(&mut summary, 8, 1e-12);
    insta::assert_json_snapshot!("eurobench_c3d_summary", summary);
    // --rate belongs to text: a C3D trial's rate is its own.
    let result = dec(&[
        "eurobench",
        "prts",
        "--sway",
        c3d_path.to_str().expect("UTF-8"),
        "--reference",
        &reference,
        "--out",
        dir.path().join("pi-bad").to_str().expect("UTF-8"),
        "--columns",
        ",Tilt,Sway",
        "--rate",
        "100",
    ]);
    let message = stderr(&result);
    assert_eq!(result.status.code(), Some(2), "{message}");
    assert!(result.stdout.is_empty());
    assert!(
        message.contains("--rate") && message.contains("trial.c3d is a C3D file"),
        "{message}"
    );
    // Without a tilt channel a C3D trial is refused (the ideal tilt is for text trials).
    let result = dec(&[
        "eurobench",
        "prts",
        "--sway",
        c3d_path.to_str().expect("UTF-8"),
        "--reference",
        &reference,
        "--out",
        dir.path().join("pi-bad").to_str().expect("UTF-8"),
        "--columns",
        ",,Sway",
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert!(
        stderr(&result).contains("name its tilt channel"),
        "{}",
        stderr(&result)
    );
}
