//! C3D recordings written with `c3dio` and read back by `dec_signal::c3d`: the FRF equals
//! the one of the same numbers as CSV, marker angles equal their closed form, and corrupt
//! or truncated files are refused without a panic.

#[path = "../../../tests/support/c3d_writer.rs"]
mod c3d_writer;

use c3d_writer::{Marker, Trial};
use dec_signal::c3d::{read_c3d, C3dError, C3dRequest, SagittalAxes, SwaySource};
use dec_signal::lab_format::ReadOptions;
use dec_signal::measured_request::{measured_report, CycleSpec, Harmonics, MeasuredRequest, Units};
use dec_signal::recording::{ColumnNames, GapPolicy, Recording};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::f64::consts::TAU;

fn request(tilt: &str, sway: SwaySource) -> C3dRequest {
    C3dRequest {
        tilt: tilt.to_string(),
        sway,
        axes: SagittalAxes::default(),
        units: Units::Rad,
        gaps: GapPolicy::Refuse,
    }
}

/// A periodic tilt (harmonics 1, 3, 5 of a 5 s cycle) and a sway that is a scaled,
/// delayed copy plus a little aperiodic noise, at `rate` Hz for `cycles` cycles.
fn signals(rate: f64, cycles: usize) -> (Vec<f64>, Vec<f64>) {
    let cycle = 5.0;
    let n = (rate * cycle) as usize * cycles;
    let wave = |t: f64| {
        0.01 * (TAU * t / cycle).sin()
            + 0.006 * (3.0 * TAU * t / cycle + 0.4).sin()
            + 0.004 * (5.0 * TAU * t / cycle + 1.1).sin()
    };
    let tilt: Vec<f64> = (0..n).map(|i| wave(i as f64 / rate)).collect();
    let sway: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / rate;
            0.8 * wave(t - 0.12) + 1e-4 * (1.7 * t * t).sin()
        })
        .collect();
    (tilt, sway)
}

fn frf_request() -> MeasuredRequest {
    let mut r = MeasuredRequest::new(CycleSpec::Cycle {
        cycle: 5.0,
        harmonics: Harmonics::Odd,
    });
    r.max_frequency = 1.0;
    r
}

/// The CSV route's recording of the same numbers (no time column, the rate given).
fn csv_recording(rate: f64, tilt: &[f64], sway: &[f64]) -> Recording {
    let mut text = String::from("tilt,sway\n");
    for (a, b) in tilt.iter().zip(sway) {
        text.push_str(&format!("{a},{b}\n"));
    }
    let options = ReadOptions {
        rate: Some(rate),
        ..ReadOptions::default()
    };
    let columns = ColumnNames {
        time: String::new(),
        tilt: "tilt".into(),
        sway: "sway".into(),
    };
    Recording::read(&text, &columns, &options, GapPolicy::Refuse).expect("the CSV reads")
}

