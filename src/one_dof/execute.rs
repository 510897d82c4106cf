//! Event-exact execution of a 1-DOF plan against a true friction, and §III-D iteration.
use super::plan::{OneDofPlan, OneDofProblem, forward, plan};
use crate::error::{Result, check};

/// The outcome of executing a plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Execution {
    /// Achieved relative displacement `d(T)` once the object is at rest on the finger (m).
    pub d_actual: f64,
    /// Finger position at the end (m, from its start).
    pub finger_q: f64,
    /// Finger velocity at the end (m/s).
    pub finger_v: f64,
    /// Times at which the object started or stopped slipping (s).
    pub events: Vec<f64>,
    /// Time at which everything is at rest (s); later than the plan's T if the object
    /// was still sliding when the finger stopped.
    pub t_rest: f64,
}

/// Executes `plan` open-loop on a system whose true friction acceleration is `a_o_true`,
/// from rest with `d = 0`, exactly: every piece has constant accelerations, so slip stops are
/// found in closed form. After the plan the finger holds still until the object is at rest.
pub fn execute(plan: &OneDofPlan, a_o_true: f64) -> Result<Execution> {
    check::positive("true friction acceleration", a_o_true)?;
    let (mut qf, mut vf, mut qo, mut vo) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut t = 0.0;
    let mut events = Vec::new();
    let pieces = plan.finger_pieces();
    let hold = (f64::INFINITY, 0.0);
    for &(duration, af) in pieces.iter().chain(std::iter::once(&hold)) {
        let is_hold = duration.is_infinite();
        let mut remaining = duration;
        while remaining > 0.0 {
            let u = vo - vf;
            if is_hold && u == 0.0 {
                break;
            }
            let d_ddot = forward(a_o_true, u, af);
            if u == 0.0 && d_ddot != 0.0 {
                events.push(t);
            }
            let ao = af + d_ddot;
            // Slip stops when u + d̈ τ = 0 with τ > 0. Under the hold (q̈_f = 0) friction always
            // decelerates the slip, so the hold ends.
            let tau_stop = if u != 0.0 && u * d_ddot < 0.0 {
                -u / d_ddot
            } else {
                f64::INFINITY
            };
            let stops = tau_stop <= remaining;
            let tau = tau_stop.min(remaining);
            qf += vf * tau + 0.5 * af * tau * tau;
            qo += vo * tau + 0.5 * ao * tau * tau;
            vf += af * tau;
            vo += ao * tau;
            t += tau;
            remaining -= tau;
            if stops {
                vo = vf;
                events.push(t);
            }
        }
    }
    Ok(Execution {
        d_actual: qo - qf,
        finger_q: qf,
        finger_v: vf,
        events,
        t_rest: t,
    })
}

/// One iteration of §III-D.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Iteration {
    /// The goal this iteration planned for (the residual so far), m.
    pub d_goal: f64,
    /// Its plan.
    pub plan: OneDofPlan,
    /// What the execution achieved.
    pub execution: Execution,
    /// Residual `d_goal,total − Σ d_actual` after this iteration, m.
    pub residual: f64,
}

/// Plans and executes `iterations` times, each time for the residual measured (perfectly)
/// after the previous execution; the true friction is `mu_ratio · a_o`. Stops early if the
/// residual is exactly zero.
pub fn iterate(
    problem: &OneDofProblem,
    mu_ratio: f64,
    iterations: usize,
) -> Result<Vec<Iteration>> {
    problem.validate()?;
    check::positive("mu-ratio", mu_ratio)?;
    let mut out = Vec::new();
    let mut residual = problem.d_goal;
    for _ in 0..iterations {
        if residual == 0.0 {
            break;
        }
        let p = plan(&OneDofProblem {
            d_goal: residual,
            ..*problem
        })?;
        let execution = execute(&p, mu_ratio * problem.a_o)?;
        let d_goal = residual;
        residual -= execution.d_actual;
        out.push(Iteration {
            d_goal,
            plan: p,
            execution,
            residual,
        });
    }
    Ok(out)
}
