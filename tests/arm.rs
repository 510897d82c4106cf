//! The planar 3R arm: FK(IK(x)) = x on both elbow branches, joint rates invert the task
//! derivatives, and unreachable or singular poses are errors.
mod common;

use common::Rng;
use nalgebra::Vector3;
use slidegrasp::arm::{ArmConfig, Elbow, JointState, Planar3R};
use slidegrasp::dynamics::HandState;

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[test]
fn fk_of_ik_is_identity_on_both_branches() {
    let mut rng = Rng::new(31);
    for elbow in [Elbow::Positive, Elbow::Negative] {
        let arm = Planar3R::new(ArmConfig {
            elbow,
            base: [0.1, -0.2, 0.3],
            ..ArmConfig::default()
        })
        .unwrap();
        let mut n = 0;
        for _ in 0..500 {
            let x = Vector3::new(
                rng.uniform(-1.2, 1.2),
                rng.uniform(-1.2, 1.2),
                rng.uniform(-3.0, 3.0),
            );
            let Ok(q) = arm.inverse(&x) else { continue };
            n += 1;
            assert_eq!(q.y > 0.0, elbow == Elbow::Positive);
            let back = arm.forward(&q);
            assert!(
                (back.xy() - x.xy()).norm() < 1e-12 && wrap(back.z - x.z).abs() < 1e-12,
                "{x} -> {q} -> {back}"
            );
        }
        assert!(n > 150, "enough reachable samples: {n}");
    }
}

#[test]
fn joint_rates_invert_the_task_derivatives() {
    let arm = Planar3R::new(ArmConfig::default()).unwrap();
    let mut rng = Rng::new(32);
    for _ in 0..100 {
        let js = JointState {
            q: Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(0.3, 2.5),
                rng.uniform(-1.5, 1.5),
            ),
            qd: rng.vec3([2.0, 5.0, 20.0]),
            qdd: rng.vec3([12.0, 80.0, 100.0]),
        };
        let hand = arm.hand_state(&js);
        let back = arm.joint_state(&hand, Some(&js.q)).unwrap();
        assert!((back.q - js.q).norm() < 1e-9, "{} vs {}", back.q, js.q);
        assert!((back.qd - js.qd).norm() < 1e-8 * (1.0 + js.qd.norm()));
        assert!((back.qdd - js.qdd).norm() < 1e-7 * (1.0 + js.qdd.norm()));
        // finite-difference check of the hand acceleration (J q̈ + J̇ q̇)
        let h = 1e-6;
        let at = |dt: f64| arm.forward(&(js.q + js.qd * dt + js.qdd * (0.5 * dt * dt)));
        let fd = (at(h) - at(0.0) * 2.0 + at(-h)) / (h * h);
        assert!(
            (fd - hand.qdd).norm() < 1e-3 * (1.0 + hand.qdd.norm()),
            "{fd} vs {}",
            hand.qdd
        );
    }
}

#[test]
fn unreachable_and_singular_poses_are_errors() {
    let arm = Planar3R::new(ArmConfig::default()).unwrap();
    let far = HandState {
        q: Vector3::new(2.0, 0.0, 0.0),
        qd: Vector3::zeros(),
        qdd: Vector3::zeros(),
    };
    let e = arm.joint_state(&far, None).unwrap_err().to_string();
    assert!(
        e.contains("reachable") && e.contains("wrist distance"),
        "{e}"
    );
    // stretched straight: q2 = 0 is singular
    let x = arm.forward(&Vector3::new(0.3, 0.0, 0.2));
    let e = arm.inverse(&x).unwrap_err().to_string();
    assert!(e.contains("singular") || e.contains("reachable"), "{e}");
    assert!(arm.inverse(&Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    let bad = ArmConfig {
        qd_max: [2.0, -5.0, 20.0],
        ..ArmConfig::default()
    };
    let e = Planar3R::new(bad).unwrap_err().to_string();
    assert!(e.contains("arm.qd_max[1]"), "{e}");
}
