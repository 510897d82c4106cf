//! The slide controller: filter the measured relative motion, then correct the hand's
//! acceleration and the top pad's force so that the relative motion follows the plan.
//!
//! While the plan slides, the wanted error dynamics are `ë = a_des = −k_p ê − k_d ė̂` with
//! `k_p = ω²`, `k_d = 2ω` (critically damped, `ω = 2π·bandwidth_hz`). Since
//! `ë = u − (ρ n − 1) a_F` ([`super::filter`]):
//! * grip: the friction scale `σ = ρ n` is chosen as the `M`-weighted least-squares solution
//!   of `−(σ − 1) a_F = a_des` (`σ = 1 − a_Fᵀ W a_des / a_Fᵀ W a_F`, `W = diag(1, 1, ℓ²)`,
//!   ℓ the plate's radius of gyration), so `n = σ/ρ̂`; σ can only act along `a_F`;
//! * hand: `u = a_des + (ρ̂ n − 1) a_F`, the rest, in all three directions.
//!
//! After the slide the grip holds `n = max(1, 1/ρ̂)` (at least the planned friction for
//! the second sticking phase). The hand brakes its correction's velocity within half of the
//! friction the plan's own sticking leaves ([`BRAKE_SHARE`]; the plan's utilization at the
//! estimated friction), so that the grasp keeps holding.
use std::collections::VecDeque;

use nalgebra::Vector3;
use serde::Serialize;

use super::filter::{FilterNoise, RelativeMotionFilter, StepInput};
use super::options::{ActuationKind, FeedbackOptions};
use super::reference::SlideReference;
use super::sensing::Measurement;
use crate::planning::Phase;

/// The grip never presses less than this times the force that holds the plate at its pad
/// distance (eq. 38): below it the bottom pad's pressure vanishes at its edge and the plate
/// tips out of the pinch.
pub const HOLD_MARGIN: f64 = 1.25;

/// Spectral density of the relative acceleration the filter's model leaves out (m²/s³).
pub const ACCEL_NOISE: f64 = 0.02;

/// The share of the sticking grasp's spare friction that braking the hand correction may
/// use.
pub const BRAKE_SHARE: f64 = 0.5;
/// The brake's time constant where it is not limited by [`BRAKE_SHARE`] (s).
pub const BRAKE_TIME: f64 = 0.02;

/// What the controller asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Hand acceleration added to the plan's (world axes: m/s², m/s², rad/s²).
    pub hand_accel: Vector3<f64>,
    /// Top pad force (N).
    pub force: f64,
}

/// What the controller measured and commanded, at one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeedbackSample {
    /// The latest measured deviation from the planned relative pose (mm, mm, deg).
    pub measured_deviation: [f64; 3],
    /// The filter's friction ratio ρ̂.
    pub rho: f64,
    /// The top pad force commanded (N).
    pub force: f64,
    /// The hand acceleration correction commanded (m/s², m/s², rad/s²).
    pub hand_accel: [f64; 3],
}

/// What the feedback did in one execution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeedbackSummary {
    /// The mode.
    pub mode: &'static str,
    /// Measurements used.
    pub measurements: usize,
    /// Commands computed while the plan slid.
    pub corrections: usize,
    /// Largest hand correction applied: translation (m/s²) and rotation (rad/s²).
    pub max_hand_accel: [f64; 2],
    /// Range of the top pad force applied (N).
    pub force_range: [f64; 2],
    /// The friction ratio μ_true/μ_plan estimated by the end of the slide.
    pub rho_estimate: f64,
    /// μ estimated (ρ̂ μ_plan).
    pub mu_estimate: f64,
    /// The open-loop miss the plan's sensitivity predicts at the estimated μ (mm):
    /// `|∂r_final/∂μ| μ_plan |ρ̂ − 1|`.
    pub predicted_open_loop_miss_mm: f64,
    /// The filtered deviation from the planned relative pose at the end of the slide (mm).
    pub deviation_at_slide_end_mm: f64,
    /// The fraction of Table I's accelerations the plan left to the hand (set by the loop).
    pub reserve: f64,
}

