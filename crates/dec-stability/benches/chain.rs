//! The chain's analyses on the two-link preset (`params/two-link.json`, τ = 0.15 s): one
//! stability report (`analyse_chain`, target under 50 ms), a 40 × 40 chart over the hip's
//! gains and the 200 × 200 charts over the hip's and the ankle's (`scan_chain_region`,
//! target under 5 s); figures in `docs/performance.md`.

use criterion::{criterion_main, Criterion};
use dec_model::chain::Chain;
use dec_stability::chain::{analyse_chain, scan_chain_region};
use dec_stability::GridAxis;

fn report(c: &mut Criterion) {
    let chain = Chain::two_link();
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    group.bench_function("analyse_chain_two_link", |b| {
        b.iter(|| analyse_chain(&chain).expect("report"))
    });
    group.finish();
}

fn chart(c: &mut Criterion) {
    let chain = Chain::two_link();
    let kp = GridAxis::new("kp", -200.0, 0.0, 40).expect("valid axis");
    let kd = GridAxis::new("kd", -100.0, 0.0, 40).expect("valid axis");
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    group.bench_function("chart_40x40_hip", |b| {
        b.iter(|| scan_chain_region(&chain, "hip", kp, kd).expect("chart"))
    });
    let kp = GridAxis::new("kp", -200.0, 0.0, 200).expect("valid axis");
    let kd = GridAxis::new("kd", -100.0, 0.0, 200).expect("valid axis");
    group.bench_function("chart_200x200_hip", |b| {
        b.iter(|| scan_chain_region(&chain, "hip", kp, kd).expect("chart"))
    });
    let ankle = GridAxis::new("kp", -400.0, 0.0, 200).expect("valid axis");
    let ankle_d = GridAxis::new("kd", -400.0, 0.0, 200).expect("valid axis");
    group.bench_function("chart_200x200_ankle", |b| {
        b.iter(|| scan_chain_region(&chain, "ankle", ankle, ankle_d).expect("chart"))
    });
    group.finish();
}

// criterion_group! expands to an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::report, super::chart);
}
criterion_main!(group::benches);
