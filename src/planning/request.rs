//! What the planner is asked: the grasp now and the grasp wanted, the object and the arm, the
//! settings ([`PlanRequest`], [`PlannerOptions`]), and the checks of those inputs.
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::sqp::SqpOptions;
use crate::arm::ArmConfig;
use crate::error::{Error, Result, check};
use crate::pinch::PinchParams;

/// What the planner optimises (the paper states none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// Minimal `T_total` plus a small joint-effort term.
    Time,
    /// Minimal slide time `T₂` (less sensitivity to μ), plus `(T₁+T₃)/500` and the effort term.
    Robust,
}

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOptions {
    /// Objective.
    pub objective: Objective,
    /// Friction margin: sticking phases keep utilization ≤ 1 − margin.
    pub margin: f64,
    /// Sampled joint limits are tightened by this fraction so the dense trajectory keeps the
    /// true limits between samples.
    pub limit_backoff: f64,
    /// Sharpness ρ of the Kreisselmeier–Steinhauser aggregation of each constraint's samples
    /// (per phase, segment and kind) into one smooth constraint; conservative by ≤ ln(N)/ρ.
    pub aggregation: f64,
    /// Segments of each phase aggregated separately (≥ 3: the first and the last sample
    /// each alone, the interior split evenly). One aggregate per phase switches its worst
    /// sample between the phase's ends, where the gradients differ most, and that kink
    /// caps the SQP's steps; four segments plan more regrasps, and shorter ones (docs/planner.md,
    /// "Planner survey").
    pub segments: usize,
    /// Constraint samples per phase.
    pub samples_per_phase: usize,
    /// Integration intervals of the slide.
    pub slide_intervals: usize,
    /// Weight of the joint-effort term (s).
    pub effort_weight: f64,
    /// Output sampling rate (Hz); 500 is the paper's control rate.
    pub rate: f64,
    /// Start the samples with a rest ([`Plan::lead_in`](super::Plan::lead_in), less than one
    /// sample interval) so that T₁ falls on a sample instant. A controller ticking at `rate`
    /// then switches the hand's acceleration to the slide's exactly at T₁; inside a tick, the
    /// switch is smeared over the tick and the miss depends on where in it T₁ falls
    /// (docs/scenarios.md, "Control ticks").
    pub align_slide_start: bool,
    /// Relative perturbation for the μ and normal-force sensitivity (0.05 = ±5 %).
    pub sensitivity_delta: f64,
    /// A plan whose forward check misses by more than this (mm) is rejected.
    pub forward_tolerance_mm: f64,
    /// … or by more than this (deg).
    pub forward_tolerance_deg: f64,
    /// Number of object headings tried as initial guesses.
    pub headings: usize,
    /// At most this many initial guesses go to the SQP (least violating first).
    pub max_starts: usize,
    /// Coarse-to-fine search (None: the starts are solved on the full problem).
    pub coarse: Option<CoarseSearch>,
    /// SQP settings (of the search; the refinement has its own iteration limit).
    pub sqp: SqpOptions,
}

/// Coarse-to-fine search. The SQP's progress from a start is limited by how far a step can go
/// along curved active constraints, not by the cost of a step, so the starts are solved on the
/// same problem sampled coarsely (about a quarter of the work per evaluation), and only the
/// best end point is refined on the full problem, its SQP started from the search's final
/// Hessian model ([`sqp::solve_warm`](super::sqp::solve_warm): the §IX-A refinement takes 6
/// iterations from it, 15 from `I`). The refinement enforces every constraint at the full sampling
/// density; a plan is feasible there or not returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseSearch {
    /// Constraint samples per phase of the search problem.
    pub samples_per_phase: usize,
    /// Slide integration intervals of the search problem.
    pub slide_intervals: usize,
    /// SQP iterations of the refinement on the full problem; while it ends infeasible there,
    /// it is repeated (at least 10 iterations a round), up to the search's iteration limit,
    /// before the plan is declared infeasible. Default 150, the SQP's own limit, so that a
    /// refinement ends converged or stalled: at a cap of 30, 20 of the survey's 48 plans end
    /// there, still improving; refined to the end they are 0.80-1.00× as
    /// long (geometric mean of all 48 0.983×, none longer) for 1.09× the instructions per
    /// plan (docs/planner.md, "Planner survey").
    pub refine_iterations: usize,
}

impl Default for CoarseSearch {
    fn default() -> Self {
        Self {
            samples_per_phase: 10,
            slide_intervals: 50,
            refine_iterations: 150,
        }
    }
}

