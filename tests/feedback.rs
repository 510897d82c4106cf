//! Feedback during the slide: the controller lands the planned grasp in the planner's own
//! model world and in MuJoCo when μ is wrong by ±12 %, degrades smoothly with vision noise,
//! and is reproducible; bad settings name their key.
use slidegrasp::Error;
use slidegrasp::feedback::{FeedbackMode, FeedbackOptions, run_model_world};
use slidegrasp::planning::{Plan, plan};
use slidegrasp::scenario::{Scenario, run};

const IX_A: &str = r#"
[grasp]
initial = [-0.011, -0.022, 164.0]
goal = [0.0, 0.0, 180.0]
[friction]
mu_plan = 0.16
[gripper]
actuation = "force"
[feedback]
mode = "hand+grip"
"#;

fn ix_a(extra: &str) -> Scenario {
    Scenario::from_toml(&format!("{IX_A}\n{extra}"), "feedback").unwrap()
}

fn ix_a_plan(s: &Scenario) -> Plan {
    plan(&s.plan_request(s.initial, s.mu_plan)).unwrap()
}

fn with(s: &Scenario, mode: FeedbackMode, vision_mm: f64, latency_ms: f64) -> FeedbackOptions {
    let mut o = s.feedback;
    o.mode = mode;
    o.sensing.vision_mm = vision_mm;
    o.sensing.latency_ms = latency_ms;
    o.sensing.rate_hz = 500.0;
    o
}

#[test]
fn in_the_model_world_each_mode_lands_what_open_loop_misses() {
    let s = ix_a("");
    let p = ix_a_plan(&s);
    for ratio in [0.88, 1.12] {
        let mu = 0.16 * ratio;
        // open loop the plate misses by centimetres or leaves the pinch (γ > γ_max)
        let open = run_model_world(&p, &with(&s, FeedbackMode::None, 0.0, 0.0), mu, 1)
            .map(|r| r.error[0])
            .unwrap_or_else(|e| {
                assert!(matches!(e, Error::GammaBeyondMax { .. }), "{e}");
                f64::INFINITY
            });
        assert!(open > 5.0, "open loop at {ratio}: {open} mm");
        for mode in [
            FeedbackMode::Hand,
            FeedbackMode::Grip,
            FeedbackMode::HandGrip,
        ] {
            let run = run_model_world(&p, &with(&s, mode, 0.0, 0.0), mu, 1).unwrap();
            let sum = run.summary.unwrap();
            assert!(
                run.error[0] < 0.5 && run.error[1] < 1.0,
                "{mode:?} at μ ratio {ratio}: {run:?} (open loop {open} mm)"
            );
            // the filter's friction ratio is the world's
            assert!((sum.rho_estimate - ratio).abs() < 0.02, "{mode:?}: {sum:?}");
        }
    }
}

#[test]
fn with_perfect_sensing_hand_and_grip_land_exactly_in_the_model_world() {
    let s = ix_a("");
    let p = ix_a_plan(&s);
    for ratio in [0.88, 1.12] {
        let o = with(&s, FeedbackMode::HandGrip, 0.0, 0.0);
        let run = run_model_world(&p, &o, 0.16 * ratio, 1).unwrap();
        assert!(run.error[0] < 0.1 && run.error[1] < 0.1, "{ratio}: {run:?}");
    }
}

#[test]
fn the_model_world_landing_degrades_smoothly_with_vision_noise() {
    let s = ix_a("");
    let p = ix_a_plan(&s);
    let mean_error = |vision_mm: f64| {
        let runs: Vec<f64> = (1..=4)
            .map(|seed| {
                let o = with(&s, FeedbackMode::HandGrip, vision_mm, 2.0);
                run_model_world(&p, &o, 0.16 * 0.88, seed).unwrap().error[0]
            })
            .collect();
        runs.iter().sum::<f64>() / runs.len() as f64
    };
    let errors: Vec<f64> = [0.0, 0.2, 0.5, 1.0].map(mean_error).to_vec();
    // no cliff: each level's mean miss is bounded by the noise it saw, and none exceeds the
    // open-loop miss's tenth
    for (e, sigma) in errors.iter().zip([0.0, 0.2, 0.5, 1.0]) {
        assert!(*e <= 0.1 + 1.5 * sigma, "{errors:?}");
    }
    assert!(
        errors[3] > errors[0],
        "noise should cost something: {errors:?}"
    );
}

#[test]
fn a_slip_sensor_beside_a_noisy_camera_lands_closer_in_the_model_world() {
    let s = ix_a("");
    let p = ix_a_plan(&s);
    let mean_error = |slip: Option<f64>| {
        let total: f64 = (1..=4)
            .map(|seed| {
                let mut o = with(&s, FeedbackMode::HandGrip, 1.0, 2.0);
                o.sensing.slip_noise_mm_s = slip;
                run_model_world(&p, &o, 0.16 * 0.88, seed).unwrap().error[0]
            })
            .sum();
        total / 4.0
    };
    let (vision, both) = (mean_error(None), mean_error(Some(2.0)));
    assert!(
        both < 0.5 * vision,
        "vision only {vision} mm, with slip {both} mm"
    );
}

