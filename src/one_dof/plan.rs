//! §III-A/B dynamics and the analytic plan of §III-C, eq. 1-5.
use crate::error::{Result, check};

/// The accelerations accepted (m/s², unit mass; §III's are ~1): the plan's phase times stay
/// exact over this range (a_f / a up to 10¹²); a_f = 10³⁰⁰ or a = 10⁻³⁰⁰ would execute to
/// an achieved displacement of 0 without a word.
pub const ACCEL_RANGE: (f64, f64) = (1e-6, 1e6);

/// The 1-DOF regrasp problem (unit mass, accelerations in m/s², distances in m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OneDofProblem {
    /// Finger acceleration limit `a_f` (> a_o).
    pub a_f: f64,
    /// Friction acceleration `a_o = μ f_N` (> a).
    pub a_o: f64,
    /// Sticking-phase finger acceleration `a` (> 0).
    pub a: f64,
    /// Desired relative displacement `d_goal = d(T)` (≠ 0).
    pub d_goal: f64,
}

impl OneDofProblem {
    /// Checks `a_f > a_o > a > 0`, each within [`ACCEL_RANGE`], and `d_goal ≠ 0`, all finite.
    pub fn validate(&self) -> Result<&Self> {
        let (lo, hi) = ACCEL_RANGE;
        check::within("a", self.a, lo, hi)?;
        check::greater_than("a-o", self.a_o, "a", self.a)?;
        check::within("a-o", self.a_o, lo, hi)?;
        check::greater_than("a-f", self.a_f, "a-o", self.a_o)?;
        check::within("a-f", self.a_f, lo, hi)?;
        check::nonzero("d-goal", self.d_goal)?;
        Ok(self)
    }
}

/// The plan: phase durations (s) and the finger acceleration profile.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OneDofPlan {
    /// First sticking phase, `q̈_f = a`.
    pub t1: f64,
    /// Sliding under `q̈_f = −a_f`.
    pub t2: f64,
    /// Sliding under `q̈_f = a` until `ḋ = 0`.
    pub t3: f64,
    /// Final sticking phase, `q̈_f = a`, `T₄ = T₁ − T₃` (eq. 4).
    pub t4: f64,
    /// The problem it solves.
    pub problem: OneDofProblem,
}

/// Solves eq. 1-4 by eq. 5 (for `|d_goal|`; the motion mirrors for `d_goal < 0`).
pub fn plan(problem: &OneDofProblem) -> Result<OneDofPlan> {
    problem.validate()?;
    let OneDofProblem {
        a_f,
        a_o,
        a,
        d_goal,
    } = *problem;
    let d = d_goal.abs();
    let t1 = a_f / a * (d * (a + a_o) / (2.0 * (a + a_f) * (a_f - a_o))).sqrt();
    let t2 = (2.0 * d * (a + a_o) / ((a + a_f) * (a_f - a_o))).sqrt();
    let t3 = (2.0 * d * (a_f - a_o) / ((a + a_f) * (a + a_o))).sqrt();
    Ok(OneDofPlan {
        t1,
        t2,
        t3,
        t4: t1 - t3,
        problem: *problem,
    })
}

impl OneDofPlan {
    /// The finger's constant-acceleration pieces `(duration, q̈_f)`.
    pub fn finger_pieces(&self) -> [(f64, f64); 3] {
        let s = self.problem.d_goal.signum();
        let (a, a_f) = (self.problem.a, self.problem.a_f);
        [
            (self.t1, s * a),
            (self.t2, -s * a_f),
            (self.t3 + self.t4, s * a),
        ]
    }

    /// Total duration `T = T₁ + T₂ + T₃ + T₄` (s).
    pub fn total(&self) -> f64 {
        self.t1 + self.t2 + self.t3 + self.t4
    }
}

/// Forward dynamics (§III-A): `d̈` for relative velocity `d_dot` and finger acceleration `qdd_f`.
pub fn forward(a_o: f64, d_dot: f64, qdd_f: f64) -> f64 {
    if d_dot != 0.0 {
        -d_dot.signum() * a_o - qdd_f
    } else if qdd_f.abs() <= a_o {
        0.0
    } else {
        qdd_f.signum() * a_o - qdd_f
    }
}

/// Inverse dynamics (§III-B): the finger acceleration giving `d̈ = d_ddot`. Returns `None` when
/// `ḋ = d̈ = 0` (any `|q̈_f| ≤ a_o` keeps the grasp).
pub fn inverse(a_o: f64, d_dot: f64, d_ddot: f64) -> Option<f64> {
    if d_dot != 0.0 {
        Some(-d_dot.signum() * a_o - d_ddot)
    } else if d_ddot != 0.0 {
        Some(-d_ddot.signum() * a_o - d_ddot)
    } else {
        None
    }
}
