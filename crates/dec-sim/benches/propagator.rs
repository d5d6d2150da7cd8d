//! Propagator throughput on the paper's Condition 3 (u = 0.1 cos 10t, dt = 1 ms):
//! state steps per second, with the bare recurrence x <- e^{Ah} x as the bound.
//!
//! Run: `cargo bench -p dec-sim`. Throughput is reported per element = per step.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dec_model::Model;
use dec_sim::{Propagator, Scenario, Simulation};

/// Steps in one iteration: Condition 3's 20 s at 1 ms.
const STEPS: u64 = 20_000;

fn condition3(c: &mut Criterion) {
    let model = Model::human();
    let scenario = Scenario::condition3();
    let propagator = Propagator::new(&model, scenario.dt).unwrap();
    let x0 = scenario.initial_state();
    let mut group = c.benchmark_group("condition3_20s_dt1ms");
    group.throughput(Throughput::Elements(STEPS));

    group.bench_function("simulation_run_to_end", |b| {
        b.iter(|| {
            let mut run =
                Simulation::new(&propagator, &scenario.input, black_box(x0), 0.0, STEPS).unwrap();
            black_box(run.run_to_end())
        })
    });

    group.bench_function("simulation_iterator_rows", |b| {
        b.iter(|| {
            let run =
                Simulation::new(&propagator, &scenario.input, black_box(x0), 0.0, STEPS).unwrap();
            let mut sum = 0.0;
            for row in run {
                sum += row.state[0] + row.u;
            }
            black_box(sum)
        })
    });

    group.bench_function("stateless_step", |b| {
        b.iter(|| {
            let mut x = black_box(x0);
            for k in 0..STEPS {
                x = propagator.step(&x, k as f64 * scenario.dt, &scenario.input);
            }
            black_box(x)
        })
    });

    let transition = *propagator.transition_matrix();
    group.bench_function("bare_recurrence_bound", |b| {
        b.iter(|| {
            let mut x = black_box(scenario.initial_state() + nalgebra::Vector4::repeat(0.1));
            for _ in 0..STEPS {
                x = transition * x;
            }
            black_box(x)
        })
    });
    group.finish();

    c.bench_function("propagator_new_dt1ms", |b| {
        b.iter(|| Propagator::new(black_box(&model), black_box(0.001)).unwrap())
    });
}

criterion_group!(benches, condition3);
criterion_main!(benches);
