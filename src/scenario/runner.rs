//! The closed loop of §IX-B.
use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use super::config::{Estimator, FirstShot, GUARD_GAMMA, Scenario};
use super::estimate::{MuEstimate, estimate_contact};
use crate::arm::Planar3R;
use crate::dynamics::{grasp_error, grasp_in_degrees};
use crate::error::{Error, Result};
use crate::feedback::{FeedbackMode, FeedbackSummary, SlideReference};
use crate::planning::{
    Excursion, Plan, PlanRequest, WarmStart, excursion, nearest_feasible_goal, no_plan, plan,
    plan_warm,
};
use crate::simulation::{
    ExecutionOptions, ExecutionReport, FeedbackSetup, JointReference, Testbed,
    execute_with_feedback,
};

/// One plan-execute-measure iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// 1-based.
    pub iteration: usize,
    /// μ the plan used.
    pub mu_plan: f64,
    /// Measured grasp before (m, m, deg).
    pub initial: [f64; 3],
    /// Planned final grasp (the goal).
    pub planned_final: [f64; 3],
    /// Simulated final grasp, true (m, m, deg).
    pub simulated_final: [f64; 3],
    /// Measured final grasp (with vision noise).
    pub measured_final: [f64; 3],
    /// True final error to the goal (mm, deg).
    pub error: [f64; 2],
    /// μ estimate after this iteration (the next plan's μ).
    pub mu_estimate: f64,
    /// Its relative uncertainty (the next plan's guard, [`FirstShot`]).
    pub mu_uncertainty: f64,
    /// The torsional constant c (eq. 44) this iteration planned with: `[gripper] c`, or the
    /// last one learned ([`Estimator::Contact`]).
    pub c_model: f64,
    /// How the estimate came about, if estimated.
    pub estimate: Option<MuEstimate>,
    /// Phase durations of the plan (s).
    pub t: [f64; 3],
    /// SQP iterations of the plan: the search's and the refinement's.
    pub sqp_iterations: [usize; 2],
    /// Whether the plan started warm from another plan ([`run_warm`]).
    pub warm: bool,
    /// Planning time (ms).
    pub plan_ms: f64,
    /// Simulation time (ms).
    pub sim_ms: f64,
    /// Estimation time (ms).
    pub estimate_ms: f64,
    /// What the in-motion feedback did (absent in mode `none`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackSummary>,
    /// The plan's check at μ(1 − uncertainty) ([`FirstShot`]), if checked.
    pub guard: Option<Guard>,
    /// Set when no plan reached the goal and the nearest reachable grasp was planned.
    pub best_effort: Option<BestEffort>,
}

/// The check of a plan against a lower μ than planned.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Guard {
    /// The first plan's hand motion in the model at μ(1 − uncertainty).
    pub excursion: Option<Excursion>,
    /// Why the model could not run it there (e.g. the plate left the pinch).
    pub failed: Option<String>,
    /// γ it may reach: [`GUARD_GAMMA`] γ_max (m).
    pub gamma_limit: f64,
    /// Whether it went beyond, and the plan executed was planned at μ(1 − uncertainty).
    pub replanned: bool,
}

/// A goal short of the scenario's, planned because the scenario's had no plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestEffort {
    /// Why the goal itself did not plan (the binding constraint).
    pub binding: String,
    /// The fraction of the way planned.
    pub fraction: f64,
    /// The goal planned (m, m, deg).
    pub goal: [f64; 3],
    /// Its distance to the scenario's goal (mm, deg).
    pub shortfall: [f64; 2],
}

/// How a scenario ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "kebab-case")]
pub enum Verdict {
    /// The measured grasp is within tolerance.
    Success,
    /// The iterations ran out outside tolerance.
    OutsideTolerance,
    /// No plan exists at the current μ estimate.
    Infeasible {
        /// The μ it was planned with.
        mu: f64,
        /// If the estimate was a lower bound (no slip seen): the bound, μ ≥ this.
        mu_at_least: Option<f64>,
        /// The planner's reason (the binding constraint).
        reason: String,
    },
    /// The simulated plate left the pinch: the measured grasp lies beyond γ_max (eq. 38).
    GraspLost {
        /// The measured grasp (m, m, deg).
        measured: [f64; 3],
        /// Its γ = |r_xy| (m).
        gamma: f64,
        /// γ_max (m).
        gamma_max: f64,
    },
}

