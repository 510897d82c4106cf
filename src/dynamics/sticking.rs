//! Sticking dynamics, eq. 13: the object rides rigidly in the hand.
use nalgebra::{Matrix2, Vector2, Vector3};

use super::GraspModel;
use super::hand::HandState;
use crate::error::Result;
use crate::friction::GraspLimitSurface;

/// Pose and twist of the object CM, `q_o = [x, y, θ]` and `q̇_o` (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// `q_o`.
    pub q: Vector3<f64>,
    /// `q̇_o`.
    pub qd: Vector3<f64>,
}

impl ObjectState {
    /// The body-frame grasp `r_fᴮ = [R(θ)ᵀ(p_f − p_o), θ_f − θ]` for hand pose `q_f`.
    pub fn relative_pose(&self, q_f: &Vector3<f64>) -> Vector3<f64> {
        let d = super::relative::T(self.q.z).transpose() * (q_f - self.q);
        Vector3::new(d.x, d.y, q_f.z - self.q.z)
    }
}

/// The object's state and acceleration when it is stuck at body-frame grasp `r_b` in a hand
/// moving as `hand`: `θ = θ_f − r_θ`, `p_o = p_f − R(θ) r_xy` and its derivatives.
pub fn stuck_object(hand: &HandState, r_b: &Vector3<f64>) -> (ObjectState, Vector3<f64>) {
    let theta = hand.q.z - r_b.z;
    let (w, alpha) = (hand.qd.z, hand.qdd.z);
    let (s, c) = theta.sin_cos();
    let rot = Matrix2::new(c, -s, s, c);
    let r = Vector2::new(r_b.x, r_b.y);
    let rr = rot * r;
    // R' = ω R S with S = [[0, −1], [1, 0]]; R S r = (−rr_y, rr_x).
    let rsr = Vector2::new(-rr.y, rr.x);
    let p = Vector2::new(hand.q.x, hand.q.y) - rr;
    let pd = Vector2::new(hand.qd.x, hand.qd.y) - rsr * w;
    let pdd = Vector2::new(hand.qdd.x, hand.qdd.y) - rsr * alpha + rr * (w * w);
    (
        ObjectState {
            q: Vector3::new(p.x, p.y, theta),
            qd: Vector3::new(pd.x, pd.y, w),
        },
        Vector3::new(pdd.x, pdd.y, alpha),
    )
}

/// What sticking at `r_b` requires of the grasp right now.
#[derive(Debug, Clone)]
pub struct StickingRequirement {
    /// The object's state while stuck.
    pub object: ObjectState,
    /// Its acceleration `q̈_o`.
    pub qdd: Vector3<f64>,
    /// The friction wrench sticking needs, `w = M q̈_o − g` (eq. 13), frame 𝓑⁺.
    pub wrench: Vector3<f64>,
    /// The grasp limit surface at this configuration.
    pub gls: GraspLimitSurface,
}

/// The wrench the grasp must supply to keep the object stuck at `r_b` (eq. 13).
pub fn sticking_wrench(
    model: &dyn GraspModel,
    hand: &HandState,
    r_b: &Vector3<f64>,
) -> Result<StickingRequirement> {
    let (object, qdd) = stuck_object(hand, r_b);
    let r_f = Vector2::new(hand.q.x - object.q.x, hand.q.y - object.q.y);
    let gls = model.limit_surface(&r_f, hand.q.z)?;
    let wrench = model.mass_matrix() * qdd - model.gravity();
    Ok(StickingRequirement {
        object,
        qdd,
        wrench,
        gls,
    })
}
