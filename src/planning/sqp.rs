//! A small SQP for smooth inequality-constrained problems; clarabel solves the QPs (or, with
//! the `quadprog` feature, a dense active-set method: [`super::qp`]).
//!
//! Problem: `min f(x)` s.t. `c(x) ≤ 0`, `lb ≤ x ≤ ub`, in scaled variables `z = x / scale`.
//! Each iteration linearises (forward differences of [`Nlp::surrogate`], which may replace
//! inner solves by their linearization), solves the elastic QP
//! `min gᵀp + ½pᵀBp + ρ Σ tⱼ` s.t. `cⱼ + Jⱼp ≤ tⱼ, t ≥ 0` within a box trust region
//! (rows with `cⱼ` far from active are left out, and only rows violated at the current point
//! get a slack: `p = 0, tⱼ = cⱼ` is then feasible, and the rows that hold stay hard), and
//! accepts the step by the ℓ₁ merit `f + ν Σ max(0, cⱼ)`, against the largest merit of the
//! last few iterates (nonmonotone, [`SqpOptions::nonmonotone`]); a rejected step gets a
//! second-order correction. The merit's weight ν tracks the QP's multipliers (ν ≥ 2 max λⱼ,
//! and ρ while the elastic slack is in use); a fixed large ν (we had ν ≥ ρ = 100) turns the
//! second-order violation a step along curved active constraints makes into a loss that caps
//! the trust region (the Maratos effect): the §IX-A search crawled at steps of ~1e-4 and
//! ended at T_total 0.478 s, not 0.393 s. B is a damped-BFGS approximation of the Lagrangian
//! Hessian, started at `I` or at a related problem's ([`solve_warm`]). The elastic slack `t`
//! keeps an infeasible linearisation solvable, so a problem without a feasible point ends
//! with its least violation (the least violating iterate, which the merit's trade of
//! violation against objective may have left) and the constraint that binds, not a stall.
//! Since the iterates ride the active constraints at about the feasibility tolerance, the
//! answer is the feasible iterate of least objective (if any), not merely the last.
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::qp::DenseQp;
use crate::error::{Error, Result};

/// An evaluation `x ↦ (f(x), c(x))` in physical units.
pub type EvalFn<'a> = dyn Fn(&[f64]) -> Result<(f64, Vec<f64>)> + Sync + 'a;

/// A problem for [`solve`]. The difference quotients of a Jacobian are evaluated in parallel
/// (rayon; inside a one-thread pool they run in order, with identical results).
pub trait Nlp: Sync {
    /// Objective and constraint values `c(x)` (feasible where every `cⱼ ≤ 0`).
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)>;

    /// An evaluation for points near `x` that equals [`Nlp::evaluate`] at `x` and agrees with
    /// it to first order (e.g. inner solves replaced by their linearization at `x`); the
    /// difference quotients of the derivatives use it. Default: `evaluate` itself.
    fn surrogate<'s>(&'s self, _x: &[f64]) -> Result<Box<EvalFn<'s>>> {
        Ok(Box::new(move |x: &[f64]| self.evaluate(x)))
    }
}