/// The outcome of [`run`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioReport {
    /// Scenario name.
    pub name: String,
    /// The world's μ.
    pub mu_true: f64,
    /// Every iteration.
    pub iterations: Vec<IterationRecord>,
    /// Whether the loop ended within tolerance.
    pub success: bool,
    /// True final error to the goal (mm).
    pub final_error_mm: f64,
    /// True final error to the goal (deg).
    pub final_error_deg: f64,
    /// The end.
    pub verdict: Verdict,
}

/// Watches the loop (recordings, progress); the loop does not depend on it.
pub trait LoopObserver {
    /// After each iteration, with its plan and execution.
    fn iteration(&mut self, _record: &IterationRecord, _plan: &Plan, _execution: &ExecutionReport) {
    }
}

/// An observer that does nothing.
impl LoopObserver for () {}

/// Two observers, told in turn (a recording and the figures' samples, say).
impl<A: LoopObserver + ?Sized, B: LoopObserver + ?Sized> LoopObserver for (&mut A, &mut B) {
    fn iteration(&mut self, record: &IterationRecord, plan: &Plan, execution: &ExecutionReport) {
        self.0.iteration(record, plan, execution);
        self.1.iteration(record, plan, execution);
    }
}

/// One iteration's plan and how it came about.
struct IterationPlan {
    plan: Plan,
    /// The feedback reserve it leaves.
    reserve: f64,
    /// The μ it was planned at.
    mu: f64,
    guard: Option<Guard>,
    best_effort: Option<BestEffort>,
}

/// A plan to `goal` and the feedback reserve it leaves: the scenario's, or none when no
/// plan exists with it (the hand feedback then has only what the plan leaves of Table I);
/// with `best_effort`, when neither plans, the nearest reachable grasp on the way.
fn plan_to_goal(
    s: &Scenario,
    r: &Vector3<f64>,
    goal: &Vector3<f64>,
    mu: f64,
    warm: Option<&WarmStart>,
) -> Result<(Plan, f64, Option<BestEffort>)> {
    let request = |reserve: f64| PlanRequest {
        r_goal: *goal,
        ..s.plan_request_reserving(*r, mu, reserve)
    };
    let attempt = |reserve: f64| {
        let req = request(reserve);
        match warm {
            Some(w) => plan_warm(&req, w),
            None => plan(&req),
        }
    };
    let reserve = s.feedback.reserve;
    let (exact, reserve) = match attempt(reserve) {
        Err(Error::Infeasible { .. }) if reserve > 0.0 => (attempt(0.0), 0.0),
        other => (other, reserve),
    };
    match exact {
        Err(e) if s.best_effort && no_plan(&e) => {
            match nearest_feasible_goal(&request(reserve), BEST_EFFORT_BISECTIONS)? {
                Some(n) => {
                    let d = s.goal - n.goal;
                    let best = BestEffort {
                        binding: e.to_string(),
                        fraction: n.fraction,
                        goal: grasp_in_degrees(&n.goal),
                        shortfall: [1e3 * d.xy().norm(), d.z.abs().to_degrees()],
                    };
                    Ok((n.plan, reserve, Some(best)))
                }
                None => Err(e),
            }
        }
        other => Ok((other?, reserve, None)),
    }
}

/// Bisections of the way to a goal without a plan: the nearest goal found lies within 1/32
/// of the way of the last one that plans (on the path tried).
const BEST_EFFORT_BISECTIONS: usize = 5;

