//! §V: Γ(v) lies on the LS along its normal (maximum dissipation), and the friction
//! utilization from clarabel's SOCP and from the dual Newton method agree, are feasible and
//! are tight, for pinch and four-finger grasps.
mod common;

use common::{Rng, four_finger_grasp, soft_finger};
use nalgebra::{Matrix3, Vector2, Vector3};
use slidegrasp::dynamics::GraspModel;
use slidegrasp::friction::{
    Contact, EllipsoidLs, GraspLimitSurface, UtilizationMethod, transform_wrench_to_body,
    wrench_map,
};
use slidegrasp::pinch::{PinchGrasp, PinchParams};

const WRENCH_SCALE: [f64; 3] = [0.8, 0.8, 0.02];

fn pinch_gls(r_f: Vector2<f64>) -> GraspLimitSurface {
    let grasp = PinchGrasp::new(PinchParams::default()).unwrap();
    grasp.limit_surface(&r_f, 0.3).unwrap()
}

fn grasps() -> Vec<(&'static str, GraspLimitSurface)> {
    vec![
        ("pinch at the CM", pinch_gls(Vector2::zeros())),
        (
            "pinch at (-0.011, -0.022)",
            pinch_gls(Vector2::new(-0.011, -0.022)),
        ),
        ("pinch near gamma_max", pinch_gls(Vector2::new(0.02, 0.026))),
        ("four fingers (Fig. 8)", four_finger_grasp()),
        (
            "one finger off the CM",
            GraspLimitSurface::new(vec![Contact {
                r_f: Vector2::new(0.01, -0.03),
                ls: soft_finger(0.5, 0.02),
            }])
            .unwrap(),
        ),
    ]
}

#[test]
fn gamma_lies_on_the_surface_and_maximises_dissipation() {
    let mut rng = Rng::new(1);
    let a = Matrix3::new(4.0, 0.3, 20.0, 0.3, 6.0, -5.0, 20.0, -5.0, 9000.0);
    let ls = EllipsoidLs::new(a).unwrap();
    for _ in 0..200 {
        let v = rng.vec3([1.0, 1.0, 30.0]);
        let f = ls.gamma(&v);
        assert!((f.dot(&(a * f)) - 1.0).abs() < 1e-12, "eq. 6 at Γ(v)");
        // Every other wrench on the LS dissipates less along v (maximum work inequality).
        for _ in 0..20 {
            let g = rng.vec3([1.0, 1.0, 0.01]);
            let g = g / ls.radius(&g);
            assert!(g.dot(&v) <= f.dot(&v) + 1e-12);
        }
        // Γ(v)·v = support value.
        assert!((f.dot(&v) - ls.support(&v)).abs() < 1e-12 * ls.support(&v));
    }
}

#[test]
fn wrench_map_moves_moments_to_the_cm() {
    let r = Vector2::new(0.02, -0.01);
    let g = wrench_map(&r);
    let f = Vector3::new(1.0, 2.0, 0.1);
    // m_B = m_z + r × f = 0.1 + (0.02·2 − (−0.01)·1)
    assert!(((g * f).z - (0.1 + 0.04 + 0.01)).abs() < 1e-15);
    assert!((g * f - transform_wrench_to_body(&r, &f)).norm() < 1e-15);
    // Gᵀ maps a CM twist to the velocity of the point at r.
    let v = g.transpose() * Vector3::new(0.0, 0.0, 1.0);
    assert_eq!(v, Vector3::new(0.01, 0.02, 1.0));
}

#[test]
fn socp_and_dual_newton_agree_and_are_feasible() {
    let mut rng = Rng::new(7);
    for (name, gls) in grasps() {
        for _ in 0..60 {
            let w = rng.vec3(WRENCH_SCALE);
            let newton = gls
                .utilization_with(&w, UtilizationMethod::DualNewton)
                .unwrap();
            let socp = gls.utilization_with(&w, UtilizationMethod::Socp).unwrap();
            assert!(
                (newton.s - socp.s).abs() <= 1e-6 * socp.s,
                "{name}: newton {} vs socp {}",
                newton.s,
                socp.s
            );
            for u in [&newton, &socp] {
                let rebuilt: Vector3<f64> = gls
                    .contacts()
                    .iter()
                    .zip(&u.forces)
                    .map(|(c, f)| transform_wrench_to_body(&c.r_f, f))
                    .sum();
                let err = rebuilt - w;
                assert!(
                    err.xy().norm() < 1e-6 * w.norm() + 1e-9,
                    "{name} {:?}: Σ G f ≠ w",
                    u.method
                );
                assert!(err.z.abs() < 1e-6 * w.norm() + 1e-9);
                for (c, f) in gls.contacts().iter().zip(&u.forces) {
                    assert!(c.ls.radius(f) <= u.s * (1.0 + 1e-6), "{name}: ‖L f‖ ≤ s");
                }
            }
        }
    }
}

