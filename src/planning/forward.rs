//! The independent forward check: the stick/slip integrator of [`crate::dynamics`] drives the
//! object with a plan's *hand* motion (stick or slip decided by the model, not copied from the
//! plan), and the final grasp's sensitivity to μ and to the normal force.
use nalgebra::Vector3;
use serde::Serialize;

use super::plan::{ForwardCheck, Sensitivity};
use super::trajectory::Trajectory;
use crate::dynamics::{HandState, HandTrajectory, IntegratorOptions, grasp_error, simulate};
use crate::error::Result;
use crate::pinch::{PinchGrasp, PinchParams};

/// The hand motion of a plan followed by a hold at rest, for executing it.
struct WithHold<'a> {
    traj: &'a Trajectory<'a>,
    hold: f64,
}

impl HandTrajectory for WithHold<'_> {
    fn knots(&self) -> Vec<f64> {
        let mut k = self.traj.knots();
        k.push(k[3] + self.hold);
        k
    }

    fn state(&self, piece: usize, t: f64) -> HandState {
        if piece < 3 {
            self.traj.state(piece, t)
        } else {
            let end = self.traj.state(2, self.traj.total());
            HandState {
                q: end.q,
                qd: Vector3::zeros(),
                qdd: Vector3::zeros(),
            }
        }
    }
}

/// Runs the forward check of `traj` in a world with parameters `params`.
pub(super) fn forward_check(
    traj: &Trajectory<'_>,
    params: PinchParams,
    r_init: &Vector3<f64>,
    r_goal: &Vector3<f64>,
) -> Result<ForwardCheck> {
    let model = PinchGrasp::new(params)?;
    let hand = WithHold { traj, hold: 0.1 };
    let opts = IntegratorOptions {
        // RK4 between the knots and slip events. Against a 0.025 ms step, on the §IX-A plan
        // the final grasp at the planning μ moves by < 1e-7 mm, but at μ ∓ 5 % by 0.27 / 0.24
        // mm (0.22° / 0.21°): there the slide does not end where the plan's does, and the
        // relative twist decays towards zero over the sticking phase without reversing (no
        // stop event), which a fixed step resolves to first order only (bounding each step's
        // change of the twist by half its size, an experiment, cost 2000-4000× as much and
        // cured only μ − 5 %)
        step: 5e-4,
        sample_interval: 0.01,
    };
    let sim = simulate(&model, &hand, r_init, &opts)?;
    let r = sim.final_r_b;
    let [error_mm, error_deg] = grasp_error(&r, r_goal);
    Ok(ForwardCheck {
        final_r_b: [r.x, r.y, r.z],
        error_mm,
        error_deg,
    })
}

/// The forward check in the four perturbed worlds of [`Sensitivity`] (μ and the normal forces
/// scaled by 1 ∓ `dlt`), and `∂r_final/∂μ` by their central difference, or one-sided against
/// the planning μ's final grasp `nominal` where one side loses the plate.
pub(super) fn sensitivity(
    traj: &Trajectory<'_>,
    p: &PinchParams,
    r_init: &Vector3<f64>,
    r_goal: &Vector3<f64>,
    nominal: &[f64; 3],
    dlt: f64,
) -> Sensitivity {
    let run = |params: PinchParams| {
        forward_check(traj, params, r_init, r_goal).map_err(|e| e.to_string())
    };
    // the four perturbed worlds are independent: integrated in parallel (rayon; in order, with
    // identical results, in a one-thread pool)
    let with_mu = |f: f64| PinchParams { mu: p.mu * f, ..*p };
    let with_s = |f: f64| PinchParams { s: p.s * f, ..*p };
    let ((mu_minus, mu_plus), (normal_minus, normal_plus)) = rayon::join(
        || rayon::join(|| run(with_mu(1.0 - dlt)), || run(with_mu(1.0 + dlt))),
        || rayon::join(|| run(with_s(1.0 - dlt)), || run(with_s(1.0 + dlt))),
    );
    let slope = |lo: &[f64; 3], hi: &[f64; 3], span: f64| {
        Some([0, 1, 2].map(|i| (hi[i] - lo[i]) / (span * dlt * p.mu)))
    };
    let d_r_final_d_mu = match (&mu_minus, &mu_plus) {
        (Ok(a), Ok(b)) => slope(&a.final_r_b, &b.final_r_b, 2.0),
        (Ok(a), Err(_)) => slope(&a.final_r_b, nominal, 1.0),
        (Err(_), Ok(b)) => slope(nominal, &b.final_r_b, 1.0),
        (Err(_), Err(_)) => None,
    };
    Sensitivity {
        delta: dlt,
        mu_minus,
        mu_plus,
        d_r_final_d_mu,
        normal_minus,
        normal_plus,
    }
}

/// Where the model takes the plate under a plan's hand motion in a world at `mu`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Excursion {
    /// The μ of the world it was run in.
    pub mu: f64,
    /// Final grasp (m, m, rad).
    pub final_r_b: [f64; 3],
    /// Largest γ = |r_xy| on the way, the hold included (m).
    pub gamma_peak: f64,
}

/// Runs `plan`'s hand motion (and a 0.1 s hold) through the model at `mu` instead of the
/// planning μ: the final grasp and the largest γ reached (sampled every 2 ms and at every
/// slip event), for checking that a plan keeps the plate in the pinch when μ is lower than
/// planned.
pub fn excursion(plan: &super::Plan, mu: f64) -> Result<Excursion> {
    let traj = plan.trajectory();
    let model = PinchGrasp::new(PinchParams {
        mu,
        ..plan.request.params
    })?;
    let hand = WithHold {
        traj: &traj,
        hold: 0.1,
    };
    let opts = IntegratorOptions {
        step: 5e-4,
        sample_interval: 0.002,
    };
    let sim = simulate(&model, &hand, &plan.request.r_init, &opts)?;
    let gamma_peak = sim
        .samples
        .iter()
        .map(|s| s.r_b.xy().norm())
        .fold(sim.final_r_b.xy().norm(), f64::max);
    let r = sim.final_r_b;
    Ok(Excursion {
        mu,
        final_r_b: [r.x, r.y, r.z],
        gamma_peak,
    })
}
