//! The measured-FRF route on a realistic recording (6 cycles of the 242-state PRTS, 60.5 s
//! each, at 1 kHz: 363 000 samples), PRTS stimulus sampling, the recording reader on the
//! same recording as `dec simulate` writes it (9 columns, 63 MB) and the stimulus check.
//! Run with `cargo bench -p dec-signal --bench signal`; figures are in docs/performance.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dec_signal::binning::PETERKA242_BINS;
use dec_signal::lab_format::ReadOptions;
use dec_signal::measured::measured_frf;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::recording::{ColumnNames, GapPolicy, Recording};
use dec_signal::stimulus::Stimulus;
use dec_signal::stimulus_match::match_prts;

fn signal(c: &mut Criterion) {
    let prts = PrtsStimulus {
        sequence: PrtsSequence::Peterka242,
        state_duration: 0.25,
        peak_to_peak: 2f64.to_radians(),
    };
    let stimulus = Stimulus::Prts(prts);
    let samples = stimulus.sample(1000.0, 6.0 * 60.5).expect("valid");
    let n = samples.tilt.len() - 1;
    let tilt = &samples.tilt[..n];
    // A response with some lag: sway(t) = 0.5 tilt(t - 0.2 s) + a slow drift.
    let sway: Vec<f64> = samples.time[..n]
        .iter()
        .map(|&t| 0.5 * prts.tilt(t - 0.2) + 1e-4 * (0.05 * t).sin())
        .collect();
    let harmonics = prts.energy_harmonics(2.5);
    c.bench_function("measured FRF, peterka242, 6 cycles at 1 kHz", |b| {
        b.iter(|| {
            measured_frf(
                black_box(tilt),
                black_box(&sway),
                1000.0,
                60.5,
                &harmonics,
                &PETERKA242_BINS,
            )
            .expect("valid")
        })
    });
    c.bench_function(
        "PRTS stimulus samples, peterka242, 6 cycles at 1 kHz",
        |b| b.iter(|| black_box(&stimulus).sample(1000.0, 363.0).expect("valid")),
    );
}

/// A recording in the layout of `dec simulate`'s CSV: the 9 columns `t,u,alpha_bs,
/// alpha_bs_dot,alpha_bs_hat,alpha_fs,alpha_bf,alpha_fs_hat,ankle_torque`, each number in
/// its shortest form, 6 cycles of the 242-state PRTS (0.25 s states) at 1 kHz: 363 001
/// rows, about 63 MB like the recording of docs/performance.md. The tilt is the PRTS; the
/// other columns are smooth responses of it, of the magnitudes of a simulation.
fn simulated_recording() -> String {
    let prts = PrtsStimulus {
        sequence: PrtsSequence::Peterka242,
        state_duration: 0.25,
        peak_to_peak: 0.0349,
    };
    let mut text = String::from(
        "t,u,alpha_bs,alpha_bs_dot,alpha_bs_hat,alpha_fs,alpha_bf,alpha_fs_hat,ankle_torque\n",
    );
    let (mut sway, mut speed) = (0.0f64, 0.0f64);
    for i in 0..=363_000u32 {
        let t = f64::from(i) / 1000.0;
        let tilt = prts.tilt(t);
        // A damped response of the sway to the tilt (semi-implicit Euler at 1 ms).
        speed += 1e-3 * (-40.0 * (sway - 0.5 * tilt) - 6.0 * speed);
        sway += 1e-3 * speed;
        let columns = [
            t,
            0.2353 * tilt + 1e-3 * speed,
            sway,
            speed,
            0.37 * sway - 0.1 * tilt,
            tilt,
            sway - tilt,
            0.63 * tilt - sway,
            -1304.0 * (sway - tilt) - 14.28,
        ];
        for (k, v) in columns.iter().enumerate() {
            if k > 0 {
                text.push(',');
            }
            text.push_str(&format!("{v:?}"));
        }
        text.push('\n');
    }
    text
}

