//! A small SQP for smooth inequality-constrained problems; a dense active-set method solves
//! its QPs ([`super::qp`]).
//!
//! Problem: `min f(x)` s.t. `c(x) ≤ 0`, `lb ≤ x ≤ ub`, in scaled variables `z = x / scale`.
//! Each iteration linearises (the problem's exact derivatives, [`Nlp::derivatives`], or
//! forward differences of [`Nlp::evaluate`] where it has none), solves the elastic QP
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

/// The values and first derivatives of a problem at a point, in physical units.
pub struct Derivatives {
    /// `f(x)`.
    pub f: f64,
    /// `∇f(x)`.
    pub gradient: Vec<f64>,
    /// `c(x)`.
    pub c: Vec<f64>,
    /// `∂cⱼ/∂xᵢ` at row j, column i.
    pub jacobian: DMatrix<f64>,
}

/// A problem for [`solve`]. Without exact derivatives the difference quotients of a Jacobian
/// are evaluated in parallel (rayon; inside a one-thread pool they run in order, with
/// identical results).
pub trait Nlp: Sync {
    /// Objective and constraint values `c(x)` (feasible where every `cⱼ ≤ 0`).
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)>;

    /// The exact first derivatives at `x`, if the problem has them. Default: none (the SQP
    /// takes forward differences of [`Nlp::evaluate`]).
    fn derivatives(&self, _x: &[f64]) -> Option<Result<Derivatives>> {
        None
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
    /// Forward-difference step in scaled variables (for problems without exact derivatives).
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
    let sp = Scaled::new(nlp, lower, upper, scale, opts.fd_step);
    let z0 = DVector::from_column_slice(x0).component_div(&sp.sc);
    let z0 = z0.zip_zip_map(&sp.lb, &sp.ub, |z, l, u| z.clamp(l, u));
    let (f0, c0) = sp.eval(&z0)?;
    let m = c0.len();
    let cur = Point {
        z: z0,
        f: f0,
        c: c0,
    };
    let b = initial_hessian(hessian, n)?;
    let trace = std::env::var_os("SLIDEGRASP_SQP_TRACE").is_some();
    let (g, jac) = sp.derivs(&cur)?;
    let mut st = State::new(cur, g, jac, b, opts);
    let (iterations, mut status) = iterate(&sp, &mut st, opts, trace)?;
    let (cur, hessian) = st.answer(opts);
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
        x: sp.to_x(&cur.z),
        objective: cur.f,
        max_violation: violation(&cur.c),
        binding,
        iterations,
        evaluations: sp.evaluations.into_inner(),
        status,
        hessian,
    })
}

/// The SQP's iterations from `st` until a stopping test or the iteration limit: how many, and
/// how the run ended.
fn iterate(
    sp: &Scaled<'_>,
    st: &mut State,
    opts: &SqpOptions,
    trace: bool,
) -> Result<(usize, SqpStatus)> {
    let mut iterations = 0;
    let mut status = SqpStatus::MaxIterations;
    while iterations < opts.max_iterations {
        iterations += 1;
        if st.abandoned(opts, iterations) {
            status = SqpStatus::Infeasible;
            break;
        }
        let active: Vec<usize> = (0..st.cur.c.len())
            .filter(|&j| st.cur.c[j] > -opts.active_window)
            .collect();
        let qp = match st.subproblem(sp, &st.cur.c, &active, st.radius) {
            Ok(qp) => qp,
            Err(e) => {
                // A badly conditioned subproblem: restart the Hessian model, shrink the region.
                if st.radius < 1e-8 {
                    return Err(e);
                }
                st.b = DMatrix::identity(st.b.nrows(), st.b.ncols());
                st.radius *= 0.5;
                continue;
            }
        };
        st.qp_rows.clone_from(&qp.active_rows);
        if trace {
            st.trace(iterations, &qp, active.len());
        }
        let lam_new = st.update_penalties(&qp, &active);
        let p = qp.step;
        let model = st.model(&p);
        if let Some(end) = st.model_stops(&model, opts) {
            status = end;
            break;
        }
        if model.pred <= 0.0 {
            // rows left out of the QP predict a loss: shrink the region and retry
            st.radius = 0.5 * model.step_norm;
            if st.radius < 1e-10 {
                status = SqpStatus::Infeasible;
                break;
            }
            continue;
        }
        if let Some((next, p)) = st.trial_step(sp, &p, &active, &model, trace) {
            if let Some(end) = st.accept(sp, next, &p, &lam_new, opts)? {
                status = end;
                break;
            }
        } else if st.radius < 1e-10 {
            status = if violation(&st.cur.c) <= opts.feasibility_tol {
                SqpStatus::Converged
            } else {
                SqpStatus::Infeasible
            };
            break;
        }
    }
    Ok((iterations, status))
}

