//! §VII/§IX-A: the planner finds the paper's repositioning regrasp and the three other benchmark
//! regrasps (a pure rotation at a lower μ, where it exists); each plan keeps Table I's
//! limits on the dense 500 Hz trajectory and the friction margin in its sticking phases, passes
//! an independent forward check (a plan that fails it is an error, not a result), is
//! deterministic, and unreachable goals are errors naming the binding constraint; the
//! coarse-to-fine search's plans keep every check at the full sampling density, as a search
//! on the full problem's do.
use nalgebra::Vector3;
use slidegrasp::Error;
use slidegrasp::arm::ArmConfig;
use slidegrasp::pinch::PinchParams;
use slidegrasp::planning::sqp::SqpStatus;
use slidegrasp::planning::{
    CoarseSearch, Phase, Plan, PlanRequest, PlannerOptions, plan, plan_warm,
};
use slidegrasp::simulation::JointReference;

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

const REPOS: ([f64; 3], [f64; 3]) = ([-0.011, -0.022, 164.0], [0.0, 0.0, 180.0]);
const TRANSLATION: ([f64; 3], [f64; 3]) = ([0.0, 0.0, 180.0], [0.015, 0.0, 180.0]);
const MIXED: ([f64; 3], [f64; 3]) = ([0.01, 0.005, 170.0], [-0.005, 0.01, 185.0]);
const ROTATION: ([f64; 3], [f64; 3]) = ([0.0, 0.0, 180.0], [0.0, 0.0, 200.0]);
/// The pure 20° rotation plans at this μ, not at 0.16 (see `unreachable_goals_…`).
const ROTATION_MU: f64 = 0.08;

/// Plans `req` and checks the plan: limits on the dense samples, margin, goal, forward check.
fn checked_plan(req: &PlanRequest) -> Plan {
    checked(req, plan(req).unwrap())
}

/// Checks a plan of `req` as [`checked_plan`] does.
fn checked(req: &PlanRequest, p: Plan) -> Plan {
    // a returned plan is feasible, and its SQP status says so
    assert_ne!(p.status, SqpStatus::Infeasible, "{:?}", p.vars);
    let cfg = &req.arm;
    // dense 500 Hz samples cover the lead-in rest and the whole motion, and T₁ is a sample
    let total = p.vars.t1 + p.vars.t2 + p.vars.t3;
    assert!(p.lead_in >= 0.0 && p.lead_in < 1.0 / 500.0);
    assert!((p.samples.last().unwrap().t - (p.lead_in + total)).abs() < 1e-12);
    let t1 = p.lead_in + p.vars.t1;
    // the first slide sample is at T₁ (to 10⁻⁶ of a sample interval: a T₁ that close to the
    // grid gets no lead-in)
    let first_slide = p.samples.iter().find(|s| s.phase == Phase::Slide).unwrap();
    assert!(
        (first_slide.t - t1).abs() <= 1e-6 / 500.0,
        "T1 at {t1} is a sample: first slide sample at {}",
        first_slide.t
    );
    for s in p.samples.iter().filter(|s| s.t < p.lead_in) {
        assert!(
            s.joints.qd.norm() == 0.0 && s.joints.qdd.norm() == 0.0,
            "rest at {}",
            s.t
        );
    }
    assert!(
        p.samples
            .windows(2)
            .all(|w| w[1].t - w[0].t <= 1.0 / 500.0 + 1e-12)
    );
    for s in &p.samples {
        for i in 0..3 {
            assert!(
                s.joints.q[i] >= cfg.q_min[i] - 1e-9 && s.joints.q[i] <= cfg.q_max[i] + 1e-9,
                "q{} at {}",
                i + 1,
                s.t
            );
            for (name, v, max) in [
                ("qd", s.joints.qd[i], cfg.qd_max[i]),
                ("qdd", s.joints.qdd[i], cfg.qdd_max[i]),
            ] {
                assert!(
                    v.abs() <= max * (1.0 + 1e-6),
                    "{name}{} = {v} at {}",
                    i + 1,
                    s.t
                );
            }
        }
        if s.phase != Phase::Slide {
            assert!(s.utilization.unwrap() <= 0.9 + 1e-6, "margin at {}", s.t);
        }
    }
    assert!(p.max_joint_ratio[0] <= 1.0 + 1e-6 && p.max_joint_ratio[1] <= 1.0 + 1e-6);
    // planned grasp ends at the goal, and the model driven by the hand agrees
    let last = p.samples.last().unwrap();
    assert!((last.r_b - req.r_goal).norm() < 1e-12);
    assert!(
        p.forward.error_mm < 0.1 && p.forward.error_deg < 0.1,
        "{:?}",
        p.forward
    );
    // the world at ±5 % μ misses by millimetres or degrees
    let minus = p.sensitivity.mu_minus.as_ref().unwrap();
    let plus = p.sensitivity.mu_plus.as_ref().unwrap();
    assert!(
        minus.error_mm.max(minus.error_deg) > 1.0 && plus.error_mm.max(plus.error_deg) > 1.0,
        "{minus:?} {plus:?}"
    );
    p
}

