//! The slip estimator inverts the forward model: driven by a plan's hand motion in a model
//! world at μ = 0.15, it recovers 0.15 from the observed final grasp, starting from 0.16; a
//! miss no μ can explain leaves μ as it was; and the normal force is not identifiable beside
//! μ: it moves the final grasp the same way. The contact fit (μ and the torsional constant c)
//! recovers both from a model world whose pads resist turning more than the plan's.
use nalgebra::Vector3;
use slidegrasp::arm::Planar3R;
use slidegrasp::dynamics::{IntegratorOptions, SampledHand, simulate};
use slidegrasp::pinch::{PinchGrasp, PinchParams};
use slidegrasp::planning::{Plan, PlanRequest, plan};
use slidegrasp::scenario::{MuEstimate, estimate_contact, estimate_mu};

/// The plan and its hand motion as executed: the 500 Hz joint samples through the arm's
/// forward map.
fn planned_hand(req: &PlanRequest) -> (Plan, SampledHand) {
    let p = plan(req).unwrap();
    let arm = Planar3R::new(req.arm.clone()).unwrap();
    let hand = SampledHand::new(
        p.samples.iter().map(|s| s.t).collect(),
        p.samples
            .iter()
            .map(|s| arm.hand_state(&s.joints))
            .collect(),
    )
    .unwrap();
    (p, hand)
}

/// The final grasp a model world with `world` reaches from the request's initial grasp when
/// driven by `hand` (the estimator's integration settings).
fn observed_in(world: PinchParams, hand: &SampledHand, req: &PlanRequest) -> Vector3<f64> {
    let model = PinchGrasp::new(world).unwrap();
    let opts = IntegratorOptions {
        step: 5e-4,
        sample_interval: 1.0,
    };
    simulate(&model, hand, &req.r_init, &opts)
        .unwrap()
        .final_r_b
}

/// The slip fit of an observed final grasp `r_obs` after `p` was executed as `hand`, planned
/// with μ = 0.16.
fn fit_from_016(
    req: &PlanRequest,
    p: &Plan,
    hand: &SampledHand,
    r_obs: &Vector3<f64>,
) -> MuEstimate {
    estimate_mu(
        &req.params,
        hand,
        &p.trajectory(),
        &req.r_init,
        r_obs,
        &req.r_goal,
        0.16,
    )
    .unwrap()
}

#[test]
fn the_slip_fit_recovers_the_model_worlds_mu() {
    let req = PlanRequest::section_ix_a();
    assert_eq!(req.params.mu, 0.16);
    let (p, hand) = planned_hand(&req);
    let r_obs = observed_in(
        PinchParams {
            mu: 0.15,
            ..req.params
        },
        &hand,
        &req,
    );
    // the miss is millimetres: there is something to fit
    assert!(1e3 * (r_obs.xy() - req.r_goal.xy()).norm() > 5.0);
    let e = fit_from_016(&req, &p, &hand, &r_obs);
    assert!(e.trusted && e.lower_bound.is_none(), "{e:?}");
    assert!((e.fit - 0.15).abs() < 1e-4, "{e:?}");
    assert_eq!(e.mu, e.fit);
    assert!(e.residual[0] < 0.02 && e.residual[1] < 0.02, "{e:?}");
    // nine scan points, a few Gauss-Newton steps, the miss at the previous μ
    assert!(e.evaluations <= 20, "{e:?}");
}

