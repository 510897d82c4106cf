//! The planning driver: request → guesses → SQP → dense resampling → forward check.
use std::time::Instant;

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::guess::{GuessSettings, candidates};
use super::slide::SlideProfile;
use super::sqp::{self, Nlp, SqpOptions, SqpStatus};
use super::trajectory::{DesignVars, Phase, Trajectory, TrajectoryPoint};
use crate::arm::{ArmConfig, JOINT_NAMES, JointState, Planar3R};
use crate::dynamics::{GraspModel, HandState, HandTrajectory, IntegratorOptions, T, simulate};
use crate::error::{Error, Result, check};
use crate::friction::GraspLimitSurface;
use crate::pinch::{PinchGrasp, PinchParams};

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
    /// caps the SQP's steps; four segments plan more regrasps, and shorter ones (README,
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
    /// Start the samples with a rest ([`Plan::lead_in`], less than one sample interval) so
    /// that T₁ falls on a sample instant. A controller ticking at `rate` then switches the
    /// hand's acceleration to the slide's exactly at T₁; inside a tick, the switch is smeared
    /// over the tick and the miss depends on where in it T₁ falls (README, "Control ticks").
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
/// Hessian model ([`sqp::solve_warm`]: from `I`, the §IX-A refinement took 15 iterations, now
/// 6). The refinement enforces every constraint at the full sampling density; a plan is
/// feasible there or not returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseSearch {
    /// Constraint samples per phase of the search problem.
    pub samples_per_phase: usize,
    /// Slide integration intervals of the search problem.
    pub slide_intervals: usize,
    /// SQP iterations of the refinement on the full problem; while it ends infeasible there,
    /// it is repeated (at least 10 iterations a round), up to the search's iteration limit,
    /// before the plan is declared infeasible.
    pub refine_iterations: usize,
}

impl Default for CoarseSearch {
    fn default() -> Self {
        Self {
            samples_per_phase: 10,
            slide_intervals: 50,
            refine_iterations: 30,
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
    /// `∂r_final/∂μ` by central difference (m, m, rad per unit μ), if both ran.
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
    /// Initial guesses tried (a warm start, [`plan_warm`], counts as one).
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
    /// [`PlannerOptions::align_slide_start`] it puts the slide's start T₁ on a sample instant.
    pub lead_in: f64,
    /// Samples at `options.rate`, from the start of the lead-in (the plan's time `t` is at
    /// sample time `lead_in + t`).
    pub samples: Vec<PlanSample>,
    /// The forward check at the planning μ.
    pub forward: ForwardCheck,
    /// Friction and normal-force sensitivity.
    pub sensitivity: Sensitivity,
    profile: SlideProfile,
    /// The SQP's Hessian model at the end (scaled variables), for [`Plan::warm_start`].
    hessian: DMatrix<f64>,
}

impl Plan {
    /// A start for [`plan_warm`] of a related request (a nearby grasp, another μ).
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

/// The hand motion of a plan followed by a hold at rest, for executing it.
struct WithHold<'a> {
    traj: &'a Trajectory<'a>,
    hold: f64,
}

impl HandTrajectory for WithHold<'_> {
    fn knots(&self) -> Vec<f64> {
        let mut k = self.traj.knots();
        k.push(k[3] + self.hold);
        k
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        if piece < 3 {
            self.traj.state(piece, t)
        } else {
            let end = self.traj.state(2, self.traj.total());
            HandState {
                q: end.q,
                qd: Vector3::zeros(),
                qdd: Vector3::zeros(),
            }
        }
    }
}

/// One phase's constraint samples grouped by kind (the order of pushes per sample), each group
/// aggregated into one smooth constraint by the Kreisselmeier–Steinhauser function
/// `KS(v) = max v + ln Σ exp(ρ(vₖ − max v)) / ρ ≥ max v` (conservative by at most ln N / ρ),
/// accumulated in one pass (running max and rescaled sum, no sample storage).
#[derive(Clone)]
struct Collector {
    rho: f64,
    /// `segments × SLOTS` groups, segment-major.
    groups: Vec<Group>,
    /// Each group's worst sample described (only when asked for: they cost an allocation).
    labels: Option<Vec<String>>,
    base: usize,
    slot: usize,
}

#[derive(Clone, Copy)]
struct Group {
    worst: f64,
    /// `Σ exp(ρ(vₖ − worst))`.
    sum: f64,
}

const SLOTS: usize = 24;

impl Collector {
    fn new(rho: f64, segments: usize, labels: bool) -> Self {
        Self {
            rho,
            groups: vec![
                Group {
                    worst: f64::NEG_INFINITY,
                    sum: 0.0,
                };
                segments * SLOTS
            ],
            labels: labels.then(|| vec![String::new(); segments * SLOTS]),
            base: 0,
            slot: 0,
        }
    }

    /// Starts the next sample, which belongs to `segment`.
    fn begin(&mut self, segment: usize) {
        self.base = segment * SLOTS;
        self.slot = 0;
    }