/// The controller's state over one execution.
#[derive(Debug, Clone)]
pub struct SlideController {
    reference: SlideReference,
    options: FeedbackOptions,
    filter: RelativeMotionFilter,
    /// Inputs since the filter's time, oldest first: `(start time, input)`.
    inputs: VecDeque<(f64, StepInput)>,
    filter_time: f64,
    command: Command,
    /// The hand correction's velocity so far (world axes), for the brake.
    correction_velocity: Vector3<f64>,
    gains: (f64, f64),
    weight: Vector3<f64>,
    summary: FeedbackSummary,
    slide_end_seen: bool,
    last_deviation: Vector3<f64>,
    rho: f64,
}

impl SlideController {
    /// For an execution of `reference` that starts at time `t0`, the plate at relative pose
    /// `d0` (world axes). `gyration` is the plate's radius of gyration (m).
    pub fn new(
        reference: SlideReference,
        options: FeedbackOptions,
        t0: f64,
        d0: &Vector3<f64>,
        gyration: f64,
    ) -> Self {
        let sp = (options.sensing.vision_mm * 1e-3).max(1e-5);
        let sa = (options.sensing.vision_mm * 0.1f64.to_radians()).max(1e-5);
        let noise = FilterNoise {
            measurement: [sp, sa],
            acceleration: [ACCEL_NOISE, ACCEL_NOISE / (gyration * gyration)],
            rho_drift: 1e-4,
            rho_prior: 0.15,
        };
        let e0 = d0 - reference.at(t0).d;
        let w = 2.0 * std::f64::consts::PI * options.bandwidth_hz;
        let force = reference.press_force;
        Self {
            filter: RelativeMotionFilter::new(e0, noise),
            inputs: VecDeque::new(),
            filter_time: t0,
            command: Command {
                hand_accel: Vector3::zeros(),
                force,
            },
            correction_velocity: Vector3::zeros(),
            gains: (w * w, 2.0 * w),
            weight: Vector3::new(1.0, 1.0, gyration * gyration),
            summary: FeedbackSummary {
                mode: options.mode.name(),
                measurements: 0,
                corrections: 0,
                max_hand_accel: [0.0; 2],
                force_range: [force; 2],
                rho_estimate: 1.0,
                mu_estimate: reference.mu_plan,
                predicted_open_loop_miss_mm: 0.0,
                deviation_at_slide_end_mm: 0.0,
                reserve: options.reserve,
            },
            slide_end_seen: false,
            last_deviation: e0,
            rho: 1.0,
            reference,
            options,
        }
    }

    /// The current command.
    pub fn command(&self) -> Command {
        self.command
    }

    /// What it measured and commands now.
    pub fn trace(&self) -> FeedbackSample {
        let e = self.last_deviation;
        let u = self.command.hand_accel;
        FeedbackSample {
            measured_deviation: [1e3 * e.x, 1e3 * e.y, e.z.to_degrees()],
            rho: self.rho,
            force: self.command.force,
            hand_accel: [u.x, u.y, u.z],
        }
    }

    /// What it did so far.
    pub fn summary(&self) -> FeedbackSummary {
        self.summary
    }

    /// Records the step `[t, t + dt]` that just ran with the hand correction `u` (what was
    /// applied: the command, or less where Table I clamped it) and the top force `force`.
    pub fn record_step(&mut self, t: f64, dt: f64, u: &Vector3<f64>, force: f64) {
        let r = self.reference.at(t);
        let u = *u;
        self.correction_velocity += u * dt;
        let max = &mut self.summary.max_hand_accel;
        max[0] = max[0].max(u.xy().norm());
        max[1] = max[1].max(u.z.abs());
        let input = StepInput {
            dt,
            sliding: r.phase == Phase::Slide,
            u,
            n: self.reference.force_ratio(force),
            a_f: r.a_f,
        };
        self.inputs.push_back((t, input));
        let [lo, hi] = self.summary.force_range;
        self.summary.force_range = [lo.min(force), hi.max(force)];
    }

    /// Takes a measurement at time `now` (after the steps up to `now` were recorded) and
    /// computes the next command.
    pub fn measure(&mut self, m: &Measurement, now: f64) {
        self.summary.measurements += 1;
        // the filter catches up to the measurement's instant, updates, ...
        while let Some(&(t, s)) = self.inputs.front() {
            if t + 0.5 * s.dt > m.t_taken {
                break;
            }
            self.filter.predict(&s);
            self.filter_time = t + s.dt;
            self.inputs.pop_front();
        }
        let r = self.reference.at(m.t_taken);
        let e = m.d - r.d;
        self.filter.update(&e);
        self.last_deviation = e;
        if let (Some(dd), Some(s)) = (m.dd, self.options.sensing.slip_noise_mm_s) {
            let s = s.max(1e-3);
            self.filter
                .update_rate(&(dd - r.dd), [s * 1e-3, s * 0.1f64.to_radians()]);
        }
        // ... and a copy predicts across the latency to now
        let mut now_filter = self.filter.clone();
        for (_, s) in &self.inputs {
            now_filter.predict_mean(s);
        }
        self.control(&now_filter, now);
    }

