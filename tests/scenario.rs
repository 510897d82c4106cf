//! §IX-B in closed loop with MuJoCo: the slip estimator converges the paper's repositioning
//! regrasp to 1 mm / 1° within three iterations from either side of the planning μ, the
//! paper's fixed-μ loop does not, a world at μ = 0.34 ends with an infeasibility verdict, a
//! plate thrown out of the pinch ends the loop, and at matched μ the first shot misses by what
//! MuJoCo's friction error explains.
use std::process::Command;

use slidegrasp::planning::plan;
use slidegrasp::scenario::{Scenario, run};

fn scenario(file: &str) -> Scenario {
    let path = format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&std::fs::read_to_string(&path).unwrap(), file).unwrap()
}

#[test]
fn repos_overshoots_once_then_the_slip_estimator_converges() {
    let r = run(&scenario("repos.toml"), &mut ()).unwrap();
    assert!(r.success, "{r:#?}");
    assert!(r.iterations.len() <= 3);
    assert!(r.final_error_mm <= 1.0 && r.final_error_deg <= 1.0);
    let first = &r.iterations[0];
    assert!(
        first.error[0] > 5.0,
        "μ_true 0.15 < μ_plan 0.16 overshoots: {:?}",
        first.error
    );
    // the estimate lands near the world's μ (MuJoCo's effective μ is ~1 % below nominal)
    assert!(
        (first.mu_estimate - 0.15).abs() < 0.01,
        "{}",
        first.mu_estimate
    );
}

#[test]
fn repos_undershoot_converges_too() {
    let r = run(&scenario("repos-undershoot.toml"), &mut ()).unwrap();
    assert!(r.success && r.iterations.len() <= 3, "{r:#?}");
    assert!(r.final_error_mm <= 1.0 && r.final_error_deg <= 1.0);
    assert!(
        r.iterations[0].error[0] > 5.0,
        "μ_plan 0.14 < μ_true 0.16 undershoots"
    );
}

#[test]
fn the_papers_fixed_mu_loop_plans_at_mu_plan_throughout_and_misses_first_by_the_mu_error() {
    // A plan at 0.16 in a 0.15 world misses by what the plan's own ∂r/∂μ predicts for the
    // friction error; after that each correction misses by the same error's share of its
    // smaller slide, plus MuJoCo's millimetre-level scatter — whether that ends within 1 mm
    // in 3 iterations is not robust (planner and testbed changes at round-off level have moved
    // it between 9.49 -> 0.48 and 12.17 -> 1.43 -> 3.39 mm; measured 13.81 -> 1.77 -> 0.56 mm),
    // so it is reported, not asserted.
    let s = scenario("repos-none.toml");
    let r = run(&s, &mut ()).unwrap();
    assert!(
        r.iterations
            .iter()
            .all(|i| i.mu_plan == 0.16 && i.mu_estimate == 0.16)
    );
    // the first miss: the plan's μ-sensitivity times the friction error, μ_plan against
    // μ_true = 0.15 within the testbed's 2 % (tests/testbed.rs), to first order; the response
    // is curved (μ ∓ 5 % gives 10.4 / 8.6 mm against 9.5 mm linearized), hence ±20 %.
    // Measured: 13.81 mm in 6.7 .. 18.5 mm.
    let p = plan(&s.plan_request(s.initial, s.mu_plan)).unwrap();
    let d = p.sensitivity.d_r_final_d_mu.unwrap();
    let per_mu_mm = 1e3 * d[0].hypot(d[1]);
    let (lo, hi) = (s.mu_plan - 1.02 * s.mu_true, s.mu_plan - 0.98 * s.mu_true);
    let first = r.iterations[0].error[0];
    assert!(
        first >= 0.8 * per_mu_mm * lo && first <= 1.2 * per_mu_mm * hi,
        "first miss {first} mm vs the linearized {} .. {} mm",
        per_mu_mm * lo,
        per_mu_mm * hi
    );
    assert!(r.iterations[1].error[0] < 0.5 * first);
}