    fn push(&mut self, v: f64, label: impl FnOnce() -> String) {
        let k = self.base + self.slot;
        let g = &mut self.groups[k];
        self.slot += 1;
        if v > g.worst {
            g.sum = g.sum * (self.rho * (g.worst - v)).exp() + 1.0;
            g.worst = v;
            if let Some(labels) = &mut self.labels {
                labels[k] = label();
            }
        } else if self.rho * (v - g.worst) > -40.0 {
            // below that a term adds less than e⁻⁴⁰ to a sum ≥ 1
            g.sum += (self.rho * (v - g.worst)).exp();
        }
    }
}

/// The aggregation segment of sample `k` of `len`: with three or more segments the first and
/// the last sample are segments of their own (where the extremes of a cubic phase's
/// accelerations sit) and the interior is split evenly among the rest.
fn segment(k: usize, len: usize, segments: usize) -> usize {
    match segments {
        0 | 1 => 0,
        2 => (2 * k / len).min(1),
        _ if k == 0 => 0,
        s if k + 1 >= len => s - 1,
        s => 1 + ((k - 1) * (s - 2) / (len - 2).max(1)).min(s - 3),
    }
}

/// What one phase contributes to an evaluation.
#[derive(Clone)]
struct PhaseEval {
    constraints: Collector,
    /// `Σ (q̈ᵢ/q̈ᵢ,max)² Δt` over its samples.
    effort: f64,
    /// Joint positions at its last sample (the next phase's branch reference).
    q_last: Vector3<f64>,
}

const PHASES: [Phase; 3] = [Phase::Stick1, Phase::Slide, Phase::Stick2];

/// The design variables each phase's samples depend on (§VII-B): phase 1 on `q_o(0)`,
/// `q_o(T₁)`, `q̇_o(T₁)`, `T₁`; the slide on `q_o(T₁)`, `q̇_o(T₁)`, `T₂`; phase 3 on those and
/// `q_o(T_total)`, `T₃`.
fn depends(phase: Phase, i: usize) -> bool {
    match phase {
        Phase::Stick1 => i <= 9,
        Phase::Slide => (3..=8).contains(&i) || i == 10,
        Phase::Stick2 => (3..=8).contains(&i) || i >= 10,
    }
}

struct Problem<'a> {
    req: &'a PlanRequest,
    arm: Planar3R,
    profile: &'a SlideProfile,
    gls_init: GraspLimitSurface,
    gls_goal: GraspLimitSurface,
    m: Matrix3<f64>,
    g: Vector3<f64>,
}

/// The friction utilization `s(w)` of one constraint sample, linearized:
/// `s(w′) ≈ s + ∇s·(w′ − w)` (exact to first order, [`crate::friction::Utilization`]).
struct LinearUtilization {
    w_body: Vector3<f64>,
    s: f64,
    gradient: Vector3<f64>,
}

/// How an evaluation gets the friction utilization of its sticking samples.
enum Friction<'a> {
    /// Solve each (dual Newton, SOCP fallback).
    Solve,
    /// Solve each and keep its linearization.
    Record(&'a mut Vec<LinearUtilization>),
    /// Use the recorded linearizations, sample by sample (for difference quotients).
    Linearized(&'a [LinearUtilization], usize),
}

impl Friction<'_> {
    fn utilization(&mut self, gls: &GraspLimitSurface, w_body: &Vector3<f64>) -> Result<f64> {
        match self {
            Friction::Solve => Ok(gls.utilization(w_body)?.s),
            Friction::Record(out) => {
                let u = gls.utilization(w_body)?;
                out.push(LinearUtilization {
                    w_body: *w_body,
                    s: u.s,
                    gradient: u.gradient,
                });
                Ok(u.s)
            }
            Friction::Linearized(lin, k) => {
                let l = &lin[*k];
                *k += 1;
                Ok(l.s + l.gradient.dot(&(w_body - l.w_body)))
            }
        }
    }
}

impl<'a> Problem<'a> {
    fn new(
        req: &'a PlanRequest,
        model: &PinchGrasp,
        profile: &'a SlideProfile,
        arm: &Planar3R,
    ) -> Result<Self> {
        Ok(Self {
            req,
            arm: arm.clone(),
            profile,
            gls_init: model.limit_surface(&req.r_init.xy(), req.r_init.z)?,
            gls_goal: model.limit_surface(&req.r_goal.xy(), req.r_goal.z)?,
            m: model.mass_matrix(),
            g: model.gravity(),
        })
    }

    /// `g` turned about the object's heading so that the wrist joint (WAM joint 6, which
    /// carries most of a regrasp's rotation) sweeps through the middle of its range: every
    /// heading variable shifted, by secant steps on the mid-sweep (a turn also moves the wrist
    /// and with it joints 1 and 4, so the sweep moves by about twice the turn).
    fn centre_wrist_joint(&self, mut g: DesignVars) -> DesignVars {
        let cfg = self.arm.config();
        let mid = 0.5 * (cfg.q_min[2] + cfg.q_max[2]);
        let sweep_centre = |g: &DesignVars| {
            let traj = Trajectory::new(self.profile, &self.req.r_init, &self.req.r_goal, *g);
            let [_, k1, k2, k3] = traj.knot_times();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut q_ref = Vector3::zeros();
            for (phase, a, b) in [
                (Phase::Stick1, 0.0, k1),
                (Phase::Slide, k1, k2),
                (Phase::Stick2, k2, k3),
            ] {
                for k in 0..=10 {
                    let p = traj.point(phase, a + (b - a) * k as f64 / 10.0);
                    q_ref = self.arm.joint_state_relaxed(&p.hand, &q_ref).q;
                    lo = lo.min(q_ref.z);
                    hi = hi.max(q_ref.z);
                }
            }
            0.5 * (lo + hi)
        };
        let turn = |g: &mut DesignVars, by: f64| {
            g.q0.z += by;
            g.q1.z += by;
            g.q_end.z += by;
        };
        let mut c = sweep_centre(&g);
        let mut slope = 2.0;
        for _ in 0..3 {
            let by = (mid - c) / slope;
            if by.abs() < 1e-3 {
                break;
            }
            turn(&mut g, by);
            let c_new = sweep_centre(&g);
            if ((c_new - c) / by).abs() > 0.2 {
                slope = (c_new - c) / by;
            }
            c = c_new;
        }
        g
    }

