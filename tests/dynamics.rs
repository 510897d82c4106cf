//! §VI: contact slip is T(θ)ṙᴮ, forward(inverse(x)) = x, friction only dissipates, slip
//! onsets obey maximum dissipation, and the stick/slip integrator reproduces §III exactly.
mod common;

use common::Rng;
use nalgebra::{Vector2, Vector3};
use slidegrasp::dynamics::{
    ContactMode, GraspModel, HandState, IntegratorOptions, ObjectState, PiecewiseConstantAccel,
    RelativeMotion, T, forward_sliding, inverse_sliding, relative_twist, simulate, stuck_object,
};
use slidegrasp::friction::wrench_map;
use slidegrasp::one_dof::{OneDofProblem, execute, plan};
use slidegrasp::pinch::{PinchGrasp, PinchParams};

fn pinch(mu: f64) -> PinchGrasp {
    PinchGrasp::new(PinchParams {
        mu,
        ..PinchParams::default()
    })
    .unwrap()
}

/// A random object state and a body-frame relative motion with the pads inside γ_max.
fn random_case(rng: &mut Rng) -> (ObjectState, RelativeMotion, f64) {
    let object = ObjectState {
        q: Vector3::new(
            rng.uniform(-0.5, 0.5),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-3.0, 3.0),
        ),
        qd: rng.vec3([0.5, 0.5, 3.0]),
    };
    let rel = RelativeMotion {
        r: Vector3::new(
            rng.uniform(-0.02, 0.02),
            rng.uniform(-0.02, 0.02),
            rng.uniform(-3.0, 3.0),
        ),
        rd: rng.vec3([0.2, 0.2, 2.0]),
        rdd: rng.vec3([3.0, 3.0, 30.0]),
    };
    (object, rel, rng.uniform(-20.0, 20.0))
}

#[test]
fn contact_slip_velocity_is_t_theta_r_b_dot() {
    let mut rng = Rng::new(21);
    for _ in 0..200 {
        let (object, rel, alpha) = random_case(&mut rng);
        let w = rel.to_world(object.q.z, object.qd.z, alpha);
        let q_f = object.q + w.r;
        let qd_f = object.qd + w.rd;
        let (r_f, nu) = relative_twist(&object, &q_f, &qd_f);
        // vᵢ = q̇_f − Gᵀ q̇_o (eq. 14) at the contact centre
        let v = qd_f - wrench_map(&r_f).transpose() * object.qd;
        assert!((v - T(object.q.z) * rel.rd).norm() < 1e-12, "eq. 14 vs 19");
        assert!((wrench_map(&r_f).transpose() * nu - v).norm() < 1e-12);
        // to_body inverts to_world (eq. 18-20)
        let back = w.to_body(object.q.z, object.qd.z, alpha);
        assert!(
            (back.r - rel.r).norm() + (back.rd - rel.rd).norm() + (back.rdd - rel.rdd).norm()
                < 1e-10
        );
    }
}

#[test]
fn forward_of_inverse_is_identity_while_sliding_and_at_onset() {
    let model = pinch(0.16);
    let mut rng = Rng::new(22);
    for i in 0..200 {
        let (object, mut rel, _) = random_case(&mut rng);
        if i % 4 == 0 {
            rel.rd = Vector3::zeros(); // slip onset: zero relative velocity
        }
        // inverse needs the object's angular acceleration only through eq. 20, which it
        // computes itself; the hand state follows from the relative motion.
        let w0 = rel.to_world(object.q.z, object.qd.z, 0.0);
        let q_f = object.q + w0.r;
        let qd_f = object.qd + w0.rd;
        let qdd_f = inverse_sliding(&model, &object, &q_f, &qd_f, &rel.rdd).unwrap();
        let hand = HandState {
            q: q_f,
            qd: qd_f,
            qdd: qdd_f,
        };
        let fwd = forward_sliding(&model, &object, &hand).unwrap();
        assert!(fwd.sliding);
        let err = (fwd.relative.rdd - rel.rdd).norm() / rel.rdd.norm();
        assert!(err < 1e-8, "case {i}: relative error {err:.2e}");
        // Friction only dissipates: power of friction on the object relative to the hand.
        let (_, nu) = relative_twist(&object, &q_f, &qd_f);
        if i % 4 != 0 {
            assert!(-fwd.friction.dot(&nu) < 0.0);
        }
    }
}