/// The Hessian model's start: `I`, or `hessian` if it is n × n and finite.
fn initial_hessian(hessian: Option<&DMatrix<f64>>, n: usize) -> Result<DMatrix<f64>> {
    match hessian {
        None => Ok(DMatrix::<f64>::identity(n, n)),
        Some(h) if h.shape() == (n, n) && h.iter().all(|v| v.is_finite()) => Ok(h.clone()),
        Some(h) => Err(Error::InvalidInput {
            field: "hessian".into(),
            value: format!("{} × {} matrix", h.nrows(), h.ncols()),
            limit: format!("{n} × {n} (one row and column per variable), finite"),
        }),
    }
}

/// The problem in scaled variables `z = x / scale` with its bounds, counting evaluations.
struct Scaled<'a> {
    nlp: &'a dyn Nlp,
    sc: DVector<f64>,
    lb: DVector<f64>,
    ub: DVector<f64>,
    fd_step: f64,
    evaluations: AtomicUsize,
}

impl<'a> Scaled<'a> {
    fn new(nlp: &'a dyn Nlp, lower: &[f64], upper: &[f64], scale: &[f64], fd_step: f64) -> Self {
        let sc = DVector::from_column_slice(scale);
        let lb = DVector::from_column_slice(lower).component_div(&sc);
        let ub = DVector::from_column_slice(upper).component_div(&sc);
        Self {
            nlp,
            sc,
            lb,
            ub,
            fd_step,
            evaluations: AtomicUsize::new(0),
        }
    }

    fn to_x(&self, z: &DVector<f64>) -> Vec<f64> {
        z.component_mul(&self.sc).iter().copied().collect()
    }

