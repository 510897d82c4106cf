//! Forward-mode dual numbers for the planner's exact first derivatives: the evaluation of a
//! plan's objective and constraints is written once, generic over a scalar [`Real`], and run
//! with `f64` for values or with [`Dual15`] (`num-dual`, one derivative direction per design
//! variable) for values and their gradients in one pass.
use nalgebra::{
    ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign, Scalar, Vector3,
};
use num_dual::{DualNum, DualSVec64};

/// A scalar the evaluation can run on: `f64` or a dual number over it.
pub trait Real:
    DualNum<Primitive = f64>
    + Copy
    + Scalar
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + ClosedDivAssign
{
}

impl<T> Real for T where
    T: DualNum<Primitive = f64>
        + Copy
        + Scalar
        + ClosedAddAssign
        + ClosedSubAssign
        + ClosedMulAssign
        + ClosedDivAssign
{
}

/// A value with its derivatives along the 15 design variables of §VII-B.
pub type Dual15 = DualSVec64<15>;

/// `x` as 15 dual numbers, variable `i` seeded with the unit direction `eᵢ`.
pub fn seeded(x: &[f64]) -> Vec<Dual15> {
    x.iter()
        .enumerate()
        .map(|(i, &v)| Dual15::from_re(v).derivative(i))
        .collect()
}

/// The gradient part of `v` (zeros where it carries none).
pub fn gradient(v: &Dual15) -> [f64; 15] {
    let g = v
        .eps
        .unwrap_generic(nalgebra::Const::<15>, nalgebra::Const::<1>);
    std::array::from_fn(|i| g[i])
}

/// The value parts of a vector.
pub fn re3<T: Real>(v: &Vector3<T>) -> Vector3<f64> {
    v.map(|x| x.re())
}

/// A constant vector in the scalar type.
pub fn c3<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(T::from)
}

/// `x` clamped to `[lo, hi]` (a clamped value is a constant: its derivative is zero).
pub fn clamp<T: Real>(x: T, lo: f64, hi: f64) -> T {
    if x.re() < lo {
        T::from(lo)
    } else if x.re() > hi {
        T::from(hi)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    //! A seeded product carries the product rule's derivatives.
    use super::*;

    #[test]
    fn seeded_variables_carry_unit_derivatives() {
        let x = seeded(&[2.0; 15]);
        let y = x[0] * x[3] + x[14].sin();
        let g = gradient(&y);
        assert_eq!(y.re, 4.0 + 2.0f64.sin());
        assert_eq!(g[0], 2.0);
        assert_eq!(g[3], 2.0);
        assert_eq!(g[14], 2.0f64.cos());
        assert_eq!(g[1], 0.0);
    }
}