#[test]
fn analog_channels_give_the_frf_of_the_same_numbers_as_csv() {
    let rate = 100.0;
    let (tilt, sway) = signals(rate, 4);
    let trial = Trial {
        point_rate: 50.0,
        per_frame: 2,
        markers: vec![],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Tilt".into(), "rad".into(), tilt.clone()),
            ("Sway".into(), "rad".into(), sway.clone()),
        ],
    };
    let recording = read_c3d(
        &trial.bytes(),
        &request(
            "Tilt",
            SwaySource::Channel {
                label: "Sway".into(),
            },
        ),
    )
    .expect("the C3D reads");
    assert_eq!(recording.time.len(), tilt.len());
    let source = recording.layout.c3d.clone().expect("a C3D layout");
    assert_eq!((source.analog_rate, source.rate), (100.0, 100.0));
    // C3D stores f32: the CSV of the f32-rounded numbers gives the identical FRF.
    let rounded = |v: &[f64]| v.iter().map(|&x| x as f32 as f64).collect::<Vec<_>>();
    let csv = csv_recording(rate, &rounded(&tilt), &rounded(&sway));
    assert_eq!(recording.tilt, csv.tilt);
    assert_eq!(recording.sway, csv.sway);
    assert_eq!(recording.time, csv.time);
    let (c3d_report, _) = measured_report(recording, "trial.c3d", &frf_request()).expect("FRF");
    let (csv_report, _) = measured_report(csv, "trial.csv", &frf_request()).expect("FRF");
    assert_eq!(c3d_report.bins, csv_report.bins);
    assert_eq!(c3d_report.harmonics, csv_report.harmonics);
    // Against the unrounded numbers: each sample moved by at most 2^-24 relative, so the
    // DFT ratios move by a few 1e-8 relative; 1e-6 leaves room without hiding a real
    // error (a one-sample misalignment changes the phase by 3.6° × f at 100 Hz).
    let exact = csv_recording(rate, &tilt, &sway);
    let (exact_report, _) = measured_report(exact, "exact.csv", &frf_request()).expect("FRF");
    for (a, b) in c3d_report.bins.iter().zip(&exact_report.bins) {
        assert!((a.gain - b.gain).abs() <= 1e-6 * b.gain, "{a:?} {b:?}");
        assert!((a.phase_deg - b.phase_deg).abs() <= 1e-4, "{a:?} {b:?}");
    }
}

/// Markers of a straight body at angle θ(t) about a fixed ankle, in mm.
fn body_at(theta: &[f64], axes_y: bool) -> Vec<Marker> {
    let ankle = [120.0, -40.0, 85.0];
    let place = |r: f64, th: f64| -> [f32; 3] {
        let mut p = ankle;
        let k = if axes_y { 1 } else { 0 };
        p[k] += r * th.sin();
        p[2] += r * th.cos();
        [p[0] as f32, p[1] as f32, p[2] as f32]
    };
    vec![
        (
            "LANK".into(),
            theta.iter().map(|_| (place(0.0, 0.0), 0.5)).collect(),
        ),
        (
            "LGT".into(),
            theta.iter().map(|&t| (place(830.0, t), 0.5)).collect(),
        ),
        (
            "LSHO".into(),
            theta.iter().map(|&t| (place(1380.0, t), 0.5)).collect(),
        ),
    ]
}

#[test]
fn marker_sway_is_the_closed_form_angle_to_f32_rounding() {
    let point_rate = 100.0;
    let frames = 1000;
    let theta: Vec<f64> = (0..frames)
        .map(|i| 0.05 * (TAU * i as f64 / point_rate / 5.0).sin() + 0.02)
        .collect();
    let tilt: Vec<f64> = (0..frames * 10).map(|i| i as f64 * 1e-5).collect();
    let trial = Trial {
        point_rate: point_rate as f32,
        per_frame: 10,
        markers: body_at(&theta, false),
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![("Tilt".into(), "V".into(), tilt.clone())],
    };
    let bytes = trial.bytes();
    let two = SwaySource::parse("markers:LANK,LSHO", None).expect("spec");
    let rec = read_c3d(&bytes, &request("Tilt", two.clone())).expect("reads");
    assert_eq!(rec.time.len(), frames);
    // Coordinates ~1.4e3 mm rounded to f32 (≤ 6.1e-5 mm each): the angle moves by at most
    // about 2 · 6.1e-5 / 1380 ≈ 9e-8 rad.
    for (k, (&got, &want)) in rec.sway.iter().zip(&theta).enumerate() {
        assert!((got - want).abs() < 2e-7, "frame {k}: {got} vs {want}");
        assert_eq!(rec.time[k], k as f64 / point_rate);
        // The tilt at the frame is the analog sample simultaneous with it (every 10th).
        assert_eq!(rec.tilt[k], tilt[10 * k] as f32 as f64);
    }
    let source = rec.layout.c3d.expect("layout");
    assert_eq!(source.rate, 100.0);
    assert_eq!(source.analog_rate, 1000.0);
    let distance = source.marker_distance_m.expect("mm markers");
    assert!((distance - 1.38).abs() < 1e-6, "{distance}");
    assert_eq!(rec.layout.warnings.len(), 1, "the decimation is reported");
    // The centre of mass of a straight body lies on it: the same angle.
    let three = SwaySource::parse("markers:LANK,LGT,LSHO", None).expect("spec");
    let com = read_c3d(&bytes, &request("Tilt", three)).expect("reads");
    for (&got, &want) in com.sway.iter().zip(&theta) {
        assert!((got - want).abs() < 4e-7, "{got} vs {want}");
    }
    // A reversed anterior axis flips the sign; degrees are degrees.
    let mut flipped = request("Tilt", two.clone());
    flipped.axes = SagittalAxes::parse("-x,z").expect("axes");
    flipped.units = Units::Deg;
    let f = read_c3d(&bytes, &flipped).expect("reads");
    for (&got, &want) in f.sway.iter().zip(&theta) {
        assert!(
            (got + want.to_degrees()).abs() < 2e-7_f64.to_degrees(),
            "{got}"
        );
    }
    // A lab whose anterior axis is y, in a file whose first frame is 101: frame f is at
    // (f − 1)/rate, so the recording starts at 1 s.
    let y_trial = Trial {
        markers: body_at(&theta, true),
        first_frame: 101,
        ..trial
    };
    let mut y_request = request("Tilt", two);
    y_request.axes = SagittalAxes::parse("y,z").expect("axes");
    let y = read_c3d(&y_trial.bytes(), &y_request).expect("reads");
    assert!((y.sway[250] - theta[250]).abs() < 2e-7);
    assert_eq!(y.time[0], 1.0);
    assert_eq!(y.time[250], 350.0 / point_rate);
}

