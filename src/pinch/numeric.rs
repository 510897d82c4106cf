//! The numerically integrated pad limit surface, eq. 39-43.
//!
//! For a centre of rotation (COR) at distance `l_c` from the pad centre and angle ψ from the
//! y′ axis (Fig. 21), the sliding direction at patch point `r = [x_r, y_r]` is
//! `v̂ = [l_c cos ψ − y_r, l_c sin ψ + x_r] / Λ` (eq. 41), i.e. a unit rotation about the COR
//! point `c = l_c [−sin ψ, cos ψ]`, and the pad friction is
//! `f_t = −∫ μ v̂ p dA` (eq. 39/42), `m_z = −∫ μ (r × v̂) p dA` (eq. 40/43).
//! The integrals are elliptic (no closed form) and are evaluated by a midpoint rule on a polar
//! grid over the disk; the reverse rotation gives the opposite wrench.
use nalgebra::{Vector2, Vector3};

use super::params::{Finger, PinchParams};
use crate::error::Result;

/// A centre of rotation of the pad's relative motion (frame 𝓕′).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cor {
    /// Unit positive rotation about the point `l_c [−sin ψ, cos ψ]` (Fig. 21); `l_c ≥ 0`.
    Finite {
        /// Distance from the pad centre (m).
        l_c: f64,
        /// Angle from the y′ axis (rad).
        psi: f64,
    },
    /// The COR at infinity: pure translation with `v̂ = [cos β, sin β]`.
    AtInfinity {
        /// Direction of the sliding velocity (rad).
        beta: f64,
    },
}

/// The sweep used for fits and plots: `l_c` log-spaced from `10⁻³a` to `10³a` and at 0, ψ over
/// 24 directions, and 24 translation directions.
pub fn cor_sweep(a: f64) -> Vec<Cor> {
    let mut cors = vec![Cor::Finite { l_c: 0.0, psi: 0.0 }];
    let n_psi = 24;
    for j in 0..30 {
        let l_c = a * 10f64.powf(-3.0 + 6.0 * j as f64 / 29.0);
        for i in 0..n_psi {
            let psi = 2.0 * std::f64::consts::PI * i as f64 / n_psi as f64;
            cors.push(Cor::Finite { l_c, psi });
        }
    }
    for i in 0..n_psi {
        let beta = 2.0 * std::f64::consts::PI * i as f64 / n_psi as f64;
        cors.push(Cor::AtInfinity { beta });
    }
    cors
}

/// Midpoint rule on a polar grid of the disk of radius `a`: `(point, area weight)`.
fn patch_quadrature(a: f64, n_r: usize, n_theta: usize) -> Vec<(Vector2<f64>, f64)> {
    let dr = a / n_r as f64;
    let dth = 2.0 * std::f64::consts::PI / n_theta as f64;
    let mut pts = Vec::with_capacity(n_r * n_theta);
    for i in 0..n_r {
        let r = (i as f64 + 0.5) * dr;
        for j in 0..n_theta {
            let th = (j as f64 + 0.5) * dth;
            pts.push((Vector2::new(r * th.cos(), r * th.sin()), r * dr * dth));
        }
    }
    pts
}

/// Pad friction `[f_x, f_y, m_z]` in 𝓕′ for the relative motion about `cor` (eq. 42-43).
fn pad_friction(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
    cor: &Cor,
    quad: &[(Vector2<f64>, f64)],
) -> Vector3<f64> {
    let mut f = Vector3::zeros();
    for (r, w) in quad {
        let v = match *cor {
            Cor::Finite { l_c, psi } => Vector2::new(l_c * psi.cos() - r.y, l_c * psi.sin() + r.x),
            Cor::AtInfinity { beta } => Vector2::new(beta.cos(), beta.sin()),
        };
        let lambda = v.norm();
        if lambda == 0.0 {
            continue;
        }
        let v_hat = v / lambda;
        let wp = params.mu * params.pressure(finger, gamma, r) * w;
        f.x -= wp * v_hat.x;
        f.y -= wp * v_hat.y;
        f.z -= wp * (r.x * v_hat.y - r.y * v_hat.x);
    }
    f
}