    /// The evaluation at `z`, counted, refusing non-finite values.
    fn eval(&self, z: &DVector<f64>) -> Result<(f64, DVector<f64>)> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let (f, c) = self.nlp.evaluate(&self.to_x(z))?;
        if !f.is_finite() || c.iter().any(|v| !v.is_finite()) {
            return Err(not_finite());
        }
        Ok((f, DVector::from_vec(c)))
    }

    /// Gradient and Jacobian at `p` in scaled variables: the problem's exact derivatives
    /// (one evaluation) or forward differences (each difference quotient an evaluation).
    fn derivs(&self, p: &Point) -> Result<(DVector<f64>, DMatrix<f64>)> {
        let Some(d) = self.nlp.derivatives(&self.to_x(&p.z)) else {
            return self.difference_quotients(p);
        };
        let d = d?;
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let n = p.z.len();
        let g = DVector::from_fn(n, |i, _| d.gradient[i] * self.sc[i]);
        let mut jac = d.jacobian;
        let m = jac.nrows();
        // column-major: one slice of m entries per variable
        for (column, s) in jac.as_mut_slice().chunks_exact_mut(m.max(1)).zip(&self.sc) {
            column.iter_mut().for_each(|v| *v *= s);
        }
        if !(g.iter().all(|v| v.is_finite()) && jac.as_slice().iter().all(|v| v.is_finite())) {
            return Err(not_finite());
        }
        Ok((g, jac))
    }

    /// Gradient and Jacobian at `p` by forward differences.
    fn difference_quotients(&self, p: &Point) -> Result<(DVector<f64>, DMatrix<f64>)> {
        let n = p.z.len();
        let at = |z: &DVector<f64>| self.eval(z);
        let columns = (0..n)
            .into_par_iter()
            .map(|i| -> Result<(f64, DVector<f64>)> {
                let mut h = self.fd_step;
                if p.z[i] + h > self.ub[i] {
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
        let mut jac = DMatrix::zeros(p.c.len(), n);
        for (i, (gi, col)) in columns.into_iter().enumerate() {
            g[i] = gi;
            jac.set_column(i, &col);
        }
        Ok((g, jac))
    }
}

fn not_finite() -> Error {
    Error::SolverFailed {
        solver: "SQP",
        status: "objective or constraint not finite".into(),
    }
}

/// The quadratic model's view of a step `p`.
struct Model {
    /// The predicted decrease of the ℓ₁ merit.
    pred: f64,
    /// `Σ max(0, cⱼ + Jⱼp)`: the linearised violation after the step.
    violation: f64,
    /// `−(gᵀp + ½pᵀBp)`: the predicted decrease of the objective.
    decrease: f64,
    step_norm: f64,
}

/// The iteration's state: the current point and its derivatives, the Hessian model, the
/// penalties, the trust region and what the stopping and acceptance tests remember.
struct State {
    cur: Point,
    g: DVector<f64>,
    jac: DMatrix<f64>,
    b: DMatrix<f64>,
    /// The QP's weight on its elastic slack.
    rho: f64,
    /// The merit's weight ν on the violation.
    merit_rho: f64,
    radius: f64,
    /// The objective at the near-feasible iterates since the last far-infeasible one.
    history: Vec<f64>,
    /// (f, Σ max(0, cⱼ)) of the last `nonmonotone` accepted iterates before the current one.
    recent: VecDeque<(f64, f64)>,
    /// The feasible point of least objective seen: the iterates ride the constraints at
    /// about the tolerance, so the last one may end just outside it.
    best_feasible: Option<Point>,
    /// The iterate of least violation, the answer if none is feasible: the merit weighs
    /// the violation against the objective, so the iterates of a problem without a feasible
    /// point may leave it (returning the last iterate, a 20° rotation at μ = 1.5 ends at
    /// 222 times a limit; returning this one, at 6.2)
    least_violating: Point,
    /// The violation at the last `abandon_stall` + 1 iterations, oldest first.
    window: VecDeque<f64>,
    /// The last subproblem's active rows, the next one's starting working set.
    qp_rows: Vec<QpRow>,
}

impl State {
    fn new(
        cur: Point,
        g: DVector<f64>,
        jac: DMatrix<f64>,
        b: DMatrix<f64>,
        opts: &SqpOptions,
    ) -> Self {
        Self {
            least_violating: cur.clone(),
            cur,
            g,
            jac,
            b,
            rho: 100.0,
            merit_rho: 0.0,
            radius: opts.initial_radius,
            history: Vec::new(),
            recent: VecDeque::with_capacity(opts.nonmonotone + 1),
            best_feasible: None,
            window: VecDeque::with_capacity(opts.abandon_stall + 2),
            qp_rows: Vec::new(),
        }
    }

    /// Whether to give up as infeasible: still violating by more than `abandon_violation`
    /// after `abandon_after` iterations, or with the violation within 1 % of one value over
    /// the last `abandon_stall` iterations.
    fn abandoned(&mut self, opts: &SqpOptions, iterations: usize) -> bool {
        let viol = violation(&self.cur.c);
        self.window.push_back(viol);
        if self.window.len() > opts.abandon_stall + 1 {
            self.window.pop_front();
        }
        let stalled = opts.abandon_stall > 0
            && self.window.len() == opts.abandon_stall + 1
            && self.window.iter().fold(0.0f64, |a, &v| a.max(v))
                <= 1.01 * self.window.iter().fold(f64::INFINITY, |a, &v| a.min(v));
        viol > opts.abandon_violation && (iterations > opts.abandon_after || stalled)
    }

    /// The elastic QP at the current point with the linearisation's values `c` (the
    /// constraints', or shifted for a second-order correction) in a region of `radius`.
    fn subproblem(
        &self,
        sp: &Scaled<'_>,
        c: &DVector<f64>,
        active: &[usize],
        radius: f64,
    ) -> Result<QpSolution> {
        solve_qp(
            &self.b,
            &self.g,
            &self.jac,
            c,
            active,
            self.rho,
            radius,
            &self.cur.z,
            &sp.lb,
            &sp.ub,
            &self.qp_rows,
        )
    }

    /// The QP's multipliers on all rows (zero off the active ones), after raising the
    /// penalties to them.
    fn update_penalties(&mut self, qp: &QpSolution, active: &[usize]) -> DVector<f64> {
        let mut lam_new = DVector::zeros(self.cur.c.len());
        for (k, &j) in active.iter().enumerate() {
            lam_new[j] = qp.multipliers[k];
        }
        // ℓ₁ penalty: the merit's weight ν must exceed the multipliers; the QP's own weight ρ
        // rises only when its elastic slack stays in use (the linearisation is infeasible in
        // the box), and ν with it then.
        let lam_max = lam_new.amax();
        if self.merit_rho < 1.1 * lam_max {
            self.merit_rho = 2.0 * lam_max;
        }
        if qp.slack > 1e-9 {
            if self.rho < 1e6 {
                self.rho *= 3.0;
            }
            self.merit_rho = self.merit_rho.max(self.rho);
        }
        lam_new
    }

    /// One line of `SLIDEGRASP_SQP_TRACE` for the iteration's QP step.
    fn trace(&self, iterations: usize, qp: &QpSolution, active: usize) {
        eprintln!(
            "sqp {iterations:3}: f = {:.6} viol = {:.3e} |p| = {:.3e} radius = {:.3e} rho = {:.1e} active = {active}",
            self.cur.f,
            violation(&self.cur.c),
            qp.step.amax(),
            self.radius,
            self.rho,
        );
    }

    /// Whether the model's step ends the run: a step below `step_tol`, or at a feasible point
    /// one that keeps the linearisation feasible and predicts no decrease. Converged if the
    /// point is feasible, else infeasible.
    fn model_stops(&self, model: &Model, opts: &SqpOptions) -> Option<SqpStatus> {
        let feasible = violation(&self.cur.c) <= opts.feasibility_tol;
        (model.step_norm < opts.step_tol
            || (feasible
                && model.violation <= opts.feasibility_tol
                && model.decrease <= 1e-9 * (1.0 + self.cur.f.abs())))
        .then_some(if feasible {
            SqpStatus::Converged
        } else {
            SqpStatus::Infeasible
        })
    }

    /// What the quadratic model predicts for the step `p` at the current merit weight.
    fn model(&self, p: &DVector<f64>) -> Model {
        let c = &self.cur.c;
        let jp = &self.jac * p;
        let model_viol: f64 = c.iter().zip(&jp).map(|(cj, d)| (cj + d).max(0.0)).sum();
        let pred = self.merit_rho * l1_violation(c)
            - (self.g.dot(p) + 0.5 * p.dot(&(&self.b * p)) + self.merit_rho * model_viol);
        Model {
            pred,
            violation: model_viol,
            decrease: -(self.g.dot(p) + 0.5 * p.dot(&(&self.b * p))),
            step_norm: p.amax(),
        }
    }

    /// The reference merit: the largest of the current and the recent iterates', at the
    /// current ν.
    fn reference_merit(&self) -> f64 {
        self.recent
            .iter()
            .map(|&(f, v)| f + self.merit_rho * v)
            .fold(
                self.cur.f + self.merit_rho * l1_violation(&self.cur.c),
                f64::max,
            )
    }

    /// The step `p` judged by the merit against its prediction, with a second-order
    /// correction if it is rejected; updates the trust region. The accepted point and the
    /// step that reached it, if any.
    fn trial_step(
        &mut self,
        sp: &Scaled<'_>,
        p: &DVector<f64>,
        active: &[usize],
        model: &Model,
        trace: bool,
    ) -> Option<(Point, DVector<f64>)> {
        let (pred, step_norm) = (model.pred, model.step_norm);
        let merit_cur = self.reference_merit();
        let z_new = &self.cur.z + p;
        match sp.eval(&z_new) {
            Ok((f_new, c_new)) => {
                let ared = merit_cur - (f_new + self.merit_rho * l1_violation(&c_new));
                let ratio = ared / pred.max(1e-300);
                if trace {
                    eprintln!("    ratio = {ratio:.3} pred = {pred:.3e} ared = {ared:.3e}");
                }
                if ratio > 0.05 {
                    self.radius = next_radius(self.radius, ratio, step_norm);
                    return Some((
                        Point {
                            z: z_new,
                            f: f_new,
                            c: c_new,
                        },
                        p.clone(),
                    ));
                }
                // Second-order correction (against the Maratos effect): re-solve the QP
                // with the linearisation shifted by the curvature seen along p, first in
                // p's own region, then, if that step is rejected too, in the halved one
                // the next iteration gets either way. With only the halved one tried, a
                // correction could keep half the step at most; against that, on the
                // survey (docs/planner.md) the 48 plans take 0.91× the instructions and
                // come out 0.98× as long (geometric means; single plans 0.68-1.17×); p's own
                // region alone did as well on average but single plans came out
                // 0.60-1.35× as long, the 15 mm translation benchmark 1.35×.
                let c_soc = &c_new - &self.jac * p;
                let corrected = |radius: f64| -> Option<(Point, DVector<f64>)> {
                    let qp2 = self.subproblem(sp, &c_soc, active, radius).ok()?;
                    let z2 = &self.cur.z + &qp2.step;
                    let (f2, c2) = sp.eval(&z2).ok()?;
                    let ared2 = merit_cur - (f2 + self.merit_rho * l1_violation(&c2));
                    (ared2 / pred.max(1e-300) > 0.05).then_some((
                        Point {
                            z: z2,
                            f: f2,
                            c: c2,
                        },
                        qp2.step,
                    ))
                };
                let own = corrected(self.radius);
                let halved = next_radius(self.radius, ratio, step_norm);
                let accepted = own.or_else(|| corrected(halved));
                self.radius = halved;
                accepted
            }
            Err(_) => {
                self.radius = 0.25 * step_norm;
                None
            }
        }
    }

    /// Moves to the accepted point `next` (reached by the step `p`): its derivatives, the
    /// damped-BFGS update on the Lagrangian gradient with multipliers `lam`, and the
    /// records of the stopping tests. The status if the run ends here.
    fn accept(
        &mut self,
        sp: &Scaled<'_>,
        next: Point,
        p: &DVector<f64>,
        lam: &DVector<f64>,
        opts: &SqpOptions,
    ) -> Result<Option<SqpStatus>> {
        let (g_new, jac_new) = sp.derivs(&next)?;
        let grad_l_old = &self.g + self.jac.transpose() * lam;
        let grad_l_new = &g_new + jac_new.transpose() * lam;
        damped_bfgs(&mut self.b, p, grad_l_new - grad_l_old);
        if opts.nonmonotone > 0 {
            if self.recent.len() == opts.nonmonotone {
                self.recent.pop_front();
            }
            self.recent
                .push_back((self.cur.f, l1_violation(&self.cur.c)));
        }
        self.cur = next;
        self.g = g_new;
        self.jac = jac_new;
        Ok(self.record(opts))
    }

    /// Records the current point as the least violating or best feasible one, and tests
    /// whether the objective stopped moving: the status if so.
    fn record(&mut self, opts: &SqpOptions) -> Option<SqpStatus> {
        let cur = &self.cur;
        let viol = violation(&cur.c);
        let feasible = viol <= opts.feasibility_tol;
        if viol < violation(&self.least_violating.c) {
            self.least_violating = cur.clone();
        }
        if feasible && self.best_feasible.as_ref().is_none_or(|b| cur.f < b.f) {
            self.best_feasible = Some(cur.clone());
        }
        // near feasible (the iterates ride the active constraints at about the
        // tolerance, some just outside it) and the objective has stopped moving
        if viol <= 10.0 * opts.feasibility_tol {
            let history = &mut self.history;
            history.push(cur.f);
            let k = history.len();
            if feasible && k > 5 && (history[k - 6] - cur.f).abs() <= 1e-7 * (1.0 + cur.f.abs()) {
                return Some(SqpStatus::Converged);
            }
            if self.best_feasible.is_some()
                && k > 10
                && history[k - 11] - cur.f <= opts.stall_tol * cur.f.abs()
            {
                return Some(SqpStatus::Stalled);
            }
        } else {
            self.history.clear();
        }
        None
    }

    /// The answer: the feasible iterate of least objective if the last one is violated or
    /// worse; without a feasible one, the least violating iterate if the last one violates
    /// by more than `abandon_violation`. With the Hessian model at the last iterate.
    fn answer(self, opts: &SqpOptions) -> (Point, DMatrix<f64>) {
        let cur = self.cur;
        let point = match self.best_feasible {
            Some(b) if violation(&cur.c) > opts.feasibility_tol || b.f < cur.f => b,
            None if violation(&cur.c) > opts.abandon_violation
                && violation(&self.least_violating.c) < violation(&cur.c) =>
            {
                self.least_violating
            }
            _ => cur,
        };
        (point, self.b)
    }
}

/// Damped BFGS (Powell): `B ← B + yyᵀ/sᵀy − BssᵀB/sᵀBs` with `y` pulled towards `Bs` until
/// `sᵀy ≥ 0.2 sᵀBs`, so that `B` stays positive definite.
fn damped_bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, mut y: DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    let sy = s.dot(&y);
    if sbs > 1e-300 {
        if sy < 0.2 * sbs {
            let theta = 0.8 * sbs / (sbs - sy);
            y = &y * theta + &bs * (1.0 - theta);
        }
        let sy = s.dot(&y);
        if sy > 1e-300 {
            *b += &y * y.transpose() / sy - &bs * bs.transpose() / sbs;
        }
    }
}

/// A row of the SQP's subproblem by what it constrains, across subproblems whose rows are
/// numbered differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum QpRow {
    /// The linearised constraint j.
    Constraint(usize),
    /// The elastic slack of constraint j, t ≥ 0.
    Slack(usize),
    /// The region's upper bound on variable i.
    Upper(usize),
    /// Its lower bound.
    Lower(usize),
}

