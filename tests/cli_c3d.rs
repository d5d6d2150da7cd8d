//! `dec frf --measured` on C3D motion-capture files (written here with `c3dio`): analog
//! channels give the FRF of the same numbers as CSV, bit for bit; a marker sway the
//! closed-form FRF of a scaled, delayed copy to f32 rounding; and every refusal (unknown
//! label, invalid marker, truncated or random bytes, text-only flags) is exit 2 with one
//! line naming the file and the label or flag.

#[path = "support/c3d_writer.rs"]
mod c3d_writer;
mod support;

use std::f64::consts::TAU;
use std::path::Path;

use c3d_writer::{Marker, Trial};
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

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("writes");
    path.to_str().expect("UTF-8 path").to_string()
}

const CYCLE: f64 = 4.0;
const CYCLES: usize = 4;
const GAIN: f64 = 0.5;
const DELAY_FRAMES: usize = 2;

/// Odd harmonics 1 and 3 of the 4 s cycle, rad.
fn tilt_at(t: f64) -> f64 {
    0.02 * (TAU * t / CYCLE).sin() + 0.01 * (3.0 * TAU * t / CYCLE + 0.3).sin()
}

/// Analog tilt and sway (the tilt halved, delayed two samples, plus aperiodic noise).
#[test]
fn analog_channels_give_the_frf_of_the_same_numbers_as_csv_bit_for_bit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rate = 100.0;
    let n = (rate * CYCLE) as usize * CYCLES;
    let tilt: Vec<f64> = (0..n).map(|i| tilt_at(i as f64 / rate)).collect();
    let sway: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / rate;
            GAIN * tilt_at(t - 2.0 / rate) + 2e-4 * (0.9 * t * t).sin()
        })
        .collect();
    let trial = Trial {
        point_rate: 50.0,
        per_frame: 2,
        markers: vec![],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Platform".into(), "rad".into(), tilt.clone()),
            ("BodyAngle".into(), "rad".into(), sway.clone()),
        ],
    };
    let c3d = write(dir.path(), "Trial01.C3D", &trial.bytes());
    let mut csv = String::from("tilt,sway\n");
    for (a, b) in tilt.iter().zip(&sway) {
        csv.push_str(&format!("{},{}\n", *a as f32 as f64, *b as f32 as f64));
    }
    let csv = write(dir.path(), "trial.csv", csv.as_bytes());
    let common = ["frf", "--cycle", "4", "--max-frequency", "1"];
    let (from_c3d, _) = run(&[
        &common[..],
        &["--measured", &c3d, "--columns", ",Platform,BodyAngle"],
    ]
    .concat());
    let (from_csv, _) = run(&[
        &common[..],
        &[
            "--measured",
            &csv,
            "--columns",
            ",tilt,sway",
            "--rate",
            "100",
        ],
    ]
    .concat());
    assert_eq!(from_c3d["harmonics"], from_csv["harmonics"]);
    assert_eq!(from_c3d["bins"], from_csv["bins"]);
    let layout = &from_c3d["recording"]["layout"];
    assert_eq!(layout["c3d"]["analog_rate"], 100.0);
    assert_eq!(layout["time_from"], "rate");
    assert!(layout.get("delimiter").is_none(), "{layout}");
    let mut recording = from_c3d["recording"].clone();
    recording["file"] = "Trial01.C3D".into();
    insta::assert_json_snapshot!("c3d_analog_recording", recording);
}

/// A straight body at angle θ(t) about a fixed ankle, in mm (x anterior, z up).
fn body(theta: &[f64]) -> Vec<Marker> {
    let place = |r: f64, th: f64| -> [f32; 3] {
        [
            (250.0 + r * th.sin()) as f32,
            600.0,
            (75.0 + r * th.cos()) as f32,
        ]
    };
    ["LANK", "LGT", "LSHO"]
        .iter()
        .zip([0.0, 850.0, 1400.0])
        .map(|(label, r)| {
            (
                label.to_string(),
                theta.iter().map(|&t| (place(r, t), 1.0)).collect(),
            )
        })
        .collect()
}

/// Markers at 100 Hz swaying as the tilt halved and delayed two frames; the tilt on a
/// 1000 Hz analog channel in degrees.
fn marker_trial() -> (Trial, Vec<f64>) {
    let point_rate = 100.0;
    let frames = (point_rate * CYCLE) as usize * CYCLES;
    let theta: Vec<f64> = (0..frames)
        .map(|i| GAIN * tilt_at((i as f64 - DELAY_FRAMES as f64) / point_rate))
        .collect();
    let tilt_deg: Vec<f64> = (0..frames * 10)
        .map(|j| tilt_at(j as f64 / 1000.0).to_degrees())
        .collect();
    (
        Trial {
            point_rate: point_rate as f32,
            per_frame: 10,
            markers: body(&theta),
            point_units: "mm",
            first_frame: 1,
            integer: None,
            analog: vec![("Tilt".into(), "deg".into(), tilt_deg)],
        },
        theta,
    )
}

