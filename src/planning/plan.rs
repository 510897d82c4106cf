//! What the planner returns: a [`Plan`] (its variables, samples, forward check and
//! sensitivity) and the [`WarmStart`] it offers a related request.
use nalgebra::{DMatrix, Vector3};
use serde::Serialize;

use super::request::PlanRequest;
use super::slide::SlideProfile;
use super::sqp::SqpStatus;
use super::trajectory::{DesignVars, Phase, Trajectory};
use crate::arm::JointState;
use crate::error::{Error, Result, check};

/// One output sample of a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSample {
    /// Time (s).
    pub t: f64,
    /// Phase.
    pub phase: Phase,
    /// Object pose `q_o`.
    pub q_o: Vector3<f64>,
    /// Hand (contact centre) pose `q_f`.
    pub q_f: Vector3<f64>,
    /// Planned grasp `r_fᴮ`.
    pub r_b: Vector3<f64>,
    /// Joint positions, velocities, accelerations.
    pub joints: JointState,
    /// Friction utilization (sticking phases).
    pub utilization: Option<f64>,
}

/// The forward check's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForwardCheck {
    /// Final grasp reached by the model under the planned hand motion.
    pub final_r_b: [f64; 3],
    /// Distance to the goal (mm).
    pub error_mm: f64,
    /// Orientation error (deg).
    pub error_deg: f64,
}

/// Final-grasp errors when the world differs from the plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// Relative perturbation δ.
    pub delta: f64,
    /// Forward check at μ(1−δ): (mm, deg), or why it failed.
    pub mu_minus: std::result::Result<ForwardCheck, String>,
    /// At μ(1+δ).
    pub mu_plus: std::result::Result<ForwardCheck, String>,
    /// `∂r_final/∂μ` (m, m, rad per unit μ) by central difference, or by the one-sided
    /// difference from the planning μ's forward check where the model loses the plate on the
    /// other side (a goal near γ_max at μ(1−δ)); `None` if neither side ran.
    pub d_r_final_d_mu: Option<[f64; 3]>,
    /// With both normal forces scaled by (1−δ) (spring S scaled).
    pub normal_minus: std::result::Result<ForwardCheck, String>,
    /// … by (1+δ).
    pub normal_plus: std::result::Result<ForwardCheck, String>,
}

/// A plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The request.
    pub request: PlanRequest,
    /// The design variables found.
    pub vars: DesignVars,
    /// SQP status: `converged`, `stalled` or `max-iterations` (a returned plan is always
    /// feasible and passed its forward check).
    pub status: SqpStatus,
    /// SQP iterations of the successful start (of the search, coarse or not).
    pub iterations: usize,
    /// SQP iterations of the refinement on the full problem (0 without a coarse search).
    pub refine_iterations: usize,
    /// Objective and constraint evaluations, all starts.
    pub evaluations: usize,
    /// Initial guesses tried (a warm start, [`plan_warm`](super::plan_warm), counts as one).
    pub starts: usize,
    /// Objective value.
    pub objective_value: f64,
    /// Planning time, all of it (ms).
    pub solve_ms: f64,
    /// Of which guesses + SQP (ms).
    pub optimize_ms: f64,
    /// Highest friction utilization in the sticking phases (dense samples).
    pub max_utilization: f64,
    /// Highest |q̇ᵢ|/q̇ᵢ,max and |q̈ᵢ|/q̈ᵢ,max on the dense samples.
    pub max_joint_ratio: [f64; 2],
    /// Rest at the start pose before the motion (s), less than one sample interval: with
    /// [`PlannerOptions::align_slide_start`](super::PlannerOptions::align_slide_start) it puts
    /// the slide's start T₁ on a sample instant.
    pub lead_in: f64,
    /// Samples at `options.rate`, from the start of the lead-in (the plan's time `t` is at
    /// sample time `lead_in + t`).
    pub samples: Vec<PlanSample>,
    /// The forward check at the planning μ.
    pub forward: ForwardCheck,
    /// Friction and normal-force sensitivity.
    pub sensitivity: Sensitivity,
    /// The slide it was planned with.
    pub(super) profile: SlideProfile,
    /// The SQP's Hessian model at the end (scaled variables), for [`Plan::warm_start`].
    pub(super) hessian: DMatrix<f64>,
}

impl Plan {
    /// A start for [`plan_warm`](super::plan_warm) of a related request (a nearby grasp,
    /// another μ).
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            vars: self.vars,
            hessian: self.hessian.clone(),
        }
    }

    /// The planned motion, from t = 0 at its start (the samples' time is `lead_in` later).
    pub fn trajectory(&self) -> Trajectory<'_> {
        Trajectory::new(
            &self.profile,
            &self.request.r_init,
            &self.request.r_goal,
            self.vars,
        )
    }
}

/// Where [`plan_warm`](super::plan_warm) starts: a plan's design variables and the SQP's
/// Hessian model there (scaled variables, symmetric positive definite).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    pub(super) vars: DesignVars,
    pub(super) hessian: DMatrix<f64>,
}

impl WarmStart {
    /// A warm start from its parts (e.g. read back from `slidegrasp plan --json`'s
    /// `warm_start`): the variables finite, the Hessian model 15 × 15, finite, symmetric and
    /// positive definite. Errors name `field`.vars or `field`.hessian.
    pub fn new(field: &str, vars: &[f64], hessian: DMatrix<f64>) -> Result<Self> {
        let n = DesignVars::N;
        let bad = |what: &str, value: String, limit: &str| Error::InvalidInput {
            field: format!("{field}.{what}"),
            value,
            limit: limit.into(),
        };
        if vars.len() != n {
            return Err(bad(
                "vars",
                format!("{} values", vars.len()),
                "15 design variables",
            ));
        }
        check::finite_all(&format!("{field}.vars"), vars)?;
        if hessian.shape() != (n, n) {
            let (r, c) = hessian.shape();
            return Err(bad("hessian", format!("{r} × {c}"), "15 × 15"));
        }
        check::finite_all(&format!("{field}.hessian"), hessian.as_slice())?;
        let asym = (&hessian - hessian.transpose()).amax();
        if asym > 1e-9 * hessian.amax() {
            return Err(bad(
                "hessian",
                format!("asymmetric by {asym:e}"),
                "symmetric",
            ));
        }
        if hessian.clone().cholesky().is_none() {
            return Err(bad(
                "hessian",
                "not positive definite".into(),
                "positive definite",
            ));
        }
        Ok(Self {
            vars: DesignVars::from_slice(vars),
            hessian,
        })
    }

    /// The design variables.
    pub fn vars(&self) -> &DesignVars {
        &self.vars
    }

    /// The SQP's Hessian model (scaled variables).
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.hessian
    }
}
