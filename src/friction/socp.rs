//! The friction-utilization SOCP, solved by clarabel.
//!
//! Variables `x = [s, f₁, …, f_n]` (1 + 3n). Minimise `s` subject to
//! `Σ Gᵢ fᵢ = w` (zero cone, 3 rows) and `(s, Lᵢ fᵢ) ∈ SOC(4)` for each contact, where
//! `Lᵢ = Lᵀ` of the Cholesky factor, so `‖Lᵢfᵢ‖² = fᵢᵀAᵢfᵢ`.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Vector3;

use super::grasp::{GraspLimitSurface, Utilization, UtilizationMethod};
use super::wrench::wrench_map;
use crate::error::{Error, Result};

pub(super) fn utilization_socp(gls: &GraspLimitSurface, w: &Vector3<f64>) -> Result<Utilization> {
    let n = gls.contacts().len();
    let nx = 1 + 3 * n;
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = vec![0.0; 3 + 4 * n];
    b[..3].copy_from_slice(w.as_slice());
    for (i, c) in gls.contacts().iter().enumerate() {
        let g = wrench_map(&c.r_f);
        let col0 = 1 + 3 * i;
        for r in 0..3 {
            for k in 0..3 {
                if g[(r, k)] != 0.0 {
                    rows.push(r);
                    cols.push(col0 + k);
                    vals.push(g[(r, k)]);
                }
            }
        }
        // slack = b − A x = (s, Lᵢ fᵢ) ∈ SOC(4)
        let row0 = 3 + 4 * i;
        rows.push(row0);
        cols.push(0);
        vals.push(-1.0);
        let l = c.ls.l_t();
        for r in 0..3 {
            for k in 0..3 {
                if l[(r, k)] != 0.0 {
                    rows.push(row0 + 1 + r);
                    cols.push(col0 + k);
                    vals.push(-l[(r, k)]);
                }
            }
        }
    }
    let a = CscMatrix::new_from_triplets(3 + 4 * n, nx, rows, cols, vals);
    let p = CscMatrix::zeros((nx, nx));
    let mut q = vec![0.0; nx];
    q[0] = 1.0;
    let mut cones = vec![SupportedConeT::ZeroConeT(3)];
    cones.extend(std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), n));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let fail = |status: String| Error::SolverFailed {
        solver: "clarabel (friction-utilization SOCP)",
        status,
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| fail(format!("setup: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    if sol.status != SolverStatus::Solved {
        return Err(fail(format!("{:?}", sol.status)));
    }
    let forces = (0..n)
        .map(|i| Vector3::new(sol.x[1 + 3 * i], sol.x[2 + 3 * i], sol.x[3 + 3 * i]))
        .collect();
    Ok(Utilization {
        s: sol.x[0],
        forces,
        method: UtilizationMethod::Socp,
    })
}

/// The point of the GLS nearest to `w` in the `M⁻¹` metric (the maximum-dissipation slip
/// onset), as the SOCP `min τ : (τ, Cᵀ(w − Σ Gᵢfᵢ)) ∈ SOC, (1, Lᵢfᵢ) ∈ SOC` with `M⁻¹ = CCᵀ`.
pub(super) fn project_socp(
    gls: &GraspLimitSurface,
    m_inv: &nalgebra::Matrix3<f64>,
    w: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    let fail = |status: String| Error::SolverFailed {
        solver: "clarabel (slip-onset projection SOCP)",
        status,
    };
    let c_t = m_inv
        .cholesky()
        .ok_or_else(|| fail("mass matrix not positive definite".into()))?
        .l()
        .transpose();
    let n = gls.contacts().len();
    let nx = 1 + 3 * n;
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = vec![0.0; 4 + 4 * n];
    rows.push(0);
    cols.push(0);
    vals.push(-1.0);
    let cw = c_t * w;
    b[1..4].copy_from_slice(cw.as_slice());
    for (i, c) in gls.contacts().iter().enumerate() {
        let cg = c_t * wrench_map(&c.r_f);
        let col0 = 1 + 3 * i;
        for r in 0..3 {
            for k in 0..3 {
                if cg[(r, k)] != 0.0 {
                    rows.push(1 + r);
                    cols.push(col0 + k);
                    vals.push(cg[(r, k)]);
                }
            }
        }
        let row0 = 4 + 4 * i;
        b[row0] = 1.0;
        let l = c.ls.l_t();
        for r in 0..3 {
            for k in 0..3 {
                if l[(r, k)] != 0.0 {
                    rows.push(row0 + 1 + r);
                    cols.push(col0 + k);
                    vals.push(-l[(r, k)]);
                }
            }
        }
    }
    let a = CscMatrix::new_from_triplets(4 + 4 * n, nx, rows, cols, vals);
    let p = CscMatrix::zeros((nx, nx));
    let mut q = vec![0.0; nx];
    q[0] = 1.0;
    let cones: Vec<_> = std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), n + 1).collect();
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| fail(format!("setup: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    // reduced accuracy is acceptable here: the caller polishes the answer by Newton
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return Err(fail(format!("{:?}", sol.status)));
    }
    Ok(gls
        .contacts()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let f = Vector3::new(sol.x[1 + 3 * i], sol.x[2 + 3 * i], sol.x[3 + 3 * i]);
            super::wrench::transform_wrench_to_body(&c.r_f, &f)
        })
        .sum())
}