#[test]
fn a_marker_sway_gives_the_closed_form_frf_to_f32_rounding() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (trial, _) = marker_trial();
    let c3d = write(dir.path(), "sway.c3d", &trial.bytes());
    for spec in ["markers:LANK,LSHO", "markers:LANK,LGT,LSHO"] {
        let (value, warnings) = run(&[
            "frf",
            "--measured",
            &c3d,
            "--columns",
            ",Tilt,",
            "--sway",
            spec,
            "--units",
            "deg",
            "--cycle",
            "4",
            "--max-frequency",
            "1",
        ]);
        assert!(warnings.contains("every 10th sample"), "{warnings}");
        let harmonics = value["harmonics"].as_array().expect("harmonics");
        assert_eq!(harmonics.len(), 2);
        for (h, k) in harmonics.iter().zip([1.0, 3.0]) {
            let gain = h["gain"].as_f64().expect("gain");
            let phase = h["phase_deg"].as_f64().expect("phase");
            let expected = -360.0 * k / CYCLE * DELAY_FRAMES as f64 / 100.0;
            // f32 coordinates (~1e-7 rad) and f32 tilt (2^-24 relative): 1e-5 relative.
            assert!((gain - GAIN).abs() < 1e-5, "{spec}: gain {gain}");
            assert!((phase - expected).abs() < 1e-3, "{spec}: phase {phase}");
        }
        let distance = value["recording"]["layout"]["c3d"]["marker_distance_m"]
            .as_f64()
            .expect("distance");
        assert!(distance > 0.8 && distance < 1.41, "{distance}");
        if spec.ends_with("LGT,LSHO") {
            // The centre of mass of the straight body, 1400 mm × its fraction of the way
            // up: (0.293·0.553·850 + 0.678·(850 + 0.626·550))/0.971, to 1e-9 m.
            let up = (0.293 * 0.553 * 850.0 + 0.678 * (850.0 + 0.626 * 550.0)) / 0.971 / 1000.0;
            assert!((distance - up).abs() < 1e-6, "{distance} vs {up}");
            let mut layout = value["recording"]["layout"].clone();
            layout["c3d"]["marker_distance_m"] = ((distance * 1e6).round() / 1e6).into();
            insta::assert_json_snapshot!("c3d_marker_com_layout", layout);
        }
    }
}

#[test]
fn refusals_name_the_file_and_the_label_or_flag() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (mut trial, _) = marker_trial();
    let bytes = trial.bytes();
    let c3d = write(dir.path(), "sway.c3d", &bytes);
    let base = ["frf", "--cycle", "4", "--units", "deg", "--measured"];
    let with = |extra: &[&str], file: &str| -> Vec<String> {
        base.iter()
            .map(|s| s.to_string())
            .chain(std::iter::once(file.to_string()))
            .chain(extra.iter().map(|s| s.to_string()))
            .collect()
    };
    let check = |extra: &[&str], file: &str, needle: &str| {
        let args = with(extra, file);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        bad(&refs, needle);
    };
    check(
        &["--columns", ",Tilt,", "--sway", "markers:RANK,LSHO"],
        &c3d,
        "sway.c3d: no marker 'RANK' (its markers: LANK, LGT, LSHO)",
    );
    check(
        &["--columns", ",Encoder,Sway"],
        &c3d,
        "no analog channel 'Encoder' (its analog channels: Tilt)",
    );
    check(&[], &c3d, "--columns: a C3D file has no time column");
    check(
        &[
            "--columns",
            ",Tilt,",
            "--sway",
            "markers:LANK,LSHO",
            "--rate",
            "100",
        ],
        &c3d,
        "--rate: ",
    );
    check(
        &["--columns", ",Tilt,", "--sway", "cop:Tilt"],
        &c3d,
        "--com-height",
    );
    check(
        &[
            "--columns",
            ",Tilt,",
            "--sway",
            "markers:LANK,LSHO",
            "--sagittal-axes",
            "x,x",
        ],
        &c3d,
        "--sagittal-axes 'x,x'",
    );
    // The tilt channel is in deg: read as rad it is refused.
    let args = [
        "frf",
        "--cycle",
        "4",
        "--measured",
        &c3d,
        "--columns",
        ",Tilt,",
        "--sway",
        "markers:LANK,LSHO",
    ];
    bad(&args, "analog channel 'Tilt' is in deg");
    // Text flags on a text file.
    let csv = write(dir.path(), "t.csv", b"t,tilt,sway\n0,0,0\n0.1,1,1\n");
    check(
        &["--sway", "markers:A,B"],
        &csv,
        "--sway: only for a C3D recording",
    );
    // An invalid marker sample: refused by label and frame, or filled.
    trial.markers[2].1[100].1 = -1.0;
    let gappy = write(dir.path(), "gappy.c3d", &trial.bytes());
    check(
        &["--columns", ",Tilt,", "--sway", "markers:LANK,LSHO"],
        &gappy,
        "gappy.c3d: marker 'LSHO' is invalid at frame 101",
    );
    let filled = with(
        &[
            "--columns",
            ",Tilt,",
            "--sway",
            "markers:LANK,LSHO",
            "--fill-gaps",
        ],
        &gappy,
    );
    let refs: Vec<&str> = filled.iter().map(String::as_str).collect();
    let (value, _) = run(&refs);
    assert_eq!(value["recording"]["gaps_filled"], 1);
    // Truncated and random bytes: exit 2, one line, never a panic.
    let sway = ["--columns", ",Tilt,", "--sway", "markers:LANK,LSHO"];
    for len in [0, 100, 512, 1000, 1536, bytes.len() / 2, bytes.len() - 1] {
        let cut = write(dir.path(), "cut.c3d", &bytes[..len]);
        check(&sway, &cut, "cut.c3d: not a readable C3D file");
    }
    let mut noise = vec![0u8; 4096];
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for b in noise.iter_mut() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        *b = state as u8;
    }
    let random = write(dir.path(), "random.c3d", &noise);
    check(&sway, &random, "random.c3d: not a readable C3D file");
}