/// Iteration `k`'s plan at the loop's μ and its relative uncertainty `u` (the first shot at μ(1 − uncertainty) with
/// [`FirstShot::Low`]), checked at μ(1 − uncertainty): if the model takes the plate beyond
/// [`guard_limit`] there, planned again at that μ (to the same goal, or a best-effort one
/// short of it), which undershoots in every world within the uncertainty.
fn plan_iteration(
    s: &Scenario,
    r: &Vector3<f64>,
    (mu, u): (f64, f64),
    k: usize,
    warm: Option<&WarmStart>,
) -> Result<IterationPlan> {
    let mu = if k == 1 && s.first_shot == FirstShot::Low {
        mu * (1.0 - u)
    } else {
        mu
    };
    let (plan, reserve, best_effort) = plan_to_goal(s, r, &s.goal, mu, warm)?;
    let mut out = IterationPlan {
        plan,
        reserve,
        mu,
        guard: None,
        best_effort,
    };
    if u == 0.0 {
        return Ok(out);
    }
    let gamma_limit = guard_limit(s, &out.plan.request.r_goal);
    let low = mu * (1.0 - u);
    // a correction must also not leave the plate further from the goal than it is
    let now = grasp_error(r, &s.goal);
    let passes = |e: &Excursion| {
        let end = grasp_error(&Vector3::from(e.final_r_b), &s.goal);
        e.gamma_peak <= gamma_limit && (k == 1 || (end[0] <= now[0] && end[1] <= now[1]))
    };
    let exc = excursion(&out.plan, low);
    let safe = exc.as_ref().is_ok_and(passes);
    let (excursion, failed) = match exc {
        Ok(e) => (Some(e), None),
        Err(e) => (None, Some(e.to_string())),
    };
    if !safe {
        out = match highest_safe_mu(&out, low, &passes)? {
            Some((plan, mu)) => IterationPlan { plan, mu, ..out },
            None => {
                let goal = out.plan.request.r_goal;
                let (plan, reserve, best_effort) =
                    plan_to_goal(s, r, &goal, low, Some(&out.plan.warm_start()))?;
                IterationPlan {
                    plan,
                    reserve,
                    mu: low,
                    guard: None,
                    // a best-effort goal found at the loop's μ stays best effort
                    best_effort: best_effort.or(out.best_effort),
                }
            }
        };
    }
    out.guard = Some(Guard {
        excursion,
        failed,
        gamma_limit,
        replanned: !safe,
    });
    Ok(out)
}

/// Bisections of the planning μ between μ(1 − uncertainty) and a μ whose plan fails the guard.
const GUARD_BISECTIONS: usize = 3;

/// The plan to the same goal at the highest μ' in (`low`, `out.mu`) (by bisection) whose
/// hand motion `passes` the guard in the model at `low`: it undershoots less than the plan at
/// `low` itself. `None` if no tried μ' passes.
fn highest_safe_mu(
    out: &IterationPlan,
    low: f64,
    passes: &dyn Fn(&Excursion) -> bool,
) -> Result<Option<(Plan, f64)>> {
    let (mut lo, mut hi) = (low, out.mu);
    let mut best: Option<(Plan, f64)> = None;
    for _ in 0..GUARD_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        let req = PlanRequest {
            params: crate::pinch::PinchParams {
                mu: mid,
                ..out.plan.request.params
            },
            ..out.plan.request.clone()
        };
        let warm = best.as_ref().map_or(&out.plan, |b| &b.0).warm_start();
        match plan_warm(&req, &warm) {
            Ok(p) if excursion(&p, low).is_ok_and(|e| passes(&e)) => {
                lo = mid;
                best = Some((p, mid));
            }
            Ok(_) => hi = mid,
            Err(e) if no_plan(&e) => hi = mid,
            Err(e) => return Err(e),
        }
    }
    Ok(best)
}

/// The plate's final-grasp error (mm, with 1° counted as 1 mm) that a slip fit cannot tell
/// from a μ error: it bounds the testbed's matched-μ one-shot misses against the planner's
/// model with margin (at most 0.25 mm on 45 random regrasps, 0.43 mm on §IX-A; with the
/// first-order `implicitfast` integrator they reach 1.12 and 1.47 mm and a 3 mm bound was
/// needed: docs/testbed.md, "The integrator").
const FIT_MODEL_MM: f64 = 1.0;