impl Default for PlannerOptions {
    fn default() -> Self {
        Self {
            objective: Objective::Time,
            margin: 0.1,
            limit_backoff: 0.0,
            aggregation: 80.0,
            segments: 4,
            samples_per_phase: 40,
            slide_intervals: 200,
            effort_weight: 1e-3,
            rate: 500.0,
            align_slide_start: true,
            sensitivity_delta: 0.05,
            forward_tolerance_mm: 0.5,
            forward_tolerance_deg: 0.5,
            headings: 8,
            max_starts: 6,
            coarse: Some(CoarseSearch::default()),
            sqp: SqpOptions::default(),
        }
    }
}

/// A planning request: the grasp now and the grasp wanted (body frame, m, m, rad).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// `r_f,initᴮ`.
    pub r_init: Vector3<f64>,
    /// `r_f,goalᴮ`.
    pub r_goal: Vector3<f64>,
    /// Object and gripper (μ here is the planning μ).
    pub params: PinchParams,
    /// The arm.
    pub arm: ArmConfig,
    /// Settings.
    pub options: PlannerOptions,
}

impl PlanRequest {
    /// The paper's §IX-A repositioning regrasp, `r_init = [−0.011 m, −0.022 m, 164°]` to
    /// `r_goal = [0, 0, 180°]`, with Table I/II defaults (μ = 0.16).
    pub fn section_ix_a() -> Self {
        Self {
            r_init: Vector3::new(-0.011, -0.022, 164f64.to_radians()),
            r_goal: Vector3::new(0.0, 0.0, 180f64.to_radians()),
            params: PinchParams::default(),
            arm: ArmConfig::default(),
            options: PlannerOptions::default(),
        }
    }
}

/// Sampling and control rates accepted (Hz): below, a 0.03 s phase gets fewer than four
/// samples (and at 10⁻³ Hz a controller held its first sample for 1000 s); above, the samples
/// of a 9 s plan would take gigabytes.
pub const RATE_RANGE: (f64, f64) = (100.0, 100_000.0);

impl PlanRequest {
    /// Checks the request's inputs as the planner does before it plans; errors name the
    /// field and the limit.
    pub fn validate(&self) -> Result<()> {
        validate(self)
    }
}

/// Checks a request's inputs; errors name the field and the limit.
pub(super) fn validate(req: &PlanRequest) -> Result<()> {
    check::finite_all("init", req.r_init.as_slice())?;
    check::finite_all("goal", req.r_goal.as_slice())?;
    for (field, r) in [("init", &req.r_init), ("goal", &req.r_goal)] {
        check::within(
            &format!("{field} angle (deg)"),
            r.z.to_degrees(),
            -360.0,
            360.0,
        )?;
    }
    // the relative path turns by the difference as given: 180° to −180° is a full turn,
    // not the same grasp
    let turn = (req.r_goal.z - req.r_init.z).to_degrees();
    if turn.abs() > 180.0 {
        return Err(Error::InvalidInput {
            field: "goal".into(),
            value: format!(
                "{:.1} deg, a turn of {turn:+.1} deg",
                req.r_goal.z.to_degrees()
            ),
            limit: format!(
                "a turn of at most 180 deg from init (the same grasp the short way round is \
                 {:.1} deg)",
                (req.r_goal.z - turn.signum() * std::f64::consts::TAU).to_degrees()
            ),
        });
    }
    req.params.validate()?;
    req.arm.validate()?;
    let o = &req.options;
    check::non_negative("margin", o.margin)?;
    if o.margin >= 1.0 {
        return Err(Error::InvalidInput {
            field: "margin".into(),
            value: check::show(o.margin, None),
            limit: "< 1".into(),
        });
    }
    check::within("rate", o.rate, RATE_RANGE.0, RATE_RANGE.1)?;
    check::positive("sensitivity_delta", o.sensitivity_delta)?;
    if o.segments == 0 {
        return Err(Error::InvalidInput {
            field: "segments".into(),
            value: "0".into(),
            limit: ">= 1 (aggregation segments per phase)".into(),
        });
    }
    for (name, r) in [("init", &req.r_init), ("goal", &req.r_goal)] {
        let gamma = r.x.hypot(r.y);
        if gamma > req.params.gamma_max() {
            return Err(Error::InvalidInput {
                field: name.into(),
                value: format!(
                    "{} m (gamma = {} m)",
                    check::show_all(&[r.x, r.y], Some(4)),
                    check::show(gamma, Some(4))
                ),
                limit: format!(
                    "gamma <= gamma_max = {:.4} m (eq. 38): beyond it the plate falls out of the pinch",
                    req.params.gamma_max()
                ),
            });
        }
    }
    Ok(())
}
