//! Sliding dynamics, forward (eq. 14-17) and inverse (eq. 17 with 18-20).
use nalgebra::{Vector2, Vector3};

use super::GraspModel;
use super::hand::HandState;
use super::relative::RelativeMotion;
use super::sticking::ObjectState;
use crate::error::{Error, Result};

/// Relative speeds below this (m/s, in the `M`-weighted norm) count as zero slip.
pub const ZERO_SLIP: f64 = 1e-12;

/// The contact centre's offset `r_f = p_f − p_o` and the relative twist ν of the hand with
/// respect to the object at the CM: `ν = G(r_f)⁻ᵀ q̇_f − q̇_o`, so each contact slips with
/// `vᵢ = Gᵢᵀ ν` (eq. 14).
pub fn relative_twist(
    object: &ObjectState,
    q_f: &Vector3<f64>,
    qd_f: &Vector3<f64>,
) -> (Vector2<f64>, Vector3<f64>) {
    let r = Vector2::new(q_f.x - object.q.x, q_f.y - object.q.y);
    let nu = Vector3::new(
        qd_f.x + qd_f.z * r.y - object.qd.x,
        qd_f.y - qd_f.z * r.x - object.qd.y,
        qd_f.z - object.qd.z,
    );
    (r, nu)
}

/// `‖ν‖` weighted by `M/m`: translation speed plus rotation times the radius of gyration.
pub(crate) fn slip_speed(model: &dyn GraspModel, nu: &Vector3<f64>) -> f64 {
    let m = model.mass_matrix();
    (nu.dot(&(m * nu)) / m[(0, 0)]).sqrt()
}

/// Result of the forward dynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingAccel {
    /// Object acceleration `q̈_o` (eq. 16).
    pub qdd_o: Vector3<f64>,
    /// Friction wrench on the object, 𝓑⁺ (`Σ Gᵢ Γᵢ(vᵢ)`).
    pub friction: Vector3<f64>,
    /// Relative motion in the body frame, `r_fᴮ, ṙ_fᴮ, r̈_fᴮ` (eq. 15, 17, 20).
    pub relative: RelativeMotion,
    /// Whether the contacts slip (false: the grasp holds, `r̈_fᴮ = 0`).
    pub sliding: bool,
}

/// Forward dynamics (eq. 17): the object's and the relative acceleration for a given hand
/// acceleration. At zero slip the grasp sticks if it can (`s(w) ≤ 1`); otherwise slip starts
/// in the maximum-dissipation direction ([`crate::friction::GraspLimitSurface::slip_onset`]).
pub fn forward_sliding(
    model: &dyn GraspModel,
    object: &ObjectState,
    hand: &HandState,
) -> Result<SlidingAccel> {
    let (r_f, nu) = relative_twist(object, &hand.q, &hand.qd);
    let gls = model.limit_surface(&r_f, hand.q.z)?;
    let m = model.mass_matrix();
    let m_inv = m.try_inverse().ok_or_else(|| Error::InvalidInput {
        field: "mass matrix".into(),
        value: format!("{m:?}"),
        limit: "invertible".into(),
    })?;
    let world_rel = |qdd_o: &Vector3<f64>| RelativeMotion {
        r: hand.q - object.q,
        rd: hand.qd - object.qd,
        rdd: hand.qdd - qdd_o,
    };
    let (friction, sliding) = if slip_speed(model, &nu) > ZERO_SLIP {
        (gls.sliding_wrench(&nu), true)
    } else {
        let r_b = object.relative_pose(&hand.q);
        let (_, qdd_stick) = super::sticking::stuck_object(hand, &r_b);
        let w_req = m * qdd_stick - model.gravity();
        match gls.slip_onset(&m, &w_req)? {
            None => (w_req, false),
            Some(delta) => (gls.sliding_wrench(&delta), true),
        }
    };
    let qdd_o = m_inv * (friction + model.gravity());
    let relative = world_rel(&qdd_o).to_body(object.q.z, object.qd.z, qdd_o.z);
    Ok(SlidingAccel {
        qdd_o,
        friction,
        relative,
        sliding,
    })
}

/// Inverse dynamics: the hand acceleration `q̈_f` that makes the grasp slide with body-frame
/// relative acceleration `r_b_dd` from the current state. While slipping the friction is set
/// by the state alone, so `q̈_f = r̈_f + M⁻¹[Σ Gᵢ Γᵢ(vᵢ) + g]` with `r̈_f` from eq. 20. At zero
/// slip the slip must start along `T r̈_fᴮ` (the 3-DOF form of §III-B "initiate slip").
pub fn inverse_sliding(
    model: &dyn GraspModel,
    object: &ObjectState,
    q_f: &Vector3<f64>,
    qd_f: &Vector3<f64>,
    r_b_dd: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    crate::error::check::finite_all("r_b_dd", r_b_dd.as_slice())?;
    let (r_f, nu) = relative_twist(object, q_f, qd_f);
    let gls = model.limit_surface(&r_f, q_f.z)?;
    let m = model.mass_matrix();
    let direction = if slip_speed(model, &nu) > ZERO_SLIP {
        nu
    } else {
        if r_b_dd.norm() == 0.0 {
            return Err(Error::InvalidInput {
                field: "r_b_dd".into(),
                value: "0".into(),
                limit: "nonzero at zero slip (a grasp that does not slide is the sticking problem, eq. 13)".into(),
            });
        }
        // v = T r̈ᴮ at the contact centre, ν = G(r_f)⁻ᵀ v.
        let v = super::relative::T(object.q.z) * r_b_dd;
        Vector3::new(v.x + r_f.y * v.z, v.y - r_f.x * v.z, v.z)
    };
    let qdd_o = m
        .try_inverse()
        .map(|mi| mi * (gls.sliding_wrench(&direction) + model.gravity()))
        .ok_or_else(|| Error::InvalidInput {
            field: "mass matrix".into(),
            value: format!("{m:?}"),
            limit: "invertible".into(),
        })?;
    let body = RelativeMotion {
        r: q_f - object.q,
        rd: qd_f - object.qd,
        rdd: Vector3::zeros(),
    }
    .to_body(object.q.z, object.qd.z, qdd_o.z);
    let world = RelativeMotion {
        rdd: *r_b_dd,
        ..body
    }
    .to_world(object.q.z, object.qd.z, qdd_o.z);
    Ok(world.rdd + qdd_o)
}
