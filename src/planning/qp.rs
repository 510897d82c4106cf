//! The SQP's subproblem solver: a dense convex QP
//! `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b` (P symmetric positive semidefinite), with the
//! multipliers `z ≥ 0` of its rows.
//!
//! By default clarabel solves it (its interior-point method, at the subproblem accuracy of
//! [`crate::friction::Accuracy::Subproblem`]). With the cargo feature `quadprog`, the
//! Goldfarb–Idnani dual active-set method of the `quadprog` crate does: a dense method for
//! the SQP's 15 (+ elastic) variables and ~50 rows, each QP about 6× fewer instructions than
//! clarabel's (docs/speed.md). That crate is GPL-2.0, so the feature is off by default: a
//! build with it is a GPL-2.0 work. The method needs P strictly convex, so it solves with
//! `P + εI`, `ε = 10⁻⁸ max(1, ‖q‖∞)` (the elastic slacks have no curvature of their own).
//!
//! It also gets every row scaled to unit norm (`aⱼ/‖aⱼ‖ · x ≤ bⱼ/‖aⱼ‖`, the same QP; the
//! multipliers are scaled back). quadprog 0.1.0 counts a row violated when its slack
//! `bⱼ − aⱼ·x` is below `−f64::EPSILON`, an absolute test without an iteration limit; the
//! SQP's rows have norms from ~0.3 to ~350, and a sample on both sides of a phase junction
//! gives parallel rows. Then rounding-level violations made it add and drop the same rows
//! for ever: a subproblem of §IX-A at μ = 1.5 once the guesses' sticking phases were
//! shortened at high friction (tests/data/quadprog-cycling-subproblem.bin, the test below).
//! Scaled rows make the test relative to each row, and that subproblem solves in ~2 ms.
use nalgebra::{DMatrix, DVector};

use crate::error::Result;

/// A dense QP `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b`.
#[derive(Clone)]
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

/// The nonzeros of `m` (of its upper triangle if `upper`) in compressed-column form, read
/// column by column (so already in the sorted order clarabel keeps).
#[cfg(not(feature = "quadprog"))]
fn csc(m: &DMatrix<f64>, upper: bool) -> clarabel::algebra::CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(m.ncols() + 1);
    let (mut rows, mut vals) = (Vec::new(), Vec::new());
    colptr.push(0);
    for (j, column) in m.column_iter().enumerate() {
        // the upper triangle: rows 0..=j (`take` stops at the column's end)
        let end = if upper { j + 1 } else { column.len() };
        for (i, &v) in column.iter().enumerate().take(end) {
            if v != 0.0 {
                rows.push(i);
                vals.push(v);
            }
        }
        colptr.push(rows.len());
    }
    clarabel::algebra::CscMatrix::new(m.nrows(), m.ncols(), colptr, rows, vals)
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

/// The `ε` of `P + εI` that the `quadprog` build solves with (module docs).
#[cfg(any(test, feature = "quadprog"))]
fn regularization(q: &DVector<f64>) -> f64 {
    1e-8 * q.amax().max(1.0)
}

/// The solution `x` and the rows' multipliers `z`.
#[cfg(feature = "quadprog")]
pub(crate) fn solve(qp: &DenseQp) -> Result<(Vec<f64>, Vec<f64>)> {
    let nv = qp.q.len();
    let eps = regularization(&qp.q);
    // row-major: the symmetric P's column-major storage is its own, and Aᵀ's is A's
    let mut p = &qp.p + DMatrix::identity(nv, nv) * eps;
    let mut a = qp.a.transpose();
    let mut b = qp.b.clone();
    // each row (a column of Aᵀ) to unit norm; a zero row stays as it is
    let norms: Vec<f64> = a.column_iter().map(|row| row.norm()).collect();
    for (j, &norm) in norms.iter().enumerate().filter(|&(_, &norm)| norm > 0.0) {
        a.column_mut(j).unscale_mut(norm);
        b[j] /= norm;
    }
    let sol = quadprog::solve_qp(
        p.as_mut_slice(),
        qp.q.as_slice(),
        a.as_slice(),
        b.as_slice(),
        0,
        false,
    )
    .map_err(|e| crate::error::Error::SolverFailed {
        solver: "quadprog (SQP subproblem)",
        status: e.to_string(),
    })?;
    // a scaled row's multiplier is the row's own times its norm
    let z = sol
        .lagr
        .iter()
        .zip(&norms)
        .map(|(&z, &norm)| if norm > 0.0 { z / norm } else { z })
        .collect();
    Ok((sol.sol, z))
}

