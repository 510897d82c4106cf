//! Initial guesses from the physics of the slide.
//!
//! The slide's friction is known in advance ([`SlideProfile`]); choosing `q̇_o(T₁)` so that the
//! object's velocity swings symmetrically through the slide (`q̇_o(T₁+T₂) ≈ −q̇_o(T₁)`) keeps the
//! hand's speeds smallest. The sticking phases then accelerate from rest and decelerate to rest
//! at a fraction of the friction limit (constant-acceleration cubics, each at least
//! [`GuessSettings::min_stick`] long), and the whole motion is
//! placed so the hand is at a comfortable arm pose at mid-slide, for several object headings.
use nalgebra::Vector3;

use super::slide::SlideProfile;
use super::trajectory::{DesignVars, Phase, Trajectory};

/// How the guesses are built.
#[derive(Debug, Clone, Copy)]
pub struct GuessSettings {
    /// Slide duration (s).
    pub t2: f64,
    /// Translational acceleration of the sticking phases (m/s²).
    pub accel_limit: f64,
    /// Angular acceleration of the sticking phases (rad/s²).
    pub alpha_limit: f64,
    /// Hand position at mid-slide (x, y; m).
    pub home: Vector3<f64>,
    /// Number of object headings.
    pub headings: usize,
    /// Shortest sticking phase (s).
    pub min_stick: f64,
}

/// Candidate guesses, one per object heading.
pub fn candidates(
    profile: &SlideProfile,
    r_init: &Vector3<f64>,
    r_goal: &Vector3<f64>,
    settings: &GuessSettings,
) -> Vec<DesignVars> {
    let GuessSettings {
        t2,
        accel_limit,
        alpha_limit,
        home,
        headings,
        min_stick,
    } = *settings;
    let mut out = Vec::with_capacity(headings);
    for k in 0..headings {
        let theta1 = std::f64::consts::TAU * k as f64 / headings as f64;
        let q1 = Vector3::new(0.0, 0.0, theta1);
        let mut v1 = Vector3::zeros();
        for _ in 0..4 {
            let nodes = profile.integrate(&q1, &v1, t2);
            let v_end = nodes.qd[nodes.qd.len() - 1];
            v1 -= (v1 + v_end) * 0.5;
        }
        let nodes = profile.integrate(&q1, &v1, t2);
        let last = nodes.q.len() - 1;
        let (q2, v2) = (nodes.q[last], nodes.qd[last]);
        let dur = |v: &Vector3<f64>| {
            (v.xy().norm() / accel_limit)
                .max(v.z.abs() / alpha_limit)
                .max(min_stick)
        };
        let (t1, t3) = (dur(&v1), dur(&v2));
        let mut vars = DesignVars {
            q0: q1 - v1 * (0.5 * t1),
            q1,
            v1,
            t1,
            t2,
            q_end: q2 + v2 * (0.5 * t3),
            t3,
        };
        // put the hand at `home` (x, y) at mid-slide
        let traj = Trajectory::new(profile, r_init, r_goal, vars);
        let mid = traj.point(Phase::Slide, t1 + 0.5 * t2).hand.q;
        let shift = Vector3::new(home.x - mid.x, home.y - mid.y, 0.0);
        vars.q0 += shift;
        vars.q1 += shift;
        vars.q_end += shift;
        out.push(vars);
    }
    out
}