/// The smallest relative uncertainty of a trusted slip fit: on the loop survey 127 of the 133
/// trusted first fits land within 1.9 % of μ_true (the rest of the testbed's miss is absorbed
/// into μ).
const FIT_UNCERTAINTY_FLOOR: f64 = 0.03;

/// The loop's μ and its relative uncertainty after an iteration with plan `p`. A trusted slip
/// fit (not a no-slip bound) is a measurement of μ as uncertain as [`FIT_MODEL_MM`] over the
/// plan's final-grasp sensitivity to a relative μ change (a small correction moves little with
/// μ and fixes it poorly), at least [`FIT_UNCERTAINTY_FLOOR`]; it is fused with the loop's μ
/// and uncertainty so far by inverse variance (the first prior is μ_plan within the stated
/// uncertainty), so a poorly informed fit on a small correction does not replace a well
/// informed one. A fit that is not trusted, or no estimate, keeps the loop's μ (not the guard's
/// lowered μ the plan may have used); a no-slip bound replaces it, and so does any trusted
/// fit when the loop has no uncertainty. With an uncertainty, μ stays within it of μ_plan.
fn update_mu(
    s: &Scenario,
    p: &Plan,
    estimate: Option<&MuEstimate>,
    mu_estimate: f64,
    (mu, u): (f64, f64),
) -> (f64, f64) {
    let (next, u_next) = match estimate {
        // a no-slip bound, or any trusted fit without an uncertainty, replaces μ
        Some(e) if e.lower_bound.is_some() || (e.trusted && u == 0.0) => (mu_estimate, u),
        Some(e) if e.trusted => {
            // without a sensitivity (the model lost the plate at μ ± 5 %) the fit counts as
            // much as the loop's μ so far
            let u_fit = p.sensitivity.d_r_final_d_mu.map_or(u, |d| {
                let moves =
                    e.mu * (1e6 * (d[0] * d[0] + d[1] * d[1]) + d[2].to_degrees().powi(2)).sqrt();
                FIT_MODEL_MM / moves.max(1e-9)
            });
            let floor = FIT_UNCERTAINTY_FLOOR.min(u);
            let (next, u_fused) = fuse((mu, u), (e.mu, u_fit.max(floor)));
            (next, u_fused.max(floor))
        }
        Some(_) => (mu, u),
        None if s.feedback.mode.grip() => (mu_estimate, u),
        None => (mu, u),
    };
    if s.uncertainty > 0.0 {
        let (lo, hi) = (
            s.mu_plan * (1.0 - s.uncertainty),
            s.mu_plan * (1.0 + s.uncertainty),
        );
        (next.clamp(lo, hi), u_next)
    } else {
        (next, u_next)
    }
}

/// Two measurements of μ with relative uncertainties, fused by inverse variance in log μ:
/// the fused μ and its relative uncertainty.
fn fuse((mu_a, u_a): (f64, f64), (mu_b, u_b): (f64, f64)) -> (f64, f64) {
    let (w_a, w_b) = (u_a.powi(-2), u_b.powi(-2));
    let log_mu = (w_a * mu_a.ln() + w_b * mu_b.ln()) / (w_a + w_b);
    (log_mu.exp(), (w_a + w_b).powf(-0.5))
}

/// The γ a plan may take the plate to in the model at μ(1 − uncertainty): [`GUARD_GAMMA`]
/// γ_max, or half-way from the planned goal's γ to γ_max if that is further out (a goal near
/// γ_max is reached only by plans that go near it).
fn guard_limit(s: &Scenario, goal: &Vector3<f64>) -> f64 {
    let gmax = s.pinch.gamma_max();
    let g = goal.xy().norm();
    (GUARD_GAMMA * gmax).max(g + 0.5 * (gmax - g))
}

/// Runs the loop: measure → plan → execute → measure (→ estimate μ) until within tolerance,
/// out of iterations, or infeasible at the estimated μ.
pub fn run(s: &Scenario, observer: &mut dyn LoopObserver) -> Result<ScenarioReport> {
    run_warm(s, observer, &[])
}

