//! Delayed propagator throughput on the paper's Condition 3 (u = 0.1 cos 10t, dt = 1 ms,
//! 20 s) with τ = 0.15 s (the human preset, past its delay margin) and τ = 0.1 s.
//!
//! Run: `cargo bench -p dec-sim --bench delayed`. Throughput is reported per step.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dec_model::{Model, Params};
use dec_sim::{DelayedPropagator, DelayedSimulation, Scenario};

/// Steps in one iteration: Condition 3's 20 s at 1 ms.
const STEPS: u64 = 20_000;

fn condition3_delayed(c: &mut Criterion) {
    let scenario = Scenario::condition3();
    let mut group = c.benchmark_group("condition3_delayed_20s_dt1ms");
    group.throughput(Throughput::Elements(STEPS));
    for tau in [0.1, 0.15] {
        let model = Model::new(Params::human().with_delay(tau).unwrap()).unwrap();
        let propagator = DelayedPropagator::new(&model, scenario.dt).unwrap();
        let x0 = scenario.initial_state();
        group.bench_function(format!("run_to_end_tau_{tau}"), |b| {
            b.iter(|| {
                let mut run =
                    DelayedSimulation::new(&propagator, &scenario.input, black_box(x0), 0.0, STEPS)
                        .unwrap();
                black_box(run.run_to_end())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, condition3_delayed);
criterion_main!(benches);