    fn control(&mut self, filter: &RelativeMotionFilter, now: f64) {
        let est = filter.estimate();
        let r = self.reference.at(now);
        let mode = self.options.mode;
        let rho = est.rho.clamp(0.2, 5.0);
        self.rho = rho;
        let nominal = self.reference.press_force;
        let grip = mode.grip() && self.options.actuation.kind == ActuationKind::Force;
        let (force, hand_accel) = match r.phase {
            Phase::Stick1 => (nominal, Vector3::zeros()),
            Phase::Slide => {
                self.summary.corrections += 1;
                self.summary.rho_estimate = rho;
                let (kp, kd) = self.gains;
                let a_des = -est.e * kp - est.ed * kd;
                let force = if grip {
                    let wa = r.a_f.component_mul(&self.weight);
                    let norm = wa.dot(&r.a_f);
                    let sigma = if norm > 0.0 {
                        1.0 - wa.dot(&a_des) / norm
                    } else {
                        1.0
                    };
                    self.reference.force_for_ratio(sigma.clamp(0.2, 5.0) / rho)
                } else {
                    nominal
                };
                let force = self.clamp_force(force, &est.e, now);
                let n = self.reference.force_ratio(force);
                let u = if mode.hand() {
                    a_des + r.a_f * (rho * n - 1.0)
                } else {
                    Vector3::zeros()
                };
                (force, u)
            }
            Phase::Stick2 => {
                self.end_of_slide(&est.e);
                let force = if grip {
                    self.reference.force_for_ratio((1.0 / rho).max(1.0))
                } else {
                    nominal
                };
                let force = self.clamp_force(force, &est.e, now);
                let u = if mode.hand() {
                    self.brake(rho * self.reference.force_ratio(force), r.utilization)
                } else {
                    Vector3::zeros()
                };
                (force, u)
            }
        };
        self.command = Command { hand_accel, force };
    }

    /// The hand correction's velocity braked toward zero within [`BRAKE_SHARE`] of the
    /// friction the sticking grasp has left at friction scale `sigma` where the plan's own
    /// sticking uses `utilization` of it (translation and rotation on the elliptic bound).
    fn brake(&self, sigma: f64, utilization: f64) -> Vector3<f64> {
        let r = &self.reference;
        let v = self.correction_velocity;
        let u = -v / BRAKE_TIME;
        let spare = (1.0 - utilization / sigma).max(0.0);
        let friction = BRAKE_SHARE * spare * sigma * r.mu_plan * (2.0 * r.press_force + r.weight);
        let cap = [
            friction / r.mass + 1e-9,
            friction * r.torsion_radius / r.inertia + 1e-9,
        ];
        let load = (u.xy().norm() / cap[0]).hypot(u.z / cap[1]);
        if load > 1.0 { u / load } else { u }
    }

    /// The force within the finger's range and at least [`HOLD_MARGIN`] times what holds
    /// the plate at its estimated pad distance.
    fn clamp_force(&self, force: f64, e: &Vector3<f64>, now: f64) -> f64 {
        let a = &self.options.actuation;
        if a.kind != ActuationKind::Force {
            return self.reference.press_force;
        }
        let gamma = (self.reference.at(now).d + e).xy().norm();
        let hold = HOLD_MARGIN * self.reference.holding_force(gamma);
        force.clamp(a.force_min_n.max(hold).min(a.force_max_n), a.force_max_n)
    }

    fn end_of_slide(&mut self, e: &Vector3<f64>) {
        if self.slide_end_seen {
            return;
        }
        self.slide_end_seen = true;
        let s = &mut self.summary;
        s.mu_estimate = s.rho_estimate * self.reference.mu_plan;
        s.deviation_at_slide_end_mm = 1e3 * e.xy().norm();
        if let Some(d) = self.reference.d_r_final_d_mu {
            let d = Vector3::from(d);
            s.predicted_open_loop_miss_mm =
                1e3 * d.xy().norm() * self.reference.mu_plan * (s.rho_estimate - 1.0).abs();
        }
    }
}