#[test]
fn a_miss_no_mu_explains_is_not_trusted_and_mu_is_kept() {
    // An observed final grasp 5 mm / 2° off the plan, at right angles (in mm and degrees) to
    // the line a change of μ moves it along: the best 1-D fit explains almost none of it, as
    // with MuJoCo's torsional mismatch on a mixed slide (a trusted fit of 0.199 in a 0.17
    // world once threw the plate out of the pinch). The estimate keeps 0.16. (The same 5 mm
    // along the line is fitted, μ = 0.1635, and trusted.)
    let req = PlanRequest::section_ix_a();
    let (p, hand) = planned_hand(&req);
    let d = p.sensitivity.d_r_final_d_mu.unwrap();
    // the line of μ in (mm, mm, deg), and offsets at right angles to it
    let line = Vector3::new(1e3 * d[0], 1e3 * d[1], d[2].to_degrees()).normalize();
    let across = Vector3::new(-line.y, line.x, 0.0).normalize();
    let off = across * 5.0 + line.cross(&across).normalize() * 2.0;
    let r_obs = Vector3::new(
        req.r_goal.x + 1e-3 * off.x,
        req.r_goal.y + 1e-3 * off.y,
        req.r_goal.z + off.z.to_radians(),
    );
    let e = fit_from_016(&req, &p, &hand, &r_obs);
    assert!(!e.trusted, "{e:?}");
    assert_eq!(e.mu, 0.16);
    assert!(
        e.residual[0].hypot(e.residual[1]) > 0.5 * off.norm(),
        "{e:?}"
    );
}

#[test]
fn the_normal_force_moves_the_final_grasp_along_the_same_line_as_mu() {
    // Sliding friction is μ times the pad pressures, so ±5 % of the spring force (both normal
    // forces) and ±5 % of μ move the final grasp along one line (measured cos 0.99999, the
    // spring's effect 0.90 of μ's: the plate's weight does not scale). One observed final
    // grasp fixes their product, not each: the estimator fits μ at the nominal normal force.
    let p = plan(&PlanRequest::section_ix_a()).unwrap();
    let s = &p.sensitivity;
    let span = |a: &[f64; 3], b: &[f64; 3]| {
        Vector3::new(
            1e3 * (b[0] - a[0]),
            1e3 * (b[1] - a[1]),
            (b[2] - a[2]).to_degrees(),
        )
    };
    let mu = span(
        &s.mu_minus.as_ref().unwrap().final_r_b,
        &s.mu_plus.as_ref().unwrap().final_r_b,
    );
    let normal = span(
        &s.normal_minus.as_ref().unwrap().final_r_b,
        &s.normal_plus.as_ref().unwrap().final_r_b,
    );
    let cos = mu.dot(&normal) / (mu.norm() * normal.norm());
    assert!(cos > 0.999, "cos = {cos}");
    let ratio = normal.norm() / mu.norm();
    assert!(ratio > 0.8 && ratio < 1.0, "{ratio}");
}

#[test]
fn the_contact_fit_recovers_the_model_worlds_mu_and_torsion() {
    // §IX-A turns the plate by 16°, so its slide measures the pads' torsion: a model world at
    // μ 0.15 with c 0.70 instead of the plan's 0.63
    let req = PlanRequest::section_ix_a();
    let (p, hand) = planned_hand(&req);
    let r_obs = observed_in(
        PinchParams {
            mu: 0.15,
            c: 0.70,
            ..req.params
        },
        &hand,
        &req,
    );
    let fit = |c_sigma: f64| {
        estimate_contact(
            &req.params,
            &hand,
            &p.trajectory(),
            &req.r_init,
            &r_obs,
            &req.r_goal,
            0.16,
            Some(c_sigma),
        )
        .unwrap()
    };
    // μ alone leaves a residual the contact fit removes
    let mu_only = fit_from_016(&req, &p, &hand, &r_obs);
    let wide = fit(1.0);
    assert!(wide.trusted, "{wide:?}");
    let c = wide.c.unwrap();
    assert!((c / 0.70 - 1.0).abs() < 0.02, "{wide:?}");
    assert!((wide.mu / 0.15 - 1.0).abs() < 0.01, "{wide:?}");
    let norm = |r: [f64; 2]| r[0].hypot(r[1]);
    assert!(
        norm(wide.residual) < 0.1 * norm(mu_only.residual),
        "{wide:?} against {mu_only:?}"
    );
    // the default prior (c within 10 % of the plan's) pulls c part of the way back, not past
    let prior = fit(0.1).c.unwrap();
    eprintln!(
        "contact fit: mu {:.4} c {c:.4} (sigma 1), c {prior:.4} (sigma 0.1); residual {:?} against mu alone {:?}",
        wide.mu, wide.residual, mu_only.residual
    );
    assert!(prior > 0.645 && prior < c, "{prior} against {c}");
}
