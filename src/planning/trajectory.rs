//! The three-phase motion defined by the 15 design variables of §VII-B.
use nalgebra::Vector3;
use serde::Serialize;

use super::cubic::Cubic;
use super::slide::{SlideNodes, SlideProfile};
use crate::dual::{Real, c3, clamp};
use crate::dynamics::{HandState, HandTrajectory, RelativeMotion};

/// The 15 design variables of §VII-B: `q_o(0)`, `q_o(T₁)`, `q̇_o(T₁)`, `T₁`, `T₂`,
/// `q_o(T_total)`, `T₃`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(bound = "T: Serialize + nalgebra::Scalar")]
pub struct DesignVars<T = f64> {
    /// `q_o(0)` (m, m, rad).
    pub q0: Vector3<T>,
    /// `q_o(T₁)`.
    pub q1: Vector3<T>,
    /// `q̇_o(T₁)` (m/s, m/s, rad/s).
    pub v1: Vector3<T>,
    /// First sticking phase (s).
    pub t1: T,
    /// Sliding phase (s).
    pub t2: T,
    /// `q_o(T_total)`.
    pub q_end: Vector3<T>,
    /// Second sticking phase (s).
    pub t3: T,
}

impl DesignVars {
    /// Number of variables.
    pub const N: usize = 15;

    /// As a flat vector `[q0, q1, v1, t1, t2, q_end, t3]`.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Self::N);
        v.extend_from_slice(self.q0.as_slice());
        v.extend_from_slice(self.q1.as_slice());
        v.extend_from_slice(self.v1.as_slice());
        v.push(self.t1);
        v.push(self.t2);
        v.extend_from_slice(self.q_end.as_slice());
        v.push(self.t3);
        v
    }
}

impl<T: Real> DesignVars<T> {
    /// From the flat layout of [`DesignVars::to_vec`].
    pub fn from_slice(x: &[T]) -> Self {
        let v3 = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
        Self {
            q0: v3(0),
            q1: v3(3),
            v1: v3(6),
            t1: x[9],
            t2: x[10],
            q_end: v3(11),
            t3: x[14],
        }
    }
}

/// Which phase of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// First sticking phase.
    Stick1,
    /// Sliding phase.
    Slide,
    /// Second sticking phase.
    Stick2,
}

impl Phase {
    /// The CSV name.
    pub fn name(&self) -> &'static str {
        match self {
            Phase::Stick1 => "stick1",
            Phase::Slide => "slide",
            Phase::Stick2 => "stick2",
        }
    }
}

/// One instant of the planned motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint<T = f64> {
    /// Time (s).
    pub t: T,
    /// Phase.
    pub phase: Phase,
    /// Object pose, twist and acceleration.
    pub q_o: Vector3<T>,
    /// `q̇_o`.
    pub qd_o: Vector3<T>,
    /// `q̈_o`.
    pub qdd_o: Vector3<T>,
    /// The hand (contact centre) state.
    pub hand: HandState<T>,
    /// Planned body-frame grasp `r_fᴮ`.
    pub r_b: Vector3<T>,
}

impl<T: Real> TrajectoryPoint<T> {
    /// The point whose object moves as `(q, q̇, q̈)` with the body-frame grasp `rel`: the hand is
    /// `q_f = q_o + T(θ) rᴮ` and its derivatives (eq. 18-20).
    fn new(
        t: T,
        phase: Phase,
        (q, qd, qdd): (Vector3<T>, Vector3<T>, Vector3<T>),
        rel: &RelativeMotion<T>,
    ) -> Self {
        let w = rel.to_world(q.z, qd.z, qdd.z);
        Self {
            t,
            phase,
            q_o: q,
            qd_o: qd,
            qdd_o: qdd,
            hand: HandState {
                q: q + w.r,
                qd: qd + w.rd,
                qdd: qdd + w.rdd,
            },
            r_b: rel.r,
        }
    }
}

/// The planned motion for one set of design variables.
#[derive(Debug, Clone)]
pub struct Trajectory<'a, T = f64> {
    /// The variables.
    pub vars: DesignVars<T>,
    phase1: Cubic<T>,
    slide: SlideNodes<T>,
    phase3: Cubic<T>,
    r_init: Vector3<f64>,
    r_goal: Vector3<f64>,
    relative: &'a SlideProfile,
}

impl<'a, T: Real> Trajectory<'a, T> {
    /// Builds the three phases: cubic object motion sticking at `r_init`, the slide, and cubic
    /// object motion sticking at `r_goal` to rest.
    pub fn new(
        profile: &'a SlideProfile,
        r_init: &Vector3<f64>,
        r_goal: &Vector3<f64>,
        vars: DesignVars<T>,
    ) -> Self {
        let slide = profile.integrate(&vars.q1, &vars.v1, vars.t2);
        Self::with_slide(profile, r_init, r_goal, vars, slide)
    }

