//! Friction utilization of the pinch grasp: dual Newton vs the clarabel SOCP, and the
//! sliding wrench Σ Gᵢ Γᵢ(Gᵢᵀν). Run: `cargo bench --bench friction`.
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use slidegrasp::dynamics::GraspModel;
use slidegrasp::friction::UtilizationMethod;
use slidegrasp::pinch::{PinchGrasp, PinchParams};
use std::hint::black_box;

fn wrenches() -> Vec<Vector3<f64>> {
    (0..64)
        .map(|i| {
            let t = i as f64 * 0.7;
            Vector3::new(0.8 * t.sin(), 0.6 * (1.3 * t).cos(), 0.01 * (2.1 * t).sin())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let grasp = PinchGrasp::new(PinchParams::default()).unwrap();
    let gls = grasp
        .limit_surface(&Vector2::new(-0.011, -0.022), 0.3)
        .unwrap();
    let ws = wrenches();
    let mut g = c.benchmark_group("pinch utilization (64 wrenches)");
    for method in [UtilizationMethod::DualNewton, UtilizationMethod::Socp] {
        g.bench_function(format!("{method:?}"), |b| {
            b.iter(|| {
                for w in &ws {
                    black_box(gls.utilization_with(black_box(w), method).unwrap().s);
                }
            })
        });
    }
    g.finish();
    c.bench_function("pinch limit surface A(gamma) + GLS build", |b| {
        b.iter(|| {
            black_box(
                grasp
                    .limit_surface(black_box(&Vector2::new(-0.011, -0.022)), 0.3)
                    .unwrap(),
            )
        })
    });
    c.bench_function("pinch sliding wrench", |b| {
        b.iter(|| black_box(gls.sliding_wrench(black_box(&Vector3::new(0.1, -0.2, 1.0)))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