/// Settings of the SQP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpOptions {
    /// Iteration limit.
    pub max_iterations: usize,
    /// A point is feasible when `max cⱼ ≤ feasibility_tol`.
    pub feasibility_tol: f64,
    /// Converged when a feasible step's ∞-norm (scaled) is below this.
    pub step_tol: f64,
    /// Forward-difference step in scaled variables.
    pub fd_step: f64,
    /// Constraints with `cⱼ < −active_window` are left out of the QP (a step that violates
    /// one is caught by the merit test). On the planner, 0.15 instead of 0.3 takes the rows
    /// from ~50 to ~20 and a QP from ~0.33 to ~0.2 ms (when each row still had a slack).
    pub active_window: f64,
    /// Initial trust-region radius (scaled).
    pub initial_radius: f64,
    /// Give up as infeasible when still violating by more than `abandon_violation` after
    /// `abandon_after` iterations (a start stuck in a locally infeasible basin).
    pub abandon_after: usize,
    /// See `abandon_after`.
    pub abandon_violation: f64,
    /// Give up as infeasible sooner, once the violation is above `abandon_violation` and has
    /// stayed within 1 % of one value for this many iterations (0: never): a start stuck at
    /// a local minimum of the violation.
    pub abandon_stall: usize,
    /// Stop, [`SqpStatus::Stalled`], once a feasible point is known and the objective has
    /// fallen by at most this fraction over the last ten accepted steps (0: never). The
    /// iterates ride the active constraints at about the feasibility tolerance, so the count
    /// runs over iterates within ten times it (counting only feasible ones, as we did, it
    /// restarted at nearly every step and the test seldom fired). Along curved active
    /// constraints the SQP creeps: on the 15 mm translation the coarse search stops at
    /// iteration 103 of 150, and the refined plan is 0.1960 s long against 0.1951 s with
    /// `stall_tol = 0`.
    pub stall_tol: f64,
    /// Nonmonotone acceptance (Toint's nonmonotone trust region): a step is judged against the
    /// largest merit of the current and the last `nonmonotone` accepted iterates (0: against
    /// the current one only). Where the active rows curve strongly (the planner's friction
    /// rows vary with the object's heading at second derivatives of ~10³ per scaled unit²),
    /// a step along them that gains objective also gains a second-order violation, a
    /// monotone test rejects it and the trust region creeps at 10⁻³; the next step's
    /// linearization removes that violation. With 3 the survey's plans are shorter
    /// (docs/planner.md, "Planner survey").
    pub nonmonotone: usize,
}

impl Default for SqpOptions {
    fn default() -> Self {
        Self {
            max_iterations: 150,
            feasibility_tol: 1e-4,
            step_tol: 1e-6,
            fd_step: 1e-7,
            active_window: 0.15,
            initial_radius: 0.25,
            abandon_after: 40,
            abandon_violation: 0.05,
            abandon_stall: 10,
            stall_tol: 2e-3,
            nonmonotone: 3,
        }
    }
}

/// How the SQP ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SqpStatus {
    /// Feasible and no further progress: a KKT point to the tolerances.
    Converged,
    /// Stalled at a point that violates the constraints (least ℓ₁ violation found).
    Infeasible,
    /// Ran out of iterations.
    MaxIterations,
    /// Feasible, and the objective had stopped falling by more than `stall_tol`.
    Stalled,
}

/// The SQP's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpReport {
    /// Final point (physical units).
    pub x: Vec<f64>,
    /// Objective there.
    pub objective: f64,
    /// `max(0, max cⱼ)` there.
    pub max_violation: f64,
    /// Index of the most violated (or, if feasible, the most active) constraint.
    pub binding: usize,
    /// Iterations taken.
    pub iterations: usize,
    /// Function evaluations (each gives f and c).
    pub evaluations: usize,
    /// Status.
    pub status: SqpStatus,
    /// The damped-BFGS model `B` of the Lagrangian Hessian at the last iterate (scaled
    /// variables; `x` may be an earlier, better feasible iterate): a warm start for a related
    /// problem ([`solve_warm`]).
    pub hessian: DMatrix<f64>,
}

#[derive(Clone)]
struct Point {
    z: DVector<f64>,
    f: f64,
    c: DVector<f64>,
}

fn violation(c: &DVector<f64>) -> f64 {
    c.iter().fold(0.0f64, |m, &v| m.max(v))
}

/// `Σ max(0, cⱼ)`: the merit's violation.
fn l1_violation(c: &DVector<f64>) -> f64 {
    c.iter().map(|&v| v.max(0.0)).sum()
}

/// The trust region after a step of ∞-norm `step_norm` with actual/predicted merit decrease
/// `ratio`: doubled (to 4 at most) for a step at the boundary that earned half its predicted
/// decrease, halved for a poor one.
fn next_radius(radius: f64, ratio: f64, step_norm: f64) -> f64 {
    if ratio > 0.5 && step_norm > 0.9 * radius {
        (2.0 * radius).min(4.0)
    } else if ratio < 0.25 {
        0.5 * step_norm.max(1e-12)
    } else {
        radius
    }
}

/// Solves `nlp` from `x0` (physical units) with bounds and per-variable scales.
pub fn solve(
    nlp: &dyn Nlp,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    scale: &[f64],
    opts: &SqpOptions,
) -> Result<SqpReport> {
    solve_warm(nlp, x0, lower, upper, scale, opts, None)
}

