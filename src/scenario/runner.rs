//! The closed loop of §IX-B.
use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use super::config::{Estimator, Scenario};
use super::estimate::{MuEstimate, estimate_mu};
use crate::arm::Planar3R;
use crate::error::{Error, Result};
use crate::feedback::{FeedbackMode, FeedbackSummary, SlideReference};
use crate::planning::{Plan, WarmStart, plan, plan_warm};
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

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn deg(r: &Vector3<f64>) -> [f64; 3] {
    [r.x, r.y, r.z.to_degrees()]
}

fn error(r: &Vector3<f64>, goal: &Vector3<f64>) -> [f64; 2] {
    [
        1e3 * (r.xy() - goal.xy()).norm(),
        wrap(r.z - goal.z).abs().to_degrees(),
    ]
}

/// One iteration's plan and the feedback reserve it leaves: the scenario's, or none when no
/// plan exists with it (the hand feedback then has only what the plan leaves of Table I).
fn plan_iteration(
    s: &Scenario,
    r: &Vector3<f64>,
    mu: f64,
    warm: Option<&WarmStart>,
) -> Result<(Plan, f64)> {
    let attempt = |reserve: f64| {
        let req = s.plan_request_reserving(*r, mu, reserve);
        match warm {
            Some(w) => plan_warm(&req, w),
            None => plan(&req),
        }
    };
    let reserve = s.feedback.reserve;
    match attempt(reserve) {
        Err(Error::Infeasible { .. }) if reserve > 0.0 => Ok((attempt(0.0)?, 0.0)),
        other => Ok((other?, reserve)),
    }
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
    let mut records = Vec::new();
    let within = |r: &Vector3<f64>| {
        let e = error(r, &s.goal);
        e[0] <= s.tolerance_mm && e[1] <= s.tolerance_deg
    };
    let mut verdict = Verdict::OutsideTolerance;
    for k in 1..=s.max_iterations + 1 {
        if within(&r_meas) {
            verdict = Verdict::Success;
            break;
        }
        if k > s.max_iterations {
            break;
        }
        let gamma = r_meas.xy().norm();
        if gamma > s.pinch.gamma_max() {
            verdict = Verdict::GraspLost {
                measured: deg(&r_meas),
                gamma,
                gamma_max: s.pinch.gamma_max(),
            };
            break;
        }
        let t0 = Instant::now();
        let warm = starts.get(k - 1);
        let p = match plan_iteration(s, &r_meas, mu, warm) {
            Ok(p) => p,
            Err(e @ (Error::Infeasible { .. } | Error::ForwardCheckFailed { .. })) => {
                let mu_at_least = records
                    .last()
                    .and_then(|r: &IterationRecord| r.estimate.and_then(|e| e.lower_bound));
                verdict = Verdict::Infeasible {
                    mu,
                    mu_at_least,
                    reason: e.to_string(),
                };
                break;
            }
            Err(e) => return Err(e),
        };
        let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
        let (p, reserve) = p;
        let reference = JointReference::from_plan(&p);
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
            reference: SlideReference::from_plan(&p, s.timestep),
            options: s.feedback,
            // the in-motion camera's own noise stream
            seed: opts.seed ^ 0x9e37_79b9_7f4a_7c15,
        });
        let exec =
            execute_with_feedback(&mut testbed, &reference, &opts, &r_true, feedback.as_ref())?;
        let r_final = Vector3::from(exec.final_r_b);
        let r_seen = Vector3::from(exec.measured_final_r_b);
        let t1 = Instant::now();
        // a modulated grip voids the slip fit's nominal normal forces: the feedback's own
        // estimate of μ takes its place
        let grip_mu = exec
            .feedback
            .filter(|_| s.feedback.mode.grip())
            .map(|f| f.mu_estimate);
        let estimate = match s.estimator {
            _ if grip_mu.is_some() => None,
            Estimator::None => None,
            Estimator::Slip => {
                let hand = exec.executed_hand(&arm)?;
                Some(estimate_mu(
                    &s.pinch,
                    &hand,
                    &p.trajectory(),
                    &r_meas,
                    &r_seen,
                    &s.goal,
                    mu,
                )?)
            }
        };
        let estimate_ms = t1.elapsed().as_secs_f64() * 1e3;
        let record = IterationRecord {
            iteration: k,
            mu_plan: mu,
            initial: deg(&r_meas),
            planned_final: deg(&s.goal),
            simulated_final: deg(&r_final),
            measured_final: deg(&r_seen),
            error: error(&r_final, &s.goal),
            mu_estimate: grip_mu.or(estimate.map(|e| e.mu)).unwrap_or(mu),
            estimate,
            t: [p.vars.t1, p.vars.t2, p.vars.t3],
            sqp_iterations: [p.iterations, p.refine_iterations],
            warm: warm.is_some(),
            plan_ms,
            sim_ms: exec.sim_ms,
            estimate_ms,
            feedback: exec.feedback.map(|f| FeedbackSummary { reserve, ..f }),
        };
        observer.iteration(&record, &p, &exec);
        mu = record.mu_estimate;
        records.push(record);
        r_true = r_final;
        r_meas = r_seen;
    }
    let e = error(&r_true, &s.goal);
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
