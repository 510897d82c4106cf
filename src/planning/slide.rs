//! The sliding phase of §VII-B-2.
//!
//! The relative motion is the cubic `r_fᴮ(τ) = r_init + Δ σ(τ/T₂)`, `σ(s) = 3s² − 2s³`,
//! `Δ = r_goal − r_init`, with zero relative velocity at both ends. Its velocity
//! `ṙᴮ = Δ σ′(s)/T₂` keeps the direction Δ throughout, so every contact slips along a fixed
//! body-frame direction and the body-frame friction wrench `F(s) = Σ Gᵢ Γᵢ(Gᵢᵀ ν)`,
//! `ν = G(r)⁻ᵀ Δ` (eq. 10, 14), depends on s alone (Γ is homogeneous of degree 0). The
//! object then obeys eq. 16 as a pure quadrature, `θ̈ = F_z/I` and
//! `p̈ = R(θ) F_xy / m + g/m`, and the hand follows from eq. 18-20: `q_f = q_o + T(θ) rᴮ`.
//! This is the paper's "solve the inverse dynamics, take a small step, repeat", done once.
//! The grasp model must be rotation-covariant (its contacts turn with the hand), so F is
//! evaluated with the object at θ = 0 and rotated.
use nalgebra::{Matrix2, Vector2, Vector3};

use crate::dual::{Real, c3, clamp};
use crate::dynamics::{GraspModel, RelativeMotion};
use crate::error::{Error, Result};

/// `σ(s) = 3s² − 2s³` and its first two derivatives.
fn sigma<T: Real>(s: T) -> (T, T, T) {
    (
        s * s * (s * -2.0 + 3.0),
        s * 6.0 * (-s + 1.0),
        s * -12.0 + 6.0,
    )
}

/// Everything about the slide that does not depend on the design variables.
#[derive(Debug, Clone)]
pub struct SlideProfile {
    r_init: Vector3<f64>,
    delta: Vector3<f64>,
    /// Body-frame friction wrench at `s_k = k/n`, k = 0..=n.
    f_body: Vec<Vector3<f64>>,
    mass: f64,
    inertia: f64,
    gravity: Vector3<f64>,
}

/// The object's motion at the slide's grid nodes.
#[derive(Debug, Clone)]
pub struct SlideNodes<T = f64> {
    /// Slide duration T₂ (s).
    pub t2: T,
    /// `q_o` at the nodes.
    pub q: Vec<Vector3<T>>,
    /// `q̇_o` at the nodes.
    pub qd: Vec<Vector3<T>>,
    /// `q̈_o` at the nodes.
    pub qdd: Vec<Vector3<T>>,
}