    /// The verdict for a point the SQP could not make feasible: its most violated constraint.
    fn infeasible(&self, x: &[f64]) -> Result<Error> {
        let (_, c, labels) = self.evaluate_labelled(x, true)?;
        let j = (0..c.len())
            .max_by(|&a, &b| c[a].total_cmp(&c[b]))
            .unwrap_or(0);
        Ok(Error::Infeasible {
            binding: labels.get(j).cloned().unwrap_or_default(),
            violation: c[j].max(0.0),
        })
    }

    /// The wrench sticking needs, `M q̈_o − g` (eq. 13), in the body frame (`T(θ)ᵀ`, eq. 18).
    fn sticking_wrench_body(&self, q_o: &Vector3<f64>, qdd_o: &Vector3<f64>) -> Vector3<f64> {
        T(q_o.z).transpose() * (self.m * qdd_o - self.g)
    }

    /// The grasp limit surface a phase sticks with (none while sliding).
    fn sticking_gls(&self, phase: Phase) -> Option<&GraspLimitSurface> {
        match phase {
            Phase::Stick1 => Some(&self.gls_init),
            Phase::Stick2 => Some(&self.gls_goal),
            Phase::Slide => None,
        }
    }

    fn evaluate_labelled(&self, x: &[f64], labels: bool) -> Result<(f64, Vec<f64>, Vec<String>)> {
        let vars = DesignVars::from_slice(x);
        let traj = Trajectory::new(self.profile, &self.req.r_init, &self.req.r_goal, vars);
        let mut q_ref = None;
        let mut phases = Vec::with_capacity(3);
        for phase in PHASES {
            let e = self.evaluate_phase(&traj, phase, q_ref, labels, &mut Friction::Solve)?;
            q_ref = Some(e.q_last);
            phases.push(e);
        }
        Ok(self.combine(&vars, &phases))
    }

    /// The samples of one phase with their effort weights Δt: both ends of the sticking
    /// phases and every `stride`-th slide node (so both sides of the jumps at T₁ and T₁+T₂).
    fn phase_points(&self, traj: &Trajectory<'_>, phase: Phase) -> Vec<(TrajectoryPoint, f64)> {
        let vars = &traj.vars;
        let n = self.req.options.samples_per_phase.max(2);
        match phase {
            Phase::Stick1 => (0..=n)
                .map(|k| {
                    let t = vars.t1 * k as f64 / n as f64;
                    (traj.point(Phase::Stick1, t), vars.t1 / n as f64)
                })
                .collect(),
            Phase::Slide => {
                let n_slide = self.profile.intervals();
                let stride = (n_slide / n).max(1);
                (0..=n_slide)
                    .step_by(stride)
                    .chain(std::iter::once(n_slide))
                    .map(|k| (traj.slide_node(k), vars.t2 / n as f64))
                    .collect()
            }
            Phase::Stick2 => (0..=n)
                .map(|k| {
                    let t = vars.t1 + vars.t2 + vars.t3 * k as f64 / n as f64;
                    (traj.point(Phase::Stick2, t), vars.t3 / n as f64)
                })
                .collect(),
        }
    }

    /// One phase's constraint samples and effort; `q_ref` is the previous phase's last joint
    /// position (none for phase 1).
    fn evaluate_phase(
        &self,
        traj: &Trajectory<'_>,
        phase: Phase,
        q_ref: Option<Vector3<f64>>,
        labels: bool,
        friction: &mut Friction<'_>,
    ) -> Result<PhaseEval> {
        let o = &self.req.options;
        let cfg = self.arm.config();
        let b = 1.0 - o.limit_backoff;
        let [l1, l2, _] = cfg.links;
        let points = self.phase_points(traj, phase);
        let mut col = Collector::new(o.aggregation, o.segments, labels);
        let len = points.len();
        let mut effort = 0.0;
        let mut q_ref = q_ref.unwrap_or_else(|| {
            self.arm
                .joint_state_relaxed(&points[0].0.hand, &Vector3::zeros())
                .q
        });
        for (k, (p, dt)) in points.iter().enumerate() {
            col.begin(segment(k, len, o.segments));
            let t = p.t;
            let ph = p.phase.name();
            let d = self.arm.wrist_distance(&p.hand.q);
            col.push(d / (l1 + l2) - 0.995, || {
                format!("reach at t = {t:.3} s ({ph}): wrist within 0.995 (l1 + l2)")
            });
            col.push(((l1 - l2).abs() * 1.005 - d) / (l1 + l2), || {
                format!("reach at t = {t:.3} s ({ph}): wrist beyond |l1 - l2|")
            });
            let js = self.arm.joint_state_relaxed(&p.hand, &q_ref);
            q_ref = js.q;
            for (i, joint) in JOINT_NAMES.iter().enumerate() {
                let range = cfg.q_max[i] - cfg.q_min[i];
                col.push((js.q[i] - cfg.q_max[i]) / range, || {
                    format!(
                        "{} position at t = {t:.3} s ({ph}) <= {} rad",
                        joint, cfg.q_max[i]
                    )
                });
                col.push((cfg.q_min[i] - js.q[i]) / range, || {
                    format!(
                        "{} position at t = {t:.3} s ({ph}) >= {} rad",
                        joint, cfg.q_min[i]
                    )
                });
                let vr = js.qd[i] / (b * cfg.qd_max[i]);
                col.push(vr - 1.0, || {
                    format!(
                        "{} speed at t = {t:.3} s ({ph}) <= {} rad/s (Table I)",
                        joint, cfg.qd_max[i]
                    )
                });
                col.push(-vr - 1.0, || {
                    format!(
                        "{} speed at t = {t:.3} s ({ph}) >= -{} rad/s (Table I)",
                        joint, cfg.qd_max[i]
                    )
                });
                let ar = js.qdd[i] / (b * cfg.qdd_max[i]);
                col.push(ar - 1.0, || {
                    format!(
                        "{} acceleration at t = {t:.3} s ({ph}) <= {} rad/s^2 (Table I)",
                        joint, cfg.qdd_max[i]
                    )
                });
                col.push(-ar - 1.0, || {
                    format!(
                        "{} acceleration at t = {t:.3} s ({ph}) >= -{} rad/s^2 (Table I)",
                        joint, cfg.qdd_max[i]
                    )
                });
                effort += (js.qdd[i] / cfg.qdd_max[i]).powi(2) * dt;
            }
            if let Some(gls) = self.sticking_gls(p.phase) {
                let s = friction.utilization(gls, &self.sticking_wrench_body(&p.q_o, &p.qdd_o))?;
                col.push(s / (1.0 - o.margin) - 1.0, || {
                    format!(
                        "friction utilization at t = {t:.3} s ({ph}) <= 1 - margin = {}",
                        1.0 - o.margin
                    )
                });
            }
        }
        Ok(PhaseEval {
            constraints: col,
            effort,
            q_last: q_ref,
        })
    }