#[test]
fn invalid_markers_are_refused_by_label_or_interpolated() {
    let frames = 200;
    let theta: Vec<f64> = (0..frames).map(|i| 0.001 * i as f64).collect();
    let mut markers = body_at(&theta, false);
    markers[2].1[37].1 = -1.0; // LSHO invalid at frame 38 (1-based)
    let trial = Trial {
        point_rate: 100.0,
        per_frame: 1,
        markers,
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![("Tilt".into(), "".into(), vec![0.0; frames])],
    };
    let bytes = trial.bytes();
    let spec = SwaySource::parse("markers:LANK,LSHO", None).expect("spec");
    let e = read_c3d(&bytes, &request("Tilt", spec.clone())).expect_err("invalid");
    assert_eq!(
        e,
        C3dError::InvalidMarker {
            label: "LSHO".into(),
            frame: 38,
            time: 0.37
        }
    );
    assert!(e.to_string().contains("fill_gaps"), "{e}");
    let mut fill = request("Tilt", spec);
    fill.gaps = GapPolicy::Interpolate;
    let rec = read_c3d(&bytes, &fill).expect("filled");
    assert_eq!(rec.gaps_filled, 1);
    let midpoint = 0.5 * (rec.sway[36] + rec.sway[38]);
    assert!((rec.sway[37] - midpoint).abs() < 1e-15);
    // Interpolation cannot fill the first frame: refused naming the marker.
    let mut edge = Trial {
        markers: trial.markers.clone(),
        analog: trial.analog.clone(),
        ..trial
    };
    edge.markers[0].1[0].1 = -1.0;
    let e = read_c3d(&edge.bytes(), &fill).expect_err("edge");
    assert_eq!(
        e.to_string(),
        "marker 'LANK' has no valid value at the start of the recording (t = 0 s): interpolation cannot fill it"
    );
    // Unknown labels list what the file has.
    let e = read_c3d(
        &bytes,
        &request(
            "Tilt",
            SwaySource::parse("markers:RANK,LSHO", None).expect("spec"),
        ),
    )
    .expect_err("unknown");
    assert_eq!(
        e.to_string(),
        "no marker 'RANK' (its markers: LANK, LGT, LSHO)"
    );
    let e = read_c3d(
        &bytes,
        &request(
            "Encoder",
            SwaySource::Channel {
                label: "Tilt".into(),
            },
        ),
    )
    .expect_err("unknown");
    assert_eq!(
        e.to_string(),
        "no analog channel 'Encoder' (its analog channels: Tilt)"
    );
}

