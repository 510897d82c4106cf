//! Determinism (proptest over the seed): a seeded closed loop and a seeded batch report the
//! same, but for their timings, on one thread and on two. The planner's difference quotients,
//! the estimator's μ scan and the batch's trials run in parallel; their results must not
//! depend on how rayon schedules them.
use proptest::prelude::*;
use proptest::test_runner::Config;
use proptest::test_runner::RngSeed;
use serde_json::Value;
use slidegrasp::scenario::{Scenario, run, run_batch};

/// The cases' seed: CI sees the same cases every run (set another to explore).
const SEED: u64 = 0x51_1de;

/// The report without its wall-clock fields.
fn untimed(mut v: Value) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                m.retain(|k, _| !k.ends_with("_ms"));
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

proptest! {
    // each case plans four times and runs MuJoCo three times on each pool (< 1 s)
    #![proptest_config(Config { cases: 8, rng_seed: RngSeed::Fixed(SEED), ..Config::default() })]

    /// The paper's repositioning regrasp for one iteration (plan, execute with a noisy
    /// measurement, fit μ), and a batch of two such trials from seeded random grasps.
    #[test]
    fn seeded_runs_report_the_same_on_one_and_two_threads(seed in any::<u64>()) {
        let text = format!(
            "seed = {seed}\n[grasp]\ninitial = [-0.011, -0.022, 164.0]\ngoal = [0.0, 0.0, 180.0]\n\
             [friction]\nmu_plan = 0.16\nmu_true = 0.15\n[loop]\nmax_iterations = 1\n\
             [noise]\nvision_mm = 0.3\n[batch]\ntrials = 2\nspread_mm = 2.0\nspread_deg = 2.0\n"
        );
        let s = Scenario::from_toml(&text, "determinism").unwrap();
        let once = |threads| {
            on_threads(threads, || {
                let single = serde_json::to_value(run(&s, &mut ()).unwrap()).unwrap();
                let batch = serde_json::to_value(run_batch(&s).unwrap()).unwrap();
                (untimed(single), untimed(batch))
            })
        };
        let (single1, batch1) = once(1);
        let (single2, batch2) = once(2);
        prop_assert_eq!(&single1["iterations"].as_array().map(Vec::len), &Some(1));
        prop_assert_eq!(&batch1["reports"].as_array().map(Vec::len), &Some(2));
        prop_assert_eq!(single1, single2);
        prop_assert_eq!(batch1, batch2);
    }
}