    /// The objective and the aggregated constraints (in phase order) of three phases.
    fn combine(&self, vars: &DesignVars, phases: &[PhaseEval]) -> (f64, Vec<f64>, Vec<String>) {
        let o = &self.req.options;
        let effort: f64 = phases.iter().map(|p| p.effort).sum();
        let total = vars.t1 + vars.t2 + vars.t3;
        let f = o.effort_weight * effort
            + match o.objective {
                Objective::Time => total,
                // to first order a friction error moves the final grasp ∝ T₂² (README); the
                // sticking phases only break ties (a weight of 1/20 let them outweigh the
                // slide: the translation's T₂ ended 0.093 s instead of 0.087 s)
                Objective::Robust => vars.t2 + 0.002 * (vars.t1 + vars.t3),
            };
        let mut values = Vec::new();
        let mut labels = Vec::new();
        // shifted by the SQP's feasibility tolerance, so that a point it accepts as feasible
        // meets every sampled limit itself (a segment of one sample has no KS excess to
        // absorb the tolerance)
        let shift = o.sqp.feasibility_tol;
        for p in phases {
            let c = &p.constraints;
            for (k, g) in c.groups.iter().enumerate().filter(|(_, g)| g.sum > 0.0) {
                values.push(g.worst + g.sum.ln() / c.rho + shift);
                if let Some(l) = &c.labels {
                    labels.push(l[k].clone());
                }
            }
        }
        (f, values, labels)
    }
}

impl Nlp for Problem<'_> {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        let (f, c, _) = self.evaluate_labelled(x, false)?;
        Ok((f, c))
    }

    /// The evaluation with every friction utilization linearized at `x`, so the sticking tests
    /// are solved once per Jacobian instead of once per difference quotient; and a point that
    /// differs from `x` only in variables a phase does not depend on ([`depends`]) reuses that
    /// phase's samples from `x`.
    fn surrogate<'s>(&'s self, x: &[f64]) -> Result<Box<sqp::EvalFn<'s>>> {
        let x0 = x.to_vec();
        let vars = DesignVars::from_slice(x);
        let traj = Trajectory::new(self.profile, &self.req.r_init, &self.req.r_goal, vars);
        let mut lin: [Vec<LinearUtilization>; 3] = Default::default();
        let mut base = Vec::with_capacity(3);
        let mut q_ref = None;
        for (phase, lin) in PHASES.into_iter().zip(lin.iter_mut()) {
            let e = self.evaluate_phase(&traj, phase, q_ref, false, &mut Friction::Record(lin))?;
            q_ref = Some(e.q_last);
            base.push(e);
        }
        let base_slide = traj.slide_nodes().clone();
        Ok(Box::new(move |x: &[f64]| {
            let vars = DesignVars::from_slice(x);
            let changed = |phase| (0..x.len()).any(|i| x[i] != x0[i] && depends(phase, i));
            let (r_init, r_goal) = (&self.req.r_init, &self.req.r_goal);
            // the slide is integrated again only if its own variables moved
            let traj = if changed(Phase::Slide) {
                Trajectory::new(self.profile, r_init, r_goal, vars)
            } else {
                Trajectory::with_slide(self.profile, r_init, r_goal, vars, base_slide.clone())
            };
            let mut phases = Vec::with_capacity(3);
            let mut q_ref = None;
            for (k, phase) in PHASES.into_iter().enumerate() {
                let e = if changed(phase) {
                    self.evaluate_phase(
                        &traj,
                        phase,
                        q_ref,
                        false,
                        &mut Friction::Linearized(&lin[k], 0),
                    )?
                } else {
                    base[k].clone()
                };
                q_ref = Some(e.q_last);
                phases.push(e);
            }
            let (f, c, _) = self.combine(&vars, &phases);
            Ok((f, c))
        }))
    }
}