#[test]
fn the_centre_of_pressure_is_divided_by_the_com_height_in_its_unit() {
    let n = 300;
    let cop: Vec<f64> = (0..n).map(|i| 20.0 * (i as f64 * 0.05).sin()).collect();
    let make = |unit: &str| Trial {
        point_rate: 100.0,
        per_frame: 1,
        markers: vec![],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Tilt".into(), "deg".into(), vec![0.5; n]),
            ("COPy".into(), unit.into(), cop.clone()),
        ],
    };
    let spec = SwaySource::parse("cop:COPy", Some(0.9)).expect("spec");
    let mut req = request("Tilt", spec);
    req.units = Units::Deg;
    let rec = read_c3d(&make("mm").bytes(), &req).expect("reads");
    for (got, &mm) in rec.sway.iter().zip(&cop) {
        let want = (mm as f32 as f64 * 0.001 / 0.9).to_degrees();
        assert!(
            (got - want).abs() <= 1e-15 * want.abs().max(1.0),
            "{got} {want}"
        );
    }
    // A channel whose axis points backwards: the sway's sign flips.
    let mut back = req.clone();
    back.sway = SwaySource::parse("cop:-COPy", Some(0.9)).expect("spec");
    let flipped = read_c3d(&make("mm").bytes(), &back).expect("reads");
    for (a, b) in flipped.sway.iter().zip(&rec.sway) {
        assert_eq!(*a, -*b);
    }
    let e = read_c3d(&make("V").bytes(), &req).expect_err("not a length");
    assert!(matches!(e, C3dError::CopUnit { .. }), "{e}");
    // A tilt channel in deg read as rad is refused, naming it.
    req.units = Units::Rad;
    let e = read_c3d(&make("mm").bytes(), &req).expect_err("deg channel");
    assert_eq!(
        e.to_string(),
        "analog channel 'Tilt' is in deg (ANALOG:UNITS) but the recording's units are given as rad: give units deg"
    );
}

/// A file of 16-bit integers (coordinates in 0.1 mm steps, the tilt in 1e-5 rad steps)
/// reads to the quantised values: the angle to the quantisation's 1e-4 rad.
#[test]
fn integer_files_read_to_their_quantised_values() {
    let frames = 500;
    let theta: Vec<f64> = (0..frames)
        .map(|i| 0.04 * (i as f64 * 0.03).sin())
        .collect();
    let tilt: Vec<f64> = (0..frames * 2)
        .map(|i| 0.01 * (i as f64 * 0.01).cos())
        .collect();
    let trial = Trial {
        point_rate: 100.0,
        per_frame: 2,
        markers: body_at(&theta, false),
        point_units: "mm",
        first_frame: 1,
        integer: Some((0.1, 1e-5)),
        analog: vec![("Tilt".into(), "rad".into(), tilt.clone())],
    };
    let spec = SwaySource::parse("markers:LANK,LSHO", None).expect("spec");
    let rec = read_c3d(&trial.bytes(), &request("Tilt", spec)).expect("reads");
    assert_eq!(rec.time.len(), frames);
    for (k, (&got, &want)) in rec.sway.iter().zip(&theta).enumerate() {
        // Each coordinate within 0.05 mm (plus f32 scaling): the angle within
        // 2 × 0.05 / 1380 ≈ 7e-5 rad.
        assert!((got - want).abs() < 1e-4, "frame {k}: {got} vs {want}");
        let stored = (tilt[2 * k] / 1e-5).round() * 1e-5_f32 as f64;
        assert!(
            (rec.tilt[k] - stored).abs() < 1e-9,
            "{} {stored}",
            rec.tilt[k]
        );
    }
}

