//! Physics invariants on random states (proptest): the sliding dynamics' forward model undoes
//! its inverse, IK undoes FK on the configured elbow branch, the dual Newton utilization equals
//! the clarabel SOCP's on random grasps, and an ellipsoidal limit surface is a symmetric convex
//! set (its radius a norm, its support function symmetric and subadditive).
use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Vector2, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use proptest::test_runner::{Config, TestCaseError};
use slidegrasp::arm::{ArmConfig, Elbow, Planar3R};
use slidegrasp::dynamics::{
    HandState, ObjectState, RelativeMotion, forward_sliding, inverse_sliding,
};
use slidegrasp::friction::{
    Contact, EllipsoidLs, GraspLimitSurface, Utilization, UtilizationMethod,
    transform_wrench_to_body,
};
use slidegrasp::pinch::{Finger, PinchGrasp, PinchParams, limit_surface};

/// The cases' seed: CI sees the same cases every run (set another to explore).
const SEED: u64 = 0x51_1de;

fn vec3(scale: [f64; 3]) -> impl Strategy<Value = Vector3<f64>> {
    (
        -scale[0]..=scale[0],
        -scale[1]..=scale[1],
        -scale[2]..=scale[2],
    )
        .prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A unit direction times a magnitude in `[lo, hi]`.
fn sized(lo: f64, hi: f64, scale: [f64; 3]) -> impl Strategy<Value = Vector3<f64>> {
    (vec3([1.0; 3]), lo..=hi)
        .prop_filter("a direction", |(d, _)| d.norm() > 0.1)
        .prop_map(move |(d, m)| {
            let d = d.normalize() * m;
            Vector3::new(d.x * scale[0], d.y * scale[1], d.z * scale[2])
        })
}

fn vec2(scale: f64) -> impl Strategy<Value = Vector2<f64>> {
    (-scale..=scale, -scale..=scale).prop_map(|(x, y)| Vector2::new(x, y))
}

fn object() -> impl Strategy<Value = ObjectState> {
    (vec3([0.5, 0.5, 3.0]), vec3([0.5, 0.5, 3.0])).prop_map(|(q, qd)| ObjectState { q, qd })
}

/// The pinch of Table II at friction `mu` on a plane tilted by `alpha` (rad).
fn pinch(mu: f64, alpha: f64) -> PinchParams {
    PinchParams {
        mu,
        alpha,
        ..PinchParams::default()
    }
}

proptest! {
    #![proptest_config(Config { cases: 2000, rng_seed: RngSeed::Fixed(SEED), ..Config::default() })]

    /// forward(inverse(r̈ᴮ)) = r̈ᴮ: the hand acceleration that the inverse model computes for a
    /// body-frame relative acceleration makes the forward model slide with that acceleration,
    /// while sliding and at slip onset (zero relative velocity).
    #[test]
    fn forward_of_inverse_is_identity(
        mu in 0.05f64..1.0,
        alpha in -0.5f64..0.5,
        object in object(),
        r in vec3([0.01, 0.01, 3.0]),
        rd in vec3([0.2, 0.2, 2.0]),
        onset in any::<bool>(),
        rdd in sized(0.1, 30.0, [1.0, 1.0, 10.0]),
    ) {
        let model = PinchGrasp::new(pinch(mu, alpha)).unwrap();
        let rel = RelativeMotion {
            r,
            rd: if onset { Vector3::zeros() } else { rd },
            rdd,
        };
        let w0 = rel.to_world(object.q.z, object.qd.z, 0.0);
        let q_f = object.q + w0.r;
        let qd_f = object.qd + w0.rd;
        let qdd_f = inverse_sliding(&model, &object, &q_f, &qd_f, &rel.rdd).unwrap();
        let hand = HandState { q: q_f, qd: qd_f, qdd: qdd_f };
        let fwd = forward_sliding(&model, &object, &hand).unwrap();
        prop_assert!(fwd.sliding);
        let err = (fwd.relative.rdd - rel.rdd).norm() / rel.rdd.norm();
        prop_assert!(err < 1e-8, "relative error {err:.2e}");
    }

    /// IK(FK(q)) = q for joint positions within the limits, away from the singularity, on the
    /// branch their elbow angle is on, for random link lengths, base and tool angle; and
    /// `inverse_near` returns the same q shifted by whole turns towards a reference.
    #[test]
    fn ik_of_fk_is_identity(
        links in (0.1f64..1.0, 0.1f64..1.0, 0.05f64..0.5),
        base in vec3([0.5, 0.5, PI]),
        tool_angle in -PI..PI,
        q1 in -2.6f64..2.6,
        q2 in 0.05f64..3.09,
        negative in any::<bool>(),
        q3 in -1.6f64..1.6,
        turns in (-2i32..=2, -2i32..=2),
    ) {
        let q = Vector3::new(q1, if negative { -q2 } else { q2 }, q3);
        let arm = Planar3R::new(ArmConfig {
            links: [links.0, links.1, links.2],
            base: [base.x, base.y, base.z],
            tool_angle,
            elbow: if negative { Elbow::Negative } else { Elbow::Positive },
            q_min: [-PI, -PI, -PI],
            q_max: [PI, PI, PI],
            ..ArmConfig::default()
        })
        .unwrap();
        let x = arm.forward(&q);
        let back = arm.inverse(&x).unwrap();
        prop_assert!((back - q).amax() < 1e-9, "{q} -> {x} -> {back}");
        let shift = Vector3::new(f64::from(turns.0) * TAU, 0.0, f64::from(turns.1) * TAU);
        let near = arm.inverse_near(&x, &(q + shift)).unwrap();
        prop_assert!((near - (q + shift)).amax() < 1e-9, "{near} vs {}", q + shift);
    }
}

/// A limit surface with a random symmetric positive definite shape `A = L Lᵀ`: semi-axes
/// `s₁` of 0.1-5 N, `s₂ = s₁·[0.5, 2]` and `s₃ = s₁·torsion` (N·m), sheared (`m_z` on `f_x`, as
/// eq. 45) and rotated about z.
fn ellipsoid(torsion: std::ops::Range<f64>) -> impl Strategy<Value = EllipsoidLs> {
    (0.1f64..5.0, 0.5f64..2.0, torsion, -0.05f64..0.05, -PI..PI).prop_map(
        |(s1, k2, k3, shear, angle)| {
            let axes = EllipsoidLs::from_semi_axes(s1, k2 * s1, k3 * s1).unwrap();
            let d = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, shear, 0.0, 1.0);
            let a = d.transpose() * axes.a() * d;
            EllipsoidLs::new(0.5 * (a + a.transpose()))
                .unwrap()
                .rotated(angle)
        },
    )
}