struct QpSolution {
    step: DVector<f64>,
    /// The rows with positive multipliers.
    active_rows: Vec<QpRow>,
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
    warm: &[QpRow],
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
    let row_of = |r: usize| -> QpRow {
        if r < ma {
            QpRow::Constraint(active[r])
        } else if r < r0 {
            QpRow::Slack(active[elastic[r - ma]])
        } else if (r - r0).is_multiple_of(2) {
            QpRow::Upper((r - r0) / 2)
        } else {
            QpRow::Lower((r - r0) / 2)
        }
    };
    let index_of = |w: QpRow| -> Option<usize> {
        match w {
            QpRow::Constraint(j) => active.iter().position(|&a| a == j),
            QpRow::Slack(j) => elastic.iter().position(|&k| active[k] == j).map(|e| ma + e),
            QpRow::Upper(i) => (i < n).then_some(r0 + 2 * i),
            QpRow::Lower(i) => (i < n).then_some(r0 + 2 * i + 1),
        }
    };
    let warm_rows: Vec<usize> = warm.iter().filter_map(|&w| index_of(w)).collect();
    let (x, z) = super::qp::solve(&DenseQp { p, q, a, b: rhs }, &warm_rows)?;
    Ok(QpSolution {
        active_rows: (0..z.len()).filter(|&r| z[r] > 0.0).map(row_of).collect(),
        step: DVector::from_iterator(n, x[..n].iter().copied()),
        multipliers: z[..ma].to_vec(),
        slack: x[n..].iter().map(|t| t.max(0.0)).sum(),
    })
}
