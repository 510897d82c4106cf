//! The SQP's subproblem solver: a dense convex QP
//! `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b` (P symmetric positive semidefinite), with the
//! multipliers `z ≥ 0` of its rows.
//!
//! By default clarabel solves it (its interior-point method, at the subproblem accuracy of
//! [`crate::friction::Accuracy::Subproblem`]). With the cargo feature `quadprog`, the
//! Goldfarb–Idnani dual active-set method of the `quadprog` crate does: a dense method for
//! the SQP's 15 (+ elastic) variables and ~50 rows, each QP about 6× fewer instructions than
//! clarabel's (README, "Speed"). That crate is GPL-2.0, so the feature is off by default: a
//! build with it is a GPL-2.0 work. The method needs P strictly convex, so it solves with
//! `P + εI`, `ε = 10⁻⁸ max(1, ‖q‖∞)` (the elastic slacks have no curvature of their own).
use nalgebra::{DMatrix, DVector};

use crate::error::Result;

/// A dense QP `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b`.
pub(crate) struct DenseQp {
    /// `P` (symmetric; only its upper triangle is read by clarabel).
    pub p: DMatrix<f64>,
    /// `q`.
    pub q: DVector<f64>,
    /// `A`, one row per constraint.
    pub a: DMatrix<f64>,
    /// `b`.
    pub b: DVector<f64>,
}

/// The nonzeros of `m` (of its upper triangle if `upper`) in compressed-column form.
#[cfg(not(feature = "quadprog"))]
fn csc(m: &DMatrix<f64>, upper: bool) -> clarabel::algebra::CscMatrix<f64> {
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if (!upper || i <= j) && m[(i, j)] != 0.0 {
                rows.push(i);
                cols.push(j);
                vals.push(m[(i, j)]);
            }
        }
    }
    clarabel::algebra::CscMatrix::new_from_triplets(m.nrows(), m.ncols(), rows, cols, vals)
}

/// The solution `x` and the rows' multipliers `z`.
#[cfg(not(feature = "quadprog"))]
pub(crate) fn solve(qp: &DenseQp) -> Result<(Vec<f64>, Vec<f64>)> {
    // a subproblem's step is judged by the SQP's merit test, not by its own accuracy
    crate::friction::solve_conic(
        &csc(&qp.p, true),
        qp.q.as_slice(),
        &csc(&qp.a, false),
        qp.b.as_slice(),
        &[clarabel::solver::SupportedConeT::NonnegativeConeT(
            qp.b.len(),
        )],
        "clarabel (SQP subproblem)",
        crate::friction::Accuracy::Subproblem,
    )
}

/// The solution `x` and the rows' multipliers `z`.
#[cfg(feature = "quadprog")]
pub(crate) fn solve(qp: &DenseQp) -> Result<(Vec<f64>, Vec<f64>)> {
    let nv = qp.q.len();
    let eps = 1e-8 * qp.q.amax().max(1.0);
    // row-major: the symmetric P's column-major storage is its own, and Aᵀ's is A's
    let mut p = &qp.p + DMatrix::identity(nv, nv) * eps;
    let a = qp.a.transpose();
    let sol = quadprog::solve_qp(
        p.as_mut_slice(),
        qp.q.as_slice(),
        a.as_slice(),
        qp.b.as_slice(),
        0,
        false,
    )
    .map_err(|e| crate::error::Error::SolverFailed {
        solver: "quadprog (SQP subproblem)",
        status: e.to_string(),
    })?;
    Ok((sol.sol, sol.lagr))
}
