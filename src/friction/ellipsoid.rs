//! One contact's ellipsoidal limit surface, eq. 6-10.
use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// The ellipsoidal limit surface `fᵀ A f = 1` (eq. 6) of one patch contact, with A symmetric
/// positive definite. Stores `A⁻¹` and the inverse of a factor `A = L Lᵀ` (Cholesky's from
/// [`EllipsoidLs::new`], a model's closed form from `from_factor`), so that
/// `‖L⁻¹ v‖² = vᵀ A⁻¹ v`.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidLs {
    a: Matrix3<f64>,
    a_inv: Matrix3<f64>,
    /// `L⁻¹`: `‖L⁻¹ v‖ = √(vᵀA⁻¹v)`.
    l_inv: Matrix3<f64>,
}

impl EllipsoidLs {
    /// From the shape matrix A; fails unless A is finite, symmetric and positive definite.
    pub fn new(a: Matrix3<f64>) -> Result<Self> {
        let bad = |why: &str| Error::InvalidInput {
            field: "limit-surface matrix A".into(),
            value: format!("{a:?}"),
            limit: why.into(),
        };
        if a.iter().any(|x| !x.is_finite()) {
            return Err(bad("finite"));
        }
        if (a - a.transpose()).abs().max() > 1e-9 * a.abs().max() {
            return Err(bad("symmetric"));
        }
        let chol = a.cholesky().ok_or_else(|| bad("positive definite"))?;
        let l = chol.l();
        let l_inv = l.try_inverse().ok_or_else(|| bad("positive definite"))?;
        let a_inv = l_inv.transpose() * l_inv;
        Ok(Self { a, a_inv, l_inv })
    }

    /// From a factor `L` with `A = L Lᵀ` and its inverse, both exact closed forms of a model
    /// (no factorization: the pinch model builds its pads at every sticking step).
    pub(crate) fn from_factor(l: Matrix3<f64>, l_inv: Matrix3<f64>) -> Self {
        debug_assert!(
            (l * l_inv - Matrix3::identity()).abs().max() < 1e-9,
            "L⁻¹ is L's inverse"
        );
        Self {
            a: l * l.transpose(),
            a_inv: l_inv.transpose() * l_inv,
            l_inv,
        }
    }

    /// The axis-aligned ellipsoid with semi-axes `s₁, s₂` (N) and `s₃` (N·m), eq. 44.
    pub fn from_semi_axes(s1: f64, s2: f64, s3: f64) -> Result<Self> {
        for (name, s) in [("s1", s1), ("s2", s2), ("s3", s3)] {
            crate::error::check::positive(name, s)?;
        }
        Self::new(Matrix3::from_diagonal(&Vector3::new(
            s1.powi(-2),
            s2.powi(-2),
            s3.powi(-2),
        )))
    }

    /// The shape matrix A.
    pub fn a(&self) -> &Matrix3<f64> {
        &self.a
    }

    /// `A⁻¹`.
    pub fn a_inv(&self) -> &Matrix3<f64> {
        &self.a_inv
    }

    /// `L⁻¹` for a factor `A = L Lᵀ`.
    pub fn l_inv(&self) -> &Matrix3<f64> {
        &self.l_inv
    }

    /// `√(fᵀ A f)`: 1 on the surface, < 1 inside (sticking).
    pub fn radius(&self, f: &Vector3<f64>) -> f64 {
        f.dot(&(self.a * f)).sqrt()
    }

    /// Support function `max_{f ∈ LS} yᵀ f = √(yᵀ A⁻¹ y)`.
    pub fn support(&self, y: &Vector3<f64>) -> f64 {
        (self.l_inv * y).norm()
    }

    /// `Γ(v)` (eq. 10): the friction wrench for relative sliding twist `v`. At `v = 0` the
    /// sliding direction is undefined and any wrench in the LS is admissible; this returns 0.
    pub fn gamma(&self, v: &Vector3<f64>) -> Vector3<f64> {
        ellipsoid_gamma(&self.a_inv, v)
    }

    /// This surface expressed in axes rotated by `angle` about z: if `f' = Rᵀ f` are the wrench
    /// components in the rotated frame and this LS is `f'ᵀ A f' = 1` there, the result is the
    /// same set written in the original axes, `A⁺ = R A Rᵀ`.
    pub fn rotated(&self, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let a = r * self.a * r.transpose();
        // A rotation keeps A symmetric positive definite.
        Self::new(0.5 * (a + a.transpose())).expect("rotation preserves positive definiteness")
    }
}

/// [`EllipsoidLs::gamma`] of the surface with `A⁻¹ = a_inv`: `A⁻¹v / √(vᵀA⁻¹v)`, 0 at `v = 0`.
pub(crate) fn ellipsoid_gamma(a_inv: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let a_inv_v = a_inv * v;
    let n2 = v.dot(&a_inv_v);
    if n2 > 0.0 {
        a_inv_v / n2.sqrt()
    } else {
        Vector3::zeros()
    }
}
