//! The slip estimator inverts the forward model: driven by a plan's hand motion in a model
//! world at μ = 0.15, it recovers 0.15 from the observed final grasp, starting from 0.16.
use nalgebra::Vector3;
use slidegrasp::arm::{ArmConfig, Planar3R};
use slidegrasp::dynamics::{IntegratorOptions, SampledHand, simulate};
use slidegrasp::pinch::{PinchGrasp, PinchParams};
use slidegrasp::planning::{PlanRequest, PlannerOptions, plan};
use slidegrasp::scenario::estimate_mu;

#[test]
fn the_slip_fit_recovers_the_model_worlds_mu() {
    let req = PlanRequest {
        r_init: Vector3::new(-0.011, -0.022, 164f64.to_radians()),
        r_goal: Vector3::new(0.0, 0.0, 180f64.to_radians()),
        params: PinchParams::default(),
        arm: ArmConfig::default(),
        options: PlannerOptions::default(),
    };
    assert_eq!(req.params.mu, 0.16);
    let p = plan(&req).unwrap();
    // the executed hand motion: the plan's 500 Hz joint samples through the arm's forward map
    let arm = Planar3R::new(req.arm.clone()).unwrap();
    let hand = SampledHand::new(
        p.samples.iter().map(|s| s.t).collect(),
        p.samples
            .iter()
            .map(|s| arm.hand_state(&s.joints))
            .collect(),
    )
    .unwrap();
    let world = PinchGrasp::new(PinchParams {
        mu: 0.15,
        ..req.params
    })
    .unwrap();
    let opts = IntegratorOptions {
        step: 5e-4,
        sample_interval: 1.0,
    };
    let r_obs = simulate(&world, &hand, &req.r_init, &opts)
        .unwrap()
        .final_r_b;
    // the miss is millimetres: there is something to fit
    assert!(1e3 * (r_obs.xy() - req.r_goal.xy()).norm() > 5.0);
    let e = estimate_mu(
        &req.params,
        &hand,
        &p.trajectory(),
        &req.r_init,
        &r_obs,
        &req.r_goal,
        0.16,
    )
    .unwrap();
    assert!(e.trusted && e.lower_bound.is_none(), "{e:?}");
    assert!((e.fit - 0.15).abs() < 1e-4, "{e:?}");
    assert_eq!(e.mu, e.fit);
    assert!(e.residual[0] < 0.02 && e.residual[1] < 0.02, "{e:?}");
    // nine scan points, a few Gauss-Newton steps, the miss at the previous μ
    assert!(e.evaluations <= 20, "{e:?}");
}
