//! The planning problem as the SQP sees it (§VII-B): the objective and the sampled,
//! aggregated constraints of the 15 design variables, evaluated in `f64` for values or in dual
//! numbers ([`crate::dual`]) for their exact first derivatives.
use nalgebra::{DMatrix, Matrix3, Vector3};
use num_dual::DualSVec64;

use super::aggregate::{Collector, segment};
use super::request::{Objective, PlanRequest};
use super::slide::{SlideNodes, SlideProfile};
use super::sqp::{Derivatives, Nlp};
use super::trajectory::{DesignVars, Phase, Trajectory, TrajectoryPoint};
use crate::arm::{JOINT_NAMES, Planar3R};
use crate::dual::{self, ALL, Directions, Dual15, Real, c3, re3};
use crate::dynamics::{GraspModel, T};
use crate::error::{Error, Result};
use crate::friction::GraspLimitSurface;
use crate::pinch::PinchGrasp;

/// What one phase contributes to an evaluation.
struct PhaseEval<S> {
    constraints: Collector<S>,
    /// `Σ (q̈ᵢ/q̈ᵢ,max)² Δt` over its samples.
    effort: S,
    /// Joint positions at its last sample (the next phase's branch reference).
    q_last: Vector3<f64>,
}

impl<S: Real> PhaseEval<S> {
    /// The same evaluation in another scalar, `f` applied to each value.
    fn map<U: Real>(self, f: impl Fn(&S) -> U) -> PhaseEval<U> {
        PhaseEval {
            effort: f(&self.effort),
            constraints: self.constraints.map(f),
            q_last: self.q_last,
        }
    }
}

const PHASES: [Phase; 3] = [Phase::Stick1, Phase::Slide, Phase::Stick2];

/// The variables each phase's samples depend on, as dual directions (the layout of
/// [`DesignVars::from_slice`]: `q_o(0)` 0-2, `q_o(T₁)` 3-5, `q̇_o(T₁)` 6-8, T₁ 9, T₂ 10,
/// `q_o(T_total)` 11-13, T₃ 14). Phase 1: its cubic from `q_o(0)` at rest to
/// `(q_o(T₁), q̇_o(T₁))` in T₁, sampled at `k T₁/n`.
const STICK1_VARS: Directions<10> = Directions([0, 1, 2, 3, 4, 5, 6, 7, 8, 9]);
/// The slide: integrated from `(q_o(T₁), q̇_o(T₁))` over T₂, its nodes at `T₁ + s T₂` (T₁ only
/// in the sample times, which the constraints do not use).
const SLIDE_VARS: Directions<8> = Directions([3, 4, 5, 6, 7, 8, 9, 10]);
/// Phase 3: its cubic from the slide's end to `q_o(T_total)` at rest in T₃, sampled at
/// `T₁ + T₂ + k T₃/n` (T₁ only there: the derivative along it cancels in `t − (T₁ + T₂)`).
const STICK2_VARS: Directions<12> = Directions([3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]);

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