#[test]
fn mode_none_executes_exactly_as_without_feedback() {
    let text = std::fs::read_to_string("scenarios/repos.toml").unwrap();
    let plain = run(&Scenario::from_toml(&text, "repos").unwrap(), &mut ()).unwrap();
    let with_keys = format!(
        "{text}\n[sensing]\nrate_hz = 1000.0\nlatency_ms = 1.0\n[feedback]\nmode = \"none\"\n"
    );
    let none = run(&Scenario::from_toml(&with_keys, "repos").unwrap(), &mut ()).unwrap();
    let strip = |r: &slidegrasp::scenario::ScenarioReport| {
        r.iterations
            .iter()
            .map(|i| (i.simulated_final, i.measured_final, i.mu_estimate, i.t))
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&plain), strip(&none));
    assert!(none.iterations.iter().all(|i| i.feedback.is_none()));
}

#[test]
fn in_mujoco_hand_and_grip_land_the_first_shot_at_12_percent_off() {
    for mu_true in [0.141, 0.179] {
        let s = ix_a(
            "[loop]\nmax_iterations = 1\n[noise]\nvision_mm = 0.2\n[sensing]\nrate_hz = 500.0\n\
             latency_ms = 2.0\n",
        );
        let s = Scenario { mu_true, ..s };
        let r = run(&s, &mut ()).unwrap();
        let it = &r.iterations[0];
        assert!(
            it.error[0] <= 1.0 && it.error[1] <= 1.0,
            "μ_true {mu_true}: {:?} {:?}",
            it.error,
            it.feedback
        );
        let f = it.feedback.unwrap();
        assert!(f.corrections > 0 && f.force_range[0] < f.force_range[1]);
        // it saw the world's friction
        assert!((f.mu_estimate - mu_true).abs() < 0.01 * 0.16 * 3.0, "{f:?}");
    }
}

#[test]
fn a_clamped_hand_correction_does_not_mislead_the_filter() {
    // rotation.toml's plan needs all of Table I (no plan with the reserve), so the hand's
    // corrections hit the joint limits; the filter must be told what was applied
    let s = Scenario::from_toml(
        "[grasp]\ninitial = [0.01, 0.005, 170.0]\ngoal = [-0.005, 0.01, 185.0]\n\
         [friction]\nmu_plan = 0.16\nmu_true = 0.179\n[loop]\nmax_iterations = 1\n\
         [noise]\nvision_mm = 0.2\n[sensing]\nrate_hz = 500.0\nlatency_ms = 2.0\n\
         [gripper]\nactuation = \"force\"\n[feedback]\nmode = \"hand+grip\"\n",
        "rotation",
    )
    .unwrap();
    let r = run(&s, &mut ()).unwrap();
    let it = &r.iterations[0];
    let f = it.feedback.unwrap();
    assert_eq!(f.reserve, 0.0, "planned without the reserve");
    assert!(
        it.error[0] <= 1.0 && it.error[1] <= 1.0,
        "{:?} {f:?}",
        it.error
    );
}

#[test]
fn a_seeded_feedback_run_is_identical_on_one_and_two_threads() {
    let s = ix_a("[loop]\nmax_iterations = 1\n[noise]\nvision_mm = 0.5\n");
    let s = Scenario { mu_true: 0.15, ..s };
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&s, &mut ()).unwrap())
    };
    let (a, b) = (on(1), on(2));
    let key = |r: &slidegrasp::scenario::ScenarioReport| {
        r.iterations
            .iter()
            .map(|i| {
                (
                    i.simulated_final,
                    i.feedback.map(|f| (f.mu_estimate, f.force_range)),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(key(&a), key(&b));
}

#[test]
fn bad_feedback_settings_name_the_key_and_the_limit() {
    let cases = [
        ("[feedback]\nmode = \"both\"", "mode"),
        ("[gripper]\nactuation = \"piston\"", "actuation"),
        ("[sensing]\nrate_hz = 20.0", "sensing.rate_hz"),
        ("[sensing]\nrate_hz = 20000.0", "sensing.rate_hz"),
        ("[sensing]\nlatency_ms = -1.0", "sensing.latency_ms"),
        ("[sensing]\nlatency_ms = 101.0", "sensing.latency_ms"),
        ("[noise]\nvision_mm = -0.1", "noise.vision_mm"),
        (
            "[gripper]\nactuation = \"force\"\nforce_min_n = 3.0\nforce_max_n = 2.0",
            "gripper.force_min_n",
        ),
        (
            "[gripper]\nactuation = \"force\"\nforce_min_n = 0.0",
            "gripper.force_min_n",
        ),
        ("[feedback]\nmode = \"grip\"", "feedback.mode"),
        ("[feedback]\nmode = \"hand+grip\"", "feedback.mode"),
        ("[feedback]\nreserve = 0.9", "feedback.reserve"),
    ];
    let base = "[grasp]\ninitial = [-0.011, -0.022, 164.0]\ngoal = [0.0, 0.0, 180.0]\n";
    for (extra, key) in cases {
        let err = Scenario::from_toml(&format!("{base}{extra}\n"), "bad")
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{extra}: {err}");
        assert!(!err.contains('\n'), "one line: {err}");
    }
}