#[test]
fn section_ix_a_plans_within_limits_and_passes_its_forward_check() {
    for (init, goal) in [REPOS, TRANSLATION, MIXED] {
        checked_plan(&request(init, goal, 0.16));
    }
    checked_plan(&request(ROTATION.0, ROTATION.1, ROTATION_MU));
}

#[test]
fn planning_is_deterministic() {
    let req = request(TRANSLATION.0, TRANSLATION.1, 0.16);
    let a = plan(&req).unwrap();
    let b = plan(&req).unwrap();
    assert_eq!(a.vars.to_vec(), b.vars.to_vec());
    assert_eq!(a.iterations, b.iterations);
    // the difference quotients and the sensitivity's forward checks run in parallel; one
    // thread gives the very same plan and sensitivity
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = one.install(|| plan(&req).unwrap());
    assert_eq!(a.vars.to_vec(), c.vars.to_vec());
    assert_eq!(a.evaluations, c.evaluations);
    assert_eq!(a.sensitivity, c.sensitivity);
}

#[test]
fn a_warm_start_plans_a_neighbour_in_fewer_iterations_and_falls_back_when_it_fails() {
    let req = request(REPOS.0, REPOS.1, 0.16);
    let base = checked_plan(&req);
    let warm = base.warm_start();
    let total = |p: &Plan| p.vars.t1 + p.vars.t2 + p.vars.t3;
    // from its own solution the search starts at a local optimum and stays there (measured:
    // 5 + 6 iterations against 61 + 6 cold)
    let again = checked(&req, plan_warm(&req, &warm).unwrap());
    assert_eq!(again.starts, 1);
    assert!(
        again.iterations * 2 < base.iterations,
        "{}",
        again.iterations
    );
    assert!((total(&again) - total(&base)).abs() < 1e-3 * total(&base));
    // a neighbour 2.8 mm and 2° away reaches the cold plan's T_total (measured: 0.3500 s
    // both, 15 + 3 iterations against 77 + 3)
    let near = request([-0.013, -0.020, 166.0], REPOS.1, 0.16);
    let cold = checked_plan(&near);
    let from = checked(&near, plan_warm(&near, &warm).unwrap());
    assert_eq!(from.starts, 1);
    assert!(from.iterations * 2 < cold.iterations);
    assert!((total(&from) - total(&cold)).abs() < 1e-3 * total(&cold));
    // at μ = 0.2 the search from μ = 0.16's plan fails, and the cold starts find the cold
    // plan itself, one start later
    let high = request(REPOS.0, REPOS.1, 0.2);
    let cold = checked_plan(&high);
    let fell_back = checked(&high, plan_warm(&high, &warm).unwrap());
    assert_eq!(fell_back.starts, cold.starts + 1);
    assert_eq!(fell_back.vars.to_vec(), cold.vars.to_vec());
}