/// [`solve`] with the Hessian model started at `hessian` (an n × n positive definite matrix
/// in scaled variables, e.g. [`SqpReport::hessian`] of a related problem) instead of `I`.
pub fn solve_warm(
    nlp: &dyn Nlp,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    scale: &[f64],
    opts: &SqpOptions,
    hessian: Option<&DMatrix<f64>>,
) -> Result<SqpReport> {
    let n = x0.len();
    let sc = DVector::from_column_slice(scale);
    let lb = DVector::from_column_slice(lower).component_div(&sc);
    let ub = DVector::from_column_slice(upper).component_div(&sc);
    let evaluations = AtomicUsize::new(0);
    let to_x = |z: &DVector<f64>| -> Vec<f64> { z.component_mul(&sc).iter().copied().collect() };
    let checked = |f: &EvalFn<'_>, z: &DVector<f64>| -> Result<(f64, DVector<f64>)> {
        evaluations.fetch_add(1, Ordering::Relaxed);
        let (f, c) = f(&to_x(z))?;
        if !f.is_finite() || c.iter().any(|v| !v.is_finite()) {
            return Err(Error::SolverFailed {
                solver: "SQP",
                status: "objective or constraint not finite".into(),
            });
        }
        Ok((f, DVector::from_vec(c)))
    };
    let exact = |x: &[f64]| nlp.evaluate(x);
    let eval = |z: &DVector<f64>| checked(&exact, z);
    let z0 = DVector::from_column_slice(x0).component_div(&sc);
    let z0 = z0.zip_zip_map(&lb, &ub, |z, l, u| z.clamp(l, u));
    let (f0, c0) = eval(&z0)?;
    let m = c0.len();
    let mut cur = Point {
        z: z0,
        f: f0,
        c: c0,
    };
    let mut b = match hessian {
        None => DMatrix::<f64>::identity(n, n),
        Some(h) if h.shape() == (n, n) && h.iter().all(|v| v.is_finite()) => h.clone(),
        Some(h) => {
            return Err(Error::InvalidInput {
                field: "hessian".into(),
                value: format!("{} × {} matrix", h.nrows(), h.ncols()),
                limit: format!("{n} × {n} (one row and column per variable), finite"),
            });
        }
    };
    let mut rho = 100.0f64;
    let mut merit_rho = 0.0f64;
    let mut radius = opts.initial_radius;
    let mut iterations = 0;
    let mut status = SqpStatus::MaxIterations;
    let mut history: Vec<f64> = Vec::new();
    // (f, Σ max(0, cⱼ)) of the last `nonmonotone` accepted iterates before the current one
    let mut recent: VecDeque<(f64, f64)> = VecDeque::with_capacity(opts.nonmonotone + 1);
    // the feasible point of least objective seen: the iterates ride the constraints at about
    // the tolerance, so the last one may end just outside it
    let mut best_feasible: Option<Point> = None;
    // and the iterate of least violation, the answer if none is feasible: the merit weighs
    // the violation against the objective, so the iterates of a problem without a feasible
    // point may leave it (returning the last iterate, a 20° rotation at μ = 1.5 ends at
    // 222 times a limit; returning this one, at 6.2)
    let mut least_violating = cur.clone();
    let trace = std::env::var_os("SLIDEGRASP_SQP_TRACE").is_some();
    // gradient and Jacobian at the current point: forward differences of the problem's
    // surrogate there (each difference quotient counts as an evaluation)
    let derivs = |p: &Point| -> Result<(DVector<f64>, DMatrix<f64>)> {
        let near = nlp.surrogate(&to_x(&p.z))?;
        let at = |z: &DVector<f64>| checked(&*near, z);
        let columns = (0..n)
            .into_par_iter()
            .map(|i| -> Result<(f64, DVector<f64>)> {
                let mut h = opts.fd_step;
                if p.z[i] + h > ub[i] {
                    h = -h;
                }
                let mut zp = p.z.clone();
                zp[i] += h;
                let (fp, cp) = match at(&zp) {
                    Ok(v) => v,
                    Err(_) => {
                        h = -h;
                        zp[i] = p.z[i] + h;
                        at(&zp)?
                    }
                };
                Ok(((fp - p.f) / h, (cp - &p.c) / h))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut g = DVector::zeros(n);
        let mut jac = DMatrix::zeros(m, n);
        for (i, (gi, col)) in columns.into_iter().enumerate() {
            g[i] = gi;
            jac.set_column(i, &col);
        }
        Ok((g, jac))
    };
    let (mut g, mut jac) = derivs(&cur)?;
    // the violation at the last `abandon_stall` + 1 iterations, oldest first
    let mut window: VecDeque<f64> = VecDeque::with_capacity(opts.abandon_stall + 2);
    while iterations < opts.max_iterations {
        iterations += 1;
        let viol = violation(&cur.c);
        window.push_back(viol);
        if window.len() > opts.abandon_stall + 1 {
            window.pop_front();
        }
        // the violation within 1 % of one value over the last `abandon_stall` iterations
        let stalled = opts.abandon_stall > 0
            && window.len() == opts.abandon_stall + 1
            && window.iter().fold(0.0f64, |a, &v| a.max(v))
                <= 1.01 * window.iter().fold(f64::INFINITY, |a, &v| a.min(v));
        if viol > opts.abandon_violation && (iterations > opts.abandon_after || stalled) {
            status = SqpStatus::Infeasible;
            break;
        }
        let active: Vec<usize> = (0..m).filter(|&j| cur.c[j] > -opts.active_window).collect();
        let qp = match solve_qp(&b, &g, &jac, &cur.c, &active, rho, radius, &cur.z, &lb, &ub) {
            Ok(qp) => qp,
            Err(e) => {
                // A badly conditioned subproblem: restart the Hessian model, shrink the region.
                if radius < 1e-8 {
                    return Err(e);
                }
                b = DMatrix::identity(n, n);
                radius *= 0.5;
                continue;
            }
        };
        let p = qp.step;
        if trace {
            eprintln!(
                "sqp {iterations:3}: f = {:.6} viol = {:.3e} |p| = {:.3e} radius = {:.3e} rho = {:.1e} active = {}",
                cur.f,
                violation(&cur.c),
                p.amax(),
                radius,
                rho,
                active.len()
            );
        }
        // multipliers and penalty
        let mut lam_new = DVector::zeros(m);
        for (k, &j) in active.iter().enumerate() {
            lam_new[j] = qp.multipliers[k];
        }
        // ℓ₁ penalty: the merit's weight ν must exceed the multipliers; the QP's own weight ρ
        // rises only when its elastic slack stays in use (the linearisation is infeasible in
        // the box), and ν with it then.
        let lam_max = lam_new.amax();
        if merit_rho < 1.1 * lam_max {
            merit_rho = 2.0 * lam_max;
        }
        if qp.slack > 1e-9 {
            if rho < 1e6 {
                rho *= 3.0;
            }
            merit_rho = merit_rho.max(rho);
        }
        let model_viol: f64 = (0..m)
            .map(|j| (cur.c[j] + jac.row(j).dot(&p.transpose())).max(0.0))
            .sum();
        let pred = merit_rho * l1_violation(&cur.c)
            - (g.dot(&p) + 0.5 * p.dot(&(&b * &p)) + merit_rho * model_viol);
        let step_norm = p.amax();
        let feasible = violation(&cur.c) <= opts.feasibility_tol;
        let model_decrease = -(g.dot(&p) + 0.5 * p.dot(&(&b * &p)));
        if step_norm < opts.step_tol
            || (feasible
                && model_viol <= opts.feasibility_tol
                && model_decrease <= 1e-9 * (1.0 + cur.f.abs()))
        {
            status = if feasible {
                SqpStatus::Converged
            } else {
                SqpStatus::Infeasible
            };
            break;
        }
        if pred <= 0.0 {
            // rows left out of the QP predict a loss: shrink the region and retry
            radius = 0.5 * step_norm;
            if radius < 1e-10 {
                status = SqpStatus::Infeasible;
                break;
            }
            continue;
        }
        // the reference merit: the largest of the current and the recent iterates', at the
        // current ν
        let merit_cur = recent
            .iter()
            .map(|&(f, v)| f + merit_rho * v)
            .fold(cur.f + merit_rho * l1_violation(&cur.c), f64::max);
        let z_new = &cur.z + &p;
        let accepted = match eval(&z_new) {
            Ok((f_new, c_new)) => {
                let ared = merit_cur - (f_new + merit_rho * l1_violation(&c_new));
                let ratio = ared / pred.max(1e-300);
                if trace {
                    eprintln!("    ratio = {ratio:.3} pred = {pred:.3e} ared = {ared:.3e}");
                }
                if ratio > 0.05 {
                    radius = next_radius(radius, ratio, step_norm);
                    Some((
                        Point {
                            z: z_new,
                            f: f_new,
                            c: c_new,
                        },
                        p.clone(),
                    ))
                } else {
                    // Second-order correction (against the Maratos effect): re-solve the QP
                    // with the linearisation shifted by the curvature seen along p, first in
                    // p's own region, then, if that step is rejected too, in the halved one
                    // the next iteration gets either way. With only the halved one tried, a
                    // correction could keep half the step at most; against that, on the
                    // survey (docs/planner.md) the 48 plans take 0.91× the instructions and
                    // come out 0.98× as long (geometric means; single plans 0.68-1.17×); p's own
                    // region alone did as well on average but single plans came out
                    // 0.60-1.35× as long, the 15 mm translation benchmark 1.35×.
                    let c_soc = &c_new - &jac * &p;
                    let corrected = |radius: f64| -> Option<(Point, DVector<f64>)> {
                        let qp2 =
                            solve_qp(&b, &g, &jac, &c_soc, &active, rho, radius, &cur.z, &lb, &ub)
                                .ok()?;
                        let z2 = &cur.z + &qp2.step;
                        let (f2, c2) = eval(&z2).ok()?;
                        let ared2 = merit_cur - (f2 + merit_rho * l1_violation(&c2));
                        (ared2 / pred.max(1e-300) > 0.05).then_some((
                            Point {
                                z: z2,
                                f: f2,
                                c: c2,
                            },
                            qp2.step,
                        ))
                    };
                    let own = corrected(radius);
                    radius = next_radius(radius, ratio, step_norm);
                    own.or_else(|| corrected(radius))
                }
            }
            Err(_) => {
                radius = 0.25 * step_norm;
                None
            }
        };
        if let Some((next, p)) = accepted {
            let (g_new, jac_new) = derivs(&next)?;
            // damped BFGS on the Lagrangian gradient
            let grad_l_old = &g + jac.transpose() * &lam_new;
            let grad_l_new = &g_new + jac_new.transpose() * &lam_new;
            let s = &p;
            let mut y = grad_l_new - grad_l_old;
            let bs = &b * s;
            let sbs = s.dot(&bs);
            let sy = s.dot(&y);
            if sbs > 1e-300 {
                if sy < 0.2 * sbs {
                    let theta = 0.8 * sbs / (sbs - sy);
                    y = &y * theta + &bs * (1.0 - theta);
                }
                let sy = s.dot(&y);
                if sy > 1e-300 {
                    b += &y * y.transpose() / sy - &bs * bs.transpose() / sbs;
                }
            }
            if opts.nonmonotone > 0 {
                if recent.len() == opts.nonmonotone {
                    recent.pop_front();
                }
                recent.push_back((cur.f, l1_violation(&cur.c)));
            }
            cur = next;
            g = g_new;
            jac = jac_new;
            let viol = violation(&cur.c);
            let feasible = viol <= opts.feasibility_tol;
            if viol < violation(&least_violating.c) {
                least_violating = cur.clone();
            }
            if feasible && best_feasible.as_ref().is_none_or(|b| cur.f < b.f) {
                best_feasible = Some(cur.clone());
            }
            // near feasible (the iterates ride the active constraints at about the
            // tolerance, some just outside it) and the objective has stopped moving
            if viol <= 10.0 * opts.feasibility_tol {
                history.push(cur.f);
                let k = history.len();
                if feasible && k > 5 && (history[k - 6] - cur.f).abs() <= 1e-7 * (1.0 + cur.f.abs())
                {
                    status = SqpStatus::Converged;
                    break;
                }
                if best_feasible.is_some()
                    && k > 10
                    && history[k - 11] - cur.f <= opts.stall_tol * cur.f.abs()
                {
                    status = SqpStatus::Stalled;
                    break;
                }
            } else {
                history.clear();
            }
        } else if radius < 1e-10 {
            status = if violation(&cur.c) <= opts.feasibility_tol {
                SqpStatus::Converged
            } else {
                SqpStatus::Infeasible
            };
            break;
        }
    }
    match best_feasible {
        Some(b) if violation(&cur.c) > opts.feasibility_tol || b.f < cur.f => cur = b,
        None if violation(&cur.c) > opts.abandon_violation
            && violation(&least_violating.c) < violation(&cur.c) =>
        {
            cur = least_violating
        }
        _ => {}
    }
    // The status describes the answer: a run that broke down (its region collapsed, or its
    // violation stalled) answering with a feasible point made no further progress from it,
    // so it stalled. Labelled by how the loop ended, a feasible plan would come out
    // `infeasible` (tests/planner.rs asserts that no returned plan does).
    if status == SqpStatus::Infeasible && violation(&cur.c) <= opts.feasibility_tol {
        status = SqpStatus::Stalled;
    }
    let binding = (0..m)
        .max_by(|&a, &b| cur.c[a].total_cmp(&cur.c[b]))
        .unwrap_or(0);
    Ok(SqpReport {
        x: cur.z.component_mul(&sc).iter().copied().collect(),
        objective: cur.f,
        max_violation: violation(&cur.c),
        binding,
        iterations,
        evaluations: evaluations.into_inner(),
        status,
        hessian: b,
    })
}

struct QpSolution {
    step: DVector<f64>,
    multipliers: Vec<f64>,
    /// Σ t: how much of the linearised violation the QP could not remove.
    slack: f64,
}

#[allow(clippy::too_many_arguments)]
fn solve_qp(
    b: &DMatrix<f64>,
    g: &DVector<f64>,
    jac: &DMatrix<f64>,
    c: &DVector<f64>,
    active: &[usize],
    rho: f64,
    radius: f64,
    z: &DVector<f64>,
    lb: &DVector<f64>,
    ub: &DVector<f64>,
) -> Result<QpSolution> {
    let n = g.len();
    let ma = active.len();
    // elastic slacks only on the rows violated at p = 0: p = 0 with tⱼ = cⱼ stays feasible,
    // and a row that holds at the current point stays a hard row
    let elastic: Vec<usize> = (0..ma).filter(|&k| c[active[k]] > 0.0).collect();
    let me = elastic.len();
    let nv = n + me;
    // P = blockdiag(B, 0), symmetrized
    let mut p = DMatrix::zeros(nv, nv);
    for j in 0..n {
        for i in 0..n {
            p[(i, j)] = 0.5 * (b[(i, j)] + b[(j, i)]);
        }
    }
    let mut q = DVector::zeros(nv);
    q.rows_mut(0, n).copy_from(g);
    q.rows_mut(n, me).fill(rho);
    // rows: Jp − t ≤ −c (ma, t only on the elastic ones), −t ≤ 0 (me), then per variable
    // p ≤ hi, −p ≤ −lo (2n)
    let r0 = ma + me;
    let mut a = DMatrix::zeros(r0 + 2 * n, nv);
    let mut rhs = DVector::zeros(r0 + 2 * n);
    for (k, &j) in active.iter().enumerate() {
        a.view_mut((k, 0), (1, n)).copy_from(&jac.row(j));
        rhs[k] = -c[j];
    }
    for (e, &k) in elastic.iter().enumerate() {
        a[(k, n + e)] = -1.0;
        a[(ma + e, n + e)] = -1.0;
    }
    for i in 0..n {
        let hi = radius.min(ub[i] - z[i]).max(0.0);
        let lo = (-radius).max(lb[i] - z[i]).min(0.0);
        a[(r0 + 2 * i, i)] = 1.0;
        rhs[r0 + 2 * i] = hi;
        a[(r0 + 2 * i + 1, i)] = -1.0;
        rhs[r0 + 2 * i + 1] = -lo;
    }
    let (x, z) = super::qp::solve(&DenseQp { p, q, a, b: rhs })?;
    Ok(QpSolution {
        step: DVector::from_iterator(n, x[..n].iter().copied()),
        multipliers: z[..ma].to_vec(),
        slack: x[n..].iter().map(|t| t.max(0.0)).sum(),
    })
}
