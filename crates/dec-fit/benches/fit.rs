//! The speed of a 6-parameter fit on 5 amplitudes × 11 bins with 32 starts.
//! Run with `cargo bench -p dec-fit --bench fit`; figures in docs/performance.md.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dec_fit::{fit, synthetic, Dataset, FitOptions, Parameter, PrtsSequence, PrtsShape};
use dec_model::Params;

fn six_parameter_fit(c: &mut Criterion) {
    let mut truth = Params::human();
    truth.controller.delay = 0.15;
    truth.sensory.leak_rate = 0.3;
    let shape = PrtsShape {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
    };
    let amplitudes: Vec<f64> = [0.5f64, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let file = synthetic::noisy_frf(&truth, &shape, &amplitudes, 5, 0.8, 7).expect("synthetic");
    let data = Dataset::from_files(&[("bench".to_string(), file)]).expect("valid");
    let mut start = truth.clone();
    start.controller.kp = -2000.0;
    start.controller.kd = -600.0;
    start.controller.delay = 0.1;
    let options = FitOptions::new(vec![
        Parameter::Kp,
        Parameter::Kd,
        Parameter::Delay,
        Parameter::DeadBand,
        Parameter::LeakRate,
        Parameter::Fraction,
    ]);
    c.bench_function("fit 6 parameters, 5 amplitudes x 11 bins, 32 starts", |b| {
        b.iter(|| fit(&data, &start, &options).expect("fit"))
    });
}

criterion_group!(benches, six_parameter_fit);
criterion_main!(benches);