#[test]
fn utilization_gradients_match_finite_differences_and_each_other() {
    let mut rng = Rng::new(11);
    for (name, gls) in grasps() {
        for _ in 0..30 {
            let w = rng.vec3(WRENCH_SCALE);
            let newton = gls
                .utilization_with(&w, UtilizationMethod::DualNewton)
                .unwrap();
            let socp = gls.utilization_with(&w, UtilizationMethod::Socp).unwrap();
            // Euler's relation for a gauge: ∇s·w = s. Newton's gradient is checked to 1e-5 by
            // central differences; clarabel's duals carry its interior-point tolerances.
            assert!((newton.gradient.dot(&w) - newton.s).abs() <= 1e-9 * newton.s);
            let s = |w: Vector3<f64>| {
                gls.utilization_with(&w, UtilizationMethod::DualNewton)
                    .unwrap()
                    .s
            };
            for i in 0..3 {
                let h = 1e-6 * WRENCH_SCALE[i];
                let mut e = Vector3::zeros();
                e[i] = h;
                let fd = (s(w + e) - s(w - e)) / (2.0 * h);
                let tol = 1e-5 * newton.gradient.norm();
                assert!(
                    (newton.gradient[i] - fd).abs() <= tol,
                    "{name}: ds/dw{i} {} vs central difference {fd}",
                    newton.gradient[i]
                );
                // compared by the change in s each predicts for a wrench change of typical size
                assert!(
                    (socp.gradient[i] - newton.gradient[i]).abs() * WRENCH_SCALE[i]
                        <= 1e-3 * newton.s,
                    "{name}: SOCP dual {} vs Newton {} (s = {})",
                    socp.gradient[i],
                    newton.gradient[i],
                    newton.s
                );
            }
        }
    }
}

#[test]
fn sliding_wrenches_have_utilization_one_and_bound_the_dual() {
    let mut rng = Rng::new(11);
    for (name, gls) in grasps() {
        for _ in 0..40 {
            let nu = rng.vec3([0.3, 0.3, 5.0]);
            let w = gls.sliding_wrench(&nu);
            // Σ Gᵢ Γᵢ(Gᵢᵀν) is on the GLS with normal ν: support value reached.
            assert!(
                (nu.dot(&w) - gls.support(&nu)).abs() < 1e-10 * gls.support(&nu),
                "{name}"
            );
            for method in [UtilizationMethod::DualNewton, UtilizationMethod::Socp] {
                let s = gls.utilization_with(&w, method).unwrap().s;
                assert!((s - 1.0).abs() < 1e-6, "{name} {method:?}: s = {s}");
            }
            // Weak duality: for any y, wᵀy / h(y) ≤ s(w); the Newton answer is the maximum.
            let w2 = rng.vec3(WRENCH_SCALE);
            let s2 = gls.utilization(&w2).unwrap().s;
            for _ in 0..20 {
                let y = rng.vec3([1.0, 1.0, 40.0]);
                assert!(w2.dot(&y) / gls.support(&y) <= s2 * (1.0 + 1e-9), "{name}");
            }
            // Homogeneity: s(λ w) = λ s(w).
            let s3 = gls.utilization(&(w2 * 3.5)).unwrap().s;
            assert!((s3 - 3.5 * s2).abs() < 1e-9 * s3);
        }
    }
}

#[test]
fn one_contact_matches_the_closed_form() {
    let mut rng = Rng::new(5);
    let ls = soft_finger(0.4, 0.02);
    let r = Vector2::new(0.015, 0.01);
    let gls = GraspLimitSurface::new(vec![Contact {
        r_f: r,
        ls: ls.clone(),
    }])
    .unwrap();
    let g_inv = wrench_map(&r).try_inverse().unwrap();
    for _ in 0..50 {
        let w = rng.vec3(WRENCH_SCALE);
        let f = g_inv * w;
        let exact = f.dot(&(ls.a() * f)).sqrt();
        let s = gls.utilization(&w).unwrap().s;
        assert!((s - exact).abs() < 1e-9 * exact, "{s} vs {exact}");
    }
}

#[test]
fn more_fingers_hold_more() {
    // Adding a contact can only enlarge the GLS (Minkowski sum): utilization drops.
    let mut rng = Rng::new(3);
    let three = GraspLimitSurface::new(four_finger_grasp().contacts()[..3].to_vec()).unwrap();
    let four = four_finger_grasp();
    for _ in 0..50 {
        let w = rng.vec3(WRENCH_SCALE);
        assert!(four.utilization(&w).unwrap().s < three.utilization(&w).unwrap().s);
    }
    assert_eq!(four.utilization(&Vector3::zeros()).unwrap().s, 0.0);
}

#[test]
fn invalid_limit_surfaces_and_wrenches_are_errors() {
    assert!(EllipsoidLs::new(Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0)).is_err());
    assert!(EllipsoidLs::new(Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)).is_err());
    assert!(EllipsoidLs::from_semi_axes(1.0, -1.0, 1.0).is_err());
    assert!(GraspLimitSurface::new(vec![]).is_err());
    let e = four_finger_grasp()
        .utilization(&Vector3::new(f64::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(e.to_string().contains("wrench[0]"), "{e}");
}
