//! Forward-mode dual numbers for the planner's exact first derivatives: the evaluation of a
//! plan's objective and constraints is written once, generic over a scalar [`Real`], and run
//! with `f64` for values or with [`Dual15`] (`num-dual`, one derivative direction per design
//! variable) for values and their gradients in one pass. A part of the evaluation that depends
//! on only some of the variables runs with only their [`Directions`] (a dual operation costs
//! about `1 + directions` `f64` ones), its derivatives scattered back into the 15.
use nalgebra::{
    ClosedAddAssign, ClosedDivAssign, ClosedMulAssign, ClosedSubAssign, SVector, Scalar, Vector3,
};
use num_dual::{Derivative, DualNum, DualSVec64};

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

/// Some of the 15 design variables as the derivative directions of [`DualSVec64<N>`], direction
/// `j` along variable `self.0[j]`: a part of the evaluation that depends on no other variable
/// is run with `N` directions instead of 15, the others constants. Forward mode computes each
/// direction's derivative on its own, with the same operations whatever the other directions,
/// so the derivatives scattered back ([`Directions::lift`] to [`ALL`]) are those of one
/// evaluation in [`Dual15`] bit for bit, but for the sign of a zero along a variable outside
/// the set (+0 here, where the evaluation along all 15 may compute −0).
pub struct Directions<const N: usize>(pub [usize; N]);

/// All 15 variables in their order: the directions of [`Dual15`].
pub const ALL: Directions<15> = Directions([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]);

impl<const N: usize> Directions<N> {
    /// `x` (all 15 variables) as dual numbers: these variables seeded with their unit
    /// directions, the others constants.
    pub fn seeded(&self, x: &[f64]) -> Vec<DualSVec64<N>> {
        let mut v: Vec<_> = x.iter().map(|&xi| DualSVec64::from_re(xi)).collect();
        for (j, &i) in self.0.iter().enumerate() {
            v[i] = v[i].derivative(j);
        }
        v
    }

    /// A value's re-expression in the directions `to`: its derivative along each variable both
    /// share, zero along those only `to` has (those only `self` has are dropped).
    pub fn lift<const M: usize>(
        &self,
        to: &Directions<M>,
    ) -> impl Fn(&DualSVec64<N>) -> DualSVec64<M> + use<N, M> {
        let from: [Option<usize>; M] =
            std::array::from_fn(|k| self.0.iter().position(|&i| i == to.0[k]));
        move |v| {
            let eps = v
                .eps
                .0
                .as_ref()
                .map(|g| SVector::from_fn(|k, _| from[k].map_or(0.0, |j| g[j])));
            DualSVec64::new(v.re, Derivative::new(eps))
        }
    }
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
    //! A seeded product carries the product rule's derivatives, along all 15 directions or
    //! along a subset scattered back.
    use super::*;

    #[test]
    fn seeded_variables_carry_unit_derivatives() {
        let x = ALL.seeded(&[2.0; 15]);
        let y = x[0] * x[3] + x[14].sin();
        let g = gradient(&y);
        assert_eq!(y.re, 4.0 + 2.0f64.sin());
        assert_eq!(g[0], 2.0);
        assert_eq!(g[3], 2.0);
        assert_eq!(g[14], 2.0f64.cos());
        assert_eq!(g[1], 0.0);
    }

    #[test]
    fn a_subset_of_directions_scatters_back_to_the_full_gradient() {
        let sub = Directions([14, 0, 3]);
        let x = sub.seeded(&[2.0; 15]);
        let y = x[0] * x[3] + x[14].sin() + x[1];
        let g = gradient(&sub.lift(&ALL)(&y));
        assert_eq!(y.re, 6.0 + 2.0f64.sin());
        assert_eq!((g[0], g[3], g[14]), (2.0, 2.0, 2.0f64.cos()));
        assert_eq!(g[1], 0.0);
    }
}
