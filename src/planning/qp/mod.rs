//! The SQP's subproblem solver: a dense convex QP
//! `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b` (P symmetric positive semidefinite), with the
//! multipliers `z ≥ 0` of its rows.
//!
//! [`active_set`], a dense dual active-set method (Goldfarb–Idnani) written for these
//! subproblems (the SQP's 15 design variables and its elastic slacks, ~50-120 rows), solves
//! it. Should it fail (its step limit, a numerically dependent row), clarabel's
//! interior-point method solves the same QP, at the subproblem accuracy of
//! [`crate::friction::Accuracy::Subproblem`]; if that fails too, the error goes to the SQP,
//! which restarts its Hessian model and shrinks its region.
//!
//! clarabel is also the reference of the tests below: every subproblem of the survey's plans
//! (`scripts/planner-survey.py`) is solved by both, and both answers must satisfy the KKT
//! conditions to 1e-8 and agree in objective to 1e-8 (the elastic slacks make some
//! minimizers non-unique, so the test compares optimality, not points).
use nalgebra::{DMatrix, DVector};

use crate::error::Result;

pub(crate) mod active_set;

/// A dense QP `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b`.
#[derive(Clone)]
pub(crate) struct DenseQp {
    /// `P` (symmetric).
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

/// The solution `x` and the rows' multipliers `z`: by the active-set solver started with the
/// rows `warm` (the previous subproblem's active rows; cold should that fail), else clarabel.
pub(crate) fn solve(qp: &DenseQp, warm: &[usize]) -> Result<(Vec<f64>, Vec<f64>)> {
    #[cfg(test)]
    tests::record(qp, warm);
    let warm_solve = if warm.is_empty() {
        None
    } else {
        active_set::solve_from(qp, warm).ok()
    };
    match warm_solve.map_or_else(|| active_set::solve(qp), Ok) {
        Ok(s) => Ok((s.x, s.z)),
        Err(_) => solve_clarabel(qp),
    }
}

/// The same QP by clarabel.
fn solve_clarabel(qp: &DenseQp) -> Result<(Vec<f64>, Vec<f64>)> {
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

#[cfg(test)]
mod tests {
    //! The active-set solver against clarabel on the survey's subproblems, and on degenerate
    //! and infeasible ones.
    use super::*;
    use nalgebra::Vector3;
    use rayon::prelude::*;
    use std::cell::RefCell;

    /// Subproblems with the warm rows they were given.
    type Recorded = Vec<(DenseQp, Vec<usize>)>;

    thread_local! {
        /// The subproblems [`solve`] is given on this thread while `Some`.
        static RECORDED: RefCell<Option<Recorded>> = const { RefCell::new(None) };
    }

    pub(super) fn record(qp: &DenseQp, warm: &[usize]) {
        RECORDED.with(|r| {
            if let Some(v) = r.borrow_mut().as_mut() {
                v.push((qp.clone(), warm.to_vec()));
            }
        });
    }

    /// The regrasps of `scripts/planner-survey.py --cases 60` (its four benchmark cases, then
    /// the 60 drawn with its seed): initial and goal `(x, y, heading°)`, μ.
    const SURVEY: [([f64; 3], [f64; 3], f64); 64] = [
        ([-0.011, -0.022, 164.0], [0.0, 0.0, 180.0], 0.16),
        ([0.0, 0.0, 180.0], [0.015, 0.0, 180.0], 0.16),
        ([0.0, 0.0, 180.0], [0.0, 0.0, 200.0], 0.08),
        ([0.01, 0.005, 170.0], [-0.005, 0.01, 185.0], 0.16),
        ([-0.0053, -0.014, 184.5], [-0.0044, -0.0158, 178.0], 0.16),
        ([0.0025, 0.0164, 171.4], [0.0007, 0.0172, 164.6], 0.16),
        ([-0.0123, -0.003, 189.8], [-0.0104, -0.0037, 191.9], 0.16),
        ([0.0025, -0.0175, 182.6], [0.0045, -0.0178, 175.3], 0.16),
        ([0.0108, -0.0084, 169.3], [0.0089, -0.0093, 170.3], 0.16),
        ([0.0055, -0.0159, 182.1], [0.002, -0.0123, 182.9], 0.16),
        ([-0.0131, -0.0176, 171.2], [-0.0106, -0.0324, 170.6], 0.16),
        ([0.0127, -0.0055, 172.5], [0.0111, -0.0103, 168.4], 0.16),
        ([0.0022, 0.001, 191.3], [-0.0013, 0.0156, 198.9], 0.16),
        ([-0.0115, -0.0033, 187.7], [-0.0069, -0.0053, 186.5], 0.16),
        ([0.0139, -0.0169, 181.7], [0.0085, -0.0085, 179.3], 0.16),
        ([-0.0001, 0.0119, 167.1], [0.0018, 0.0112, 166.6], 0.16),
        ([0.0049, -0.0176, 186.0], [0.0017, -0.0029, 184.2], 0.16),
        ([0.0051, -0.0191, 178.9], [0.0012, -0.0223, 178.7], 0.16),
        ([-0.0085, -0.0085, 187.2], [-0.0201, 0.001, 193.1], 0.16),
        ([-0.0126, -0.002, 181.5], [-0.0105, -0.0066, 187.3], 0.16),
        ([-0.0066, -0.0034, 175.8], [0.0078, -0.0073, 170.2], 0.16),
        ([-0.0097, -0.0107, 172.0], [-0.0024, -0.0238, 166.9], 0.16),
        ([-0.0065, -0.0142, 181.0], [0.003, -0.0171, 184.1], 0.16),
        ([0.0005, 0.0047, 185.3], [-0.0015, 0.0052, 191.2], 0.16),
        ([0.0136, 0.0072, 181.8], [0.0015, 0.0161, 175.4], 0.16),
        ([0.004, -0.0175, 167.0], [-0.0006, -0.0157, 160.8], 0.16),
        ([0.003, -0.0159, 182.0], [0.0049, -0.0165, 183.8], 0.16),
        ([-0.0129, -0.0117, 176.3], [-0.0033, -0.0144, 177.9], 0.16),
        ([-0.0008, -0.0154, 179.6], [-0.0157, -0.0135, 176.6], 0.16),
        ([-0.0107, 0.01, 187.2], [-0.0035, -0.0032, 181.8], 0.16),
        ([-0.0143, 0.018, 180.8], [-0.0161, 0.0134, 187.5], 0.16),
        ([0.0077, -0.0081, 184.3], [0.0071, -0.01, 180.5], 0.16),
        ([-0.004, -0.0133, 188.2], [-0.0105, -0.0209, 190.0], 0.16),
        ([0.0087, 0.0103, 170.9], [0.0107, 0.0058, 174.7], 0.16),
        ([-0.0082, 0.0007, 175.7], [-0.0062, 0.0006, 180.3], 0.16),
        ([-0.0008, -0.0123, 183.2], [-0.0103, -0.009, 190.1], 0.16),
        ([0.0146, 0.0182, 175.9], [0.0186, 0.0212, 175.5], 0.16),
        ([-0.0049, -0.0007, 194.6], [-0.0069, -0.0004, 197.0], 0.16),
        ([0.009, -0.0166, 184.8], [0.012, -0.0313, 188.8], 0.16),
        ([-0.0007, -0.0129, 188.7], [0.0079, -0.0077, 195.8], 0.16),
        ([0.0067, -0.0015, 187.3], [0.0063, -0.0034, 182.0], 0.16),
        ([-0.0112, -0.014, 192.1], [-0.015, -0.0172, 193.7], 0.16),
        ([-0.0008, 0.0175, 169.7], [0.0042, 0.0182, 174.5], 0.16),
        ([0.0068, -0.0159, 187.5], [0.0022, -0.0139, 193.4], 0.16),
        ([0.0098, -0.0116, 172.6], [-0.0002, -0.0116, 176.8], 0.16),
        ([-0.0052, 0.0018, 190.0], [-0.0035, 0.0007, 187.7], 0.16),
        ([-0.0013, 0.0033, 192.1], [0.0057, -0.0099, 198.2], 0.16),
        ([-0.0111, -0.0139, 180.3], [-0.0086, -0.0287, 182.1], 0.16),
        ([0.0083, -0.014, 169.2], [0.0064, -0.0147, 166.5], 0.16),
        ([0.0006, 0.0022, 188.5], [0.002, 0.0009, 181.4], 0.16),
        ([-0.0093, -0.0183, 167.9], [-0.0231, -0.024, 172.1], 0.16),
        ([0.0124, -0.0023, 183.4], [0.0106, -0.0069, 182.6], 0.16),
        ([0.001, -0.0009, 193.2], [0.0098, -0.0055, 199.5], 0.16),
        ([-0.0089, -0.0021, 177.5], [-0.0229, 0.0032, 170.7], 0.16),
        ([-0.0078, -0.0171, 185.1], [-0.0062, -0.0183, 179.6], 0.16),
        ([0.0065, 0.0064, 169.3], [0.0114, 0.0054, 164.8], 0.16),
        ([0.0136, -0.0041, 179.6], [0.0162, 0.0002, 178.5], 0.16),
        ([0.0005, -0.0064, 170.9], [0.0088, -0.001, 168.7], 0.16),
        ([-0.0049, -0.0017, 186.1], [-0.0122, 0.0114, 188.1], 0.16),
        ([0.0004, -0.0174, 194.6], [0.0053, -0.0183, 188.2], 0.16),
        ([-0.007, -0.0184, 188.4], [-0.0067, -0.0284, 193.5], 0.16),
        ([0.0105, 0.007, 193.4], [0.0194, 0.0191, 200.1], 0.16),
        ([0.0021, 0.008, 167.7], [0.0027, 0.0061, 162.6], 0.16),
        ([0.0119, -0.0092, 165.5], [0.0125, -0.0111, 158.8], 0.16),
    ];

    /// The QP's KKT residuals, each relative to the size of the terms it balances (what
    /// rounding can resolve; the SQP's models have eigenvalues from ~10¹⁰ to rounding level):
    /// primal feasibility `(aⱼx − bⱼ)₊ / max(‖aⱼ‖ max(1, ‖x‖∞), |bⱼ|)`; dual feasibility
    /// `(−uⱼ)₊ / max(1, ‖u‖∞)` and complementarity
    /// `|uⱼ| |sⱼ| / (max(1, ‖u‖∞) max(‖aⱼ‖ max(1, ‖x‖∞), |bⱼ|))` with the unit-row
    /// multipliers `uⱼ = ‖aⱼ‖zⱼ` and slacks `sⱼ = bⱼ − aⱼx`; stationarity
    /// `‖Px + q + Aᵀz‖∞ / max(1, ‖|P||x|‖∞, ‖q‖∞, ‖|A|ᵀ|z|‖∞)`. Then the objective and
    /// its scale `max(1, |f|, ½|x|ᵀ|P||x| + |q|ᵀ|x|)`.
    fn kkt(qp: &DenseQp, x: &[f64], z: &[f64]) -> ([f64; 4], f64, f64) {
        let (x, z) = (DVector::from_column_slice(x), DVector::from_column_slice(z));
        let px = &qp.p * &x;
        let atz = qp.a.transpose() * &z;
        let slack = &qp.b - &qp.a * &x;
        let norms: Vec<f64> = qp.a.row_iter().map(|r| r.norm()).collect();
        let umax = (0..z.len())
            .map(|j| (z[j] * norms[j]).abs())
            .fold(1.0, f64::max);
        let xmax = x.amax().max(1.0);
        let mut r = [0.0f64; 4];
        for j in (0..z.len()).filter(|&j| norms[j] > 0.0) {
            let row_scale = (norms[j] * xmax).max(qp.b[j].abs());
            let u = z[j] * norms[j];
            r[0] = r[0].max(-slack[j] / row_scale);
            r[1] = r[1].max(-u / umax);
            r[2] = r[2].max(u.abs() * slack[j].abs() / (umax * row_scale));
        }
        let pxa = qp.p.abs() * x.abs();
        let atza = qp.a.abs().transpose() * z.abs();
        let scale = pxa.amax().max(qp.q.amax()).max(atza.amax()).max(1.0);
        r[3] = (&px + &qp.q + &atz).amax() / scale;
        let f = 0.5 * x.dot(&px) + qp.q.dot(&x);
        let f_scale = (0.5 * x.abs().dot(&pxa) + qp.q.abs().dot(&x.abs()))
            .max(f.abs())
            .max(1.0);
        (r, f, f_scale)
    }

    /// clarabel to tolerances well inside the test's 1e-8: its status, `x` and `z`.
    fn reference(qp: &DenseQp) -> (clarabel::solver::SolverStatus, Vec<f64>, Vec<f64>) {
        use clarabel::solver::*;
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-11,
            tol_feas: 1e-11,
            tol_ktratio: 1e-9,
            max_iter: 400,
            ..DefaultSettings::default()
        };
        let cones = [SupportedConeT::NonnegativeConeT(qp.b.len())];
        let mut s = DefaultSolver::new(
            &csc(&qp.p, true),
            qp.q.as_slice(),
            &csc(&qp.a, false),
            qp.b.as_slice(),
            &cones,
            settings,
        )
        .unwrap();
        s.solve();
        let sol = &s.solution;
        (sol.status, sol.x.clone(), sol.z.clone())
    }

    const NAMES: [&str; 4] = ["primal", "dual", "complementarity", "stationarity"];

    /// Asserts that the active-set answer is a KKT point to 1e-8, and, where clarabel solves
    /// the QP to its tolerances, that clarabel's is too and that the objectives agree to
    /// 1e-8 of the objective's scale. Where clarabel stops short (`AlmostSolved`, its reduced
    /// tolerances) the active-set objective must be no worse than clarabel's, but for what
    /// clarabel's own row violations buy (by the active-set multipliers); where clarabel
    /// calls the QP infeasible or does not converge, only the active-set answer is checked.
    /// Returns whether clarabel solved it.
    fn assert_agree(qp: &DenseQp, what: &str) -> bool {
        let s = active_set::solve(qp).unwrap_or_else(|e| panic!("{what}: {e}"));
        let (r, f, f_scale) = kkt(qp, &s.x, &s.z);
        for k in 0..4 {
            assert!(r[k] <= 1e-8, "{what}: active set {} {:e}", NAMES[k], r[k]);
        }
        let (status, xc, zc) = reference(qp);
        let (rc, fc, fc_scale) = kkt(qp, &xc, &zc);
        let scale = f_scale.max(fc_scale);
        use clarabel::solver::SolverStatus;
        match status {
            SolverStatus::Solved => {
                for k in 0..4 {
                    assert!(rc[k] <= 1e-8, "{what}: clarabel {} {:e}", NAMES[k], rc[k]);
                }
                let rel = (f - fc).abs() / scale;
                assert!(
                    rel <= 1e-8,
                    "{what}: objectives {f:e} and {fc:e} (scale {scale:e})"
                );
                true
            }
            SolverStatus::AlmostSolved => {
                // what clarabel's rows' violations v can buy, to first order: Σ zⱼ vⱼ
                let ax = &qp.a * DVector::from_column_slice(&xc);
                let bought: f64 = (0..qp.b.len())
                    .map(|j| s.z[j] * (ax[j] - qp.b[j]).max(0.0))
                    .sum();
                assert!(
                    f - fc <= 1e-8 * scale + bought,
                    "{what}: objective {f:e} against clarabel's {fc:e} (almost solved)"
                );
                false
            }
            // infeasible (these QPs have the feasible point `p = 0`, `t = c`), stalled, or
            // out of iterations
            SolverStatus::PrimalInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::InsufficientProgress
            | SolverStatus::MaxIterations => false,
            other => panic!("{what}: clarabel {other:?}"),
        }
    }

    /// Asserts that the solve started from the rows `warm` is, where it succeeds ([`solve`]
    /// falls back to a cold one otherwise), a KKT point to 1e-8 whose objective is the cold
    /// solve's to 1e-8 of the objective's scale. Returns whether it succeeded.
    fn assert_warm_agrees(qp: &DenseQp, warm: &[usize], what: &str) -> bool {
        let Ok(w) = active_set::solve_from(qp, warm) else {
            return false;
        };
        let (r, f, f_scale) = kkt(qp, &w.x, &w.z);
        for k in 0..4 {
            assert!(r[k] <= 1e-8, "{what}: warm {} {:e}", NAMES[k], r[k]);
        }
        let cold = active_set::solve(qp).unwrap_or_else(|e| panic!("{what}: {e}"));
        let (_, fc, fc_scale) = kkt(qp, &cold.x, &cold.z);
        let rel = (f - fc).abs() / f_scale.max(fc_scale);
        assert!(rel <= 1e-8, "{what}: warm objective {f:e}, cold {fc:e}");
        true
    }

    /// Reads QPs written as: n and m as little-endian u64, then P (n × n), q, A (m × n), b,
    /// column-major f64; one after another.
    fn read_qps(bytes: &[u8]) -> Vec<DenseQp> {
        let word = |k: usize| -> [u8; 8] { bytes[8 * k..8 * k + 8].try_into().unwrap() };
        let mut k = 0;
        let mut out = Vec::new();
        while 8 * k < bytes.len() {
            let n = u64::from_le_bytes(word(k)) as usize;
            let m = u64::from_le_bytes(word(k + 1)) as usize;
            k += 2;
            let mut take = |len: usize| -> Vec<f64> {
                let v = (k..k + len).map(|i| f64::from_le_bytes(word(i))).collect();
                k += len;
                v
            };
            let (p, q, a, b) = (take(n * n), take(n), take(m * n), take(m));
            out.push(DenseQp {
                p: DMatrix::from_vec(n, n, p),
                q: DVector::from_vec(q),
                a: DMatrix::from_vec(m, n, a),
                b: DVector::from_vec(b),
            });
        }
        out
    }

    fn write_qp(qp: &DenseQp, out: &mut Vec<u8>) {
        for v in [qp.q.len() as u64, qp.b.len() as u64] {
            out.extend(v.to_le_bytes());
        }
        let vals = qp.p.iter().chain(&qp.q).chain(&qp.a).chain(&qp.b);
        for v in vals {
            out.extend(v.to_le_bytes());
        }
    }

    /// A subproblem of §IX-A at μ = 1.5 on which the `quadprog` crate's Goldfarb–Idnani code
    /// (with an absolute violation test and no step limit) added and dropped the same rows for
    /// ever: 52 variables (15 and 37 elastic slacks), 120 rows of norms 0.29-350 with
    /// parallel pairs, `‖q‖∞` = 24300.
    fn degenerate_subproblem() -> DenseQp {
        let qps = read_qps(include_bytes!(
            "../../../tests/data/degenerate-subproblem.bin"
        ));
        qps.into_iter().next().unwrap()
    }

    #[test]
    fn a_degenerate_subproblem_is_solved_to_its_kkt_point() {
        let qp = degenerate_subproblem();
        assert!(assert_agree(&qp, "the degenerate subproblem"));
        let s = active_set::solve(&qp).unwrap();
        let (_, f, _) = kkt(&qp, &s.x, &s.z);
        // clarabel 1.588991281343e6 at its subproblem accuracy when the fixture was recorded
        assert!((f / 1.5889912813e6 - 1.0).abs() <= 1e-9, "objective {f}");
    }

    #[test]
    fn the_step_limit_ends_a_solve_with_an_error() {
        let qp = degenerate_subproblem();
        let steps = active_set::solve(&qp).unwrap().iterations;
        let e = active_set::solve_limited(&qp, steps - 1, &[])
            .err()
            .expect("a limit");
        assert!(e.to_string().contains("steps"), "{e}");
        assert!(active_set::solve_limited(&qp, steps, &[]).is_ok());
    }

    #[test]
    fn duplicate_and_nearly_parallel_rows_are_solved() {
        // min ½‖x − (2, 1, 0)‖² + t s.t. x₀ + x₁ ≤ 1 − t (ten copies, some perturbed at
        // rounding level and some scaled), t ≥ 0, x₂ ≥ −1 + x₀: the optimum has x₀ + x₁ = 1
        let n = 4;
        let mut rows: Vec<[f64; 4]> = Vec::new();
        let mut b = Vec::new();
        for k in 0..10 {
            let s = [1.0, 1e3, 1e-2][k % 3];
            let d = f64::EPSILON * (k as f64 - 5.0);
            rows.push([s * (1.0 + d), s, 0.0, -s]);
            b.push(s * (1.0 - d));
        }
        rows.push([0.0, 0.0, 0.0, -1.0]);
        b.push(0.0);
        rows.push([1.0, 0.0, -1.0, 0.0]);
        b.push(1.0);
        let m = rows.len();
        let mut p = DMatrix::identity(n, n);
        p[(3, 3)] = 0.0;
        let qp = DenseQp {
            p,
            q: DVector::from_column_slice(&[-2.0, -1.0, 0.0, 1.0]),
            a: DMatrix::from_fn(m, n, |i, j| rows[i][j]),
            b: DVector::from_vec(b),
        };
        assert!(assert_agree(&qp, "parallel rows"));
    }

    #[test]
    fn an_infeasible_qp_is_an_error() {
        // x ≤ −1 and −x ≤ −1
        let qp = DenseQp {
            p: DMatrix::identity(1, 1),
            q: DVector::zeros(1),
            a: DMatrix::from_column_slice(2, 1, &[1.0, -1.0]),
            b: DVector::from_column_slice(&[-1.0, -1.0]),
        };
        let e = active_set::solve(&qp).err().expect("infeasible");
        assert!(e.to_string().contains("infeasible"), "{e}");
    }

    /// Every subproblem of the survey's 64 plans (each planned on one thread, as the survey
    /// does), by both solvers. `SLIDEGRASP_QP_DUMP=PATH` also writes them to PATH (the format
    /// of [`read_qps`]).
    #[test]
    fn the_survey_subproblems_are_solved_as_clarabel_solves_them() {
        let qps: Vec<Recorded> = SURVEY
            .par_iter()
            .map(|&(init, goal, mu)| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap();
                pool.install(|| {
                    RECORDED.with(|r| *r.borrow_mut() = Some(Vec::new()));
                    let req = crate::planning::PlanRequest {
                        r_init: Vector3::new(init[0], init[1], init[2].to_radians()),
                        r_goal: Vector3::new(goal[0], goal[1], goal[2].to_radians()),
                        params: crate::pinch::PinchParams {
                            mu,
                            ..Default::default()
                        },
                        arm: Default::default(),
                        options: Default::default(),
                    };
                    // a plan or a verdict: both are made of the subproblems recorded
                    let _ = crate::planning::plan(&req);
                    RECORDED.with(|r| r.borrow_mut().take().unwrap())
                })
            })
            .collect();
        let all: Vec<(usize, usize, &DenseQp, &[usize])> = qps
            .iter()
            .enumerate()
            .flat_map(|(c, v)| {
                v.iter()
                    .enumerate()
                    .map(move |(k, (qp, warm))| (c, k, qp, warm.as_slice()))
            })
            .collect();
        assert!(all.len() > 64 * 20, "{} subproblems", all.len());
        if let Ok(path) = std::env::var("SLIDEGRASP_QP_DUMP") {
            let mut out = Vec::new();
            for (_, _, qp, _) in &all {
                write_qp(qp, &mut out);
            }
            std::fs::write(path, out).unwrap();
        }
        let solved = all
            .par_iter()
            .filter(|&&(c, k, qp, _)| assert_agree(qp, &format!("case {c}, subproblem {k}")))
            .count();
        let warm: Vec<_> = all.iter().filter(|s| !s.3.is_empty()).collect();
        let warm_solved = warm
            .par_iter()
            .filter(|&&&(c, k, qp, rows)| {
                assert_warm_agrees(qp, rows, &format!("case {c}, subproblem {k}"))
            })
            .count();
        assert!(
            warm_solved as f64 >= 0.95 * warm.len() as f64,
            "the warm start solved {warm_solved} of {}",
            warm.len()
        );
        // clarabel stops short on ~2.6 % of them (badly conditioned models); most it solves
        assert!(
            solved as f64 >= 0.95 * all.len() as f64,
            "clarabel solved {solved} of {}",
            all.len()
        );
    }
}