#[test]
fn slip_onset_is_the_maximum_dissipation_projection() {
    let model = pinch(0.16);
    let m = model.mass_matrix();
    let mut rng = Rng::new(23);
    let mut onsets = 0;
    for _ in 0..100 {
        let r_f = Vector2::new(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02));
        let gls = model.limit_surface(&r_f, 0.0).unwrap();
        let w = rng.vec3([2.0, 2.0, 0.05]);
        let s = gls.utilization(&w).unwrap().s;
        match gls.slip_onset(&m, &w).unwrap() {
            None => assert!(s <= 1.0),
            Some(delta) => {
                onsets += 1;
                assert!(s > 1.0);
                let f = w - m * delta;
                // f on the GLS with outward normal Δ: s(f) = 1 and Δᵀf = h(Δ)
                assert!((gls.utilization(&f).unwrap().s - 1.0).abs() < 1e-7);
                assert!((delta.dot(&f) - gls.support(&delta)).abs() < 1e-9 * gls.support(&delta));
                // and it is the closest point in the M⁻¹ metric: no other boundary point is nearer
                let d0 = (w - f).dot(&(m.try_inverse().unwrap() * (w - f)));
                for _ in 0..30 {
                    let g = gls.sliding_wrench(&rng.vec3([1.0, 1.0, 30.0]));
                    let d = (w - g).dot(&(m.try_inverse().unwrap() * (w - g)));
                    assert!(d >= d0 * (1.0 - 1e-9));
                }
            }
        }
    }
    assert!(onsets > 20, "the sample must exercise slip: {onsets}");
}

/// The 1-DOF plan of §III on the pinch, pads sliding along x through the CM.
fn one_dof_on_the_pinch(mu_plan: f64, mu_true: f64) {
    let p = PinchParams::default();
    let a_o = mu_plan * (p.f_n1().abs() + p.f_n2()) / p.m;
    let problem = OneDofProblem {
        a_f: 1.8 * a_o,
        a_o,
        a: 0.4 * a_o,
        d_goal: 0.02,
    };
    let pl = plan(&problem).unwrap();
    let a_o_true = mu_true * (p.f_n1().abs() + p.f_n2()) / p.m;
    let exact = execute(&pl, a_o_true).unwrap();
    let mut pieces: Vec<(f64, Vector3<f64>)> = pl
        .finger_pieces()
        .iter()
        .map(|&(t, a)| (t, Vector3::new(a, 0.0, 0.0)))
        .collect();
    pieces.push((0.2, Vector3::zeros()));
    let hand = PiecewiseConstantAccel::new(Vector3::new(0.3, -0.2, 0.5), Vector3::zeros(), &pieces);
    let sim = simulate(
        &pinch(mu_true),
        &hand,
        &Vector3::zeros(),
        &IntegratorOptions::default(),
    )
    .unwrap();
    // d = q_o − q_f along x; the grasp r_fᴮ = R(θ)ᵀ(q_f − q_o)
    let r = T(0.5) * sim.final_r_b;
    let d_sim = -r.x;
    assert!(
        (d_sim - exact.d_actual).abs() < 1e-10,
        "μ {mu_plan}/{mu_true}: {d_sim} vs {}",
        exact.d_actual
    );
    assert!(
        r.y.abs() < 1e-12 && sim.final_r_b.z.abs() < 1e-12,
        "stays 1-DOF"
    );
    assert_eq!(sim.final_mode, ContactMode::Stick);
    let times: Vec<f64> = sim.events.iter().map(|e| e.t).collect();
    assert_eq!(
        times.len(),
        exact.events.len(),
        "{times:?} vs {:?}",
        exact.events
    );
    for (a, b) in times.iter().zip(&exact.events) {
        assert!((a - b).abs() < 1e-9, "event {a} vs {b}");
    }
}