/// The friction utilization `s(w)` of a sticking sample (dual Newton, SOCP fallback), solved
/// at the value of `w` and carried to first order, `s + ∇s·(w − w_value)`: the derivatives of
/// the inner solve by the envelope theorem (∇s from its dual optimum,
/// [`crate::friction::Utilization`]); in `f64` the value itself.
pub(super) fn utilization<S: Real>(gls: &GraspLimitSurface, w_body: &Vector3<S>) -> Result<S> {
    let w = re3(w_body);
    let u = gls.utilization(&w)?;
    Ok((w_body - c3::<S>(&w)).dot(&c3(&u.gradient)) + u.s)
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
    pub(super) fn sticking_wrench_body<S: Real>(
        &self,
        q_o: &Vector3<S>,
        qdd_o: &Vector3<S>,
    ) -> Vector3<S> {
        T(q_o.z).transpose() * (self.m.map(S::from) * qdd_o - c3::<S>(&self.g))
    }

    /// The grasp limit surface a phase sticks with (none while sliding).
    pub(super) fn sticking_gls(&self, phase: Phase) -> Option<&GraspLimitSurface> {
        match phase {
            Phase::Stick1 => Some(&self.gls_init),
            Phase::Stick2 => Some(&self.gls_goal),
            Phase::Slide => None,
        }
    }

    /// [`Nlp::evaluate`] (in `f64` or dual numbers) with each constraint's worst sample
    /// described (if `labels`).
    pub(super) fn evaluate_labelled<S: Real>(
        &self,
        x: &[S],
        labels: bool,
    ) -> Result<(S, Vec<S>, Vec<String>)> {
        let vars = DesignVars::from_slice(x);
        let traj = Trajectory::new(self.profile, &self.req.r_init, &self.req.r_goal, vars);
        let mut q_ref = None;
        let mut phases = Vec::with_capacity(3);
        for phase in PHASES {
            let e = self.evaluate_phase(&traj, phase, q_ref, labels)?;
            q_ref = Some(e.q_last);
            phases.push(e);
        }
        Ok(self.combine(&vars, &phases))
    }

    /// The samples of one phase with their effort weights Δt: both ends of the sticking
    /// phases and every `stride`-th slide node (so both sides of the jumps at T₁ and T₁+T₂).
    fn phase_points<S: Real>(
        &self,
        traj: &Trajectory<'_, S>,
        phase: Phase,
    ) -> Vec<(TrajectoryPoint<S>, S)> {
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
    fn evaluate_phase<S: Real>(
        &self,
        traj: &Trajectory<'_, S>,
        phase: Phase,
        q_ref: Option<Vector3<f64>>,
        labels: bool,
    ) -> Result<PhaseEval<S>> {
        let o = &self.req.options;
        let cfg = self.arm.config();
        let b = 1.0 - o.limit_backoff;
        let [l1, l2, _] = cfg.links;
        let points = self.phase_points(traj, phase);
        let mut col = Collector::new(o.aggregation, o.segments, labels);
        let len = points.len();
        let mut effort = S::zero();
        let mut q_ref = q_ref.unwrap_or_else(|| {
            re3(&self
                .arm
                .joint_state_relaxed(&points[0].0.hand, &Vector3::zeros())
                .q)
        });
        for (k, (p, dt)) in points.iter().enumerate() {
            col.begin(segment(k, len, o.segments));
            let t = p.t.re();
            let ph = p.phase.name();
            let d = self.arm.wrist_distance(&p.hand.q);
            col.push(d / (l1 + l2) - 0.995, || {
                format!("reach at t = {t:.3} s ({ph}): wrist within 0.995 (l1 + l2)")
            });
            col.push((-d + (l1 - l2).abs() * 1.005) / (l1 + l2), || {
                format!("reach at t = {t:.3} s ({ph}): wrist beyond |l1 - l2|")
            });
            let js = self.arm.joint_state_relaxed(&p.hand, &q_ref);
            q_ref = re3(&js.q);
            for (i, joint) in JOINT_NAMES.iter().enumerate() {
                let range = cfg.q_max[i] - cfg.q_min[i];
                let vr = js.qd[i] / (b * cfg.qd_max[i]);
                let ar = js.qdd[i] / (b * cfg.qdd_max[i]);
                // in the collector's slot order: position ≤ max, ≥ min, speed ≤, ≥, acceleration
                // ≤, ≥ (the message built only for a kept label)
                let values = [
                    (js.q[i] - cfg.q_max[i]) / range,
                    (-js.q[i] + cfg.q_min[i]) / range,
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
                effort += (js.qdd[i] / cfg.qdd_max[i]).powi(2) * *dt;
            }
            if let Some(gls) = self.sticking_gls(p.phase) {
                let s = utilization(gls, &self.sticking_wrench_body(&p.q_o, &p.qdd_o))?;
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
    fn combine<S: Real>(
        &self,
        vars: &DesignVars<S>,
        phases: &[PhaseEval<S>],
    ) -> (S, Vec<S>, Vec<String>) {
        let o = &self.req.options;
        let effort: S = phases.iter().map(|p| p.effort).sum();
        let total = vars.t1 + vars.t2 + vars.t3;
        let f = effort * o.effort_weight
            + match o.objective {
                Objective::Time => total,
                // to first order a friction error moves the final grasp ∝ T₂² (docs/planner.md);
                // the sticking phases only break ties (a weight of 1/20 let them outweigh the
                // slide: the translation's T₂ ended 0.093 s instead of 0.087 s)
                Objective::Robust => vars.t2 + (vars.t1 + vars.t3) * 0.002,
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

    /// One evaluation in dual numbers: the values and their exact derivatives along the 15
    /// variables.
    fn derivatives(&self, x: &[f64]) -> Option<Result<Derivatives>> {
        Some(self.evaluate_dual(x))
    }
}

impl Problem<'_> {
    /// [`Problem::evaluate_labelled`] in dual numbers, each phase along only the variables it
    /// depends on (10, 8 and 12 directions instead of 15), the slide integrated once along its
    /// own (its end carried into the sticking phases'), the phases' values scattered back into
    /// the 15 and combined in `Dual15`: the same values and derivatives bit for bit, but for the
    /// sign of a zero derivative along a variable a phase does not depend on (+0 here, where
    /// one evaluation along all 15 may carry −0).
    fn evaluate_dual(&self, x: &[f64]) -> Result<Derivatives> {
        let (profile, r_init, r_goal) = (self.profile, &self.req.r_init, &self.req.r_goal);
        let v = DesignVars::from_slice(&SLIDE_VARS.seeded(x));
        let slide = profile.integrate(&v.q1, &v.v1, v.t2);
        // the sticking phases use only the slide's end (phase 3's start; in phase 1's
        // trajectory, unused, without its T₂ derivative)
        let (end1, end3) = (
            slide_end(&slide, &STICK1_VARS),
            slide_end(&slide, &STICK2_VARS),
        );
        let stick1 = self.phase_dual(Phase::Stick1, &STICK1_VARS, x, None, |v| {
            Trajectory::sticking_phases(profile, r_init, r_goal, v, end1)
        })?;
        let sliding = self.phase_dual(Phase::Slide, &SLIDE_VARS, x, Some(stick1.q_last), |v| {
            Trajectory::with_slide(profile, r_init, r_goal, v, slide)
        })?;
        let stick2 =
            self.phase_dual(Phase::Stick2, &STICK2_VARS, x, Some(sliding.q_last), |v| {
                Trajectory::sticking_phases(profile, r_init, r_goal, v, end3)
            })?;
        let vars = DesignVars::from_slice(&ALL.seeded(x));
        let (f, c, _) = self.combine(&vars, &[stick1, sliding, stick2]);
        Ok(Derivatives {
            f: f.re,
            gradient: dual::gradient(&f).to_vec(),
            c: c.iter().map(|v| v.re).collect(),
            jacobian: DMatrix::from_row_iterator(
                c.len(),
                DesignVars::N,
                c.iter().flat_map(dual::gradient),
            ),
        })
    }

    /// One phase in dual numbers along `directions`, on the `trajectory` of `x` seeded along
    /// them, its values scattered into the 15 directions.
    fn phase_dual<'p, const N: usize>(
        &self,
        phase: Phase,
        directions: &Directions<N>,
        x: &[f64],
        q_ref: Option<Vector3<f64>>,
        trajectory: impl FnOnce(DesignVars<DualSVec64<N>>) -> Trajectory<'p, DualSVec64<N>>,
    ) -> Result<PhaseEval<Dual15>> {
        let traj = trajectory(DesignVars::from_slice(&directions.seeded(x)));
        let e = self.evaluate_phase(&traj, phase, q_ref, false)?;
        Ok(e.map(directions.lift(&ALL)))
    }
}

/// The object state `(q_o, q̇_o)` at the end of a slide integrated along [`SLIDE_VARS`], along
/// the directions `to`.
fn slide_end<const M: usize>(
    slide: &SlideNodes<DualSVec64<8>>,
    to: &Directions<M>,
) -> (Vector3<DualSVec64<M>>, Vector3<DualSVec64<M>>) {
    let lift = SLIDE_VARS.lift(to);
    let n = slide.q.len() - 1;
    (slide.q[n].map(|c| lift(&c)), slide.qd[n].map(|c| lift(&c)))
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
    //! The dual-number derivatives equal central differences of the `f64` evaluation, at the
    //! §IX-A plan and at random points around it, and their values the evaluation's; the
    //! phase-wise ones are those of one evaluation along all 15 directions, bit for bit but for
    //! the sign of zeros.
    use rand::{Rng, SeedableRng, rngs::StdRng};

    use super::*;
    use crate::planning::plan;

    #[test]
    fn dual_derivatives_match_central_differences() {
        let req = PlanRequest::section_ix_a();
        let x_plan = plan(&req).unwrap().vars.to_vec();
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
        let (_, _, scale) = bounds_and_scale();
        let mut rng = StdRng::seed_from_u64(22);
        for point in 0..6 {
            let mut x = x_plan.clone();
            if point > 0 {
                for (xi, si) in x.iter_mut().zip(&scale) {
                    *xi += 0.05 * si * rng.random_range(-1.0..1.0);
                }
            }
            let d = problem.evaluate_dual(&x).unwrap();
            // the one evaluation along all 15 directions': its values bit for bit, its
            // derivatives too but for the sign of zeros (`==`)
            let (f15, c15, _) = problem
                .evaluate_labelled::<Dual15>(&ALL.seeded(&x), false)
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
            assert_eq!(d.f.to_bits(), f15.re.to_bits(), "point {point}");
            assert_eq!(d.gradient, dual::gradient(&f15), "point {point}");
            assert_eq!(
                bits(&d.c),
                bits(&c15.iter().map(|v| v.re).collect::<Vec<_>>())
            );
            for (j, v) in c15.iter().enumerate() {
                let row: Vec<f64> = d.jacobian.row(j).iter().copied().collect();
                assert_eq!(row, dual::gradient(v), "point {point}, row {j}");
            }
            let (f, c) = problem.evaluate(&x).unwrap();
            // the same arithmetic up to the rounding of num-dual's real parts
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
            assert!(same(d.f, f), "point {point}: objective {} against {f}", d.f);
            for (j, (a, b)) in d.c.iter().zip(&c).enumerate() {
                assert!(same(*a, *b), "point {point}, row {j}: {a} against {b}");
            }
            for i in 0..x.len() {
                let h = 1e-6 * scale[i];
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                let (fp, cp) = problem.evaluate(&xp).unwrap();
                let (fm, cm) = problem.evaluate(&xm).unwrap();
                let central = |a: f64, b: f64| (a - b) / (2.0 * h);
                // relative to the column's size in scaled units (what the SQP sees)
                let col: Vec<(f64, f64)> = std::iter::once((d.gradient[i], central(fp, fm)))
                    .chain((0..c.len()).map(|j| (d.jacobian[(j, i)], central(cp[j], cm[j]))))
                    .collect();
                let size = col.iter().map(|(e, _)| e.abs()).fold(0.0, f64::max) * scale[i];
                for (j, (exact, fd)) in col.iter().enumerate() {
                    assert!(
                        (exact - fd).abs() * scale[i] <= 1e-5 * size.max(1e-3),
                        "point {point}, variable {i}, row {j}: {exact} against {fd}"
                    );
                }
            }
        }
    }
}