#[test]
fn a_plan_whose_refinement_broke_down_after_a_feasible_point_reports_it_stalled() {
    // a 5 mm move of the survey (its case 36): the refinement finds a feasible point, then
    // stops improving and ends by the stall test; the answer is that feasible point
    // (measured: 44 + 78 iterations, T 0.152 s), labelled `stalled`, not `infeasible`
    let p = plan(&request(
        [0.0146, 0.0182, 175.9],
        [0.0186, 0.0212, 175.5],
        0.16,
    ))
    .unwrap();
    assert_eq!(p.status, SqpStatus::Stalled);
    assert!(p.max_joint_ratio.iter().all(|&r| r <= 1.0 + 1e-6));
    assert!(p.forward.error_mm < 0.1 && p.forward.error_deg < 0.1);
}

#[test]
fn the_coarse_to_fine_search_keeps_every_check_at_full_density() {
    // Both searches end at local optima, not necessarily the same: measured T_total coarse vs
    // full 0.393 vs 0.452 s (§IX-A), 0.245 vs 0.212 s (translation), 1.196 vs 1.248 s (mixed;
    // measured without the stall stop).
    for (init, goal) in [REPOS, TRANSLATION] {
        let req = request(init, goal, 0.16);
        let fast = checked_plan(&req);
        assert!(fast.refine_iterations > 0);
        // a coarse end point the full sampling finds violated is refined further, not lost
        let mut unrefined = req.clone();
        unrefined.options.coarse = Some(CoarseSearch {
            refine_iterations: 0,
            ..CoarseSearch::default()
        });
        assert!(checked_plan(&unrefined).refine_iterations > 0);
        let mut full = req.clone();
        full.options.coarse = None;
        assert_eq!(checked_plan(&full).refine_iterations, 0);
    }
}

#[test]
fn unreachable_goals_are_errors_naming_the_constraint() {
    // beyond γ_max (eq. 38)
    let e = plan(&request([0.0, 0.0, 180.0], [0.04, 0.0, 180.0], 0.16)).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("goal") && msg.contains("gamma_max"), "{msg}");
    // the paper's measured μ = 0.34: the arm cannot decelerate past the friction in time
    match plan(&request(REPOS.0, REPOS.1, 0.34)) {
        Err(Error::Infeasible { binding, violation }) => {
            assert!(violation > 0.01, "{violation}");
            assert!(
                binding.contains("WAM joint")
                    || binding.contains("utilization")
                    || binding.contains("reach"),
                "{binding}"
            );
        }
        other => panic!("expected infeasible, got {:?}", other.map(|p| p.vars)),
    }
    // a pure 20° rotation at μ = 0.16: the plate spins against the full torsional friction
    // (~42 rad/s²) and the hand, turning about the pad, swings the wrist; WAM joint 6 runs out
    // of range or acceleration (the μ = 0.08 case above plans)
    match plan(&request(ROTATION.0, ROTATION.1, 0.16)) {
        Err(Error::Infeasible { binding, .. }) => {
            assert!(binding.contains("WAM joint 6"), "{binding}")
        }
        other => panic!("expected infeasible, got {:?}", other.map(|p| p.vars)),
    }
    // μ = 1.5 and 5: the starts are sized from the friction but their slides are shortened
    // so the sticking phases stay within reach, and a failed start reports its least
    // violating iterate; so the verdict is the violation of a motion the arm could make
    // (measured 6-34 times Table I's accelerations with clarabel solving the SQP's QPs),
    // growing with μ.
    // Starts beginning up to 1.5 m from the base would give verdicts of 10⁸-10¹¹, and a
    // search that breaks down everywhere "planner failed: no initial guess could be
    // evaluated".
    for (init, goal) in [REPOS, ROTATION] {
        let verdict = |mu: f64| match plan(&request(init, goal, mu)) {
            Err(Error::Infeasible { binding, violation }) => {
                assert!(binding.contains("WAM joint"), "{binding}");
                violation
            }
            other => panic!("expected infeasible, got {:?}", other.map(|p| p.vars)),
        };
        let (v15, v5) = (verdict(1.5), verdict(5.0));
        assert!(1.0 < v15 && v15 < v5 && v5 < 1e3, "{init:?}: {v15}, {v5}");
    }
    // beyond the friction coefficients the model accepts
    let e = plan(&request(ROTATION.0, ROTATION.1, 100.0)).unwrap_err();
    assert!(
        e.to_string().contains("mu") && e.to_string().contains("10]"),
        "{e}"
    );
    // 180° to −180° is a full turn of the relative path, not the same grasp (planned, it
    // ends at a violation of 10⁹)
    let e = plan(&request([0.0, 0.0, 180.0], [0.0, 0.0, -170.0], 0.16)).unwrap_err();
    assert!(
        e.to_string().contains("goal") && e.to_string().contains("190.0 deg"),
        "{e}"
    );
    // no regrasp to make
    assert!(plan(&request([0.01, 0.0, 180.0], [0.01, 0.0, 180.0], 0.16)).is_err());
}

