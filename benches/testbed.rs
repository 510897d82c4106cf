//! One full MuJoCo execution of the §IX-A plan (settle, motion, hold at 1 ms steps with the
//! 500 Hz controller), against a bare `mj_step` loop on the same model for the same number
//! of steps. Run: `cargo bench --bench testbed`.
use criterion::{Criterion, criterion_group, criterion_main};
use mujoco_rs::prelude::*;
use slidegrasp::planning::{PlanRequest, plan};
use slidegrasp::simulation::{
    ExecutionOptions, JointReference, KEYFRAME_Q, Testbed, TestbedParams, execute,
};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let req = PlanRequest::section_ix_a();
    let reference = JointReference::from_plan(&plan(&req).unwrap());
    let params = TestbedParams::default();
    let mut tb = Testbed::new(&params).unwrap();
    let steps = execute(&mut tb, &reference, &ExecutionOptions::default())
        .unwrap()
        .steps;
    let mut g = c.benchmark_group("testbed");
    g.bench_function("execute ix-a plan", |b| {
        b.iter(|| {
            black_box(
                execute(&mut tb, &reference, &ExecutionOptions::default())
                    .unwrap()
                    .final_error_mm,
            )
        })
    });
    let model = MjModel::from_xml_string(&params.mjcf(Some(KEYFRAME_Q))).unwrap();
    let mut data = model.make_data();
    g.bench_function(format!("bare mj_step x{steps}"), |b| {
        b.iter(|| {
            data.reset_keyframe(0).unwrap();
            for _ in 0..steps {
                data.step();
            }
            black_box(data.qpos()[4])
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