#[test]
fn matched_friction_misses_by_what_mujocos_friction_explains_then_converges() {
    // Measured: 0.43 mm (0.10°) in one shot, with T₁ on a control tick. The testbed's
    // friction is within 2 % of μ_true's (tests/testbed.rs), and the plan's final grasp moves
    // by |∂r/∂μ| per unit μ (its own forward-model sensitivity): 2 % of μ is 3.8 mm for this
    // plan.
    let s = scenario("matched.toml");
    let r = run(&s, &mut ()).unwrap();
    assert!(r.success && r.iterations.len() <= 3, "{r:#?}");
    let p = plan(&s.plan_request(s.initial, s.mu_plan)).unwrap();
    let d = p.sensitivity.d_r_final_d_mu.unwrap();
    let bound_mm = 1e3 * d[0].hypot(d[1]) * 0.02 * s.mu_true;
    let first = &r.iterations[0];
    assert!(
        first.error[0] <= bound_mm,
        "{:?} vs {bound_mm}",
        first.error
    );
}

#[test]
fn vision_noise_still_converges_within_2_mm() {
    let r = run(&scenario("noisy.toml"), &mut ()).unwrap();
    assert!(r.success && r.iterations.len() <= 3, "{r:#?}");
    assert!(r.final_error_mm <= 2.0 && r.final_error_deg <= 2.0);
    // the loop saw noisy grasps: the measured and true finals differ
    let it = &r.iterations[0];
    assert!(it.measured_final != it.simulated_final);
}

