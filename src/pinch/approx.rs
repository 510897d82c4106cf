//! The sheared-ellipsoid approximation of the pad limit surfaces, eq. 44-52.
//!
//! In 𝓕′ the ellipsoid `f_eᵀ A_e f_e = 1` with `A_e = diag(s₁⁻², s₂⁻², s₃⁻²)`,
//! `s₁ = s₂ = μ|f_N|`, `s₃ = c a μ|f_N|` (eq. 44) is sheared by `m_z = m_{z,e} + κ f_{x,e}`
//! (eq. 45), `κ(γ) = −f_g γ / f_N2` (eq. 48, from `m_z* = −μ f_g γ`, eq. 47), giving
//! `A_m = D⁻¹ A_e D⁻ᵀ` (eq. 50). Finger 1 is the case γ = 0 (κ = 0) with its own `|f_N1|`.
//! Rotating into 𝓕⁺ by `R^{𝓕′𝓕⁺}(φ)`, `φ = atan2(y_rf, x_rf)` (eq. 51) gives
//! `A = R⁻¹ A_m R⁻ᵀ` (eq. 52).
use nalgebra::{Matrix3, Vector2, Vector3};

use super::params::{Finger, PinchParams, gamma_within};
use crate::dynamics::GraspModel;
use crate::error::Result;
use crate::friction::{
    Contact, EllipsoidLs, GraspLimitSurface, ellipsoid_gamma, transform_wrench_to_body, wrench_map,
};

/// `κ(γ) = −f_g γ / f_N2` (eq. 48), m. Zero for finger 1.
pub fn kappa(params: &PinchParams, finger: Finger, gamma: f64) -> f64 {
    match finger {
        Finger::One => 0.0,
        Finger::Two => kappa2(params.f_g(), params.f_n2(), gamma),
    }
}

/// Finger 2's `κ(γ) = −f_g γ / f_N2` (eq. 48) from `f_g` and `f_N2`.
fn kappa2(f_g: f64, f_n2: f64, gamma: f64) -> f64 {
    -f_g * gamma / f_n2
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
    Ok(shear_factor(
        semi_axes(params, finger),
        kappa(params, finger, gamma),
    ))
}

/// The diagonals of `A_e^{1/2}` and `A_e^{−1/2}` on `finger`: `(s₁⁻¹, s₁⁻¹, s₃⁻¹)` and
/// `(s₁, s₁, s₃)`, `s₁ = μ|f_N|`, `s₃ = c a μ|f_N|` (eq. 44).
fn semi_axes(params: &PinchParams, finger: Finger) -> (Vector3<f64>, Vector3<f64>) {
    let f_n = params.normal_force(finger);
    let s1 = params.mu * f_n;
    let s3 = params.c * params.a * params.mu * f_n;
    (
        Vector3::new(1.0 / s1, 1.0 / s1, 1.0 / s3),
        Vector3::new(s1, s1, s3),
    )
}

/// `(L, L⁻¹) = (D⁻¹ A_e^{1/2}, A_e^{−1/2} D)` ([`a_m_factor`]) for the diagonals of
/// [`semi_axes`] and shear κ = `k`.
fn shear_factor(
    (a_e_sqrt, a_e_sqrt_inv): (Vector3<f64>, Vector3<f64>),
    k: f64,
) -> (Matrix3<f64>, Matrix3<f64>) {
    let d_inv = Matrix3::new(1.0, 0.0, -k, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    (
        d_inv * Matrix3::from_diagonal(&a_e_sqrt),
        Matrix3::from_diagonal(&a_e_sqrt_inv) * shear(k),
    )
}

/// The shear `D` of eq. 45 with κ = `k`.
fn shear(k: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, k, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
}

/// `A` (eq. 52): the pad limit surface in 𝓕⁺ for the pad centre at `r_f` from the CM
/// (world-aligned axes).
pub fn limit_surface(
    params: &PinchParams,
    finger: Finger,
    r_f: &Vector2<f64>,
) -> Result<EllipsoidLs> {
    params.validate()?;
    let gamma = r_f.norm();
    let (l_m, l_m_inv) = a_m_factor(params, finger, gamma)?;
    let r = pad_rotation(r_f, gamma);
    Ok(EllipsoidLs::from_factor(r.transpose() * l_m, l_m_inv * r))
}

/// `R = R^{𝓕′𝓕⁺}(φ)` of eq. 51 for the pad centre at `r_f`, `γ = |r_f|`. In closed form: with
/// `A_m = L_m L_mᵀ` ([`a_m_factor`]) and `R` orthogonal, `A = Rᵀ A_m R = (Rᵀ L_m)(Rᵀ L_m)ᵀ`
/// and `(Rᵀ L_m)⁻¹ = L_m⁻¹ R`; `φ = atan2(y_rf, x_rf)` enters only as `sin φ = y_rf/γ`,
/// `cos φ = x_rf/γ`.
fn pad_rotation(r_f: &Vector2<f64>, gamma: f64) -> Matrix3<f64> {
    // at γ = 0, φ = atan2(0, 0) = 0
    let (s, c) = if gamma > 0.0 {
        (r_f.y / gamma, r_f.x / gamma)
    } else {
        (0.0, 1.0)
    };
    Matrix3::new(s, -c, 0.0, c, s, 0.0, 0.0, 0.0, 1.0)
}

/// The pinch grasp as a [`GraspModel`]: both pads at the hand's contact centre.
///
/// Holds what its limit surfaces need that does not depend on the grasp configuration, each
/// computed once by the same expressions as [`limit_surface`] (so bit for bit the same
/// values): the dynamics ask for the limit surface at every integration stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinchGrasp {
    params: PinchParams,
    mass: Matrix3<f64>,
    gravity: Vector3<f64>,
    gamma_max: f64,
    /// `f_g` and `f_N2`, for κ(γ) of finger 2 (eq. 48).
    f_g: f64,
    f_n2: f64,
    /// Finger 1's factor `(L_m, L_m⁻¹)` of [`a_m_factor`]: with κ = 0 it does not depend on γ.
    pad1: (Matrix3<f64>, Matrix3<f64>),
    /// Finger 2's `A_e^{1/2}` and `A_e^{−1/2}` diagonals (eq. 44).
    pad2_axes: (Vector3<f64>, Vector3<f64>),
}

