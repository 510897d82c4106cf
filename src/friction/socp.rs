//! The conic programs of the friction model, solved by clarabel.
//!
//! * Friction utilization: variables `x = [s, f₁, …, f_n]` (1 + 3n). Minimise `s` subject to
//!   `Σ Gᵢ fᵢ = w` (zero cone, 3 rows) and `(s, Lᵢ fᵢ) ∈ SOC(4)` for each contact, where
//!   `Lᵢ = Lᵀ` of the Cholesky factor, so `‖Lᵢfᵢ‖² = fᵢᵀAᵢfᵢ`.
//! * Slip onset: the point of the GLS nearest to `w` in the `M⁻¹` metric,
//!   `min τ : (τ, Cᵀ(w − Σ Gᵢfᵢ)) ∈ SOC(4), (1, Lᵢfᵢ) ∈ SOC(4)` with `M⁻¹ = CCᵀ`.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Matrix3, Vector3};

use super::contact::{Contact, Utilization, UtilizationMethod};
use super::wrench::{transform_wrench_to_body, wrench_map};
use crate::error::{Error, Result};

/// Sparse matrix entries collected row by row.
#[derive(Default)]
pub(crate) struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    /// One entry (zeros are skipped).
    pub(crate) fn push(&mut self, r: usize, c: usize, v: f64) {
        if v != 0.0 {
            self.rows.push(r);
            self.cols.push(c);
            self.vals.push(v);
        }
    }

    /// `scale · block` with its top-left corner at (r0, c0).
    fn block(&mut self, r0: usize, c0: usize, block: &Matrix3<f64>, scale: f64) {
        for r in 0..3 {
            for k in 0..3 {
                self.push(r0 + r, c0 + k, scale * block[(r, k)]);
            }
        }
    }

    /// The `m × n` matrix.
    pub(crate) fn matrix(self, m: usize, n: usize) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(m, n, self.rows, self.cols, self.vals)
    }
}

/// How accurate a conic solve must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Accuracy {
    /// clarabel's `Solved` only.
    Full,
    /// `AlmostSolved` too (its reduced tolerances), for answers the caller polishes.
    Almost,
    /// `AlmostSolved` too and no iterative refinement of the KKT solves: an SQP subproblem,
    /// whose step the merit test judges.
    Subproblem,
}

/// Solves `min ½xᵀPx + qᵀx` s.t. `b − Ax ∈ cones` with clarabel's defaults, to `accuracy`.
/// The error names `solver` and the status.
pub(crate) fn solve_conic(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    solver: &'static str,
    accuracy: Accuracy,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let fail = |status: String| Error::SolverFailed { solver, status };
    let settings = DefaultSettings {
        verbose: false,
        iterative_refinement_enable: accuracy != Accuracy::Subproblem,
        ..DefaultSettings::default()
    };
    let mut s =
        DefaultSolver::new(p, q, a, b, cones, settings).map_err(|e| fail(format!("setup: {e}")))?;
    s.solve();
    let sol = &s.solution;
    let ok = sol.status == SolverStatus::Solved
        || (accuracy != Accuracy::Full && sol.status == SolverStatus::AlmostSolved);
    if !ok {
        return Err(fail(format!("{:?}", sol.status)));
    }
    Ok((sol.x.clone(), sol.z.clone()))
}

/// Rows `(t, Lᵢᵀ fᵢ) ∈ SOC(4)` per contact from `row0` (`Aᵢ = Lᵢ Lᵢᵀ` by Cholesky: triangular,
/// so six entries a block), where column 0 holds t (`with_t`) or the cone's first entry is the
/// constant `b[row] = 1` (radius 1).
fn contact_cones(
    contacts: &[Contact],
    a: &mut Triplets,
    b: &mut [f64],
    row0: usize,
    with_t: bool,
    solver: &'static str,
) -> Result<()> {
    for (i, c) in contacts.iter().enumerate() {
        let row = row0 + 4 * i;
        if with_t {
            a.push(row, 0, -1.0);
        } else {
            b[row] = 1.0;
        }
        let l = c.ls.a().cholesky().ok_or_else(|| Error::SolverFailed {
            solver,
            status: format!("contacts[{i}]: limit surface not positive definite"),
        })?;
        a.block(row + 1, 1 + 3 * i, &l.l().transpose(), -1.0);
    }
    Ok(())
}