    /// As [`Trajectory::new`], with the slide already integrated for `vars`' `q_o(T₁)`,
    /// `q̇_o(T₁)` and `T₂` (e.g. reused while only the sticking phases' variables change).
    pub(crate) fn with_slide(
        profile: &'a SlideProfile,
        r_init: &Vector3<f64>,
        r_goal: &Vector3<f64>,
        vars: DesignVars<T>,
        slide: SlideNodes<T>,
    ) -> Self {
        let n = slide.q.len() - 1;
        let end = (slide.q[n], slide.qd[n]);
        Self::from_parts(profile, r_init, r_goal, vars, slide, end)
    }

    /// The sticking phases of `vars` alone, phase 3 starting from the slide's end state
    /// `(q_o, q̇_o)` (e.g. to evaluate each along its own dual directions); the slide's points
    /// are not there to ask for.
    pub(crate) fn sticking_phases(
        profile: &'a SlideProfile,
        r_init: &Vector3<f64>,
        r_goal: &Vector3<f64>,
        vars: DesignVars<T>,
        slide_end: (Vector3<T>, Vector3<T>),
    ) -> Self {
        let slide = SlideNodes {
            t2: vars.t2,
            q: Vec::new(),
            qd: Vec::new(),
            qdd: Vec::new(),
        };
        Self::from_parts(profile, r_init, r_goal, vars, slide, slide_end)
    }

    fn from_parts(
        profile: &'a SlideProfile,
        r_init: &Vector3<f64>,
        r_goal: &Vector3<f64>,
        vars: DesignVars<T>,
        slide: SlideNodes<T>,
        (q_end_slide, qd_end_slide): (Vector3<T>, Vector3<T>),
    ) -> Self {
        let phase1 = Cubic::new(vars.q0, Vector3::zeros(), vars.q1, vars.v1, vars.t1);
        let phase3 = Cubic::new(
            q_end_slide,
            qd_end_slide,
            vars.q_end,
            Vector3::zeros(),
            vars.t3,
        );
        Self {
            vars,
            phase1,
            slide,
            phase3,
            r_init: *r_init,
            r_goal: *r_goal,
            relative: profile,
        }
    }

    /// Phase boundaries `[0, T₁, T₁+T₂, T_total]`.
    pub fn knot_times(&self) -> [T; 4] {
        let v = &self.vars;
        [T::zero(), v.t1, v.t1 + v.t2, v.t1 + v.t2 + v.t3]
    }

    /// Total duration (s).
    pub fn total(&self) -> T {
        self.knot_times()[3]
    }

    /// The slide's object motion at its grid nodes.
    pub fn slide_nodes(&self) -> &SlideNodes<T> {
        &self.slide
    }

    /// The point at `t` on `phase` (one-sided at the phase boundaries).
    pub fn point(&self, phase: Phase, t: T) -> TrajectoryPoint<T> {
        let [_, k1, k2, _] = self.knot_times();
        let sticking = |r: &Vector3<f64>| RelativeMotion {
            r: c3(r),
            rd: Vector3::zeros(),
            rdd: Vector3::zeros(),
        };
        let ((q, qd, qdd), rel) = match phase {
            Phase::Stick1 => (self.phase1.eval(t), sticking(&self.r_init)),
            Phase::Slide => {
                let s = (t - k1) / self.vars.t2;
                (
                    self.slide.at(s),
                    self.relative.relative(clamp(s, 0.0, 1.0), self.vars.t2),
                )
            }
            Phase::Stick2 => (self.phase3.eval(t - k2), sticking(&self.r_goal)),
        };
        TrajectoryPoint::new(t, phase, (q, qd, qdd), &rel)
    }

    /// The point at slide grid node k (exact, no interpolation).
    pub fn slide_node(&self, k: usize) -> TrajectoryPoint<T> {
        let n = self.slide.q.len() - 1;
        let s = k as f64 / n as f64;
        let (q, qd, qdd) = (self.slide.q[k], self.slide.qd[k], self.slide.qdd[k]);
        let rel = self.relative.relative(T::from(s), self.vars.t2);
        TrajectoryPoint::new(
            self.vars.t1 + self.vars.t2 * s,
            Phase::Slide,
            (q, qd, qdd),
            &rel,
        )
    }
}

impl Trajectory<'_> {
    /// Phase containing `t` (the later phase at a boundary).
    pub fn phase_at(&self, t: f64) -> Phase {
        let [_, k1, k2, _] = self.knot_times();
        if t < k1 {
            Phase::Stick1
        } else if t < k2 {
            Phase::Slide
        } else {
            Phase::Stick2
        }
    }
}

impl HandTrajectory for Trajectory<'_> {
    fn knots(&self) -> Vec<f64> {
        self.knot_times().to_vec()
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        let phase = match piece {
            0 => Phase::Stick1,
            1 => Phase::Slide,
            _ => Phase::Stick2,
        };
        self.point(phase, t).hand
    }
}