#[test]
fn a_plan_that_fails_its_forward_check_is_not_returned() {
    // every start's plan misses the goal by some 1e-5 mm in the forward model: with a
    // tolerance of 1e-12 each is rejected, all starts are tried, and the verdict is the
    // forward check's closest miss, so more starts never report a worse one
    let verdict = |max_starts: usize| {
        let mut req = request(TRANSLATION.0, TRANSLATION.1, 0.16);
        req.options.forward_tolerance_mm = 1e-12;
        req.options.forward_tolerance_deg = 1e-12;
        req.options.max_starts = max_starts;
        match plan(&req) {
            Err(Error::ForwardCheckFailed {
                error_mm,
                error_deg,
                limit_mm,
                ..
            }) => {
                assert!(error_mm > 0.0 && limit_mm == 1e-12);
                error_mm.max(error_deg)
            }
            other => panic!("expected the forward check to reject the plan: {other:?}"),
        }
    };
    let (one, all) = (verdict(1), verdict(PlannerOptions::default().max_starts));
    assert!(
        all <= one,
        "closest miss of all starts {all} > the first start's {one}"
    );
}

#[test]
fn an_execution_that_re_sticks_mid_slide_integrates_and_is_continuous_in_mu() {
    // The §IX-A plan at μ = 0.2 executed at μ + 5 %: the slide stops early, the grasp sticks,
    // and it slips again inside the slide where the sticking wrench leaves the limit surface
    // smoothly. That onset integrates (not "slip cannot start or stop"), so the plan has a
    // μ + 5 % sensitivity.
    use slidegrasp::dynamics::{ContactMode, HandTrajectory, IntegratorOptions, simulate};
    use slidegrasp::pinch::PinchGrasp;
    use slidegrasp::planning::{DesignVars, SlideProfile, Trajectory};
    let req = request(REPOS.0, REPOS.1, 0.2);
    assert!(plan(&req).unwrap().sensitivity.mu_plus.is_ok());
    // that plan's design variables when clarabel solved the SQP's QPs (another QP solver
    // may land the planner elsewhere, where μ + 5 % does not re-stick), so the integrator
    // is tested on this hand motion whatever solves them
    const VARS: [f64; 15] = [
        0.8329043324313162,
        0.21253119177675242,
        1.207659749728576,
        0.876028285040738,
        0.19592624628675767,
        1.2175067641713395,
        0.9953011583927075,
        -0.41607294045338533,
        -0.27371983774761666,
        0.08070267532382701,
        0.19214729834536212,
        0.6831594496569819,
        0.5157818905314302,
        1.4368873601294352,
        0.1650203610202108,
    ];
    let model = PinchGrasp::new(req.params).unwrap();
    let slide_intervals = PlannerOptions::default().slide_intervals;
    let profile = SlideProfile::new(&model, &req.r_init, &req.r_goal, slide_intervals).unwrap();
    let traj = Trajectory::new(
        &profile,
        &req.r_init,
        &req.r_goal,
        DesignVars::from_slice(&VARS),
    );
    let knots = traj.knots();
    let opts = IntegratorOptions {
        step: 5e-4,
        sample_interval: 0.01,
    };
    let finals = [1.04, 1.05, 1.06].map(|f| {
        let model = PinchGrasp::new(PinchParams {
            mu: 0.2 * f,
            ..req.params
        })
        .unwrap();
        let sim = simulate(&model, &traj, &req.r_init, &opts).unwrap();
        if f == 1.05 {
            // a re-stick and a new onset, both inside the slide (T₁, T₁ + T₂)
            let inside = |m| {
                sim.events
                    .iter()
                    .any(|e| e.mode == m && e.t > knots[1] && e.t < knots[2])
            };
            assert!(
                inside(ContactMode::Stick) && inside(ContactMode::Slip),
                "{:?}",
                sim.events
            );
        }
        sim.final_r_b
    });
    // the final grasp moves smoothly with μ through it: the midpoint's deviation from the
    // chord is second order
    let chord = finals[2] - finals[0];
    let bend = finals[1] - (finals[0] + finals[2]) * 0.5;
    assert!(bend.norm() <= 0.1 * chord.norm(), "{finals:?}");
}

