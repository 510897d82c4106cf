//! The loop survey, the guard against grasp loss, best-effort goals and the nearest feasible
//! goal (issue 23).
mod common;

use nalgebra::Vector3;
use slidegrasp::pinch::PinchParams;
use slidegrasp::planning::{PlanRequest, excursion, nearest_feasible_goal, plan};
use slidegrasp::scenario::{Scenario, run, survey_trial};

fn refused(text: &str, key: &str) {
    match Scenario::from_toml(text, "t") {
        Err(slidegrasp::error::Error::InvalidInput { field, .. }) => assert_eq!(field, key),
        other => panic!("{key}: expected a refusal, got {other:?}"),
    }
}

#[test]
fn new_keys_are_validated() {
    let grasp = "[grasp]\ninitial = [0.0, 0.0, 170.0]\ngoal = [0.0, 0.0, 180.0]\n";
    refused(
        &format!("{grasp}[friction]\nuncertainty = 0.6\n"),
        "friction.uncertainty",
    );
    refused(
        &format!("{grasp}[friction]\nuncertainty = -0.1\n"),
        "friction.uncertainty",
    );
    refused("[survey]\nmove_mm = [5.0, 3.0]\n", "survey.move_mm");
    refused("[survey]\ntrials = 0\n", "survey.trials");
    refused("[survey]\nmu_true_spread = 0.95\n", "survey.mu_true_spread");
    refused("[survey]\nmove_deg = 200.0\n", "survey.move_deg");
    // unknown keys and wrong types name the file's line through toml's report
    refused("[survey]\nmoves = 3\n", "scenario");
    refused(
        &format!("{grasp}[friction]\nfirst_shot = \"high\"\n"),
        "scenario",
    );
    refused(&format!("{grasp}[loop]\nbest_effort = 1\n"), "scenario");
    // no [grasp] without a [survey]
    refused("[friction]\nmu_plan = 0.16\n", "grasp");
    let (code, _, err) = common::run_cli(&["batch", "/dev/null"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn survey_draws_are_seeded_and_within_their_ranges() {
    let text = std::fs::read_to_string("scenarios/survey.toml").unwrap();
    let s = Scenario::from_toml(&text, "survey").unwrap();
    let v = s.survey.expect("a survey");
    assert!(v.trials >= 200);
    let gmax = s.pinch.gamma_max();
    for i in 0..200 {
        let t = survey_trial(&s, &v, i).unwrap();
        assert_eq!(t, survey_trial(&s, &v, i).unwrap(), "trial {i} is seeded");
        let (x, y, th) = (
            1e3 * t.initial.x,
            1e3 * t.initial.y,
            t.initial.z.to_degrees(),
        );
        assert!(
            (-12.0..=12.0).contains(&x) && (-18.0..=18.0).contains(&y),
            "{x} {y}"
        );
        assert!((168.0..=192.0).contains(&th), "{th}");
        let d = t.goal - t.initial;
        let len = 1e3 * d.xy().norm();
        assert!((3.0 - 1e-9..=20.0 + 1e-9).contains(&len), "move {len} mm");
        assert!(d.z.to_degrees().abs() <= 10.0 + 1e-9);
        assert!(t.goal.xy().norm() <= gmax && t.initial.xy().norm() <= gmax);
        let r = t.mu_true / s.mu_plan - 1.0;
        assert!(r.abs() <= 0.12 + 1e-12, "mu_true {}", t.mu_true);
    }
}

/// A regrasp whose exact plan (joint 6 leaves its ±1.6 rad range) does not exist: the
/// nearest goal on the way plans, is short of the goal and on the straight path.
#[test]
fn nearest_feasible_goal_lies_on_the_way_and_plans() {
    let req = PlanRequest {
        r_init: Vector3::new(-0.0022, -0.0107, 183.5739f64.to_radians()),
        r_goal: Vector3::new(0.0091, -0.0079, 175.2803f64.to_radians()),
        ..PlanRequest::section_ix_a()
    };
    let exact = plan(&req);
    assert!(
        exact.is_err(),
        "the exact goal plans: {:?}",
        exact.map(|p| p.vars)
    );
    let n = nearest_feasible_goal(&req, 5)
        .unwrap()
        .expect("a nearer goal plans");
    assert!(n.fraction > 0.0 && n.fraction < 1.0);
    let on_path = req.r_init + n.fraction * (req.r_goal - req.r_init);
    assert!((on_path - n.goal).norm() < 1e-12);
    assert_eq!(n.plan.request.r_goal, n.goal);
    assert!(n.plan.forward.error_mm < 0.5);
    let d = req.r_goal - n.goal;
    assert!((n.shortfall[0] - 1e3 * d.xy().norm()).abs() < 1e-9);
}

/// On a regrasp towards γ_max the plan at μ 0.16 throws the plate out in the model at
/// μ(1 − 0.12): the loop plans its first shot at a lower μ, and that shot keeps the plate
/// in the pinch in the model at μ(1 − 0.12) and in MuJoCo at μ 6 % below the plan's.
#[test]
fn the_guard_keeps_the_first_shot_in_the_pinch() {
    let text = "[grasp]\ninitial = [0.0108, -0.0003, 168.6025]\ngoal = [0.026, 0.0055, 159.3087]\n\
                [friction]\nmu_plan = 0.16\nmu_true = 0.1504\n[loop]\nmax_iterations = 1\n";
    let s = Scenario::from_toml(text, "guard").unwrap();
    let unguarded = plan(&s.plan_request(s.initial, 0.16)).unwrap();
    let low = 0.16 * 0.88;
    let out = excursion(&unguarded, low);
    assert!(
        out.as_ref()
            .map_or(true, |e| e.gamma_peak > 0.9 * s.pinch.gamma_max()),
        "{out:?}"
    );
    let r = run(&s, &mut ()).unwrap();
    let it = &r.iterations[0];
    let g = it.guard.as_ref().expect("checked");
    assert!(
        g.replanned && it.mu_plan < 0.16 && it.mu_plan >= low - 1e-12,
        "{g:?}"
    );
    let gmax = PinchParams::default().gamma_max();
    let end = Vector3::from(it.simulated_final);
    assert!(end.xy().norm() < gmax, "{end:?}");
    // it undershoots: the plate stops short of the goal on its way there
    let planned = Vector3::from(it.planned_final);
    let start = Vector3::from(it.initial);
    assert!((end.xy() - start.xy()).norm() < (planned.xy() - start.xy()).norm());
}

#[test]
fn plan_json_names_the_nearest_feasible_goal() {
    let (code, out, err) = common::run_cli(&[
        "plan",
        "--init=-0.0022,-0.0107,183.5739",
        "--goal=0.0091,-0.0079,175.2803",
        "--json",
    ]);
    assert_eq!(code, 1, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["status"], "infeasible");
    let n = &j["nearest_goal"];
    let f = n["fraction"].as_f64().expect("a nearest goal");
    assert!(f > 0.0 && f < 1.0, "{n}");
    assert!(n["shortfall_mm"].as_f64().unwrap() > 0.0);
    assert_eq!(n["goal"].as_array().unwrap().len(), 3);
}