#[test]
fn a_world_at_mu_0_34_ends_infeasible_with_exit_code_1() {
    let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .args([
            "scenario",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/repos-mu034.toml"),
            "--json",
            "--no-record",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["success"], false);
    assert_eq!(v["verdict"]["verdict"], "infeasible");
    let bound = v["verdict"]["mu_at_least"].as_f64().unwrap();
    assert!(
        bound > 0.2 && bound <= 0.34,
        "no slip observed bounds μ from below: {bound}"
    );
    assert!(
        v["verdict"]["reason"]
            .as_str()
            .unwrap()
            .contains("no feasible plan")
    );
}

#[test]
fn a_plate_thrown_out_of_the_pinch_ends_the_loop_with_exit_code_1() {
    // planned at μ 0.2 in a 0.1 world, the sticking phases need twice the friction there is
    let dir = std::env::temp_dir().join(format!("slidegrasp-lost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("lost.toml");
    std::fs::write(
        &file,
        "[grasp]\ninitial = [-0.011, -0.022, 164.0]\ngoal = [0.0, 0.0, 180.0]\n\
         [friction]\nmu_plan = 0.2\nmu_true = 0.1\n[loop]\nestimator = \"none\"\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .args(["scenario", file.to_str().unwrap(), "--json", "--no-record"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["verdict"]["verdict"], "grasp-lost");
    assert!(v["verdict"]["gamma"].as_f64().unwrap() > v["verdict"]["gamma_max"].as_f64().unwrap());
    assert_eq!(v["iterations"].as_array().unwrap().len(), 1);
}

#[test]
fn bad_scenario_files_name_the_key_and_exit_2() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[friction]\nmu_pla = 0.1\n",
            "mu_pla",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[friction]\nmu_true = -0.1\n",
            "friction.mu_true",
        ),
        (
            // refused when the file is read, naming the file's key, not the planner's "mu"
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[friction]\nmu_plan = 50\n",
            "friction.mu_plan",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.05, 0, 180]\n",
            "grasp.goal",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[loop]\nestimator = \"magic\"\n",
            "magic",
        ),
        (
            "[grasp]\ninitial = [0, 0]\ngoal = [0.01, 0, 180]\n",
            "initial",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[simulation]\ntimestep = 0.01\n",
            "simulation.timestep",
        ),
        (
            // T1 on a 1 ms sample could fall between two 2 ms control ticks
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[planner]\nrate = 1000.0\n",
            "planner.rate",
        ),
        (
            // divides the tick, but 10⁹ steps a second of motion (it ran for minutes)
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[simulation]\ntimestep = 1e-9\n",
            "simulation.timestep",
        ),
        (
            // simulated step by step: 10⁹ s aborted on allocating its samples
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[simulation]\nsettle = 1e9\n",
            "simulation.settle",
        ),
        (
            // 0.002 s / 0.0008 = 2.5 steps per control tick
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[simulation]\ntimestep = 0.0008\n",
            "simulation.timestep",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[loop]\nc_sigma = 2.0\n",
            "loop.c_sigma",
        ),
        (
            "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\n[simulation]\nintegrator = \"euler\"\n",
            "integrator",
        ),
        ("[grasp\n", "scenario"),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
            .args(["scenario", path.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(key), "{text}: {err:?} should name {key}");
        assert!(!err.contains("panicked"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn repeatability_batch_summarises_ten_seeded_trials() {
    use slidegrasp::scenario::run_batch;
    let s = scenario("repeatability.toml");
    let b = run_batch(&s).unwrap();
    assert_eq!(b.trials, 10);
    assert_eq!(b.reports.len(), 10);
    // every trial started somewhere else (±3 mm / ±3°) and was seeded: distinct first errors
    let firsts: std::collections::BTreeSet<u64> = b
        .reports
        .iter()
        .map(|r| r.iterations[0].error[0].to_bits())
        .collect();
    assert_eq!(firsts.len(), 10);
    for spread in b
        .error_mm
        .iter()
        .flatten()
        .chain(b.plan_ms.iter().flatten())
    {
        assert!(
            spread.min <= spread.q1
                && spread.q1 <= spread.median
                && spread.median <= spread.q3
                && spread.q3 <= spread.max
        );
    }
    // measured: 100 % within 2 mm / 2° (median 10.2 mm after the first try, 0.8 mm after the
    // second)
    assert!(b.success_rate >= 0.9, "{}", b.success_rate);
    // each trial's first plan starts warm from the nominal grasp's plan, a neighbour: its
    // searches take fewer iterations than the nominal plan's own cold one (measured: median 17
    // against 60; nine trials 6-30, trial 7 91); trial 0 plans its later iterations cold, and
    // the others start them warm from trial 0's
    let nominal = slidegrasp::planning::plan(&s.plan_request(s.initial, s.mu_plan)).unwrap();
    let trial0 = b.reports[0].iterations.len();
    let mut warm_searches: Vec<usize> = b
        .reports
        .iter()
        .map(|r| r.iterations[0].sqp_iterations[0])
        .collect();
    warm_searches.sort_unstable();
    assert!(
        warm_searches[warm_searches.len() / 2] < nominal.iterations,
        "{warm_searches:?} against {}",
        nominal.iterations
    );
    for (i, r) in b.reports.iter().enumerate() {
        assert!(r.iterations[0].warm, "{}", r.name);
        for it in &r.iterations[1..] {
            assert_eq!(
                it.warm,
                i > 0 && it.iteration <= trial0,
                "{} {}",
                r.name,
                it.iteration
            );
        }
    }
    // the same seed gives the same batch
    let again = run_batch(&s).unwrap();
    assert_eq!(again.reports[3].final_error_mm, b.reports[3].final_error_mm);
}

/// Runs `slidegrasp scenario NAME --no-record` in `dir`, asserts that it exits 2, and returns
/// its standard error.
fn refused_in(dir: &std::path::Path, name: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .current_dir(dir)
        .args(["scenario", name, "--no-record"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    err
}

#[test]
fn a_bare_scenario_name_is_looked_up_in_scenarios() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-lookup-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    // refused when read (an unknown key), so that nothing is planned: the message names the
    // file that was found and the key
    std::fs::write(
        dir.join("scenarios/looked-up.toml"),
        "[grasp]\ninitial = [0, 0, 180]\ngoal = [0.01, 0, 180]\nbogus = 1\n",
    )
    .unwrap();
    for name in ["looked-up.toml", "looked-up"] {
        let err = refused_in(&dir, name);
        assert!(
            err.contains("scenario: scenarios/looked-up.toml") && err.contains("bogus"),
            "{name}: {err}"
        );
    }
    // a file in the working directory is read as given, and a missing one is named as given
    std::fs::write(dir.join("looked-up.toml"), "[grasp\n").unwrap();
    for (name, says) in [
        ("looked-up.toml", "invalid scenario"),
        ("missing.toml", "missing.toml"),
    ] {
        let err = refused_in(&dir, name);
        assert!(!err.contains("scenarios/"), "{name}: {err}");
        assert!(err.contains(says), "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