/// [`run`] with iteration k's plan warm-started from `starts[k − 1]` (a plan of a nearby
/// request, e.g. another trial's iteration k: [`plan_warm`]); iterations beyond `starts` plan
/// cold.
pub fn run_warm(
    s: &Scenario,
    observer: &mut dyn LoopObserver,
    starts: &[WarmStart],
) -> Result<ScenarioReport> {
    let world = s.testbed_params();
    let mut testbed = Testbed::new(&world)?;
    let arm = Planar3R::new(s.arm.clone())?;
    let mut r_true = s.initial;
    let mut r_meas = s.initial;
    let mut mu = s.mu_plan;
    let mut u = s.uncertainty;
    // the planner's and the estimator's pinch model: the world's stays as built
    let mut model = s.clone();
    let mut records: Vec<IterationRecord> = Vec::new();
    let verdict = loop {
        let k = records.len() + 1;
        if let Some(v) = stop_before(s, &r_meas, k) {
            break v;
        }
        let t0 = Instant::now();
        let warm = starts.get(k - 1);
        let ip = match plan_iteration(&model, &r_meas, (mu, u), k, warm) {
            Ok(p) => p,
            Err(e) if no_plan(&e) => {
                let mu_at_least = records
                    .last()
                    .and_then(|r| r.estimate.and_then(|e| e.lower_bound));
                break Verdict::Infeasible {
                    mu,
                    mu_at_least,
                    reason: if s.best_effort {
                        format!("{e}; no grasp on the way to the goal plans either")
                    } else {
                        e.to_string()
                    },
                };
            }
            Err(e) => return Err(e),
        };
        let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
        let IterationPlan {
            plan: p,
            reserve,
            mu: mu_planned,
            guard,
            best_effort,
        } = ip;
        let exec = execute(s, &mut testbed, &p, &r_true, k)?;
        let r_final = Vector3::from(exec.final_r_b);
        let r_seen = Vector3::from(exec.measured_final_r_b);
        let t1 = Instant::now();
        let (mu_estimate, estimate) =
            estimate(&model, &exec, &arm, &p, &r_meas, &r_seen, mu_planned)?;
        let (mu_estimate, u_next) = update_mu(s, &p, estimate.as_ref(), mu_estimate, (mu, u));
        let estimate_ms = t1.elapsed().as_secs_f64() * 1e3;
        let record = IterationRecord {
            iteration: k,
            mu_plan: mu_planned,
            initial: grasp_in_degrees(&r_meas),
            planned_final: grasp_in_degrees(&p.request.r_goal),
            simulated_final: grasp_in_degrees(&r_final),
            measured_final: grasp_in_degrees(&r_seen),
            error: grasp_error(&r_final, &s.goal),
            mu_estimate,
            mu_uncertainty: u_next,
            c_model: model.pinch.c,
            estimate,
            t: [p.vars.t1, p.vars.t2, p.vars.t3],
            sqp_iterations: [p.iterations, p.refine_iterations],
            warm: warm.is_some(),
            plan_ms,
            sim_ms: exec.sim_ms,
            estimate_ms,
            feedback: exec.feedback.map(|f| FeedbackSummary { reserve, ..f }),
            guard,
            best_effort,
        };
        observer.iteration(&record, &p, &exec);
        mu = record.mu_estimate;
        u = u_next;
        if let Some(c) = record.estimate.and_then(|e| e.c) {
            model.pinch.c = c;
        }
        records.push(record);
        r_true = r_final;
        r_meas = r_seen;
    };
    let e = grasp_error(&r_true, &s.goal);
    Ok(ScenarioReport {
        name: s.name.clone(),
        mu_true: s.mu_true,
        success: verdict == Verdict::Success,
        final_error_mm: e[0],
        final_error_deg: e[1],
        iterations: records,
        verdict,
    })
}