/// The recording reader on [`simulated_recording`]: the whole text in memory (the route of
/// a pipe, the Python module and `--tilt-file`), the same read in blocks from a file
/// (the kernel's copy included), the same by two threads (`dec frf --measured FILE`), and
/// the stimulus check of the
/// tilt read.
fn reader(c: &mut Criterion) {
    let text = simulated_recording();
    let columns = ColumnNames {
        time: "t".into(),
        tilt: "alpha_fs".into(),
        sway: "alpha_bs".into(),
    };
    let options = ReadOptions::default();
    let mut file = tempfile::NamedTempFile::new().expect("temporary file");
    std::io::Write::write_all(&mut file, text.as_bytes()).expect("written");
    let path = file.path().to_path_buf();
    let read =
        || Recording::read(black_box(&text), &columns, &options, GapPolicy::Refuse).expect("valid");
    let recording = read();
    assert_eq!(recording.time.len(), 363_001);
    let mut group = c.benchmark_group("reader");
    group.sample_size(20);
    group.bench_function("Recording::read, 63 MB text, 9 columns", |b| b.iter(read));
    group.bench_function("Recording::read_stream, 63 MB file, 9 columns", |b| {
        b.iter(|| {
            let mut source = std::fs::File::open(&path).expect("open");
            let streamed = Recording::read_stream(
                &mut source,
                u64::MAX,
                &columns,
                &options,
                GapPolicy::Refuse,
            )
            .expect("plain");
            assert_eq!(streamed.time.len(), 363_001);
            streamed
        })
    });
    group.bench_function(
        "Recording::read_file_stream, 63 MB file, two threads",
        |b| {
            b.iter(|| {
                let source = std::fs::File::open(&path).expect("open");
                let size = source.metadata().expect("metadata").len();
                let streamed = Recording::read_file_stream(
                    &source,
                    size,
                    u64::MAX,
                    &columns,
                    &options,
                    GapPolicy::Refuse,
                )
                .expect("plain");
                assert_eq!(streamed.time.len(), 363_001);
                streamed
            })
        },
    );
    group.bench_function("match_prts, 363 000 samples", |b| {
        b.iter(|| {
            match_prts(
                black_box(&recording.tilt),
                1000.0,
                PrtsSequence::Peterka242,
                0.25,
            )
            .expect("matches")
        })
    });
    group.finish();
}

/// `dec group`'s pooling at the size of a lab's study: 50 subjects × 5 amplitudes (one
/// model document per subject with every amplitude, as `dec group` reads them) × 11 bins,
/// 2000 bootstrap draws per condition, with coherence: `pool_conditions`, the whole
/// library call.
fn group(c: &mut Criterion) {
    use dec_signal::group::GroupOptions;
    use dec_signal::group_conditions::{
        pool_conditions, ConditionFrf, ConditionOptions, SubjectFrf,
    };
    use num_complex::Complex64;
    let subjects: Vec<SubjectFrf> = (0..50)
        .map(|s| SubjectFrf {
            name: format!("s{s}.json"),
            conditions: (0..5)
                .map(|a| ConditionFrf {
                    peak_to_peak: Some(0.0087 * f64::from(1u32 << a)),
                    bins: (0..11)
                        .map(|b| {
                            let x = (s * 11 + b + a) as f64;
                            (
                                0.05 * (b + 1) as f64,
                                Complex64::from_polar(1.0 + 0.1 * x.sin(), -0.1 * x),
                            )
                        })
                        .collect(),
                    coherence: Some((0..11).map(|b| 0.5 + 0.04 * b as f64).collect()),
                })
                .collect(),
        })
        .collect();
    c.bench_function("group_50_subjects_5_amplitudes_2000_draws", |b| {
        b.iter(|| {
            black_box(
                pool_conditions(
                    &subjects,
                    &GroupOptions::default(),
                    &ConditionOptions::default(),
                )
                .ok(),
            )
        })
    });
}

criterion_group!(benches, signal, group, reader);
criterion_main!(benches);
