//! Prescribed hand motions.
use nalgebra::Vector3;

/// Pose, twist and acceleration of the hand's contact centre `q_f = [x_f, y_f, θ_f]` (world),
/// in `f64` or in the planner's dual numbers ([`crate::dual`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandState<T = f64> {
    /// `q_f` (m, m, rad).
    pub q: Vector3<T>,
    /// `q̇_f`.
    pub qd: Vector3<T>,
    /// `q̈_f`.
    pub qdd: Vector3<T>,
}

/// A hand motion that is smooth inside pieces separated by knots (the acceleration may jump
/// at a knot, as at T₁ and T₁+T₂ of a plan).
pub trait HandTrajectory {
    /// Knots `t₀ < t₁ < … < t_N`; piece `k` spans `[t_k, t_{k+1}]`.
    fn knots(&self) -> Vec<f64>;
    /// The state at `t` evaluated on piece `k` (one-sided at the knots).
    fn state(&self, piece: usize, t: f64) -> HandState;
}

/// Piecewise-constant hand acceleration from a given initial state (exact kinematics).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseConstantAccel {
    knots: Vec<f64>,
    /// State at the start of each piece.
    starts: Vec<(Vector3<f64>, Vector3<f64>)>,
    accels: Vec<Vector3<f64>>,
}

impl PiecewiseConstantAccel {
    /// Pieces `(duration, acceleration)` from `(q0, qd0)` at t = 0.
    pub fn new(q0: Vector3<f64>, qd0: Vector3<f64>, pieces: &[(f64, Vector3<f64>)]) -> Self {
        let mut knots = vec![0.0];
        let mut starts = Vec::new();
        let mut accels = Vec::new();
        let (mut q, mut qd) = (q0, qd0);
        for &(dt, acc) in pieces {
            starts.push((q, qd));
            accels.push(acc);
            q += qd * dt + acc * (0.5 * dt * dt);
            qd += acc * dt;
            knots.push(knots.last().copied().unwrap_or(0.0) + dt);
        }
        Self {
            knots,
            starts,
            accels,
        }
    }
}

impl HandTrajectory for PiecewiseConstantAccel {
    fn knots(&self) -> Vec<f64> {
        self.knots.clone()
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        let k = piece.min(self.accels.len() - 1);
        let tau = t - self.knots[k];
        let (q0, qd0) = self.starts[k];
        let a = self.accels[k];
        HandState {
            q: q0 + qd0 * tau + a * (0.5 * tau * tau),
            qd: qd0 + a * tau,
            qdd: a,
        }
    }
}

/// A hand motion known at sample times (e.g. measured in an execution): in each sample
/// interval (a piece) the constant acceleration that takes the sampled twist to the next one,
/// from the sampled pose (which it meets at the next sample to O(h³ · jerk)). A cubic Hermite
/// interpolant of poses and twists overshoots in acceleration where the motion's acceleration
/// jumps (T₁, T₁+T₂); near the friction limit that started spurious slips (3-4 stick/slip
/// events instead of 1 on the §IX-A plan) and made the final grasp jitter by ~0.1 mm in μ.
/// The samples' accelerations are not used.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledHand {
    t: Vec<f64>,
    states: Vec<HandState>,
}

impl SampledHand {
    /// From samples with strictly increasing times (at least two).
    pub fn new(t: Vec<f64>, states: Vec<HandState>) -> crate::error::Result<Self> {
        if t.len() < 2 || t.len() != states.len() || t.windows(2).any(|w| w[1] <= w[0]) {
            return Err(crate::error::Error::InvalidInput {
                field: "sampled hand motion".into(),
                value: format!("{} times, {} states", t.len(), states.len()),
                limit: "at least two samples with increasing times".into(),
            });
        }
        Ok(Self { t, states })
    }
}

impl HandTrajectory for SampledHand {
    fn knots(&self) -> Vec<f64> {
        self.t.clone()
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        let k = piece.min(self.t.len() - 2);
        let (a, b) = (&self.states[k], &self.states[k + 1]);
        let acc = (b.qd - a.qd) / (self.t[k + 1] - self.t[k]);
        let tau = t - self.t[k];
        HandState {
            q: a.q + a.qd * tau + acc * (0.5 * tau * tau),
            qd: a.qd + acc * tau,
            qdd: acc,
        }
    }
}