/// Every prefix, byte flip and random file is refused or read, never a panic.
#[test]
fn truncated_corrupt_and_random_files_are_refused_without_a_panic() {
    let theta: Vec<f64> = (0..120).map(|i| 0.01 * i as f64).collect();
    let trial = Trial {
        point_rate: 100.0,
        per_frame: 2,
        markers: body_at(&theta, false),
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![("Tilt".into(), "rad".into(), vec![0.1; 240])],
    };
    let bytes = trial.bytes();
    let spec = request(
        "Tilt",
        SwaySource::parse("markers:LANK,LSHO", None).expect("spec"),
    );
    read_c3d(&bytes, &spec).expect("the whole file reads");
    let panicked = |r: &Result<Recording, C3dError>| matches!(r, Err(C3dError::Corrupt(m)) if m.contains("parser failed"));
    for len in 0..bytes.len() {
        let r = read_c3d(&bytes[..len], &spec);
        assert!(r.is_err(), "a {len}-byte prefix of {} read", bytes.len());
        assert!(!panicked(&r), "prefix {len}: {r:?}");
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let header_and_parameters = 512 * bytes[0] as usize + 2048;
    for _ in 0..3000 {
        let mut flipped = bytes.clone();
        for _ in 0..1 + rng.next_u32() % 4 {
            let at = rng.next_u32() as usize % header_and_parameters.min(bytes.len());
            flipped[at] = rng.next_u32() as u8;
        }
        let r = read_c3d(&flipped, &spec);
        assert!(!panicked(&r), "{r:?}");
    }
    for size in [0usize, 10, 511, 512, 1024, 5000, 100_000] {
        let mut random = vec![0u8; size];
        rng.fill_bytes(&mut random);
        let r = read_c3d(&random, &spec);
        assert!(matches!(r, Err(C3dError::Corrupt(_))), "{size}: {r:?}");
        // With the signature and a valid processor the parser is reached.
        if size >= 1024 {
            random[0] = 2;
            random[1] = 0x50;
            random[512 + 3] = 0x54;
            let r = read_c3d(&random, &spec);
            assert!(r.is_err() && !panicked(&r), "{r:?}");
        }
    }
}

/// A type-2 force plate turned 90° in the lab (plate x = lab −y, plate y = lab x), its
/// transducer origin 40 mm below the surface and off centre, under a body whose COP moves
/// along the lab's x axis as h θ(t): the channels are the moments about the transducer
/// origin of that COP (M = P × F with P on the surface at z = c), and the sway read back
/// is AP(COP) / h, against the COP the channels were made from, within the f32 storage's
/// rounding; the FRF is the one of θ itself (the constant offset only moves the mean).
#[test]
fn a_force_plate_gives_the_centre_of_pressure_of_its_channels() {
    let rate = 100.0;
    let (tilt, theta) = signals(rate, 4);
    let h = 0.9;
    let (a, b, c) = (2.0, -3.0, -40.0); // ORIGIN, mm
    let centre = [300.0, 200.0, 0.0]; // the surface's centre in the lab, mm
    let (half_x, half_y) = (250.0, 200.0);
    let (ex, ey) = ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]);
    let corner = |sx: f64, sy: f64| -> [f32; 3] {
        std::array::from_fn(|k| (centre[k] + sx * half_x * ex[k] + sy * half_y * ey[k]) as f32)
    };
    let corners = [
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
    ];
    let n = tilt.len();
    let (mut fx, mut fy, mut fz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut mx, mut my, mut mz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // The COP relative to the surface's centre, plate frame, mm: AP along plate y, a fixed
    // 10 mm to the lab's +y (plate −x).
    let mut truth = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / rate;
        let ap = 1000.0 * h * theta[i] - 300.0; // so that the lab x of the COP is h θ
        let (qx, qy) = (-10.0, ap);
        let (px, py) = (qx + a, qy + b);
        fx[i] = 4.0 * (0.7 * t).sin();
        fy[i] = 3.0 * (1.3 * t).cos();
        fz[i] = 700.0 + 15.0 * (0.4 * t).sin();
        mx[i] = py * fz[i] - c * fy[i];
        my[i] = c * fx[i] - px * fz[i];
        mz[i] = 0.5;
        truth.push((centre[0] + qx * ex[0] + qy * ey[0]) / 1000.0 / h);
    }
    let newtons = |v: &[f64]| v.to_vec();
    // One static marker: a file of markers and plates, POINT:UNITS giving the plate's
    // length unit.
    let reference: Marker = ("REF".into(), vec![([0.0, 0.0, 1000.0], 0.0); n]);
    let trial = Trial {
        point_rate: 100.0,
        per_frame: 1,
        markers: vec![reference],
        point_units: "mm",
        first_frame: 1,
        integer: None,
        analog: vec![
            ("Tilt".into(), "rad".into(), tilt.clone()),
            ("Fx1".into(), "N".into(), newtons(&fx)),
            ("Fy1".into(), "N".into(), newtons(&fy)),
            ("Fz1".into(), "N".into(), newtons(&fz)),
            ("Mx1".into(), "Nmm".into(), mx.clone()),
            ("My1".into(), "Nmm".into(), my.clone()),
            ("Mz1".into(), "Nmm".into(), mz),
        ],
    };
    let plate = c3d_writer::type2_plate([2, 3, 4, 5, 6, 7], [2.0, -3.0, -40.0], corners);
    let bytes = trial.bytes_with_plates(vec![plate]);
    let spec = SwaySource::parse("cop:Plate1", Some(h)).expect("spec");
    assert_eq!(
        spec,
        SwaySource::Plate {
            plate: 1,
            com_height: h
        }
    );
    let recording = read_c3d(&bytes, &request("Tilt", spec)).expect("the plate's COP reads");
    assert_eq!(recording.sway.len(), n);
    // The f32 storage moves each channel by at most 2^-24 relative: the COP by at most
    // (|M_y| + |c F_x| + |p_x F_z|) 2^-24 / |F_z| (and the same for y), here < 1e-5 mm.
    let eps = 2f64.powi(-24);
    for (i, (got, want)) in recording.sway.iter().zip(&truth).enumerate() {
        let px = my[i].abs() / fz[i].abs() + a.abs() + 10.0;
        let py = mx[i].abs() / fz[i].abs() + b.abs();
        let bound = 3.0 * eps * (px + py + c.abs()) / 1000.0 / h + 1e-15;
        assert!(
            (got - want).abs() <= bound,
            "sample {i}: {got} vs {want} (bound {bound})"
        );
    }
    let source = recording.layout.c3d.clone().expect("a C3D layout");
    assert!(source.sway.contains("force plate 1"), "{}", source.sway);
    let (report, _) = measured_report(recording, "plate.c3d", &frf_request()).expect("FRF");
    let exact = csv_recording(rate, &tilt, &theta);
    let (exact_report, _) = measured_report(exact, "exact.csv", &frf_request()).expect("FRF");
    for (x, y) in report.bins.iter().zip(&exact_report.bins) {
        assert!((x.gain - y.gain).abs() <= 1e-6 * y.gain, "{x:?} {y:?}");
        assert!((x.phase_deg - y.phase_deg).abs() <= 1e-4, "{x:?} {y:?}");
    }
    // Refusals name the plate.
    let spec = SwaySource::parse("cop:plate2", Some(h)).expect("spec");
    let e = read_c3d(&bytes, &request("Tilt", spec)).expect_err("no plate 2");
    assert!(
        e.to_string()
            .starts_with("force plate 2: the file describes 1 force plate"),
        "{e}"
    );
    let mut light = trial;
    light.analog[3].2[57] = 5.0;
    let bytes = light.bytes_with_plates(vec![c3d_writer::type2_plate(
        [2, 3, 4, 5, 6, 7],
        [2.0, -3.0, -40.0],
        corners,
    )]);
    let spec = SwaySource::parse("cop:plate1", Some(h)).expect("spec");
    let e = read_c3d(&bytes, &request("Tilt", spec)).expect_err("nobody on the plate");
    assert!(e.to_string().contains("at analog sample 57"), "{e}");
    assert!(SwaySource::parse("cop:-plate1", Some(h)).is_err());
    assert!(SwaySource::parse("cop:plate0", Some(h)).is_err());
    assert!(matches!(
        SwaySource::parse("cop:plate1", None),
        Err(C3dError::ComHeightMissing)
    ));
}
