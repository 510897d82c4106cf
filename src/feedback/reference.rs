//! What the feedback compares against: the planned relative motion and the friction the
//! plate was planned to feel, sampled on the execution's clock.
use nalgebra::Vector3;

use crate::planning::{Phase, Plan};

/// One instant of the planned motion, in the quantities the controller uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePoint {
    /// Phase.
    pub phase: Phase,
    /// The hand relative to the plate, world axes: `d = q_f − q_o` (m, m, rad).
    pub d: Vector3<f64>,
    /// `ḋ`.
    pub dd: Vector3<f64>,
    /// The plate's acceleration due to friction, `a_F = M⁻¹ Σ Gᵢ Γᵢ = q̈_o − M⁻¹ g` (world
    /// axes); while sliding a friction scale σ moves the plate's acceleration by `(σ−1) a_F`.
    pub a_f: Vector3<f64>,
    /// The friction utilization the plan's sticking needs here (0 while it slides).
    pub utilization: f64,
}

/// The planned motion on a uniform grid of the execution's time (the plan's samples start
/// with its `lead_in`, a rest, so the plan's `t = 0` is execution time `lead_in`).
#[derive(Debug, Clone, PartialEq)]
pub struct SlideReference {
    points: Vec<ReferencePoint>,
    h: f64,
    /// Start and end of the slide (execution time, s).
    pub slide: (f64, f64),
    /// End of the motion (execution time, s).
    pub end: f64,
    /// The top pad's planned normal force `(L_S/L)|S|` (N).
    pub press_force: f64,
    /// `|f_g|`, the plate's weight across the pinch (N): the bottom pad carries
    /// `press_force + |f_g|`.
    pub weight: f64,
    /// The pads' radius `a` (m).
    pub pad_radius: f64,
    /// The plate's mass (kg).
    pub mass: f64,
    /// The plate's moment of inertia about its CM (kg m²).
    pub inertia: f64,
    /// `c a`: the torsional friction of a pad is `c a μ f_N` (m).
    pub torsion_radius: f64,
    /// The μ of the plan.
    pub mu_plan: f64,
    /// `∂r_final/∂μ` of the plan (m, m, rad per unit μ), if its sensitivity run had one.
    pub d_r_final_d_mu: Option<[f64; 3]>,
}

impl SlideReference {
    /// Samples `plan` every `h` seconds.
    pub fn from_plan(plan: &Plan, h: f64) -> Self {
        let traj = plan.trajectory();
        let total = traj.total();
        let params = &plan.request.params;
        let m_inv_g = params
            .mass_matrix()
            .try_inverse()
            .map(|mi| mi * params.gravity_in_plane())
            .unwrap_or_default();
        let n = ((plan.lead_in + total) / h).ceil() as usize + 1;
        let points = (0..n)
            .map(|k| {
                let t = (k as f64 * h - plan.lead_in).clamp(0.0, total);
                let p = traj.point(traj.phase_at(t), t);
                let sample = plan
                    .samples
                    .partition_point(|s| s.t < k as f64 * h)
                    .min(plan.samples.len() - 1);
                ReferencePoint {
                    phase: p.phase,
                    d: p.hand.q - p.q_o,
                    dd: p.hand.qd - p.qd_o,
                    a_f: p.qdd_o - m_inv_g,
                    utilization: plan.samples[sample].utilization.unwrap_or(0.0),
                }
            })
            .collect();
        let [_, k1, k2, _] = traj.knot_times();
        Self {
            points,
            h,
            slide: (plan.lead_in + k1, plan.lead_in + k2),
            end: plan.lead_in + total,
            press_force: params.f_n1().abs(),
            weight: params.f_g().abs(),
            pad_radius: params.a,
            mass: params.m,
            inertia: params.inertia,
            torsion_radius: params.c * params.a,
            mu_plan: params.mu,
            d_r_final_d_mu: plan.sensitivity.d_r_final_d_mu,
        }
    }

    /// The point at execution time `t` (the nearest grid point; clamped to the ends).
    pub fn at(&self, t: f64) -> ReferencePoint {
        let k = (t / self.h).round().max(0.0) as usize;
        self.points[k.min(self.points.len() - 1)]
    }

    /// The ratio of the total normal force `F_top + F_bottom` at top force `f` to the
    /// planned one: sliding friction scales with it.
    pub fn force_ratio(&self, f: f64) -> f64 {
        (2.0 * f + self.weight) / (2.0 * self.press_force + self.weight)
    }

    /// The least top force that holds the plate at pad distance `gamma` (eq. 38 solved for
    /// the spring: `(L_S/L)|S| ≥ |f_g|(4γ/a − 1)`), N.
    pub fn holding_force(&self, gamma: f64) -> f64 {
        self.weight * (4.0 * gamma / self.pad_radius - 1.0)
    }

    /// The top force whose [`SlideReference::force_ratio`] is `n`.
    pub fn force_for_ratio(&self, n: f64) -> f64 {
        0.5 * (n * (2.0 * self.press_force + self.weight) - self.weight)
    }
}