/// `--sway cop:plate1`: a force plate (type 2, origin 40 mm below the surface) under a
/// body whose centre of pressure is h × (the tilt halved and delayed two samples), the
/// channels made from that COP by M = P × F: gain 0.5 and the delay's phase at the
/// stimulus harmonics, the layout naming the plate and its channels (snapshot).
#[test]
fn a_force_plate_centre_of_pressure_gives_the_closed_form_frf() {
    let dir = tempfile::tempdir().expect("temp dir");
    let rate = 100.0;
    let n = (rate * CYCLE) as usize * CYCLES;
    let h = 0.9;
    let c = -40.0; // ORIGIN z, mm (a = b = 0)
    let tilt: Vec<f64> = (0..n).map(|i| tilt_at(i as f64 / rate)).collect();
    let (mut fx, mut fy, mut fz, mut mx, mut my) = (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let t = i as f64 / rate;
        let theta = GAIN * tilt_at(t - DELAY_FRAMES as f64 / rate);
        // The plate's axes are the lab's: COP x = h θ (mm), y = 15 mm.
        let (px, py) = (1000.0 * h * theta, 15.0);
        let (x, y, z) = (3.0 * (0.9 * t).sin(), -2.0, 690.0 + 10.0 * (0.3 * t).cos());
        fx.push(x);
        fy.push(y);
        fz.push(z);
        mx.push(py * z - c * y);
        my.push(c * x - px * z);
    }
    let frame = vec![([0.0f32, 0.0, 1000.0], 0.0f32); n];
    let trial = Trial {
        point_rate: 100.0,
        per_frame: 1,
        markers: vec![("REF".into(), frame)],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Platform".into(), "rad".into(), tilt.clone()),
            ("Fx1".into(), "N".into(), fx),
            ("Fy1".into(), "N".into(), fy),
            ("Fz1".into(), "N".into(), fz),
            ("Mx1".into(), "N.mm".into(), mx),
            ("My1".into(), "N.mm".into(), my),
            ("Mz1".into(), "N.mm".into(), vec![0.0; n]),
        ],
    };
    let corners = [
        [250.0, 200.0, 0.0],
        [-250.0, 200.0, 0.0],
        [-250.0, -200.0, 0.0],
        [250.0, -200.0, 0.0],
    ];
    let plate = c3d_writer::type2_plate([2, 3, 4, 5, 6, 7], [0.0, 0.0, c as f32], corners);
    let file = write(
        dir.path(),
        "plate.c3d",
        &trial.bytes_with_plates(vec![plate]),
    );
    let (value, _) = run(&[
        "frf",
        "--measured",
        &file,
        "--columns",
        ",Platform,",
        "--sway",
        "cop:plate1",
        "--com-height",
        "0.9",
        "--cycle",
        "4",
        "--max-frequency",
        "1",
    ]);
    for p in value["harmonics"].as_array().expect("harmonics") {
        let f = p["frequency_hz"].as_f64().expect("f");
        let gain = p["gain"].as_f64().expect("gain");
        let phase = p["phase_deg"].as_f64().expect("phase");
        let expected = -360.0 * f * DELAY_FRAMES as f64 / rate;
        if gain > 1e-3 {
            assert!((gain - GAIN).abs() < 1e-5, "gain {gain} at {f} Hz");
            assert!((phase - expected).abs() < 1e-3, "phase {phase} at {f} Hz");
        }
    }
    let mut layout = value["recording"]["layout"].clone();
    layout["c3d"]["marker_distance_m"] = serde_json::Value::Null;
    insta::assert_json_snapshot!("c3d_force_plate_layout", layout);
    // A text recording is refused --sway; a plate the file lacks is named.
    bad(
        &[
            "frf",
            "--measured",
            &file,
            "--columns",
            ",Platform,",
            "--sway",
            "cop:plate3",
            "--com-height",
            "0.9",
            "--cycle",
            "4",
        ],
        "force plate 3",
    );
}