#[test]
fn one_dof_case_of_the_integrator_matches_section_iii() {
    one_dof_on_the_pinch(0.16, 0.16);
    one_dof_on_the_pinch(0.16, 0.13);
    one_dof_on_the_pinch(0.16, 0.19);
}

#[test]
fn a_sliding_plate_in_a_still_hand_loses_energy_until_it_sticks() {
    let model = pinch(0.16);
    let m = model.mass_matrix();
    // Hand moving with the plate at (0.4, 0.1) m/s and spinning, then an abrupt stop.
    let qd0 = Vector3::new(0.4, 0.1, 2.0);
    let stop = 0.004;
    let hand = PiecewiseConstantAccel::new(
        Vector3::zeros(),
        qd0,
        &[(stop, -qd0 / stop), (0.3, Vector3::zeros())],
    );
    let r_b0 = Vector3::new(-0.01, 0.015, 0.4);
    let opts = IntegratorOptions {
        step: 1e-4,
        sample_interval: 0.0,
    };
    let sim = simulate(&model, &hand, &r_b0, &opts).unwrap();
    let ke = |o: &ObjectState| 0.5 * o.qd.dot(&(m * o.qd));
    let after: Vec<_> = sim.samples.iter().filter(|s| s.t >= stop).collect();
    assert!(after.len() > 100);
    for w in after.windows(2) {
        assert!(
            ke(&w[1].object) <= ke(&w[0].object) + 1e-15,
            "kinetic energy rose at t = {}",
            w[1].t
        );
    }
    assert!(ke(&after[0].object) > 1e-4, "the plate was moving");
    assert_eq!(sim.final_mode, ContactMode::Stick);
    assert!(ke(&sim.final_object) < 1e-24, "at rest in a still hand");
    assert!(
        sim.events.iter().any(|e| e.mode == ContactMode::Stick),
        "re-stuck inside a step"
    );
    assert!((sim.final_r_b - r_b0).norm() > 1e-3, "it slid");
}

#[test]
fn no_creep_while_the_hand_accelerates_below_the_friction_limit() {
    let model = pinch(0.16);
    let p = PinchParams::default();
    let limit = 0.16 * (p.f_n1().abs() + p.f_n2()) / p.m;
    let hand = PiecewiseConstantAccel::new(
        Vector3::zeros(),
        Vector3::zeros(),
        &[
            (0.2, Vector3::new(0.3 * limit, 0.0, 0.0)),
            (0.2, Vector3::new(0.0, -0.3 * limit, 0.0)),
        ],
    );
    let r_b0 = Vector3::new(0.012, -0.008, 2.0);
    let sim = simulate(&model, &hand, &r_b0, &IntegratorOptions::default()).unwrap();
    assert!(sim.events.is_empty(), "{:?}", sim.events);
    for s in &sim.samples {
        assert!((s.r_b - r_b0).norm() < 1e-12);
    }
    // the same motion at 3× the limit slides
    let hand = PiecewiseConstantAccel::new(
        Vector3::zeros(),
        Vector3::zeros(),
        &[(0.01, Vector3::new(3.0 * limit, 0.0, 0.0))],
    );
    let sim = simulate(&model, &hand, &r_b0, &IntegratorOptions::default()).unwrap();
    assert_eq!(sim.events[0].t, 0.0);
    assert_eq!(sim.events[0].mode, ContactMode::Slip);
}

