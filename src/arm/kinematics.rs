//! Forward and inverse kinematics, the Jacobian and joint rates of the planar 3R arm.
use nalgebra::{Matrix3, Vector3};

use super::config::{ArmConfig, Elbow};
use crate::dynamics::HandState;
use crate::error::{Error, Result};

/// Joint positions, velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// `q` (rad).
    pub q: Vector3<f64>,
    /// `q̇` (rad/s).
    pub qd: Vector3<f64>,
    /// `q̈` (rad/s²).
    pub qdd: Vector3<f64>,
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
    pub fn wrist_distance(&self, x: &Vector3<f64>) -> f64 {
        let [_, _, l3] = self.cfg.links;
        let [bx, by, _] = self.cfg.base;
        let a3 = x.z - self.cfg.tool_angle;
        let wx = x.x - l3 * a3.cos() - bx;
        let wy = x.y - l3 * a3.sin() - by;
        wx.hypot(wy)
    }

    /// Analytic IK on the configured elbow branch. Errors when the wrist is out of reach or
    /// the pose is singular.
    pub fn inverse(&self, x: &Vector3<f64>) -> Result<Vector3<f64>> {
        crate::error::check::finite_all("hand pose", x.as_slice())?;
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
                value: format!("[{:.4}, {:.4}, {:.4}]", x.x, x.y, x.z),
                limit: format!(
                    "reachable: wrist distance {:.4} m within [{:.4}, {:.4}] m",
                    d2.sqrt(),
                    (l1 - l2).abs(),
                    l1 + l2
                ),
            });
        }
        let s2_mag = (1.0 - c2 * c2).sqrt();
        if s2_mag < self.cfg.singular_sin {
            return Err(Error::InvalidInput {
                field: "hand pose".into(),
                value: format!("[{:.4}, {:.4}, {:.4}]", x.x, x.y, x.z),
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
        let wrap = |a: f64| {
            (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        Ok(Vector3::new(wrap(q1), q2, wrap(q3)))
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
        let lu = self.jacobian(&q).lu();
        let qd = lu.solve(&hand.qd).ok_or_else(|| Error::InvalidInput {
            field: "hand pose".into(),
            value: format!("{:?}", hand.q),
            limit: "non-singular Jacobian".into(),
        })?;
        let rhs = hand.qdd - self.jdot_qd(&q, &qd);
        let qdd = lu.solve(&rhs).ok_or_else(|| Error::InvalidInput {
            field: "hand pose".into(),
            value: format!("{:?}", hand.q),
            limit: "non-singular Jacobian".into(),
        })?;
        Ok(JointState { q, qd, qdd })
    }

    /// Joint state for the planner's constraint functions: never fails. Out of reach, the
    /// elbow is clamped just short of singular, so the joint values stay finite and continuous
    /// while the reach constraint pushes the optimiser back.
    pub(crate) fn joint_state_relaxed(&self, hand: &HandState, q_ref: &Vector3<f64>) -> JointState {
        let [l1, l2, l3] = self.cfg.links;
        let [bx, by, bt] = self.cfg.base;
        let x = hand.q;
        let a3 = x.z - self.cfg.tool_angle;
        let wx = x.x - l3 * a3.cos() - bx;
        let wy = x.y - l3 * a3.sin() - by;
        let c_max = (1.0 - (2.0 * self.cfg.singular_sin).powi(2)).sqrt();
        let c2 = ((wx * wx + wy * wy - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-c_max, c_max);
        let s2 = match self.cfg.elbow {
            Elbow::Positive => (1.0 - c2 * c2).sqrt(),
            Elbow::Negative => -(1.0 - c2 * c2).sqrt(),
        };
        let q2 = s2.atan2(c2);
        let mut q1 = wy.atan2(wx) - (l2 * s2).atan2(l1 + l2 * c2) - bt;
        let mut q3 = a3 - bt - q1 - q2;
        q1 += ((q_ref.x - q1) / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        q3 += ((q_ref.z - q3) / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        let q = Vector3::new(q1, q2, q3);
        let lu = self.jacobian(&q).lu();
        let qd = lu.solve(&hand.qd).unwrap_or_else(Vector3::zeros);
        let qdd = lu
            .solve(&(hand.qdd - self.jdot_qd(&q, &qd)))
            .unwrap_or_else(Vector3::zeros);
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
