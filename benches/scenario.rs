//! The whole §IX scenario (`scenarios/repos.toml`: plan + MuJoCo + μ estimation per
//! iteration, until within 1 mm / 1°), no recording. Run: `cargo bench --bench scenario`.
use criterion::{Criterion, criterion_group, criterion_main};
use slidegrasp::scenario::{Scenario, run};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/repos.toml"))
            .unwrap();
    let s = Scenario::from_toml(&text, "repos").unwrap();
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10);
    g.bench_function("repos.toml", |b| {
        b.iter(|| black_box(run(&s, &mut ()).unwrap().success))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
