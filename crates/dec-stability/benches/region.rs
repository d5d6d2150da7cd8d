//! The region scan: a 1000 × 1000 K_p^a × K_d^a grid on the human preset.
//!
//! Target (issue 5): under 0.1 s for the whole process, output included; this
//! benchmark measures the library part (closed forms, rayon over rows).

use criterion::{criterion_main, Criterion};
use dec_model::Model;
use dec_stability::{scan_region, GridAxis};

fn region_1000x1000(c: &mut Criterion) {
    let model = Model::human();
    let kp = GridAxis::new("kp", -3000.0, 0.0, 1000).expect("valid axis");
    let kd = GridAxis::new("kd", -1200.0, 100.0, 1000).expect("valid axis");
    let mut group = c.benchmark_group("region");
    group.sample_size(20);
    group.bench_function("scan_1000x1000", |b| {
        b.iter(|| scan_region(&model, kp, kd).expect("scan"))
    });
    group.bench_function("scan_and_json_1000x1000", |b| {
        b.iter(|| {
            let map = scan_region(&model, kp, kd).expect("scan");
            serde_json::to_vec(&map).expect("json").len()
        })
    });
    group.bench_function("scan_and_parallel_json_1000x1000", |b| {
        b.iter(|| {
            let mut sink = std::io::sink();
            scan_region(&model, kp, kd)
                .expect("scan")
                .write_json(&mut sink)
                .expect("write")
        })
    });
    group.finish();
}

// criterion_group! expands to an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::region_1000x1000);
}
use group::benches;
criterion_main!(benches);
