//! The periodic steady-state solver: one orbit at the dip (A = 0.01 rad, six extrema) and
//! the paper's 17-amplitude sweep (1e-4 to 1 rad at ω = 10 rad/s), human preset.
//! The delayed steady state (`HarmonicOrbit`, τ = 0.1 s: the harmonic series, its extrema
//! by FFT and Newton) at the same tilt, and its 17-amplitude sweep.
//! Run with `cargo bench -p dec-sim --bench periodic`; figures are recorded in docs/sweep.md
//! and docs/performance.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dec_model::{Model, Params};
use dec_sim::{sweep, HarmonicOrbit, PeriodicOrbit, SinusoidalTilt, SweepMethod};

fn periodic(c: &mut Criterion) {
    let model = Model::human();
    let tilt = SinusoidalTilt {
        amplitude: 0.01,
        frequency: 10.0,
    };
    c.bench_function("periodic orbit, A = 0.01 rad, w = 10 rad/s", |b| {
        b.iter(|| {
            PeriodicOrbit::new(black_box(&model), black_box(tilt))
                .expect("stable")
                .gain()
        })
    });
    let amplitudes: Vec<f64> = (0..17)
        .map(|i| 10f64.powf(-4.0 + 0.25 * i as f64))
        .collect();
    c.bench_function("paper sweep, 17 amplitudes, periodic", |b| {
        b.iter(|| {
            sweep(
                black_box(&model),
                10.0,
                black_box(&amplitudes),
                SweepMethod::Periodic,
            )
            .expect("stable")
        })
    });
}

fn harmonic_orbit(c: &mut Criterion) {
    let model = Model::new(Params::human().with_delay(0.1).expect("valid")).expect("valid");
    let amplitudes: Vec<f64> = (0..17)
        .map(|i| 10f64.powf(-4.0 + 0.25 * i as f64))
        .collect();
    let mut group = c.benchmark_group("harmonic_orbit_tau_0.1");
    for amplitude in [0.01, 1.0] {
        let tilt = SinusoidalTilt {
            amplitude,
            frequency: 10.0,
        };
        group.bench_function(format!("A = {amplitude} rad, w = 10 rad/s"), |b| {
            b.iter(|| {
                HarmonicOrbit::new(black_box(&model), black_box(tilt))
                    .expect("stable")
                    .gain()
            })
        });
    }
    group.bench_function("17 amplitudes", |b| {
        b.iter(|| {
            amplitudes
                .iter()
                .map(|&amplitude| {
                    let tilt = SinusoidalTilt {
                        amplitude,
                        frequency: 10.0,
                    };
                    HarmonicOrbit::new(&model, tilt).expect("stable").gain()
                })
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group!(benches, periodic, harmonic_orbit);
criterion_main!(benches);
