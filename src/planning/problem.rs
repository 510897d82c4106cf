//! The planning problem as the SQP sees it (§VII-B): the objective and the sampled,
//! aggregated constraints of the 15 design variables, and the surrogate whose difference
//! quotients give the SQP its derivatives.
use nalgebra::{Matrix3, Vector3};

use super::aggregate::{Collector, segment};
use super::request::{Objective, PlanRequest};
use super::slide::SlideProfile;
use super::sqp::{self, Nlp};
use super::trajectory::{DesignVars, Phase, Trajectory, TrajectoryPoint};
use crate::arm::{JOINT_NAMES, Planar3R};
use crate::dynamics::{GraspModel, T};
use crate::error::{Error, Result};
use crate::friction::GraspLimitSurface;
use crate::pinch::PinchGrasp;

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

/// The planning problem of one request at one sampling density.
pub(super) struct Problem<'a> {
    req: &'a PlanRequest,
    arm: Planar3R,
    /// The slide, at this problem's sampling density.
    pub(super) profile: &'a SlideProfile,
    gls_init: GraspLimitSurface,
    gls_goal: GraspLimitSurface,
    m: Matrix3<f64>,
    g: Vector3<f64>,
}

/// The friction utilization `s(w)` of one constraint sample, linearized:
/// `s(w′) ≈ s + ∇s·(w′ − w)` (exact to first order, [`crate::friction::Utilization`]).
pub(super) struct LinearUtilization {
    w_body: Vector3<f64>,
    s: f64,
    gradient: Vector3<f64>,
}

/// How an evaluation gets the friction utilization of its sticking samples.
pub(super) enum Friction<'a> {
    /// Solve each (dual Newton, SOCP fallback).
    Solve,
    /// Solve each and keep its linearization.
    Record(&'a mut Vec<LinearUtilization>),
    /// Use the recorded linearizations, sample by sample (for difference quotients).
    Linearized(&'a [LinearUtilization], usize),
}

impl Friction<'_> {
    /// `s(w)` of the sample `w_body` (body frame).
    pub(super) fn utilization(
        &mut self,
        gls: &GraspLimitSurface,
        w_body: &Vector3<f64>,
    ) -> Result<f64> {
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
    /// The problem of `req` with the slide `profile` (its sampling density).
    pub(super) fn new(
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
    pub(super) fn centre_wrist_joint(&self, mut g: DesignVars) -> DesignVars {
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
    pub(super) fn infeasible(&self, x: &[f64]) -> Result<Error> {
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
    pub(super) fn sticking_wrench_body(
        &self,
        q_o: &Vector3<f64>,
        qdd_o: &Vector3<f64>,
    ) -> Vector3<f64> {
        T(q_o.z).transpose() * (self.m * qdd_o - self.g)
    }

    /// The grasp limit surface a phase sticks with (none while sliding).
    pub(super) fn sticking_gls(&self, phase: Phase) -> Option<&GraspLimitSurface> {
        match phase {
            Phase::Stick1 => Some(&self.gls_init),
            Phase::Stick2 => Some(&self.gls_goal),
            Phase::Slide => None,
        }
    }

    /// [`Nlp::evaluate`] with each constraint's worst sample described (if `labels`).
    pub(super) fn evaluate_labelled(
        &self,
        x: &[f64],
        labels: bool,
    ) -> Result<(f64, Vec<f64>, Vec<String>)> {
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
                let vr = js.qd[i] / (b * cfg.qd_max[i]);
                let ar = js.qdd[i] / (b * cfg.qdd_max[i]);
                // in the collector's slot order: position ≤ max, ≥ min, speed ≤, ≥, acceleration
                // ≤, ≥ (the message built only for a kept label)
                let values = [
                    (js.q[i] - cfg.q_max[i]) / range,
                    (cfg.q_min[i] - js.q[i]) / range,
                    vr - 1.0,
                    -vr - 1.0,
                    ar - 1.0,
                    -ar - 1.0,
                ];
                for (k, v) in values.into_iter().enumerate() {
                    col.push(v, || {
                        let (what, op, bound, unit) = match k {
                            0 => ("position", "<=", cfg.q_max[i], "rad"),
                            1 => ("position", ">=", cfg.q_min[i], "rad"),
                            2 => ("speed", "<=", cfg.qd_max[i], "rad/s (Table I)"),
                            3 => ("speed", ">=", -cfg.qd_max[i], "rad/s (Table I)"),
                            4 => ("acceleration", "<=", cfg.qdd_max[i], "rad/s^2 (Table I)"),
                            _ => ("acceleration", ">=", -cfg.qdd_max[i], "rad/s^2 (Table I)"),
                        };
                        format!("{joint} {what} at t = {t:.3} s ({ph}) {op} {bound} {unit}")
                    });
                }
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
                // to first order a friction error moves the final grasp ∝ T₂² (docs/planner.md);
                // the sticking phases only break ties (a weight of 1/20 let them outweigh the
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
            p.constraints.aggregates(shift, &mut values, &mut labels);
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

/// Bounds and scales of the 15 variables (durations 0.03-3 s).
pub(super) fn bounds_and_scale() -> ([f64; 15], [f64; 15], [f64; 15]) {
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

#[cfg(test)]
mod tests {
    //! The surrogate the SQP differentiates agrees with the exact evaluation to first order in
    //! every variable, whether a phase is recomputed or reused.
    use super::*;
    use crate::planning::plan;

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
