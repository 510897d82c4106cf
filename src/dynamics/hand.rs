//! Prescribed hand motions.
use nalgebra::Vector3;

/// Pose, twist and acceleration of the hand's contact centre `q_f = [x_f, y_f, θ_f]` (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandState {
    /// `q_f` (m, m, rad).
    pub q: Vector3<f64>,
    /// `q̇_f`.
    pub qd: Vector3<f64>,
    /// `q̈_f`.
    pub qdd: Vector3<f64>,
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
