//! Arm parameters with Table I/II defaults.
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// Elbow branch of the analytic IK: the sign of `q₂`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    /// `q₂ > 0`.
    Positive,
    /// `q₂ < 0`.
    Negative,
}

/// The joints by index with the WAM joints they stand for (§IX: joints 1, 4 and 6).
pub const JOINT_NAMES: [&str; 3] = ["q1 (WAM joint 1)", "q2 (WAM joint 4)", "q3 (WAM joint 6)"];

/// The planar 3R arm. SI units, radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmConfig {
    /// Link lengths (m): WAM 1→4, 4→6, 6→pad centre (Table II: 0.552, 0.303, 0.287).
    pub links: [f64; 3],
    /// Base placement `[x, y, θ]` in the world (m, m, rad).
    pub base: [f64; 3],
    /// Mount angle of the pad frame 𝓕 on the last link (rad): `θ_f = θ_base + q₁ + q₂ + q₃ +
    /// tool_angle`. The paper does not give it; it decides which hand orientations joint 6's
    /// range can reach. Default π (the pad frame's x axis points back along the last link):
    /// with 0 the §IX-A regrasp needs joint 6 beyond its ±1.6 rad range.
    pub tool_angle: f64,
    /// Joint position lower limits (rad); WAM joints 1, 4, 6 (Barrett's ranges ±2.6, −0.9…3.1, ±1.6).
    pub q_min: [f64; 3],
    /// Joint position upper limits (rad).
    pub q_max: [f64; 3],
    /// Joint speed limits |q̇| (rad/s), Table I: 2, 5, 20.
    pub qd_max: [f64; 3],
    /// Joint acceleration limits |q̈| (rad/s²), Table I: 12, 80, 100.
    pub qdd_max: [f64; 3],
    /// Elbow branch used along a whole trajectory.
    pub elbow: Elbow,
    /// Poses with `|sin q₂|` below this are singular (errors).
    pub singular_sin: f64,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            links: [0.552, 0.303, 0.287],
            base: [0.0, 0.0, 0.0],
            tool_angle: std::f64::consts::PI,
            q_min: [-2.6, -0.9, -1.6],
            q_max: [2.6, 3.1, 1.6],
            qd_max: [2.0, 5.0, 20.0],
            qdd_max: [12.0, 80.0, 100.0],
            elbow: Elbow::Positive,
            singular_sin: 1e-3,
        }
    }
}

impl ArmConfig {
    /// Checks every field; errors name the field and its limit.
    pub fn validate(&self) -> Result<&Self> {
        for i in 0..3 {
            check::positive(&format!("arm.links[{i}]"), self.links[i])?;
            check::finite(&format!("arm.base[{i}]"), self.base[i])?;
            check::finite(&format!("arm.q_min[{i}]"), self.q_min[i])?;
            check::greater_than(
                &format!("arm.q_max[{i}]"),
                self.q_max[i],
                &format!("arm.q_min[{i}]"),
                self.q_min[i],
            )?;
            check::positive(&format!("arm.qd_max[{i}]"), self.qd_max[i])?;
            check::positive(&format!("arm.qdd_max[{i}]"), self.qdd_max[i])?;
        }
        check::finite("arm.tool_angle", self.tool_angle)?;
        check::positive("arm.singular_sin", self.singular_sin)?;
        if self.singular_sin >= 1.0 {
            return Err(Error::InvalidInput {
                field: "arm.singular_sin".into(),
                value: check::show(self.singular_sin, None),
                limit: "< 1".into(),
            });
        }
        Ok(self)
    }
}
