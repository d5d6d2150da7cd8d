//! The periodic steady-state solver: one orbit at the dip (A = 0.01 rad, six extrema) and
//! the paper's 17-amplitude sweep (1e-4 to 1 rad at ω = 10 rad/s), human preset.
//! Run with `cargo bench -p dec-sim --bench periodic`; figures are recorded in docs/sweep.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dec_model::Model;
use dec_sim::{sweep, PeriodicOrbit, SinusoidalTilt, SweepMethod};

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

criterion_group!(benches, periodic);
criterion_main!(benches);