#[test]
fn stuck_object_follows_the_hand_rigidly() {
    let mut rng = Rng::new(24);
    for _ in 0..50 {
        let hand = HandState {
            q: rng.vec3([1.0, 1.0, 3.0]),
            qd: rng.vec3([1.0, 1.0, 3.0]),
            qdd: rng.vec3([5.0, 5.0, 30.0]),
        };
        let r_b = rng.vec3([0.02, 0.02, 3.0]);
        let (obj, qdd) = stuck_object(&hand, &r_b);
        assert!((obj.relative_pose(&hand.q) - r_b).norm() < 1e-12);
        let (_, nu) = relative_twist(&obj, &hand.q, &hand.qd);
        assert!(nu.norm() < 1e-12, "no slip");
        // finite-difference the stuck pose along the hand motion
        let h = 1e-5;
        let at = |dt: f64| {
            let hs = HandState {
                q: hand.q + hand.qd * dt + hand.qdd * (0.5 * dt * dt),
                qd: hand.qd + hand.qdd * dt,
                qdd: hand.qdd,
            };
            stuck_object(&hs, &r_b).0
        };
        let fd = (at(h).qd - at(-h).qd) / (2.0 * h);
        assert!(
            (fd - qdd).norm() < 1e-5 * (1.0 + qdd.norm()),
            "{fd} vs {qdd}"
        );
    }
}

#[test]
fn grasp_lost_beyond_gamma_max_is_an_error() {
    let model = pinch(0.16);
    let hand = PiecewiseConstantAccel::new(
        Vector3::zeros(),
        Vector3::zeros(),
        &[(0.1, Vector3::zeros())],
    );
    let e = simulate(
        &model,
        &hand,
        &Vector3::new(0.05, 0.0, 0.0),
        &IntegratorOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("gamma_max"), "{e}");
    let object = ObjectState {
        q: Vector3::zeros(),
        qd: Vector3::zeros(),
    };
    let e = inverse_sliding(
        &model,
        &object,
        &Vector3::new(0.01, 0.0, 0.0),
        &Vector3::zeros(),
        &Vector3::zeros(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("r_b_dd"), "{e}");
}

#[test]
fn slip_onset_newton_matches_the_projection_socp() {
    let model = pinch(0.16);
    let m = model.mass_matrix();
    let mut rng = Rng::new(25);
    let mut compared = 0;
    for _ in 0..60 {
        let r_f = Vector2::new(rng.uniform(-0.025, 0.025), rng.uniform(-0.025, 0.025));
        let gls = model.limit_surface(&r_f, 0.0).unwrap();
        let w = rng.vec3([3.0, 3.0, 0.08]);
        match (
            gls.slip_onset(&m, &w).unwrap(),
            gls.slip_onset_socp(&m, &w).unwrap(),
        ) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                compared += 1;
                // clarabel's default tolerances (1e-8 gap) leave up to 8e-5 relative in Δ here
                assert!((a - b).norm() <= 1e-4 * b.norm(), "{a} vs {b}");
            }
            other => panic!("stick/slip disagree: {other:?}"),
        }
    }
    assert!(compared > 20);
}

#[test]
fn a_wrench_grazing_the_limit_surface_slips_along_its_normal() {
    // A smooth slip onset is found by bisection, where s(w) exceeds 1 by ~1e-13. The onset
    // there, taken as it comes, is round-off in an arbitrary direction (slip turns back within
    // any step and the integration fails); it must be the limit of the onsets further out.
    let model = pinch(0.16);
    let m = model.mass_matrix();
    let mut rng = Rng::new(29);
    for _ in 0..40 {
        let r_f = Vector2::new(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02));
        let gls = model.limit_surface(&r_f, 0.0).unwrap();
        let w = rng.vec3([2.0, 2.0, 0.05]);
        let on_surface = w / gls.utilization(&w).unwrap().s;
        let onset = |eps: f64| {
            gls.slip_onset(&m, &(on_surface * (1.0 + eps)))
                .unwrap()
                .unwrap()
        };
        // the onset grows ∝ s − 1 along a direction that converges (O(s − 1) in angle)
        let reference = onset(1e-9);
        for eps in [1e-13, 1e-11] {
            let d = onset(eps);
            let angle = d
                .normalize()
                .dot(&reference.normalize())
                .clamp(-1.0, 1.0)
                .acos();
            let ratio = d.norm() / reference.norm() / (eps / 1e-9);
            assert!(
                (ratio - 1.0).abs() < 0.01,
                "eps {eps}: |Δ| {ratio} × (s − 1)-proportional"
            );
            assert!(
                angle < 1e-6,
                "eps {eps}: {angle} rad from the onset at 1e-9"
            );
        }
    }
}
