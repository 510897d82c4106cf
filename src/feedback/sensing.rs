//! The in-motion sensors: vision of the plate in the hand (sampled, delayed, noisy) and the
//! force-controlled finger (a first-order lag).
use std::collections::VecDeque;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

use super::options::{Actuation, Sensing};

/// One measurement of the relative pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// When the pose was measured (s).
    pub t_taken: f64,
    /// When the controller has it (s).
    pub t_ready: f64,
    /// The hand relative to the plate, world axes: `d = [R(θ_o) r_xy, r_θ]`, from the
    /// measured body-frame grasp `r_fᴮ` and the hand's angle (joint encoders, exact).
    pub d: Vector3<f64>,
    /// `ḋ`, if a slip sensor measured it.
    pub dd: Option<Vector3<f64>>,
}

/// `d = q_f − q_o` (world axes) from the body-frame grasp `r_b` and the hand angle `theta_f`:
/// `θ_o = θ_f − r_θ`, `p_f − p_o = R(θ_o) r_xy`.
pub fn world_relative(r_b: &Vector3<f64>, theta_f: f64) -> Vector3<f64> {
    let (s, c) = (theta_f - r_b.z).sin_cos();
    Vector3::new(c * r_b.x - s * r_b.y, s * r_b.x + c * r_b.y, r_b.z)
}

/// A camera that measures the body-frame grasp at a fixed rate; each measurement reaches the
/// controller `latency` later. Noise: σ on each position coordinate, σ/10 degrees per
/// millimetre on the angle, as the loop's final vision measurement.
#[derive(Debug, Clone)]
pub struct VisionSensor {
    period: f64,
    latency: f64,
    next: f64,
    noise: Option<(Normal<f64>, Normal<f64>)>,
    slip: Option<(Normal<f64>, Normal<f64>)>,
    rng: StdRng,
    queue: VecDeque<Measurement>,
}

impl VisionSensor {
    /// The first measurement is taken at `t0`; the noise is seeded by `seed`.
    pub fn new(sensing: &Sensing, t0: f64, seed: u64) -> Self {
        let sigma = sensing.vision_mm * 1e-3;
        let sigma_th = sensing.vision_mm * 0.1f64.to_radians();
        let noise = if sensing.vision_mm > 0.0 {
            Normal::new(0.0, sigma)
                .ok()
                .zip(Normal::new(0.0, sigma_th).ok())
        } else {
            None
        };
        let slip = sensing.slip_noise_mm_s.and_then(|s| {
            let s = s.max(1e-12);
            Normal::new(0.0, s * 1e-3)
                .ok()
                .zip(Normal::new(0.0, s * 0.1f64.to_radians()).ok())
        });
        Self {
            slip,
            period: 1.0 / sensing.rate_hz,
            latency: sensing.latency_ms * 1e-3,
            next: t0,
            noise,
            rng: StdRng::seed_from_u64(seed),
            queue: VecDeque::new(),
        }
    }

    /// Offers the true state at time `t` (called every simulation step): the grasp `r_b`,
    /// the hand angle and the true `ḋ`; measures them if a measurement is due.
    pub fn observe(&mut self, t: f64, r_b: &Vector3<f64>, theta_f: f64, dd: &Vector3<f64>) {
        if t + 1e-9 < self.next {
            return;
        }
        self.next += self.period * ((t + 1e-9 - self.next) / self.period).floor().max(0.0);
        self.next += self.period;
        let mut r = *r_b;
        if let Some((n, n_th)) = &self.noise {
            r.x += n.sample(&mut self.rng);
            r.y += n.sample(&mut self.rng);
            r.z += n_th.sample(&mut self.rng);
        }
        let dd = self.slip.map(|(n, n_th)| {
            Vector3::new(
                dd.x + n.sample(&mut self.rng),
                dd.y + n.sample(&mut self.rng),
                dd.z + n_th.sample(&mut self.rng),
            )
        });
        self.queue.push_back(Measurement {
            t_taken: t,
            t_ready: t + self.latency,
            d: world_relative(&r, theta_f),
            dd,
        });
    }

    /// The oldest measurement the controller has by time `t`, if any.
    pub fn ready(&mut self, t: f64) -> Option<Measurement> {
        if self.queue.front().is_some_and(|m| m.t_ready <= t + 1e-9) {
            self.queue.pop_front()
        } else {
            None
        }
    }
}

/// The force-controlled finger: `ḟ = (f_cmd − f)·2π f_bw`, the command clamped to its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceFinger {
    force: f64,
    actuation: Actuation,
}

impl ForceFinger {
    /// At rest, pressing with `force` (N).
    pub fn new(actuation: Actuation, force: f64) -> Self {
        Self { force, actuation }
    }

    /// The force it applies (N).
    pub fn force(&self) -> f64 {
        self.force
    }

    /// Advances the lag by `dt` toward the command (clamped to the finger's range).
    pub fn step(&mut self, command: f64, dt: f64) -> f64 {
        let a = &self.actuation;
        let target = command.clamp(a.force_min_n, a.force_max_n);
        let decay = (-dt * std::f64::consts::TAU * a.force_bandwidth_hz).exp();
        self.force = target + (self.force - target) * decay;
        self.force
    }
}
