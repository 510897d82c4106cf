//! Limit-surface identification in simulation: the plate is servoed through steady relative
//! twists against a still hand and the time-averaged friction wrench is compared with the
//! model's pinch limit surface (pads 1 and 2, eq. 44-52), at the pad centre in frame 𝓕′.
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::model::{KEYFRAME_Q, TestbedParams};
use super::testbed::{Testbed, mj_err};
use crate::error::{Result, check};
use crate::friction::{Contact, GraspLimitSurface};
use crate::pinch::{Finger, PinchParams, limit_surface_local};

/// One probe: a steady relative twist and the wrench it met.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LsProbe {
    /// What the probe is (translation, pad-centre rotation, COR at l).
    pub kind: String,
    /// Twist of the pads relative to the plate at the pad centre, 𝓕′ (m/s, m/s, rad/s).
    pub twist: [f64; 3],
    /// Time-averaged friction wrench on the plate about the pad centre, 𝓕′ (N, N, N·m).
    pub measured: [f64; 3],
    /// The model's sliding wrench `Σ Γᵢ(ν)` for the same twist.
    pub model: [f64; 3],
    /// Radial error: the measured wrench's utilization of the model LS, minus 1.
    pub radial_error: f64,
    /// Angle between measured and model wrench in the normalised space
    /// `(f_x/μΣf_N, f_y/μΣf_N, m_z/(c a μ Σf_N))` (deg).
    pub direction_error_deg: f64,
}

fn pinch_gls(p: &PinchParams, gamma: f64) -> Result<GraspLimitSurface> {
    GraspLimitSurface::new(vec![
        Contact {
            r_f: Vector2::zeros(),
            ls: limit_surface_local(p, Finger::One, gamma)?,
        },
        Contact {
            r_f: Vector2::zeros(),
            ls: limit_surface_local(p, Finger::Two, gamma)?,
        },
    ])
}

/// The probe twists: translations in 8 directions, ± rotation about the pad centre, and
/// centres of rotation at 0.5a, a, 2a in 4 directions, both senses.
fn probes(a: f64, speed: f64) -> Vec<(String, Vector3<f64>)> {
    let mut out = Vec::new();
    for k in 0..8 {
        let b = k as f64 * std::f64::consts::FRAC_PI_4;
        out.push((
            format!("translation {:.0} deg", b.to_degrees()),
            Vector3::new(speed * b.cos(), speed * b.sin(), 0.0),
        ));
    }
    for s in [1.0, -1.0] {
        out.push((
            format!("rotation about the pad centre ({s:+})"),
            Vector3::new(0.0, 0.0, s * speed / a),
        ));
    }
    for l in [0.5 * a, a, 2.0 * a] {
        for k in 0..4 {
            let b = k as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
            let c = Vector2::new(l * b.cos(), l * b.sin());
            for s in [1.0, -1.0] {
                let w = s * speed / l.max(a);
                out.push((
                    format!("COR at {:.2} a, {:.0} deg ({s:+})", l / a, b.to_degrees()),
                    Vector3::new(w * c.y, -w * c.x, w),
                ));
            }
        }
    }
    out
}

/// Runs the identification at pad distance `gamma` (m) from the plate's CM.
pub fn identify_limit_surface(params: &TestbedParams, gamma: f64) -> Result<Vec<LsProbe>> {
    params.validate()?;
    params.pinch.check_gamma(gamma)?;
    check::finite("gamma", gamma)?;
    let p = PinchParams {
        mu: params.mu_true,
        ..params.pinch
    };
    let gls = pinch_gls(&p, gamma)?;
    let sum_n = p.f_n1().abs() + p.f_n2();
    let (s1, s3) = (p.mu * sum_n, p.c * p.a * p.mu * sum_n);
    let norm = |f: &Vector3<f64>| Vector3::new(f.x / s1, f.y / s1, f.z / s3);
    let dt = params.timestep;
    let (n_transient, n_average) = ((0.02 / dt) as usize, (0.04 / dt) as usize);
    let q = Vector3::from(KEYFRAME_Q);
    let mut out = Vec::new();
    for (kind, nu) in probes(p.a, 0.05) {
        let mut tb = Testbed::new(params)?;
        // pad at (0, γ) in the plate frame: 𝓕′ coincides with the hand's axes
        tb.place(&q, &Vector3::new(0.0, gamma, 0.0));
        for k in 0..200 {
            if k % 2 == 0 {
                tb.control(&q, &Vector3::zeros(), &Vector3::zeros(), 2500.0, 100.0);
            }
            tb.step();
        }
        // plate twist relative to the hand at its CM (0, −γ): −ν at the pad, moved to the CM
        let w = -nu.z;
        let v_cm = Vector3::new(-nu.x + w * gamma, -nu.y, w);
        tb.set_relative_velocity(&v_cm);
        let mut sum = Vector3::zeros();
        for k in 0..(n_transient + n_average) {
            if k % 2 == 0 {
                tb.control(&q, &Vector3::zeros(), &Vector3::zeros(), 2500.0, 100.0);
            }
            let applied = tb.servo_plate(&v_cm, 0.002);
            tb.step();
            if k >= n_transient {
                sum += applied;
            }
        }
        // a probe MuJoCo declared unstable (it reset the state) measured nothing
        if let Some(w) = tb.instability() {
            return Err(mj_err(
                &format!("limit-surface probe '{kind}'"),
                format!("unstable ({w}); MuJoCo reset its state"),
            ));
        }
        // friction on the plate balances the servo force; move the moment to the pad centre
        let f_cm = -sum / n_average as f64;
        let measured = Vector3::new(f_cm.x, f_cm.y, f_cm.z + gamma * f_cm.x);
        let model = gls.sliding_wrench(&nu);
        let s = gls.utilization(&measured)?.s;
        let (a, b) = (norm(&measured), norm(&model));
        let angle = (a.dot(&b) / (a.norm() * b.norm()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        out.push(LsProbe {
            kind,
            twist: nu.into(),
            measured: measured.into(),
            model: model.into(),
            radial_error: s - 1.0,
            direction_error_deg: angle,
        });
    }
    Ok(out)
}
