//! The measured-FRF route on a realistic recording (6 cycles of the 242-state PRTS, 60.5 s
//! each, at 1 kHz: 363 000 samples), and PRTS stimulus sampling.
//! Run with `cargo bench -p dec-signal --bench signal`; figures are in docs/performance.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dec_signal::binning::PETERKA242_BINS;
use dec_signal::measured::measured_frf;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::stimulus::Stimulus;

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

criterion_group!(benches, signal, group);
criterion_main!(benches);
