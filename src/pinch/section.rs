//! Sections of a limit surface through its centre (the paper's Fig. 22 as planes): the
//! wrenches `[f_x, f_y, m_z]` (frame 𝓕′) with one component zero.
//!
//! Both the sheared ellipsoid A(γ) (`Γ(ν)`, eq. 10 with eq. 50) and the integrated pad
//! friction (eq. 39-43) map a sliding twist ν to a wrench `w(ν) = ∇H(ν)`, the gradient of the
//! convex dissipation `H(ν) = max_{f ∈ LS} νᵀf`; so `w_k` does not decrease in `ν_k`. For
//! each direction φ in the other two twist components, bisection on `ν_k` finds the twist
//! whose wrench has `w_k = 0`: a point of the section, exact to the bisection's resolution
//! (no sampling of the surface near the plane).
use nalgebra::Vector3;

use super::params::{Finger, PinchParams};
use super::{limit_surface_local, numeric_sliding_wrench};
use crate::error::Result;

/// Bisection steps on `atan ν_k` over (−π/2, π/2): 2⁻⁵⁰ π.
const STEPS: usize = 50;

/// `n` points of the section `w_zero = 0` of the surface that `wrench` traces, the twist's
/// angular component scaled by `1/a` (so that points spread evenly along the section). `zero`
/// is 0 (f_x), 1 (f_y) or 2 (m_z).
pub fn section(
    wrench: &dyn Fn(&Vector3<f64>) -> Result<Vector3<f64>>,
    zero: usize,
    a: f64,
    n: usize,
) -> Result<Vec<Vector3<f64>>> {
    let scale = Vector3::new(1.0, 1.0, 1.0 / a);
    let (i, j) = match zero {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    (0..n)
        .map(|m| {
            let phi = std::f64::consts::TAU * m as f64 / n as f64;
            let twist = |tau: f64| {
                let mut nu = Vector3::zeros();
                nu[i] = phi.cos();
                nu[j] = phi.sin();
                nu[zero] = tau.tan();
                nu.component_mul(&scale)
            };
            let half = std::f64::consts::FRAC_PI_2;
            let (mut lo, mut hi) = (-half, half);
            let mut w = Vector3::zeros();
            for _ in 0..STEPS {
                let mid = 0.5 * (lo + hi);
                w = wrench(&twist(mid))?;
                if w[zero] < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Ok(w)
        })
        .collect()
}

/// A(γ)'s wrench at twist ν (eq. 50, frame 𝓕′): pad `finger`'s alone, or both pads' sum.
pub fn model_wrench(
    params: &PinchParams,
    fingers: &[Finger],
    gamma: f64,
) -> Result<impl Fn(&Vector3<f64>) -> Result<Vector3<f64>>> {
    let ls = fingers
        .iter()
        .map(|&f| limit_surface_local(params, f, gamma))
        .collect::<Result<Vec<_>>>()?;
    Ok(move |nu: &Vector3<f64>| Ok(ls.iter().map(|l| l.gamma(nu)).sum()))
}

/// The integrated pad friction at twist ν (eq. 39-43, frame 𝓕′): `fingers`' sum.
pub fn numeric_wrench(
    params: &PinchParams,
    fingers: &[Finger],
    gamma: f64,
) -> impl Fn(&Vector3<f64>) -> Result<Vector3<f64>> {
    let (params, fingers) = (*params, fingers.to_vec());
    move |nu: &Vector3<f64>| {
        fingers
            .iter()
            .map(|&f| numeric_sliding_wrench(&params, f, gamma, nu))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ellipsoid's section by bisection is the ellipse `uᵀ A_sub u = 1` of A's 2 × 2
    /// block, and the integrated surface's points have their zero component at round-off.
    #[test]
    fn sections_lie_on_the_surface_and_in_their_plane() {
        let p = PinchParams::default();
        let gamma = 0.02;
        let ls = limit_surface_local(&p, Finger::Two, gamma).unwrap();
        let model = model_wrench(&p, &[Finger::Two], gamma).unwrap();
        let numeric = numeric_wrench(&p, &[Finger::Two], gamma);
        let scale = p.mu * p.f_n2();
        for zero in 0..3 {
            for w in section(&model, zero, p.a, 24).unwrap() {
                assert!(w[zero].abs() < 1e-9 * scale, "{zero}: {w}");
                assert!((ls.radius(&w) - 1.0).abs() < 1e-9, "{zero}: {w}");
            }
            let pts = section(&numeric, zero, p.a, 24).unwrap();
            for w in &pts {
                assert!(w[zero].abs() < 1e-6 * scale, "{zero}: {w}");
                // the approximation is within 15 % of the integrated surface (App. B)
                assert!((ls.radius(w) - 1.0).abs() < 0.15, "{zero}: {w}");
            }
            // the section goes all the way round: opposite directions, opposite points
            let (a, b) = (pts[0], pts[12]);
            assert!((a + b).norm() < 1e-6 * scale, "{a} {b}");
        }
    }
}