const UTILIZATION: &str = "clarabel (friction-utilization SOCP)";
const PROJECTION: &str = "clarabel (slip-onset projection SOCP)";

fn unpack_forces(contacts: &[Contact], x: &[f64]) -> Vec<Vector3<f64>> {
    (0..contacts.len())
        .map(|i| Vector3::new(x[1 + 3 * i], x[2 + 3 * i], x[3 + 3 * i]))
        .collect()
}

/// The friction utilization of `w` by the SOCP, for the grasp of `contacts`.
pub(super) fn utilization_socp(contacts: &[Contact], w: &Vector3<f64>) -> Result<Utilization> {
    let n = contacts.len();
    let nx = 1 + 3 * n;
    let mut a = Triplets::default();
    let mut b = vec![0.0; 3 + 4 * n];
    b[..3].copy_from_slice(w.as_slice());
    for (i, c) in contacts.iter().enumerate() {
        a.block(0, 1 + 3 * i, &wrench_map(&c.r_f), 1.0);
    }
    contact_cones(contacts, &mut a, &mut b, 3, true, UTILIZATION)?;
    let mut q = vec![0.0; nx];
    q[0] = 1.0;
    let mut cones = vec![SupportedConeT::ZeroConeT(3)];
    cones.extend(std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), n));
    let (x, z) = solve_conic(
        &CscMatrix::zeros((nx, nx)),
        &q,
        &a.matrix(3 + 4 * n, nx),
        &b,
        &cones,
        UTILIZATION,
        Accuracy::Full,
    )?;
    Ok(Utilization {
        s: x[0],
        forces: unpack_forces(contacts, &x),
        // the optimal value's sensitivity to b = w is −z on the equality rows
        gradient: -Vector3::new(z[0], z[1], z[2]),
        method: UtilizationMethod::Socp,
    })
}

/// The point of the GLS of `contacts` nearest to `w` in the `M⁻¹` metric (the
/// maximum-dissipation slip onset).
pub(super) fn project_socp(
    contacts: &[Contact],
    m_inv: &Matrix3<f64>,
    w: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    let c_t = m_inv
        .cholesky()
        .ok_or_else(|| Error::SolverFailed {
            solver: PROJECTION,
            status: "mass matrix not positive definite".into(),
        })?
        .l()
        .transpose();
    let n = contacts.len();
    let nx = 1 + 3 * n;
    let mut a = Triplets::default();
    let mut b = vec![0.0; 4 + 4 * n];
    a.push(0, 0, -1.0);
    b[1..4].copy_from_slice((c_t * w).as_slice());
    for (i, c) in contacts.iter().enumerate() {
        a.block(1, 1 + 3 * i, &(c_t * wrench_map(&c.r_f)), 1.0);
    }
    contact_cones(contacts, &mut a, &mut b, 4, false, PROJECTION)?;
    let mut q = vec![0.0; nx];
    q[0] = 1.0;
    let cones: Vec<_> = std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), n + 1).collect();
    // reduced accuracy is acceptable here: the caller polishes the answer by Newton
    let (x, _) = solve_conic(
        &CscMatrix::zeros((nx, nx)),
        &q,
        &a.matrix(4 + 4 * n, nx),
        &b,
        &cones,
        PROJECTION,
        Accuracy::Almost,
    )?;
    Ok(contacts
        .iter()
        .zip(unpack_forces(contacts, &x))
        .map(|(c, f)| transform_wrench_to_body(&c.r_f, &f))
        .sum())
}