impl PinchGrasp {
    /// A pinch grasp with validated parameters.
    pub fn new(params: PinchParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            mass: params.mass_matrix(),
            gravity: params.gravity_in_plane(),
            gamma_max: params.gamma_max(),
            f_g: params.f_g(),
            f_n2: params.f_n2(),
            pad1: a_m_factor(&params, Finger::One, 0.0)?,
            pad2_axes: semi_axes(&params, Finger::Two),
        })
    }

    /// Object and gripper parameters (validated).
    pub fn params(&self) -> &PinchParams {
        &self.params
    }

    /// Both pads' factors `(Rᵀ L_m, L_m⁻¹ R)` at `r_f` as in [`limit_surface`], γ checked.
    fn pad_factors(&self, r_f: &Vector2<f64>) -> Result<[(Matrix3<f64>, Matrix3<f64>); 2]> {
        let (gamma, k) = self.shear(r_f)?;
        let r = pad_rotation(r_f, gamma);
        let pad2 = shear_factor(self.pad2_axes, k);
        Ok([self.pad1, pad2].map(|(l_m, l_m_inv)| (r.transpose() * l_m, l_m_inv * r)))
    }

    /// The inverse factors `L_m⁻¹ R` of [`PinchGrasp::pad_factors`] alone.
    fn pad_inverse_factors(&self, r_f: &Vector2<f64>) -> Result<[Matrix3<f64>; 2]> {
        let (gamma, k) = self.shear(r_f)?;
        let r = pad_rotation(r_f, gamma);
        let pad2 = Matrix3::from_diagonal(&self.pad2_axes.1) * shear(k);
        Ok([self.pad1.1 * r, pad2 * r])
    }

    /// γ = |r_f|, checked against γ_max, and finger 2's κ(γ) (eq. 48).
    fn shear(&self, r_f: &Vector2<f64>) -> Result<(f64, f64)> {
        let gamma = gamma_within(r_f.norm(), self.gamma_max)?;
        Ok((gamma, kappa2(self.f_g, self.f_n2, gamma)))
    }
}

impl GraspModel for PinchGrasp {
    fn mass_matrix(&self) -> Matrix3<f64> {
        self.mass
    }

    fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    fn limit_surface(&self, r_f: &Vector2<f64>, _theta_f: f64) -> Result<GraspLimitSurface> {
        let contacts = self.pad_factors(r_f)?.map(|(l, l_inv)| Contact {
            r_f: *r_f,
            ls: EllipsoidLs::from_factor(l, l_inv),
        });
        GraspLimitSurface::new(contacts.into())
    }

    /// [`GraspLimitSurface::sliding_wrench`] of [`GraspModel::limit_surface`] from the pads'
    /// `A⁻¹ = L⁻ᵀ L⁻¹` alone (the same operations, so the same wrench bit for bit).
    fn sliding_wrench(
        &self,
        r_f: &Vector2<f64>,
        _theta_f: f64,
        nu: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        let pads = self.pad_inverse_factors(r_f)?;
        let g = wrench_map(r_f);
        Ok(pads
            .iter()
            .map(|l_inv| {
                let a_inv = l_inv.transpose() * l_inv;
                transform_wrench_to_body(r_f, &ellipsoid_gamma(&a_inv, &(g.transpose() * nu)))
            })
            .sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slip dynamics' friction without the surface is the surface's, bit for bit.
    #[test]
    fn sliding_wrench_is_the_limit_surface_one() {
        let grasp = PinchGrasp::new(PinchParams::default()).unwrap();
        for (i, r_f) in [[-0.011, -0.022], [0.0, 0.0], [0.02, 0.005], [0.0, -0.03]]
            .iter()
            .enumerate()
        {
            let r_f = Vector2::new(r_f[0], r_f[1]);
            let nu = Vector3::new(0.3 - 0.2 * i as f64, -0.1, 2.0 * i as f64 - 1.5);
            let gls = grasp.limit_surface(&r_f, 0.3).unwrap();
            let fast = grasp.sliding_wrench(&r_f, 0.3, &nu).unwrap();
            assert_eq!(fast, gls.sliding_wrench(&nu), "r_f {r_f:?}");
        }
        assert!(
            grasp
                .sliding_wrench(&Vector2::new(0.0, -0.04), 0.3, &Vector3::x())
                .is_err()
        );
    }
}