#[cfg(test)]
mod tests {
    //! A degenerate subproblem (on which quadprog 0.1.0 cycled) is solved to its KKT point.
    use super::*;

    /// The SQP subproblem that quadprog cycled on with unscaled rows: 52 variables (15 and
    /// 37 elastic slacks), 120 rows of norms 0.29-350 with parallel pairs, `‖q‖∞` = 24300.
    /// Little-endian: n and m as u64, then P (n × n), q, A (m × n), b, column-major f64.
    fn cycling_subproblem() -> DenseQp {
        let bytes = include_bytes!("../../tests/data/quadprog-cycling-subproblem.bin");
        let word = |k: usize| -> [u8; 8] { bytes[8 * k..8 * k + 8].try_into().unwrap() };
        let (n, m) = (
            u64::from_le_bytes(word(0)) as usize,
            u64::from_le_bytes(word(1)) as usize,
        );
        let vals: Vec<f64> = (2..bytes.len() / 8)
            .map(|k| f64::from_le_bytes(word(k)))
            .collect();
        assert_eq!(vals.len(), n * n + n + m * n + m);
        let (p, rest) = vals.split_at(n * n);
        let (q, rest) = rest.split_at(n);
        let (a, b) = rest.split_at(m * n);
        DenseQp {
            p: DMatrix::from_column_slice(n, n, p),
            q: DVector::from_column_slice(q),
            a: DMatrix::from_column_slice(m, n, a),
            b: DVector::from_column_slice(b),
        }
    }

    #[test]
    fn a_degenerate_subproblem_is_solved_to_its_kkt_point() {
        let qp = cycling_subproblem();
        // a solver that cycles never returns: wait for it on another thread, and fail after
        // two minutes (it takes milliseconds) rather than hang the suite
        let (tx, rx) = std::sync::mpsc::channel();
        let job = qp.clone();
        std::thread::spawn(move || tx.send(solve(&job)));
        let (x, z) = rx
            .recv_timeout(std::time::Duration::from_secs(120))
            .expect("the QP solver did not return")
            .expect("the QP solver failed");
        let (x, z) = (DVector::from_vec(x), DVector::from_vec(z));
        let slack = &qp.b - &qp.a * &x;
        // each row's violation in its own units (a unit normal)
        for j in 0..qp.b.len() {
            let violation = -slack[j] / qp.a.row(j).norm();
            assert!(violation <= 1e-9, "row {j} violated by {violation:e}");
            assert!(z[j] >= 0.0, "multiplier {j} = {:e}", z[j]);
        }
        let objective = 0.5 * x.dot(&(&qp.p * &x)) + qp.q.dot(&x);
        // complementarity Σ zⱼ sⱼ (the duality gap) and stationarity to 1e-8 relative; the
        // quadprog build solves with P + εI, which leaves εx in the residual of P
        let gap: f64 = z
            .iter()
            .zip(slack.iter())
            .map(|(z, s)| z * s.max(0.0))
            .sum();
        assert!(gap <= 1e-8 * objective.abs(), "Σ zⱼ sⱼ = {gap:e}");
        let stationarity = (&qp.p * &x + &qp.q + qp.a.transpose() * &z).amax();
        let eps = regularization(&qp.q);
        assert!(
            stationarity <= eps * (1.0 + x.amax()),
            "‖Px + q + Aᵀz‖∞ = {stationarity:e} (‖q‖∞ = {:e})",
            qp.q.amax()
        );
        // both builds' solvers reach this optimum (clarabel 1.588991281343e6, quadprog
        // 1.588991281292e6 when the test was written)
        assert!(
            (objective / 1.5889912813e6 - 1.0).abs() <= 1e-9,
            "objective {objective}"
        );
    }
}
