//! Forward and inverse kinematics, the Jacobian and joint rates of the planar 3R arm.
use nalgebra::{Matrix3, Vector2, Vector3};

use super::config::{ArmConfig, Elbow};
use crate::dual::{Real, clamp};
use crate::dynamics::{HandState, wrap_angle};
use crate::error::{Error, Result, check};

/// Joint positions, velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState<T = f64> {
    /// `q` (rad).
    pub q: Vector3<T>,
    /// `q̇` (rad/s).
    pub qd: Vector3<T>,
    /// `q̈` (rad/s²).
    pub qdd: Vector3<T>,
}

/// The arm with a validated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Planar3R {
    cfg: ArmConfig,
}

impl Planar3R {
    /// An arm from a configuration (validated).
    pub fn new(cfg: ArmConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self { cfg })
    }

    /// The configuration.
    pub fn config(&self) -> &ArmConfig {
        &self.cfg
    }

    /// Hand pose `[x_f, y_f, θ_f]` (world) for joint angles `q`.
    pub fn forward(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let [l1, l2, l3] = self.cfg.links;
        let [bx, by, bt] = self.cfg.base;
        let (a1, a2, a3) = (bt + q.x, bt + q.x + q.y, bt + q.x + q.y + q.z);
        Vector3::new(
            bx + l1 * a1.cos() + l2 * a2.cos() + l3 * a3.cos(),
            by + l1 * a1.sin() + l2 * a2.sin() + l3 * a3.sin(),
            a3 + self.cfg.tool_angle,
        )
    }

    /// `J(q) = ∂x/∂q`.
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let [l1, l2, l3] = self.cfg.links;
        let bt = self.cfg.base[2];
        let (a1, a2, a3) = (bt + q.x, bt + q.x + q.y, bt + q.x + q.y + q.z);
        let (s1, s2, s3) = (l1 * a1.sin(), l2 * a2.sin(), l3 * a3.sin());
        let (c1, c2, c3) = (l1 * a1.cos(), l2 * a2.cos(), l3 * a3.cos());
        Matrix3::new(
            -s1 - s2 - s3,
            -s2 - s3,
            -s3,
            c1 + c2 + c3,
            c2 + c3,
            c3,
            1.0,
            1.0,
            1.0,
        )
    }

    /// `J̇(q, q̇) q̇`, the velocity-product term of the task acceleration.
    fn jdot_qd(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Vector3<f64> {
        let [l1, l2, l3] = self.cfg.links;
        let bt = self.cfg.base[2];
        let (a1, a2, a3) = (bt + q.x, bt + q.x + q.y, bt + q.x + q.y + q.z);
        let (w1, w2, w3) = (qd.x, qd.x + qd.y, qd.x + qd.y + qd.z);
        Vector3::new(
            -(l1 * a1.cos() * w1 * w1 + l2 * a2.cos() * w2 * w2 + l3 * a3.cos() * w3 * w3),
            -(l1 * a1.sin() * w1 * w1 + l2 * a2.sin() * w2 * w2 + l3 * a3.sin() * w3 * w3),
            0.0,
        )
    }

    /// Wrist point (joint 6) distance from the base for hand pose `x`: the IK reaches it iff
    /// `|l₁ − l₂| ≤ d ≤ l₁ + l₂`.
    pub fn wrist_distance<T: Real>(&self, x: &Vector3<T>) -> T {
        let [_, _, l3] = self.cfg.links;
        let [bx, by, _] = self.cfg.base;
        let a3 = x.z - self.cfg.tool_angle;
        let wx = x.x - a3.cos() * l3 - bx;
        let wy = x.y - a3.sin() * l3 - by;
        (wx * wx + wy * wy).sqrt()
    }

    /// Analytic IK on the configured elbow branch. Errors when the wrist is out of reach or
    /// the pose is singular.
    pub fn inverse(&self, x: &Vector3<f64>) -> Result<Vector3<f64>> {
        check::finite_all("hand pose", x.as_slice())?;
        let [l1, l2, l3] = self.cfg.links;
        let [bx, by, bt] = self.cfg.base;
        let a3 = x.z - self.cfg.tool_angle;
        let wx = x.x - l3 * a3.cos() - bx;
        let wy = x.y - l3 * a3.sin() - by;
        let d2 = wx * wx + wy * wy;
        let c2 = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c2) {
            return Err(Error::InvalidInput {
                field: "hand pose".into(),
                value: check::show_all(x.as_slice(), Some(4)),
                limit: format!(
                    "reachable: wrist distance {} m within [{:.4}, {:.4}] m",
                    check::show(d2.sqrt(), Some(4)),
                    (l1 - l2).abs(),
                    l1 + l2
                ),
            });
        }
        let s2_mag = (1.0 - c2 * c2).sqrt();
        if s2_mag < self.cfg.singular_sin {
            return Err(Error::InvalidInput {
                field: "hand pose".into(),
                value: check::show_all(x.as_slice(), Some(4)),
                limit: format!(
                    "non-singular: |sin q2| = {s2_mag:.2e} below {:.1e}",
                    self.cfg.singular_sin
                ),
            });
        }
        let s2 = match self.cfg.elbow {
            Elbow::Positive => s2_mag,
            Elbow::Negative => -s2_mag,
        };
        let q2 = s2.atan2(c2);
        let q1 = wy.atan2(wx) - (l2 * s2).atan2(l1 + l2 * c2) - bt;
        let q3 = a3 - bt - q1 - q2;
        // Wrap q1 and q3 into (−π, π] so joint ranges read naturally.
        Ok(Vector3::new(wrap_angle(q1), q2, wrap_angle(q3)))
    }

    /// IK with `q₁` and `q₃` shifted by whole turns to lie nearest `q_ref` (continuity along a
    /// trajectory).
    pub fn inverse_near(&self, x: &Vector3<f64>, q_ref: &Vector3<f64>) -> Result<Vector3<f64>> {
        let mut q = self.inverse(x)?;
        for i in [0, 2] {
            q[i] += ((q_ref[i] - q[i]) / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        }
        Ok(q)
    }

    /// `q̇ = J⁻¹ẋ` and `q̈ = J⁻¹(ẍ − J̇q̇)` in closed form, from the directions `u(aᵢ)` of the
    /// links (absolute angles `a₁ = q₁ + base`, `a₂ = a₁ + q₂`, `a₃ = a₂ + q₃`) and `sin q₂`.
    /// The hand's angular rate is `ȧ₃ = θ̇_f`; the wrist `w = x − l₃u(a₃)` then moves at
    /// `ẇ = ẋ − l₃ȧ₃u⊥(a₃)`, `ẅ = ẍ − l₃(ä₃u⊥(a₃) − ȧ₃²u(a₃))` (`u⊥` is `u` turned by +90°),
    /// and the 2R chain `ẇ = l₁ȧ₁u⊥(a₁) + l₂ȧ₂u⊥(a₂)` gives `ȧ₁ = ẇ·u(a₂) / (l₁ sin q₂)` and
    /// `ȧ₂ = −ẇ·u(a₁) / (l₂ sin q₂)`; the same with `ẅ + l₁ȧ₁²u(a₁) + l₂ȧ₂²u(a₂)` gives the
    /// accelerations. `None` where `sin q₂ = 0` (singular).
    fn rates<T: Real>(
        &self,
        links: &[Vector2<T>; 3],
        sin_q2: T,
        hand: &HandState<T>,
    ) -> Option<(Vector3<T>, Vector3<T>)> {
        if sin_q2.re() == 0.0 || !sin_q2.re().is_finite() {
            return None;
        }
        let [l1, l2, l3] = self.cfg.links;
        let [u1, u2, u3] = links;
        let u3_perp = Vector2::new(-u3.y, u3.x);
        let (w3, dw3) = (hand.qd.z, hand.qdd.z);
        let wd = hand.qd.xy() - u3_perp * (w3 * l3);
        let wdd = hand.qdd.xy() - (u3_perp * dw3 - u3 * (w3 * w3)) * T::from(l3);
        let solve = |v: Vector2<T>| (v.dot(u2) / (sin_q2 * l1), -v.dot(u1) / (sin_q2 * l2));
        let (w1, w2) = solve(wd);
        let (dw1, dw2) = solve(wdd + u1 * (w1 * l1 * w1) + u2 * (w2 * l2 * w2));
        Some((
            Vector3::new(w1, w2 - w1, w3 - w2),
            Vector3::new(dw1, dw2 - dw1, dw3 - dw2),
        ))
    }

    /// Joint positions, velocities and accelerations for a hand state (IK near `q_ref` if
    /// given): `q = IK(x)`, `q̇ = J⁻¹ẋ`, `q̈ = J⁻¹(ẍ − J̇q̇)`.
    pub fn joint_state(
        &self,
        hand: &HandState,
        q_ref: Option<&Vector3<f64>>,
    ) -> Result<JointState> {
        let q = match q_ref {
            Some(r) => self.inverse_near(&hand.q, r)?,
            None => self.inverse(&hand.q)?,
        };
        let bt = self.cfg.base[2];
        let u = |a: f64| {
            let (s, c) = a.sin_cos();
            Vector2::new(c, s)
        };
        let links = [u(bt + q.x), u(bt + q.x + q.y), u(bt + q.x + q.y + q.z)];
        let (qd, qdd) = self
            .rates(&links, q.y.sin(), hand)
            .ok_or_else(|| Error::InvalidInput {
                field: "hand pose".into(),
                value: format!("{:?}", hand.q),
                limit: "non-singular Jacobian".into(),
            })?;
        Ok(JointState { q, qd, qdd })
    }

    /// Joint state for the planner's constraint functions: never fails. Out of reach, the
    /// elbow is clamped just short of singular, so the joint values stay finite and continuous
    /// while the reach constraint pushes the optimiser back.
    pub(crate) fn joint_state_relaxed<T: Real>(
        &self,
        hand: &HandState<T>,
        q_ref: &Vector3<f64>,
    ) -> JointState<T> {
        let [l1, l2, l3] = self.cfg.links;
        let [bx, by, bt] = self.cfg.base;
        let x = hand.q;
        let a3 = x.z - self.cfg.tool_angle;
        let (s3, c3) = a3.sin_cos();
        let wx = x.x - c3 * l3 - bx;
        let wy = x.y - s3 * l3 - by;
        let c_max = (1.0 - (2.0 * self.cfg.singular_sin).powi(2)).sqrt();
        let d2 = wx * wx + wy * wy;
        let c2 = clamp((d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -c_max, c_max);
        let s2 = match self.cfg.elbow {
            Elbow::Positive => (-c2 * c2 + 1.0).sqrt(),
            Elbow::Negative => -(-c2 * c2 + 1.0).sqrt(),
        };
        let q2 = s2.atan2(c2);
        // link 1's direction u(a₁), a₁ = atan2(w) − atan2(l₂s₂, l₁ + l₂c₂), from the wrist
        // vector and the elbow triangle without trigonometry; u(a₂) is u(a₁) turned by q₂
        let (kx, ky) = (c2 * l2 + l1, s2 * l2);
        let k = (d2 * (kx * kx + ky * ky)).sqrt();
        let u1 = Vector2::new(wx * kx + wy * ky, wy * kx - wx * ky) / k;
        let u2 = Vector2::new(u1.x * c2 - u1.y * s2, u1.y * c2 + u1.x * s2);
        let mut q1 = wy.atan2(wx) - ky.atan2(kx) - bt;
        let mut q3 = a3 - bt - q1 - q2;
        // whole turns towards the reference (a constant shift)
        let tau = std::f64::consts::TAU;
        q1 += ((q_ref.x - q1.re()) / tau).round() * tau;
        q3 += ((q_ref.z - q3.re()) / tau).round() * tau;
        let q = Vector3::new(q1, q2, q3);
        let (qd, qdd) = self
            .rates(&[u1, u2, Vector2::new(c3, s3)], s2, hand)
            .unwrap_or_else(|| (Vector3::zeros(), Vector3::zeros()));
        JointState { q, qd, qdd }
    }

    /// Hand state from a joint state (the forward map of [`Planar3R::joint_state`]).
    pub fn hand_state(&self, js: &JointState) -> HandState {
        let j = self.jacobian(&js.q);
        HandState {
            q: self.forward(&js.q),
            qd: j * js.qd,
            qdd: j * js.qdd + self.jdot_qd(&js.q, &js.qd),
        }
    }
}

#[cfg(test)]
mod tests {
    //! Within reach, the planner's relaxed joint state is the strict one; beyond it, finite.
    use super::*;

    #[test]
    fn relaxed_joint_state_equals_the_strict_one_within_reach() {
        for elbow in [Elbow::Positive, Elbow::Negative] {
            let arm = Planar3R::new(ArmConfig {
                elbow,
                ..ArmConfig::default()
            })
            .unwrap();
            let sign = if elbow == Elbow::Positive { 1.0 } else { -1.0 };
            for k in 0..50 {
                let f = k as f64 / 49.0;
                let js = JointState {
                    q: Vector3::new(-1.0 + 2.0 * f, sign * (0.2 + 0.6 * f), 1.4 - 2.8 * f),
                    qd: Vector3::new(1.5 - 3.0 * f, 4.0 * f - 2.0, 15.0 - 30.0 * f),
                    qdd: Vector3::new(10.0 * f - 5.0, 60.0 - 120.0 * f, 90.0 * f - 45.0),
                };
                let hand = arm.hand_state(&js);
                let strict = arm.joint_state(&hand, Some(&js.q)).unwrap();
                let relaxed = arm.joint_state_relaxed(&hand, &js.q);
                assert!((relaxed.q - strict.q).norm() < 1e-12, "{k}: {}", relaxed.q);
                assert!(
                    (relaxed.qd - strict.qd).norm() < 1e-9,
                    "{k}: {}",
                    relaxed.qd
                );
                assert!(
                    (relaxed.qdd - strict.qdd).norm() < 1e-7,
                    "{k}: {}",
                    relaxed.qdd
                );
                assert!((relaxed.qdd - js.qdd).norm() < 1e-7, "{k}: {}", relaxed.qdd);
            }
            // out of reach the elbow is clamped short of singular: finite rates
            let far: HandState = HandState {
                q: Vector3::new(1.5, 0.0, 0.0),
                qd: Vector3::new(0.1, 0.2, 1.0),
                qdd: Vector3::new(1.0, -1.0, 5.0),
            };
            let js = arm.joint_state_relaxed(&far, &Vector3::zeros());
            assert!(
                js.q.iter()
                    .chain(&js.qd)
                    .chain(&js.qdd)
                    .all(|v| v.is_finite())
            );
            assert!(arm.joint_state(&far, None).is_err());
        }
    }
}
