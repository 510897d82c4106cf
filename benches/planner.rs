//! The planner on the §IX-A repositioning regrasp and three others (15 mm translation, 20°
//! rotation, a mixed one). Run: `cargo bench --bench planner` (add `RAYON_NUM_THREADS=1` for
//! one thread). The pure rotation has no plan at μ = 0.16 (WAM joint 6's range and
//! acceleration bind, tests/planner.rs); it is benchmarked at μ = 0.08, where it plans, and at
//! 0.16 to its infeasibility verdict. The group `replan` plans two neighbours of §IX-A (the
//! initial grasp 2.8 mm and 2° away; μ = 0.17) cold and warm from §IX-A's plan
//! ([`plan_warm`]).
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use slidegrasp::arm::ArmConfig;
use slidegrasp::pinch::PinchParams;
use slidegrasp::planning::{PlanRequest, PlannerOptions, plan, plan_warm};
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
    let warm = plan(&request([-0.011, -0.022, 164.0], [0.0, 0.0, 180.0], 0.16))
        .expect("§IX-A plans")
        .warm_start();
    let mut g = c.benchmark_group("replan");
    g.sample_size(10);
    for (name, init, mu) in [
        ("ix-a neighbour 2.8 mm 2 deg", [-0.013, -0.020, 166.0], 0.16),
        ("ix-a at mu 0.17", [-0.011, -0.022, 164.0], 0.17),
    ] {
        let req = request(init, [0.0, 0.0, 180.0], mu);
        g.bench_function(format!("{name} cold"), |b| {
            b.iter(|| black_box(plan(black_box(&req)).is_ok()))
        });
        g.bench_function(format!("{name} warm"), |b| {
            b.iter(|| black_box(plan_warm(black_box(&req), &warm).is_ok()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