/// Sampling and control rates accepted (Hz): below, a 0.03 s phase gets fewer than four
/// samples (and at 10⁻³ Hz a controller held its first sample for 1000 s); above, the samples
/// of a 9 s plan would take gigabytes.
pub const RATE_RANGE: (f64, f64) = (100.0, 100_000.0);

fn validate(req: &PlanRequest) -> Result<()> {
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

/// Bounds and scales of the 15 variables (durations 0.03-3 s).
fn bounds_and_scale() -> ([f64; 15], [f64; 15], [f64; 15]) {
    let pos = |lo: f64, hi: f64, th: f64| [lo, lo, -th, hi, hi, th];
    let p = pos(-2.0, 2.0, 20.0);
    let v = pos(-5.0, 5.0, 40.0);
    let (t_lo, t_hi) = (0.03, 3.0);
    let lower = [
        p[0], p[1], p[2], p[0], p[1], p[2], v[0], v[1], v[2], t_lo, t_lo, p[0], p[1], p[2], t_lo,
    ];
    let upper = [
        p[3], p[4], p[5], p[3], p[4], p[5], v[3], v[4], v[5], t_hi, t_hi, p[3], p[4], p[5], t_hi,
    ];
    let scale = [
        0.1, 0.1, 1.0, 0.1, 0.1, 1.0, 1.0, 1.0, 5.0, 0.2, 0.1, 0.1, 0.1, 1.0, 0.2,
    ];
    (lower, upper, scale)
}

/// Runs the forward check of `traj` in a world with parameters `params`.
fn forward_check(
    traj: &Trajectory<'_>,
    params: PinchParams,
    r_init: &Vector3<f64>,
    r_goal: &Vector3<f64>,
) -> Result<ForwardCheck> {
    let model = PinchGrasp::new(params)?;
    let hand = WithHold { traj, hold: 0.1 };
    let opts = IntegratorOptions {
        // RK4 between the knots and slip events. Against a 0.025 ms step, on the §IX-A plan
        // the final grasp at the planning μ moves by < 1e-7 mm, but at μ ∓ 5 % by 0.27 / 0.24
        // mm (0.22° / 0.21°): there the slide does not end where the plan's does, and the
        // relative twist decays towards zero over the sticking phase without reversing (no
        // stop event), which a fixed step resolves to first order only (bounding each step's
        // change of the twist by half its size, an experiment, cost 2000-4000× as much and
        // cured only μ − 5 %)
        step: 5e-4,
        sample_interval: 0.01,
    };
    let sim = simulate(&model, &hand, r_init, &opts)?;
    let r = sim.final_r_b;
    let d = r - r_goal;
    let dth = (d.z + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    Ok(ForwardCheck {
        final_r_b: [r.x, r.y, r.z],
        error_mm: 1e3 * d.xy().norm(),
        error_deg: dth.abs().to_degrees(),
    })
}

/// Plans the regrasp. Errors name the binding constraint when no plan exists.
pub fn plan(req: &PlanRequest) -> Result<Plan> {
    plan_from(req, None)
}

/// [`plan`], tried first from a related plan's solution and Hessian model
/// ([`Plan::warm_start`]): the coarse search from there, then the refinement, as for a cold
/// start. If that start fails, the cold starts follow as in [`plan`]. For a neighbour (a grasp
/// a few mm or degrees away, μ a few per cent off) it takes a fraction of the iterations,
/// mostly to the same plan; from a distant one it may end at a worse local optimum than the
/// cold starts would (README, "Warm starts").
pub fn plan_warm(req: &PlanRequest, warm: &WarmStart) -> Result<Plan> {
    plan_from(req, Some(warm))
}

/// Where [`plan_warm`] starts: a plan's design variables and the SQP's Hessian model there
/// (scaled variables, symmetric positive definite).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    vars: DesignVars,
    hessian: DMatrix<f64>,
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

fn plan_from(req: &PlanRequest, warm: Option<&WarmStart>) -> Result<Plan> {
    let start = Instant::now();
    validate(req)?;
    let o = req.options;
    let model = PinchGrasp::new(req.params)?;
    let profile = SlideProfile::new(&model, &req.r_init, &req.r_goal, o.slide_intervals)?;
    let arm = Planar3R::new(req.arm.clone())?;
    let problem = Problem::new(req, &model, &profile, &arm)?;
    // the problem the starts are solved on: the full one or its coarse sampling
    let coarse_req = o.coarse.map(|c| PlanRequest {
        options: PlannerOptions {
            samples_per_phase: c.samples_per_phase,
            slide_intervals: c.slide_intervals,
            ..o
        },
        ..req.clone()
    });
    let coarse_profile = coarse_req
        .as_ref()
        .map(|r| SlideProfile::new(&model, &req.r_init, &req.r_goal, r.options.slide_intervals))
        .transpose()?;
    let coarse = coarse_req
        .as_ref()
        .zip(coarse_profile.as_ref())
        .map(|(r, pr)| Problem::new(r, &model, pr, &arm))
        .transpose()?;
    let search = coarse.as_ref().unwrap_or(&problem);
    let p = &req.params;
    let (lower, upper, scale) = bounds_and_scale();
    // the physics-based starts, least violating first (not built when a warm start plans)
    let cold_starts = || -> Vec<(f64, DesignVars)> {
        let sum_n = p.f_n1().abs() + p.f_n2();
        let accel_limit = 0.25 * (1.0 - o.margin) * p.mu * sum_n / p.m;
        let alpha_limit = 0.25 * (1.0 - o.margin) * p.c * p.a * p.mu * sum_n / p.inertia;
        let [l1, l2, l3] = req.arm.links;
        let home = Vector3::new(req.arm.base[0] + 0.75 * (l1 + l2), req.arm.base[1], 0.0);
        // A slide of T₂ swings the object's velocity by about a_f T₂ (a_f = μΣf_N/m, §VI-B),
        // so the symmetric guess enters it at a_f T₂/2, and its sticking phase travels
        // (a_f T₂/2)² / (2 accel_limit) to get there. With high friction that leaves the
        // arm's reach: at μ = 1.5 the guesses started 1.5 m from the base, every start kept
        // the relaxed kinematics' 10⁹-fold violations, and the verdict named one of those.
        // Both slides are shortened alike so that travel stays within half the reach (at the
        // Table II friction it is within it: nothing changes), and the sticking phases'
        // 0.3 s floor with them: once it binds (μ ≳ 0.3) it sets their length, and at μ = 5
        // the unscaled floor let a phase travel a metre, so that five of six starts of a 20°
        // rotation began at ~10⁷ times a limit.
        let a_f = p.mu * sum_n / p.m;
        let travel = 0.5 * (l1 + l2 + l3);
        let slides = [0.15, 0.25];
        let t2_fit = 2.0 * (2.0 * accel_limit * travel).sqrt() / a_f;
        let shrink = (t2_fit / slides[1]).min(1.0);
        let mut guesses = Vec::new();
        for t2 in slides {
            let t2 = (t2 * shrink).max(DesignVars::from_slice(&lower).t2);
            guesses.extend(candidates(
                search.profile,
                &req.r_init,
                &req.r_goal,
                &GuessSettings {
                    t2,
                    accel_limit,
                    alpha_limit,
                    home,
                    headings: o.headings.max(1),
                    min_stick: 0.3 * shrink,
                },
            ));
        }
        // each heading also with the wrist joint centred in its range
        let centred: Vec<DesignVars> = guesses
            .iter()
            .map(|&g| search.centre_wrist_joint(g))
            .collect();
        guesses.extend(centred);
        // try the least-violating starts first
        let mut scored: Vec<(f64, DesignVars)> = guesses
            .drain(..)
            .filter_map(|g| {
                search
                    .evaluate(&g.to_vec())
                    .ok()
                    .map(|(_, c)| (c.iter().fold(0.0f64, |m, &v| m.max(v)), g))
            })
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        scored
    };
    let mut evaluations = 0;
    // the full problem from a coarse end point, repeated in rounds (each warm-started from the
    // last one's Hessian model) while the full sampling still finds it violated, up to the
    // search's iteration budget: (report, iterations)
    let refine = |c: CoarseSearch,
                  mut x: Vec<f64>,
                  mut hessian: DMatrix<f64>,
                  evaluations: &mut usize|
     -> Result<(sqp::SqpReport, usize)> {
        let mut max_iterations = c.refine_iterations;
        let mut its = 0;
        loop {
            let round = SqpOptions {
                max_iterations,
                ..o.sqp
            };
            let r = sqp::solve_warm(&problem, &x, &lower, &upper, &scale, &round, Some(&hessian))?;
            *evaluations += r.evaluations;
            its += r.iterations;
            if r.max_violation <= o.sqp.feasibility_tol || its >= o.sqp.max_iterations {
                return Ok((r, its));
            }
            max_iterations = c.refine_iterations.max(10);
            (x, hessian) = (r.x, r.hessian);
        }
    };
    // the least violating end point so far (refined where it was refined), for the verdict
    let mut best: Option<sqp::SqpReport> = None;
    let mut found = None;
    // the closest of the feasible plans that failed their forward check (miss in units of
    // the tolerances, error): the verdict if no start succeeds
    let mut rejected = None;
    let mut starts = 0;
    // the warm start first, if any, then the cold ones (built only when reached)
    let mut cold: Option<Vec<(f64, DesignVars)>> = None;
    let warm_starts = usize::from(warm.is_some());
    loop {
        let (g, hessian) = match warm {
            Some(w) if starts == 0 => (w.vars, Some(&w.hessian)),
            _ => match cold
                .get_or_insert_with(cold_starts)
                .get(starts - warm_starts)
            {
                Some(&(_, g)) if starts - warm_starts < o.max_starts => (g, None),
                _ => break,
            },
        };
        starts += 1;
        if std::env::var_os("SLIDEGRASP_SQP_TRACE").is_some() {
            let (_, c, labels) = search.evaluate_labelled(&g.to_vec(), true)?;
            let mut idx: Vec<usize> = (0..c.len()).collect();
            idx.sort_by(|&a, &b| c[b].total_cmp(&c[a]));
            eprintln!("start {starts}: {:?}", g);
            for &j in idx.iter().take(8) {
                eprintln!("  {:+.3} {}", c[j], labels[j]);
            }
        }
        // a start whose subproblems break down is abandoned, not the whole plan
        let Ok(rep) = sqp::solve_warm(search, &g.to_vec(), &lower, &upper, &scale, &o.sqp, hessian)
        else {
            continue;
        };
        evaluations += rep.evaluations;
        // a feasible end point is a plan even if optimality was not proven in time; on the
        // coarse problem it is refined on the full one, and a refinement that stays
        // violated moves the search on to the next start
        let end = match o.coarse {
            Some(c) if rep.max_violation <= o.sqp.feasibility_tol => {
                let Ok((r, its)) = refine(c, rep.x.clone(), rep.hessian.clone(), &mut evaluations)
                else {
                    continue;
                };
                (
                    sqp::SqpReport {
                        iterations: rep.iterations,
                        ..r
                    },
                    its,
                )
            }
            _ => (rep, 0),
        };
        if end.0.max_violation <= o.sqp.feasibility_tol {
            // the plan must pass its own forward check; one that fails it is not returned,
            // and the next start is tried
            let traj = Trajectory::new(
                &profile,
                &req.r_init,
                &req.r_goal,
                DesignVars::from_slice(&end.0.x),
            );
            let forward = forward_check(&traj, req.params, &req.r_init, &req.r_goal)?;
            if forward.error_mm <= o.forward_tolerance_mm
                && forward.error_deg <= o.forward_tolerance_deg
            {
                found = Some((end, traj, forward));
                break;
            }
            // the verdict names the closest miss (in units of the tolerances)
            let miss = (forward.error_mm / o.forward_tolerance_mm)
                .max(forward.error_deg / o.forward_tolerance_deg);
            if rejected.as_ref().is_none_or(|&(m, _)| miss < m) {
                rejected = Some((
                    miss,
                    Error::ForwardCheckFailed {
                        error_mm: forward.error_mm,
                        error_deg: forward.error_deg,
                        limit_mm: o.forward_tolerance_mm,
                        limit_deg: o.forward_tolerance_deg,
                    },
                ));
            }
            continue;
        }
        if best
            .as_ref()
            .is_none_or(|b| end.0.max_violation < b.max_violation)
        {
            best = Some(end.0);
        }
    }
    let Some(((rep, refine_iterations), traj, forward)) = found else {
        return Err(match (rejected, best) {
            (Some((_, e)), _) => e,
            (None, Some(b)) => problem.infeasible(&b.x)?,
            // every search broke down (its subproblems failed: at μ = 1.5 the violations are
            // large enough that clarabel reports the elastic QP infeasible): the verdict is
            // the least violating start's, said to be one
            (None, None) => match cold.as_ref().and_then(|c| c.first()) {
                Some((_, g)) => match problem.infeasible(&g.to_vec())? {
                    Error::Infeasible { binding, violation } => Error::Infeasible {
                        binding: format!(
                            "{binding}, at the least violating start (every search broke down)"
                        ),
                        violation,
                    },
                    e => e,
                },
                None => Error::SolverFailed {
                    solver: "planner",
                    status: "no initial guess could be evaluated".into(),
                },
            },
        });
    };
    let optimize_ms = start.elapsed().as_secs_f64() * 1e3;
    let vars = traj.vars;
    // dense resampling at the output rate, after a rest of `lead_in` that puts T₁ on sample
    // `k1` (one within 10⁻⁶ of an interval of the grid needs no rest)
    let k1 = o.align_slide_start.then(|| {
        let x = vars.t1 * o.rate;
        if (x - x.round()).abs() < 1e-6 {
            x.round()
        } else {
            x.ceil()
        }
    });
    let lead_in = k1.map_or(0.0, |k1| (k1 / o.rate - vars.t1).max(0.0));
    let total = lead_in + traj.total();
    let n = (total * o.rate).ceil() as usize;
    let mut samples = Vec::with_capacity(n + 1);
    let mut q_ref: Option<Vector3<f64>> = None;
    let mut max_util = 0.0f64;
    let mut ratio = [0.0f64; 2];
    for k in 0..=n {
        let t = (k as f64 / o.rate).min(total);
        // the plan's time; sample k1 is the slide's start
        let t_plan = if k1 == Some(k as f64) {
            vars.t1
        } else {
            (t - lead_in).max(0.0)
        };
        let phase = traj.phase_at(t_plan);
        let mut pt = traj.point(phase, t_plan);
        if t < lead_in {
            // at rest at the start pose (the motion starts from rest, §VII-A condition 5)
            pt.qdd_o = Vector3::zeros();
            pt.hand.qdd = Vector3::zeros();
        }
        let js = arm.joint_state(&pt.hand, q_ref.as_ref())?;
        q_ref = Some(js.q);
        let utilization = match problem.sticking_gls(phase) {
            Some(gls) => Some(
                Friction::Solve
                    .utilization(gls, &problem.sticking_wrench_body(&pt.q_o, &pt.qdd_o))?,
            ),
            None => None,
        };
        if let Some(u) = utilization {
            max_util = max_util.max(u);
        }
        for i in 0..3 {
            ratio[0] = ratio[0].max(js.qd[i].abs() / req.arm.qd_max[i]);
            ratio[1] = ratio[1].max(js.qdd[i].abs() / req.arm.qdd_max[i]);
        }
        samples.push(PlanSample {
            t,
            phase,
            q_o: pt.q_o,
            q_f: pt.hand.q,
            r_b: pt.r_b,
            joints: js,
            utilization,
        });
        if t >= total {
            break;
        }
    }
    let dlt = o.sensitivity_delta;
    let run = |params: PinchParams| {
        forward_check(&traj, params, &req.r_init, &req.r_goal).map_err(|e| e.to_string())
    };
    // the four perturbed worlds are independent: integrated in parallel (rayon; in order, with
    // identical results, in a one-thread pool)
    let with_mu = |f: f64| PinchParams { mu: p.mu * f, ..*p };
    let with_s = |f: f64| PinchParams { s: p.s * f, ..*p };
    let ((mu_minus, mu_plus), (normal_minus, normal_plus)) = rayon::join(
        || rayon::join(|| run(with_mu(1.0 - dlt)), || run(with_mu(1.0 + dlt))),
        || rayon::join(|| run(with_s(1.0 - dlt)), || run(with_s(1.0 + dlt))),
    );
    let d_r_final_d_mu = match (&mu_minus, &mu_plus) {
        (Ok(a), Ok(b)) => {
            Some([0, 1, 2].map(|i| (b.final_r_b[i] - a.final_r_b[i]) / (2.0 * dlt * p.mu)))
        }
        _ => None,
    };
    let sensitivity = Sensitivity {
        delta: dlt,
        mu_minus,
        mu_plus,
        d_r_final_d_mu,
        normal_minus,
        normal_plus,
    };
    Ok(Plan {
        request: req.clone(),
        vars,
        status: rep.status,
        iterations: rep.iterations,
        refine_iterations,
        evaluations,
        starts,
        objective_value: rep.objective,
        solve_ms: start.elapsed().as_secs_f64() * 1e3,
        optimize_ms,
        max_utilization: max_util,
        max_joint_ratio: ratio,
        lead_in,
        samples,
        forward,
        sensitivity,
        profile,
        hessian: rep.hessian,
    })
}

/// The largest μ in `[lo, hi]` for which the regrasp plans, by bisection to `tol`; `None` if
/// even `lo` is infeasible. Returns the μ and the planner's verdict just above it.
pub fn max_feasible_mu(
    req: &PlanRequest,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<(Option<f64>, Option<String>)> {
    check::positive("max-mu lower bound", lo)?;
    check::greater_than("max-mu upper bound", hi, "lower bound", lo)?;
    // each μ is planned warm from the plan at the highest feasible μ so far (a neighbour)
    let feasible = |mu: f64, warm: Option<&WarmStart>| -> std::result::Result<Plan, String> {
        let r = PlanRequest {
            params: PinchParams { mu, ..req.params },
            ..req.clone()
        };
        plan_from(&r, warm).map_err(|e| e.to_string())
    };
    let mut warm = match feasible(lo, None) {
        Ok(p) => p.warm_start(),
        Err(e) => return Ok((None, Some(e))),
    };
    if feasible(hi, Some(&warm)).is_ok() {
        return Ok((Some(hi), None));
    }
    let (mut a, mut b) = (lo, hi);
    let mut why = None;
    while b - a > tol {
        let mid = 0.5 * (a + b);
        match feasible(mid, Some(&warm)) {
            Ok(p) => {
                a = mid;
                warm = p.warm_start();
            }
            Err(e) => {
                b = mid;
                why = Some(e);
            }
        }
    }
    Ok((Some(a), why))
}

#[cfg(test)]
mod tests {
    //! The surrogate the SQP differentiates agrees with the exact evaluation to first order in
    //! every variable, whether a phase is recomputed or reused; the aggregation segments
    //! partition a phase's samples in time order, with its ends alone.
    use super::*;

    #[test]
    fn segments_partition_the_samples_in_order_with_the_ends_alone() {
        for len in [3, 11, 41, 52] {
            for segments in 1..=6 {
                let s: Vec<usize> = (0..len).map(|k| segment(k, len, segments)).collect();
                assert!(
                    s.windows(2).all(|w| w[0] <= w[1]),
                    "{len} {segments}: {s:?}"
                );
                assert_eq!(s[0], 0);
                assert_eq!(s[len - 1], segments - 1, "{len} {segments}: {s:?}");
                if segments >= 3 {
                    assert!(
                        s[1] >= 1 && s[len - 2] <= segments - 2,
                        "{len} {segments}: {s:?}"
                    );
                }
                if len - 2 >= segments {
                    // every segment gets a sample
                    assert!(
                        (0..segments).all(|g| s.contains(&g)),
                        "{len} {segments}: {s:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_surrogate_matches_the_exact_evaluation_to_first_order() {
        let req = PlanRequest::section_ix_a();
        let x = plan(&req).unwrap().vars.to_vec();
        let model = PinchGrasp::new(req.params).unwrap();
        let profile = SlideProfile::new(
            &model,
            &req.r_init,
            &req.r_goal,
            req.options.slide_intervals,
        )
        .unwrap();
        let arm = Planar3R::new(req.arm.clone()).unwrap();
        let problem = Problem::new(&req, &model, &profile, &arm).unwrap();
        let near = problem.surrogate(&x).unwrap();
        let (f0, c0) = problem.evaluate(&x).unwrap();
        let (_, _, scale) = bounds_and_scale();
        for i in 0..x.len() {
            // the error of the linearization shrinks like h², a wrong reuse like h
            let mut errors = Vec::new();
            for h in [1e-3, 1e-4] {
                let mut xp = x.clone();
                xp[i] += h * scale[i];
                let (fe, ce) = problem.evaluate(&xp).unwrap();
                let (fs, cs) = near(&xp).unwrap();
                let e = ce
                    .iter()
                    .zip(&cs)
                    .map(|(a, b)| (a - b).abs())
                    .fold((fe - fs).abs(), f64::max);
                let moved = ce
                    .iter()
                    .zip(&c0)
                    .map(|(a, b)| (a - b).abs())
                    .fold((fe - f0).abs(), f64::max);
                errors.push((e, moved));
            }
            let (e3, m3) = errors[0];
            let (e4, m4) = errors[1];
            assert!(m3 > 0.0 && m4 > 0.0, "variable {i} moves nothing");
            assert!(
                e3 <= 0.05 * m3 && e4 <= 0.01 * m4,
                "variable {i}: {errors:?}"
            );
            assert!(
                e4 <= 0.02 * e3 + 1e-12,
                "variable {i}: not second order: {errors:?}"
            );
        }
    }
}
