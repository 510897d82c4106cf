//! The planar 3R arm standing for the WAM's joints 1, 4 and 6 (§IX): link lengths from
//! Table II, velocity and acceleration limits from Table I. The end effector is the pads'
//! contact centre and the hand orientation is `θ_f = θ_base + q₁ + q₂ + q₃`.
//!
//! Inverse kinematics is analytic with both elbow branches; joint rates follow from the task
//! derivatives, `q̇ = J⁻¹ẋ` and `q̈ = J⁻¹(ẍ − J̇q̇)`. Singular (`sin q₂ ≈ 0`) and unreachable
//! poses are errors, not NaNs.

mod config;
mod kinematics;

pub use config::{ArmConfig, Elbow, JOINT_NAMES};
pub use kinematics::{JointState, Planar3R};
