//! Noise study speed: 200 runs × 600 s at dt = 1 ms (120 M steps) of quiet stance with
//! vestibular noise at the paper's θ, on all available cores (rayon), and a 1/10 study,
//! also with the feedback delay.
//!
//! `cargo bench -p dec-sim --bench noise`; figures in docs/performance.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dec_model::Params;
use dec_sim::noise::{NoiseSpec, NoiseStudy, OrnsteinUhlenbeck, Spectrum};
use dec_sim::Input;

fn study(runs: u64, duration: f64) -> NoiseStudy {
    NoiseStudy {
        x0: [0.0; 4],
        input: Input::Zero {},
        noise: NoiseSpec {
            vestibular: Some(OrnsteinUhlenbeck {
                sd: 0.0035,
                correlation_time: 0.1,
            }),
            motor: None,
            seed: 1,
        },
        runs,
        duration,
        burn_in: 0.0,
        dt: 0.001,
        dead_bands: vec![0.0028],
        spectrum: Spectrum::default(),
    }
}

fn bench(c: &mut Criterion) {
    let params = Params::human();
    let mut group = c.benchmark_group("noise_study");
    group.sample_size(10);
    let small = study(20, 600.0);
    group.bench_function("20 runs x 600 s, dt 1 ms (12 M steps)", |b| {
        b.iter(|| small.run(&params).expect("valid study"))
    });
    let full = study(200, 600.0);
    group.bench_function("200 runs x 600 s, dt 1 ms (120 M steps)", |b| {
        b.iter(|| full.run(&params).expect("valid study"))
    });
    // The delayed model (τ = 0.08 s, inside the human preset's margin of 0.108 s).
    let delayed = Params::human().with_delay(0.08).expect("valid delay");
    group.bench_function("20 runs x 600 s, dt 1 ms, delay 0.08 s (12 M steps)", |b| {
        b.iter(|| small.run(&delayed).expect("valid study"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
