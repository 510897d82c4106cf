//! The relative-motion filter: a Kalman filter on the deviation from the planned relative
//! motion and the friction ratio the plate feels.
//!
//! State `x = [e, ė, ρ]` with `e = d − d_p` the deviation of the measured relative pose
//! `d = q_f − q_o` (world axes) from the plan's and `ρ = μ_true/μ_plan`. While the plan
//! slides, the plate's acceleration is `q̈_o = q̈_o,p + (ρ n − 1) a_F` for a top-force ratio
//! `n` (sliding friction scales with `μ` and the total normal force; [`super::SlideReference`]),
//! and the hand's is the plan's plus the correction `u`, so
//!
//! `ë = u − (ρ n − 1) a_F`,
//!
//! linear in the state for known `u`, `n`, `a_F`. While the grasp sticks `ë = 0` and ρ is not
//! observable. What the model leaves out (the friction direction's dependence on the slip
//! direction, tracking error) is white acceleration noise.
use nalgebra::{SMatrix, SVector, Vector3};

type State = SVector<f64, 7>;
type Cov = SMatrix<f64, 7, 7>;

/// What moved the state during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInput {
    /// Step length (s).
    pub dt: f64,
    /// Whether the plan slides in this step.
    pub sliding: bool,
    /// The hand correction applied (world axes, m/s², m/s², rad/s²).
    pub u: Vector3<f64>,
    /// The applied top-force ratio `n`.
    pub n: f64,
    /// The plan's friction acceleration `a_F`.
    pub a_f: Vector3<f64>,
}

/// Noise levels of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterNoise {
    /// σ of a measured position coordinate (m) and of the angle (rad).
    pub measurement: [f64; 2],
    /// Spectral density of the unmodelled acceleration (m²/s³ for x, y; rad²/s³ for θ).
    pub acceleration: [f64; 2],
    /// Spectral density of ρ's drift (1/s).
    pub rho_drift: f64,
    /// Prior σ of ρ.
    pub rho_prior: f64,
}

/// The filter's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// `e`.
    pub e: Vector3<f64>,
    /// `ė`.
    pub ed: Vector3<f64>,
    /// `ρ`.
    pub rho: f64,
}

/// Kalman filter on `[e, ė, ρ]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativeMotionFilter {
    x: State,
    p: Cov,
    noise: FilterNoise,
}

impl RelativeMotionFilter {
    /// Starts at `e = e0`, `ė = 0`, `ρ = 1`.
    pub fn new(e0: Vector3<f64>, noise: FilterNoise) -> Self {
        let mut x = State::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&e0);
        x[6] = 1.0;
        let [sp, sa] = noise.measurement;
        let mut p = Cov::zeros();
        for i in 0..3 {
            let s = if i < 2 { sp } else { sa };
            p[(i, i)] = s * s;
            // the plate rests in the pinch before the motion
            p[(i + 3, i + 3)] = (0.1 * s).powi(2) + 1e-12;
        }
        p[(6, 6)] = noise.rho_prior.powi(2);
        Self { x, p, noise }
    }

    /// The estimate.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            e: self.x.fixed_rows::<3>(0).into(),
            ed: self.x.fixed_rows::<3>(3).into(),
            rho: self.x[6],
        }
    }

    /// The variance of ρ.
    pub fn rho_variance(&self) -> f64 {
        self.p[(6, 6)]
    }

    /// The mean after one step, without the covariance (a prediction).
    pub fn predict_mean(&mut self, s: &StepInput) {
        self.x = transition(s) * self.x + offset(s);
    }

    /// One step: mean and covariance.
    pub fn predict(&mut self, s: &StepInput) {
        let f = transition(s);
        self.predict_mean(s);
        let mut q = Cov::zeros();
        let dt = s.dt;
        for i in 0..3 {
            let qa = self.noise.acceleration[if i < 2 { 0 } else { 1 }];
            // white acceleration: the discrete covariance of (position, velocity)
            q[(i, i)] = qa * dt.powi(3) / 3.0;
            q[(i, i + 3)] = qa * dt.powi(2) / 2.0;
            q[(i + 3, i)] = q[(i, i + 3)];
            q[(i + 3, i + 3)] = qa * dt;
        }
        q[(6, 6)] = self.noise.rho_drift * dt;
        self.p = f * self.p * f.transpose() + q;
    }

    /// The measurement update with a measured deviation `z = e + v`.
    pub fn update(&mut self, z: &Vector3<f64>) {
        let noise = self.noise.measurement;
        self.update_block(0, z, noise);
    }

    /// The update with a measured deviation rate `z = ė + v` (a slip sensor) of σ `noise`
    /// (m/s for x, y; rad/s for θ).
    pub fn update_rate(&mut self, z: &Vector3<f64>, noise: [f64; 2]) {
        self.update_block(3, z, noise);
    }

    /// `H` selects the three states from `row`: the innovation covariance is that diagonal
    /// block of `P` plus `R`.
    fn update_block(&mut self, row: usize, z: &Vector3<f64>, [sp, sa]: [f64; 2]) {
        let mut s = self.p.fixed_view::<3, 3>(row, row).into_owned();
        s[(0, 0)] += sp * sp;
        s[(1, 1)] += sp * sp;
        s[(2, 2)] += sa * sa;
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let k = self.p.fixed_view::<7, 3>(0, row) * s_inv;
        let innovation = z - self.x.fixed_rows::<3>(row);
        self.x += k * innovation;
        let kh_p = k * self.p.fixed_view::<3, 7>(row, 0);
        self.p -= kh_p;
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

/// `x_{k+1} = F x_k + c`: constant acceleration `u + a_F − ρ n a_F` over the step.
fn transition(s: &StepInput) -> Cov {
    let dt = s.dt;
    let mut f = Cov::identity();
    for i in 0..3 {
        f[(i, i + 3)] = dt;
        if s.sliding {
            f[(i, 6)] = -0.5 * dt * dt * s.n * s.a_f[i];
            f[(i + 3, 6)] = -dt * s.n * s.a_f[i];
        }
    }
    f
}

fn offset(s: &StepInput) -> State {
    let dt = s.dt;
    let acc = if s.sliding {
        s.u + s.a_f
    } else {
        Vector3::zeros()
    };
    let mut c = State::zeros();
    for i in 0..3 {
        c[i] = 0.5 * dt * dt * acc[i];
        c[i + 3] = dt * acc[i];
    }
    c
}