/// Points of the numerically integrated limit surface of `finger` at pad distance γ, frame
/// 𝓕′, one per COR and its reverse (so `2 · cors.len()` points).
pub fn numeric_limit_surface(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
    cors: &[Cor],
) -> Result<Vec<Vector3<f64>>> {
    params.validate()?;
    params.check_gamma(gamma)?;
    let quad = patch_quadrature(params.a, 48, 96);
    let mut out = Vec::with_capacity(2 * cors.len());
    for cor in cors {
        let f = pad_friction(params, finger, gamma, cor, &quad);
        out.push(f);
        out.push(-f);
    }
    Ok(out)
}

/// The numerically integrated friction wrench `[f_x, f_y, m_z]` (frame 𝓕′, moment about the
/// pad centre) that the pad of `finger` at pad distance γ exerts on the object when the pad
/// moves relative to the object with twist `nu` (m/s, m/s, rad/s at the pad centre): every
/// patch point drags the object along its own relative velocity `[ν_x − ν_z y_r, ν_y + ν_z x_r]`
/// with `μ p dA` (eq. 39-43 for an arbitrary twist rather than a COR). Zero for `nu = 0`.
pub fn numeric_sliding_wrench(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
    nu: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    params.validate()?;
    params.check_gamma(gamma)?;
    crate::error::check::finite_all("twist", nu.as_slice())?;
    let mut f = Vector3::zeros();
    for (r, w) in patch_quadrature(params.a, 48, 96) {
        let u = Vector2::new(nu.x - nu.z * r.y, nu.y + nu.z * r.x);
        let n = u.norm();
        if n == 0.0 {
            continue;
        }
        let df = u * (params.mu * params.pressure(finger, gamma, &r) * w / n);
        f.x += df.x;
        f.y += df.y;
        f.z += r.x * df.y - r.y * df.x;
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pinch::kappa;

    #[test]
    fn the_sliding_wrench_of_a_twist_is_the_cor_point_it_slides_about() {
        let p = PinchParams::default();
        let gamma = 0.02;
        // a unit rotation about the COR l_c[−sin ψ, cos ψ] is the twist [l_c cos ψ, l_c sin ψ, 1]
        // at the pad centre; the COR point is the friction on the pad, the twist's on the object
        for (l_c, psi) in [(0.0, 0.0), (0.3 * p.a, 0.7), (2.0 * p.a, -2.0)] {
            let cor = Cor::Finite { l_c, psi };
            let point = numeric_limit_surface(&p, Finger::Two, gamma, &[cor]).unwrap()[0];
            let nu = Vector3::new(l_c * psi.cos(), l_c * psi.sin(), 1.0);
            let w = numeric_sliding_wrench(&p, Finger::Two, gamma, &nu).unwrap();
            assert!((w + point).norm() < 1e-12 * point.norm(), "{w} {point}");
        }
    }

    #[test]
    fn a_translation_meets_mu_f_n_and_the_kappa_moment() {
        let p = PinchParams::default();
        let gamma = 0.02;
        let nu = Vector3::new(0.03, 0.0, 0.0);
        let w = numeric_sliding_wrench(&p, Finger::Two, gamma, &nu).unwrap();
        // the whole pad slides along x: μ f_N2 along x, and the linear pressure's moment,
        // −μ ∫ y p₂ dA = κ μ f_N2 (eq. 47-48)
        let f = p.mu * p.f_n2();
        assert!((w.x / f - 1.0).abs() < 1e-3, "{w}");
        assert!(w.y.abs() < 1e-12, "{w}");
        let m = kappa(&p, Finger::Two, gamma) * f;
        assert!((w.z / m - 1.0).abs() < 1e-3, "{} vs {m}", w.z);
        // pad 1's uniform pressure has no such moment
        let w1 = numeric_sliding_wrench(&p, Finger::One, gamma, &nu).unwrap();
        assert!(w1.z.abs() < 1e-9 * f * p.a, "{w1}");
    }
}