/// One to four contacts within `reach` of the CM (in x and y), each with a surface of
/// [`ellipsoid`].
fn grasp(reach: f64, torsion: std::ops::Range<f64>) -> impl Strategy<Value = GraspLimitSurface> {
    prop::collection::vec((vec2(reach), ellipsoid(torsion)), 1..=4).prop_map(|cs| {
        GraspLimitSurface::new(
            cs.into_iter()
                .map(|(r_f, ls)| Contact { r_f, ls })
                .collect(),
        )
        .unwrap()
    })
}

/// `u` rebuilds `w` from contact forces within `s` times each limit surface (to 1e-6 relative
/// and clarabel's absolute 1e-8).
fn check_forces(
    gls: &GraspLimitSurface,
    w: &Vector3<f64>,
    u: &Utilization,
) -> Result<(), TestCaseError> {
    let rebuilt: Vector3<f64> = gls
        .contacts()
        .iter()
        .zip(&u.forces)
        .map(|(c, f)| transform_wrench_to_body(&c.r_f, f))
        .sum();
    let err = rebuilt - w;
    prop_assert!(
        err.xy().norm() <= 1e-6 * w.norm() + 1e-9,
        "{:?}: Σ G f ≠ w",
        u.method
    );
    prop_assert!(
        err.z.abs() <= 1e-6 * w.norm() + 1e-9,
        "{:?}: Σ G f ≠ w",
        u.method
    );
    for (c, f) in gls.contacts().iter().zip(&u.forces) {
        prop_assert!(
            c.ls.radius(f) <= u.s * (1.0 + 1e-6) + 1e-8,
            "{:?}: ‖L f‖ > s",
            u.method
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 1000, rng_seed: RngSeed::Fixed(SEED), ..Config::default() })]

    /// On pad-like contacts (torsion `s₃/s₁ = c·a` of pads 4-40 mm in radius at c = 0.63,
    /// eq. 44) within 2 cm of the CM, where Newton's method on the dual certifies its
    /// utilization (all but rare grasps), it equals the clarabel SOCP's to 1e-6 (and clarabel's absolute 1e-8); both rebuild
    /// the wrench from admissible contact forces. (Farther out, with a moment arm above ten
    /// torsion radii, Newton may stop short of its 1e-13 gradient test, ~1 % of grasps with
    /// contacts 5 cm out: the next property's fallback to the SOCP answers those.)
    #[test]
    fn dual_newton_utilization_equals_the_socp(
        gls in grasp(0.02, 0.0025..0.025),
        w in sized(1e-3, 10.0, [1.0, 1.0, 0.05]),
    ) {
        // Newton declines to certify a rare grasp (its fallback is the next property's)
        let newton = gls.utilization_with(&w, UtilizationMethod::DualNewton);
        prop_assume!(newton.is_ok());
        let newton = newton.unwrap();
        let socp = gls.utilization_with(&w, UtilizationMethod::Socp).unwrap();
        // to clarabel's absolute tolerance (10⁻⁸) as well as the relative one
        prop_assert!(
            (newton.s - socp.s).abs() <= 1e-6 * socp.s + 1e-8,
            "newton {} vs socp {}", newton.s, socp.s
        );
        check_forces(&gls, &w, &newton)?;
        check_forces(&gls, &w, &socp)?;
    }

    /// On any proportions (torsion 10⁻⁴-1 m times the force axis, contacts within 5 cm) the
    /// utilization, by Newton where it certifies its answer and by the SOCP where it does not,
    /// equals the SOCP's.
    #[test]
    fn the_utilization_equals_the_socp_on_any_grasp(
        gls in grasp(0.05, 1e-4..1.0),
        w in sized(1e-3, 10.0, [1.0, 1.0, 0.05]),
    ) {
        let socp = gls.utilization_with(&w, UtilizationMethod::Socp).unwrap();
        let u = gls.utilization(&w).unwrap();
        prop_assert!((u.s - socp.s).abs() <= 1e-6 * socp.s + 1e-8, "{:?} {} vs socp {}", u.method, u.s, socp.s);
        check_forces(&gls, &w, &u)?;
    }

    /// A pad's limit surface of the pinch model (eq. 44-52) at any pad position within γ_max
    /// is an ellipsoid `fᵀAf = 1` with A symmetric positive definite; its radius `√(fᵀAf)` is a
    /// norm (symmetric, homogeneous, convex), its support function is symmetric and
    /// subadditive, and the maximum-dissipation wrench Γ(v) is odd and on the surface.
    #[test]
    fn ellipsoidal_limit_surfaces_are_symmetric_and_convex(
        mu in 0.05f64..2.0,
        alpha in -1.0f64..1.0,
        finger_two in any::<bool>(),
        at in (0.0f64..=1.0, -PI..PI),
        f in vec3([5.0, 5.0, 0.1]),
        g in vec3([5.0, 5.0, 0.1]),
        t in -10.0f64..10.0,
    ) {
        let params = pinch(mu, alpha);
        let gamma = at.0 * params.gamma_max();
        let r_f = Vector2::new(gamma * at.1.cos(), gamma * at.1.sin());
        let finger = if finger_two { Finger::Two } else { Finger::One };
        let ls = limit_surface(&params, finger, &r_f).unwrap();
        let a = ls.a();
        prop_assert!((a - a.transpose()).norm() <= 1e-12 * a.norm(), "A symmetric: {a}");
        prop_assert!(a.symmetric_eigenvalues().min() > 0.0, "A positive definite: {a}");
        let r = |f: &Vector3<f64>| ls.radius(f);
        let tol = 1e-12 * (r(&f) + r(&g));
        prop_assert!((r(&-f) - r(&f)).abs() <= tol);
        prop_assert!((r(&(f * t)) - t.abs() * r(&f)).abs() <= tol * (1.0 + t.abs()));
        prop_assert!(r(&((f + g) * 0.5)) <= 0.5 * (r(&f) + r(&g)) + tol, "midpoint convexity");
        let h = |y: &Vector3<f64>| ls.support(y);
        let tol = 1e-12 * (h(&f) + h(&g));
        prop_assert!((h(&-f) - h(&f)).abs() <= tol);
        prop_assert!(h(&(f + g)) <= h(&f) + h(&g) + tol, "subadditive");
        if f.norm() > 1e-9 {
            let on = ls.gamma(&f);
            prop_assert!((r(&on) - 1.0).abs() <= 1e-9, "Γ(v) on the surface: {}", r(&on));
            prop_assert!((ls.gamma(&-f) + on).norm() <= 1e-12 * on.norm(), "Γ odd");
            // maximum dissipation: Γ(v) maximises vᵀf over the set, the support function
            prop_assert!((f.dot(&on) - h(&f)).abs() <= 1e-9 * h(&f));
        }
    }
}
