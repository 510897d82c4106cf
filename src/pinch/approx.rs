//! The sheared-ellipsoid approximation of the pad limit surfaces, eq. 44-52.
//!
//! In 𝓕′ the ellipsoid `f_eᵀ A_e f_e = 1` with `A_e = diag(s₁⁻², s₂⁻², s₃⁻²)`,
//! `s₁ = s₂ = μ|f_N|`, `s₃ = c a μ|f_N|` (eq. 44) is sheared by `m_z = m_{z,e} + κ f_{x,e}`
//! (eq. 45), `κ(γ) = −f_g γ / f_N2` (eq. 48, from `m_z* = −μ f_g γ`, eq. 47), giving
//! `A_m = D⁻¹ A_e D⁻ᵀ` (eq. 50). Finger 1 is the case γ = 0 (κ = 0) with its own `|f_N1|`.
//! Rotating into 𝓕⁺ by `R^{𝓕′𝓕⁺}(φ)`, `φ = atan2(y_rf, x_rf)` (eq. 51) gives
//! `A = R⁻¹ A_m R⁻ᵀ` (eq. 52).
use nalgebra::{Matrix3, Vector2, Vector3};

use super::params::{Finger, PinchParams};
use crate::dynamics::GraspModel;
use crate::error::Result;
use crate::friction::{Contact, EllipsoidLs, GraspLimitSurface};

/// `κ(γ) = −f_g γ / f_N2` (eq. 48), m. Zero for finger 1.
pub fn kappa(params: &PinchParams, finger: Finger, gamma: f64) -> f64 {
    match finger {
        Finger::One => 0.0,
        Finger::Two => -params.f_g() * gamma / params.f_n2(),
    }
}

/// `A_m` (eq. 50): the pad limit surface in 𝓕′ (y′ from the CM towards the pad centre).
pub fn limit_surface_local(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
) -> Result<EllipsoidLs> {
    params.validate()?;
    let (l, l_inv) = a_m_factor(params, finger, gamma)?;
    Ok(EllipsoidLs::from_factor(l, l_inv))
}

/// A factor of `A_m = D⁻¹ A_e D⁻ᵀ` (eq. 50) and its inverse, for validated parameters after
/// checking γ: `A_m = L Lᵀ` with `L = D⁻¹ A_e^{1/2}`, `A_e^{1/2} = diag(s₁⁻¹, s₁⁻¹, s₃⁻¹)`
/// (eq. 44), so `L⁻¹ = A_e^{−1/2} D` with the shear `D` of eq. 45 (`m_z = m_{z,e} + κ f_{x,e}`).
fn a_m_factor(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
) -> Result<(Matrix3<f64>, Matrix3<f64>)> {
    params.check_gamma(gamma)?;
    let f_n = params.normal_force(finger);
    let s1 = params.mu * f_n;
    let s3 = params.c * params.a * params.mu * f_n;
    let k = kappa(params, finger, gamma);
    let d_inv = Matrix3::new(1.0, 0.0, -k, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let d = Matrix3::new(1.0, 0.0, k, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let a_e_sqrt = Vector3::new(1.0 / s1, 1.0 / s1, 1.0 / s3);
    let a_e_sqrt_inv = Vector3::new(s1, s1, s3);
    Ok((
        d_inv * Matrix3::from_diagonal(&a_e_sqrt),
        Matrix3::from_diagonal(&a_e_sqrt_inv) * d,
    ))
}

/// `A` (eq. 52): the pad limit surface in 𝓕⁺ for the pad centre at `r_f` from the CM
/// (world-aligned axes).
pub fn limit_surface(
    params: &PinchParams,
    finger: Finger,
    r_f: &Vector2<f64>,
) -> Result<EllipsoidLs> {
    params.validate()?;
    pad_limit_surface(params, finger, r_f)
}

/// [`limit_surface`] for validated parameters (a [`PinchGrasp`]'s, checked once when it was
/// built: its limit surface is rebuilt at every step of a slip). In closed form: with
/// `A_m = L_m L_mᵀ` ([`a_m_factor`]) and `R = R^{𝓕′𝓕⁺}(φ)` of eq. 51 orthogonal,
/// `A = Rᵀ A_m R = (Rᵀ L_m)(Rᵀ L_m)ᵀ` and `(Rᵀ L_m)⁻¹ = L_m⁻¹ R`; `φ = atan2(y_rf, x_rf)`
/// enters only as `sin φ = y_rf/γ`, `cos φ = x_rf/γ`.
fn pad_limit_surface(
    params: &PinchParams,
    finger: Finger,
    r_f: &Vector2<f64>,
) -> Result<EllipsoidLs> {
    let gamma = r_f.norm();
    let (l_m, l_m_inv) = a_m_factor(params, finger, gamma)?;
    // at γ = 0, φ = atan2(0, 0) = 0
    let (s, c) = if gamma > 0.0 {
        (r_f.y / gamma, r_f.x / gamma)
    } else {
        (0.0, 1.0)
    };
    let r = Matrix3::new(s, -c, 0.0, c, s, 0.0, 0.0, 0.0, 1.0);
    Ok(EllipsoidLs::from_factor(r.transpose() * l_m, l_m_inv * r))
}

/// The pinch grasp as a [`GraspModel`]: both pads at the hand's contact centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinchGrasp {
    params: PinchParams,
}

impl PinchGrasp {
    /// A pinch grasp with validated parameters.
    pub fn new(params: PinchParams) -> Result<Self> {
        params.validate()?;
        Ok(Self { params })
    }

    /// Object and gripper parameters (validated).
    pub fn params(&self) -> &PinchParams {
        &self.params
    }
}

impl GraspModel for PinchGrasp {
    fn mass_matrix(&self) -> Matrix3<f64> {
        self.params.mass_matrix()
    }

    fn gravity(&self) -> Vector3<f64> {
        self.params.gravity_in_plane()
    }

    fn limit_surface(&self, r_f: &Vector2<f64>, _theta_f: f64) -> Result<GraspLimitSurface> {
        GraspLimitSurface::new(vec![
            Contact {
                r_f: *r_f,
                ls: pad_limit_surface(&self.params, Finger::One, r_f)?,
            },
            Contact {
                r_f: *r_f,
                ls: pad_limit_surface(&self.params, Finger::Two, r_f)?,
            },
        ])
    }
}
