//! The planner on the §IX-A repositioning regrasp and three others (15 mm translation, 20°
//! rotation, a mixed one). Run: `cargo bench --bench planner` (add `RAYON_NUM_THREADS=1` for
//! one thread). The pure rotation has no plan at μ = 0.16 (WAM joint 6's range and
//! acceleration bind, tests/planner.rs); it is benchmarked at μ = 0.08, where it plans, and at
//! 0.16 to its infeasibility verdict.
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use slidegrasp::arm::ArmConfig;
use slidegrasp::pinch::PinchParams;
use slidegrasp::planning::{PlanRequest, PlannerOptions, plan};
use std::hint::black_box;

fn request(init: [f64; 3], goal: [f64; 3], mu: f64) -> PlanRequest {
    PlanRequest {
        r_init: Vector3::new(init[0], init[1], init[2].to_radians()),
        r_goal: Vector3::new(goal[0], goal[1], goal[2].to_radians()),
        params: PinchParams {
            mu,
            ..PinchParams::default()
        },
        arm: ArmConfig::default(),
        options: PlannerOptions::default(),
    }
}

fn bench(c: &mut Criterion) {
    let cases = [
        (
            "ix-a repositioning",
            [-0.011, -0.022, 164.0],
            [0.0, 0.0, 180.0],
            0.16,
        ),
        (
            "translation 15 mm",
            [0.0, 0.0, 180.0],
            [0.015, 0.0, 180.0],
            0.16,
        ),
        (
            "rotation 20 deg mu 0.08",
            [0.0, 0.0, 180.0],
            [0.0, 0.0, 200.0],
            0.08,
        ),
        ("mixed", [0.01, 0.005, 170.0], [-0.005, 0.01, 185.0], 0.16),
        (
            "rotation 20 deg mu 0.16 (infeasible)",
            [0.0, 0.0, 180.0],
            [0.0, 0.0, 200.0],
            0.16,
        ),
    ];
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    for (name, init, goal, mu) in cases {
        let req = request(init, goal, mu);
        g.bench_function(name, |b| {
            b.iter(|| black_box(plan(black_box(&req)).is_ok()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
