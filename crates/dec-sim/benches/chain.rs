//! Chain simulation throughput: the two-link preset (`params/two-link.json`, τ = 0.15 s on
//! both joints, every dead band 0.0028 rad/s) under u = 0.03 cos 3t from a perturbation that
//! opens and closes the hip's dead band, 20 s at dt = 1 ms: output steps per second.
//!
//! Run: `cargo bench -p dec-sim --bench chain`. Throughput is reported per element = per step.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dec_model::chain::ChainParams;
use dec_sim::chain_sim::ChainSimulation;
use dec_sim::Input;

/// Steps in one iteration: 20 s at 1 ms.
const STEPS: u64 = 20_000;

fn two_link(c: &mut Criterion) {
    let input = Input::Cosine {
        amplitude: 0.03,
        frequency: 3.0,
        phase: 0.0,
        offset: 0.0,
    };
    let x0 = vec![0.005, -0.004, 0.01, -0.02, 0.001, 0.0, 0.0];
    let mut group = c.benchmark_group("two_link_20s_dt1ms");
    group.throughput(Throughput::Elements(STEPS));
    for (name, delay) in [("delay_0.15", 0.15), ("no_delay", 0.0)] {
        let params = ChainParams::two_link().with_delay(delay).unwrap();
        let mut probe =
            ChainSimulation::new(&params, &input, x0.clone(), 0.0, 0.001, STEPS).unwrap();
        probe.run_to_end();
        eprintln!(
            "{name}: {} substeps per step, {} state events in the run",
            probe.substeps(),
            probe.events()
        );
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut run =
                    ChainSimulation::new(&params, &input, black_box(x0.clone()), 0.0, 0.001, STEPS)
                        .unwrap();
                black_box(run.run_to_end())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, two_link);
criterion_main!(benches);