/// Survey trial 0's regrasp (seed 23): at μ 0.16 and the guard's lower μ, its plans exceeded
/// joint 1's 12 rad/s² between the SQP's constraint samples, on the 500 Hz output grid.
const SURVEY_0: ([f64; 3], [f64; 3]) = (
    [
        -0.006_906_101_367_595_036,
        0.014_777_083_500_966_882,
        173.829_312_103_491_73,
    ],
    [
        -0.024_717_045_353_228_76,
        0.019_291_119_234_025_482,
        176.870_683_326_388_64,
    ],
);

#[test]
fn plans_keep_table_i_on_the_output_grid_between_the_constraint_samples() {
    // few constraint samples leave long gaps for the output grid to fall into
    let sparse = |(init, goal): ([f64; 3], [f64; 3]), mu: f64| PlanRequest {
        options: PlannerOptions {
            samples_per_phase: 8,
            coarse: None,
            ..PlannerOptions::default()
        },
        ..request(init, goal, mu)
    };
    for req in [
        request(SURVEY_0.0, SURVEY_0.1, 0.16),
        request(SURVEY_0.0, SURVEY_0.1, 0.1408),
        sparse(REPOS, 0.16),
        sparse(MIXED, 0.16),
    ] {
        match plan(&req) {
            Ok(p) => {
                // the testbed's check of a reference: every sample within Table I (to 10⁻⁶)
                JointReference::from_plan(&p)
                    .check_motion(&req.arm)
                    .unwrap();
                assert!(p.max_joint_ratio.iter().all(|&r| r <= 1.0 + 1e-6));
                assert_eq!(p.request, req, "the plan keeps the request as asked");
            }
            Err(e) => assert!(matches!(e, Error::Infeasible { .. }), "{e}"),
        }
    }
}

#[test]
fn the_mu_sensitivity_is_one_sided_where_the_model_loses_the_plate_on_one_side() {
    // a goal 0.3 mm inside γ_max: at μ(1 − δ) the plate overshoots out of the pinch, so the
    // slope comes from μ(1 + δ) against the planning μ's own forward check
    let near = request(
        [0.006494, 0.016570, 169.6456],
        [0.005821, 0.032779, 167.7806],
        0.16,
    );
    let p = plan(&near).unwrap();
    let s = &p.sensitivity;
    assert!(s.mu_minus.is_err(), "{:?}", s.mu_minus);
    let plus = s.mu_plus.as_ref().unwrap().final_r_b;
    let d = s.d_r_final_d_mu.unwrap();
    for i in 0..3 {
        let one_sided = (plus[i] - p.forward.final_r_b[i]) / (s.delta * near.params.mu);
        assert_eq!(d[i], one_sided);
    }
    // where both sides run, the one-sided slope agrees with the central one to first order
    let p = plan(&request(REPOS.0, REPOS.1, 0.16)).unwrap();
    let s = &p.sensitivity;
    let central = s.d_r_final_d_mu.unwrap();
    let plus = s.mu_plus.as_ref().unwrap().final_r_b;
    let one_sided: Vec<f64> = (0..3)
        .map(|i| (plus[i] - p.forward.final_r_b[i]) / (s.delta * 0.16))
        .collect();
    let xy = |v: &[f64]| v[0].hypot(v[1]);
    let rel = ((one_sided[0] - central[0]).hypot(one_sided[1] - central[1])) / xy(&central);
    eprintln!("one-sided against central, relative: {rel:.3}; {one_sided:?} against {central:?}");
    assert!(rel < 0.2, "{rel}");
}