impl SlideProfile {
    /// Precomputes the friction along the slide on `n` intervals.
    pub fn new(
        model: &dyn GraspModel,
        r_init: &Vector3<f64>,
        r_goal: &Vector3<f64>,
        n: usize,
    ) -> Result<Self> {
        let delta = r_goal - r_init;
        if delta.xy().norm() == 0.0 && delta.z == 0.0 {
            return Err(Error::InvalidInput {
                field: "goal".into(),
                value: format!("{:?}", r_goal.as_slice()),
                limit: "different from the initial grasp".into(),
            });
        }
        let n = n.max(4);
        let mut f_body = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let (sg, _, _) = sigma(k as f64 / n as f64);
            let r = r_init + delta * sg;
            let gls = model.limit_surface(&r.xy(), r.z)?;
            // ν = G(r)⁻ᵀ v with the contact slip v along Δ (body frame, θ = 0)
            let nu = Vector3::new(delta.x + r.y * delta.z, delta.y - r.x * delta.z, delta.z);
            f_body.push(gls.sliding_wrench(&nu));
        }
        let m = model.mass_matrix();
        Ok(Self {
            r_init: *r_init,
            delta,
            f_body,
            mass: m[(0, 0)],
            inertia: m[(2, 2)],
            gravity: model.gravity(),
        })
    }

    /// Number of grid intervals.
    pub fn intervals(&self) -> usize {
        self.f_body.len() - 1
    }

    /// The body-frame friction wrench at node k.
    pub fn friction_at(&self, k: usize) -> Vector3<f64> {
        self.f_body[k]
    }

    /// The planned relative motion at phase fraction `s` of a slide lasting `t2`.
    pub fn relative<T: Real>(&self, s: T, t2: T) -> RelativeMotion<T> {
        let (sg, sd, sdd) = sigma(s);
        let delta = c3::<T>(&self.delta);
        RelativeMotion {
            r: c3::<T>(&self.r_init) + delta * sg,
            rd: delta * (sd / t2),
            rdd: delta * (sdd / (t2 * t2)),
        }
    }

    fn accel<T: Real>(&self, k: usize, theta: T) -> Vector3<T> {
        let f = self.f_body[k];
        let (s, c) = theta.sin_cos();
        let fxy = Matrix2::new(c, -s, s, c) * Vector2::new(T::from(f.x), T::from(f.y));
        Vector3::new(
            (fxy.x + self.gravity.x) / self.mass,
            (fxy.y + self.gravity.y) / self.mass,
            T::from((f.z + self.gravity.z) / self.inertia),
        )
    }

    /// Integrates eq. 16 over the slide from the object state `(q1, v1)` at T₁ (corrected
    /// trapezoid, fourth order in the grid step).
    pub fn integrate<T: Real>(&self, q1: &Vector3<T>, v1: &Vector3<T>, t2: T) -> SlideNodes<T> {
        let n = self.intervals();
        let h = t2 / n as f64;
        let mut q = Vec::with_capacity(n + 1);
        let mut qd = Vec::with_capacity(n + 1);
        let mut qdd = Vec::with_capacity(n + 1);
        // rotation first (it does not depend on position), then translation
        let alpha = |k: usize| (self.f_body[k].z + self.gravity.z) / self.inertia;
        let mut th = q1.z;
        let mut w = v1.z;
        let mut p = Vector2::new(q1.x, q1.y);
        let mut v = Vector2::new(v1.x, v1.y);
        let mut a = self.accel(0, th);
        q.push(Vector3::new(p.x, p.y, th));
        qd.push(Vector3::new(v.x, v.y, w));
        qdd.push(a);
        for k in 0..n {
            let (a0, a1) = (alpha(k), alpha(k + 1));
            let w1 = w + h * (0.5 * (a0 + a1));
            th += (w + w1) * h * 0.5 - h * h * (a1 - a0) / 12.0;
            w = w1;
            let a_next = self.accel(k + 1, th);
            let (ax0, ax1) = (Vector2::new(a.x, a.y), Vector2::new(a_next.x, a_next.y));
            let v_next = v + (ax0 + ax1) * (h * 0.5);
            p += (v + v_next) * (h * 0.5) - (ax1 - ax0) * (h * h / 12.0);
            v = v_next;
            a = a_next;
            q.push(Vector3::new(p.x, p.y, th));
            qd.push(Vector3::new(v.x, v.y, w));
            qdd.push(a);
        }
        SlideNodes { t2, q, qd, qdd }
    }
}

impl<T: Real> SlideNodes<T> {
    /// Object state and acceleration at phase fraction `s ∈ [0, 1]` (cubic Hermite between
    /// nodes for the pose, its derivative for the twist, linear for the acceleration).
    pub fn at(&self, s: T) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let n = self.q.len() - 1;
        let x = clamp(clamp(s, 0.0, 1.0) * n as f64, 0.0, n as f64);
        let k = (x.re().floor() as usize).min(n - 1);
        let u = x - k as f64;
        let h = self.t2 / n as f64;
        let (p0, p1, v0, v1) = (self.q[k], self.q[k + 1], self.qd[k] * h, self.qd[k + 1] * h);
        let (u2, u3) = (u * u, u * u * u);
        let pos = p0 * (u3 * 2.0 - u2 * 3.0 + 1.0)
            + v0 * (u3 - u2 * 2.0 + u)
            + p1 * (u3 * -2.0 + u2 * 3.0)
            + v1 * (u3 - u2);
        let vel = (p0 * (u2 * 6.0 - u * 6.0)
            + v0 * (u2 * 3.0 - u * 4.0 + 1.0)
            + p1 * (u2 * -6.0 + u * 6.0)
            + v1 * (u2 * 3.0 - u * 2.0))
            / h;
        let acc = self.qdd[k] * (-u + 1.0) + self.qdd[k + 1] * u;
        (pos, vel, acc)
    }
}
