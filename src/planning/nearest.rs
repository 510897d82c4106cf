//! The reachable grasp nearest to a goal that has no plan: the planner's request moved back
//! along the straight relative path `r_init → r_goal` until a plan exists.
use nalgebra::Vector3;

use super::plan::Plan;
use super::planner::{plan, plan_warm};
use super::request::PlanRequest;
use crate::error::{Error, Result};

/// A goal short of the requested one that plans.
#[derive(Debug, Clone)]
pub struct NearestGoal {
    /// The fraction of the way from `r_init` to the requested goal (0, 1).
    pub fraction: f64,
    /// That goal (m, m, rad).
    pub goal: Vector3<f64>,
    /// Its distance to the requested goal (mm, deg).
    pub shortfall: [f64; 2],
    /// Its plan.
    pub plan: Plan,
}

/// Whether a planner error says only that this goal has no plan (as opposed to bad input).
pub fn no_plan(e: &Error) -> bool {
    matches!(
        e,
        Error::Infeasible { .. } | Error::ForwardCheckFailed { .. }
    )
}

/// The largest fraction `s` of the way to `req.r_goal`, found by `steps` bisections of (0, 1)
/// (the move is not planned at s = 1; the caller knows it fails), whose goal
/// `r_init + s (r_goal − r_init)` plans; `None` if none of the tried fractions plans. Each
/// trial after a feasible one starts warm from it. Feasibility need not be monotone in `s`
/// (small corrections meet the phases' duration floors), so this is the nearest goal on the
/// path the bisection finds, not a proven optimum.
pub fn nearest_feasible_goal(req: &PlanRequest, steps: usize) -> Result<Option<NearestGoal>> {
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut best: Option<NearestGoal> = None;
    for _ in 0..steps {
        let s = 0.5 * (lo + hi);
        let goal = req.r_init + s * (req.r_goal - req.r_init);
        let r = PlanRequest {
            r_goal: goal,
            ..req.clone()
        };
        let attempt = match &best {
            Some(b) => plan_warm(&r, &b.plan.warm_start()),
            None => plan(&r),
        };
        match attempt {
            Ok(p) => {
                lo = s;
                let d = req.r_goal - goal;
                best = Some(NearestGoal {
                    fraction: s,
                    goal,
                    shortfall: [1e3 * d.xy().norm(), d.z.abs().to_degrees()],
                    plan: p,
                });
            }
            Err(e) if no_plan(&e) => hi = s,
            Err(e) => return Err(e),
        }
    }
    Ok(best)
}