/// The verdict that ends the loop before iteration `k` plans from the measured grasp
/// `r_meas`, if any: success within tolerance, out of iterations, or the grasp lost.
fn stop_before(s: &Scenario, r_meas: &Vector3<f64>, k: usize) -> Option<Verdict> {
    let e = grasp_error(r_meas, &s.goal);
    if e[0] <= s.tolerance_mm && e[1] <= s.tolerance_deg {
        return Some(Verdict::Success);
    }
    // a plate thrown out by the last iteration is lost, not merely outside tolerance
    let gamma = r_meas.xy().norm();
    if gamma > s.pinch.gamma_max() {
        return Some(Verdict::GraspLost {
            measured: grasp_in_degrees(r_meas),
            gamma,
            gamma_max: s.pinch.gamma_max(),
        });
    }
    (k > s.max_iterations).then_some(Verdict::OutsideTolerance)
}

/// Iteration `k`'s execution of plan `p` from the true grasp `r_true` in the testbed, with the
/// scenario's gains, rests, measurement noise (seeded per iteration) and in-motion feedback.
fn execute(
    s: &Scenario,
    testbed: &mut Testbed,
    p: &Plan,
    r_true: &Vector3<f64>,
    k: usize,
) -> Result<ExecutionReport> {
    let reference = JointReference::from_plan(p);
    let opts = ExecutionOptions {
        settle: s.settle_hold[0],
        hold: s.settle_hold[1],
        kp: s.gains[0],
        kd: s.gains[1],
        vision_mm: s.vision_mm,
        seed: s.seed.wrapping_add(k as u64),
        control_rate: s.world.control_rate,
    };
    let feedback = (s.feedback.mode != FeedbackMode::None).then(|| FeedbackSetup {
        reference: SlideReference::from_plan(p, s.timestep),
        options: s.feedback,
        // the in-motion camera's own noise stream
        seed: opts.seed ^ 0x9e37_79b9_7f4a_7c15,
    });
    execute_with_feedback(testbed, &reference, &opts, r_true, feedback.as_ref())
}

/// The μ the next iteration plans with, and the slip fit if it ran: the scenario's estimator
/// on the executed motion from `r_meas` to the measured `r_seen`, or the feedback's own
/// estimate when it modulated the grip (which voids the fit's nominal normal forces), or
/// `mu` unchanged.
fn estimate(
    s: &Scenario,
    exec: &ExecutionReport,
    arm: &Planar3R,
    p: &Plan,
    r_meas: &Vector3<f64>,
    r_seen: &Vector3<f64>,
    mu: f64,
) -> Result<(f64, Option<MuEstimate>)> {
    let grip_mu = exec
        .feedback
        .filter(|_| s.feedback.mode.grip())
        .map(|f| f.mu_estimate);
    let estimate = match s.estimator {
        _ if grip_mu.is_some() => None,
        Estimator::None => None,
        Estimator::Slip | Estimator::Contact => {
            let hand = exec.executed_hand(arm)?;
            let c_sigma = (s.estimator == Estimator::Contact).then_some(s.c_sigma);
            Some(estimate_contact(
                &s.pinch,
                &hand,
                &p.trajectory(),
                r_meas,
                r_seen,
                &p.request.r_goal,
                mu,
                c_sigma,
            )?)
        }
    };
    Ok((grip_mu.or(estimate.map(|e| e.mu)).unwrap_or(mu), estimate))
}

#[cfg(test)]
mod tests {
    use super::fuse;

    #[test]
    fn fusion_weighs_each_measurement_by_its_inverse_variance() {
        // equal uncertainties: the geometric mean, σ/√2
        let (mu, u) = fuse((0.16, 0.04), (0.15, 0.04));
        assert!((mu - (0.16f64 * 0.15).sqrt()).abs() < 1e-12);
        assert!((u - 0.04 / 2f64.sqrt()).abs() < 1e-12);
        // a fit 4× as uncertain moves log μ by 1/17 of the way and barely lowers σ
        let (mu, u) = fuse((0.15, 0.03), (0.20, 0.12));
        let moved = (mu / 0.15).ln() / (0.20f64 / 0.15).ln();
        assert!((moved - 1.0 / 17.0).abs() < 1e-12, "{moved}");
        assert!(u < 0.03 && u > 0.029);
    }
}
