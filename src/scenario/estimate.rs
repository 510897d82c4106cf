//! Friction estimation from an observed slip (`estimator = "slip"`).
//!
//! The forward model (the stick/slip integrator of [`crate::dynamics`]) is driven by the
//! *executed* hand motion from the measured initial grasp; μ is the value for which it ends
//! at the measured final grasp: a log-spaced scan of the misfit
//! `√((Δxy/1 mm)² + (Δθ/1°)²)` and a golden-section refinement. A run that did not slip only
//! bounds μ from below: the smallest μ at which the model holds the plate stuck through the
//! planned motion (the executed one tracked it to a fraction of a millimetre, and its sampled
//! accelerations are too noisy for this), `μ* = μ · max_t s(w(t))` since the utilization
//! scales as 1/μ; the estimate is then raised 25 % past that bound. A fit that leaves more
//! than half of the miss unexplained is not trusted and μ is kept (see [`MuEstimate`]).
use nalgebra::Vector3;
use serde::Serialize;

use crate::dynamics::{HandTrajectory, IntegratorOptions, SampledHand, simulate, sticking_wrench};
use crate::error::{Result, check};
use crate::pinch::{PinchGrasp, PinchParams};

/// The estimate and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MuEstimate {
    /// The μ to plan with next: the fit if it is trusted, else the previous μ.
    pub mu: f64,
    /// The best-fitting μ (or 1.25 μ* without slip).
    pub fit: f64,
    /// Whether the fit explains at least half of the deviation from the plan (cost of the
    /// residual ≤ ½ cost of the miss predicted at the previous μ). A fit that does not is a
    /// model mismatch μ cannot absorb (e.g. torsional friction), and raising μ on it risks a
    /// plan that needs more friction than the world has, so μ is kept.
    pub trusted: bool,
    /// When no slip was seen: the lower bound μ* (and `mu` = 1.25 μ*).
    pub lower_bound: Option<f64>,
    /// Misfit of the model at `fit` (mm, deg).
    pub residual: [f64; 2],
    /// Forward simulations run.
    pub evaluations: usize,
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Estimates μ from the executed hand motion `hand`, the grasp `r0` measured before and `r_obs`
/// after it; `planned` is the planned hand motion and `mu_prev` the μ it was planned with.
pub fn estimate_mu(
    params: &PinchParams,
    hand: &SampledHand,
    planned: &dyn HandTrajectory,
    r0: &Vector3<f64>,
    r_obs: &Vector3<f64>,
    mu_prev: f64,
) -> Result<MuEstimate> {
    check::positive("mu_prev", mu_prev)?;
    let opts = IntegratorOptions {
        step: 5e-4,
        sample_interval: 1.0,
    };
    let mut evaluations = 0usize;
    let mut final_at = |mu: f64| -> Option<Vector3<f64>> {
        evaluations += 1;
        let model = PinchGrasp::new(PinchParams { mu, ..*params }).ok()?;
        simulate(&model, hand, r0, &opts).ok().map(|s| s.final_r_b)
    };
    let misfit = |r: &Vector3<f64>, target: &Vector3<f64>| {
        [
            1e3 * (r.xy() - target.xy()).norm(),
            wrap(r.z - target.z).to_degrees().abs(),
        ]
    };
    let cost = |m: [f64; 2]| m[0].hypot(m[1]);
    let observed = misfit(r_obs, r0);
    if observed[0] < 0.2 && observed[1] < 0.2 {
        // no slip: the friction the planned motion needs to keep the plate stuck at r0
        let model = PinchGrasp::new(PinchParams {
            mu: mu_prev,
            ..*params
        })?;
        let knots = planned.knots();
        let mut worst = 0.0f64;
        for piece in 0..knots.len() - 1 {
            let n = (((knots[piece + 1] - knots[piece]) / 1e-3).ceil() as usize).max(1);
            for k in 0..=n {
                let t = knots[piece] + (knots[piece + 1] - knots[piece]) * k as f64 / n as f64;
                let req = sticking_wrench(&model, &planned.state(piece, t), r0)?;
                worst = worst.max(req.gls.utilization(&req.wrench)?.s);
            }
        }
        let bound = mu_prev * worst;
        let mu = 1.25 * bound;
        let residual = final_at(mu)
            .map(|r| misfit(&r, r_obs))
            .unwrap_or([f64::NAN; 2]);
        return Ok(MuEstimate {
            mu,
            fit: mu,
            trusted: true,
            lower_bound: Some(bound),
            residual,
            evaluations,
        });
    }
    let grid: Vec<f64> = (0..9)
        .map(|k| mu_prev * 0.5 * 6f64.powf(k as f64 / 8.0))
        .collect();
    let costs: Vec<f64> = grid
        .iter()
        .map(|&mu| {
            final_at(mu)
                .map(|r| cost(misfit(&r, r_obs)))
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    let best = (0..grid.len())
        .min_by(|&a, &b| costs[a].total_cmp(&costs[b]))
        .unwrap_or(0);
    let (mut a, mut b) = (
        grid[best.saturating_sub(1)],
        grid[(best + 1).min(grid.len() - 1)],
    );
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - phi * (b - a);
    let mut d = a + phi * (b - a);
    let mut fc = final_at(c)
        .map(|r| cost(misfit(&r, r_obs)))
        .unwrap_or(f64::INFINITY);
    let mut fd = final_at(d)
        .map(|r| cost(misfit(&r, r_obs)))
        .unwrap_or(f64::INFINITY);
    for _ in 0..14 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = final_at(c)
                .map(|r| cost(misfit(&r, r_obs)))
                .unwrap_or(f64::INFINITY);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = final_at(d)
                .map(|r| cost(misfit(&r, r_obs)))
                .unwrap_or(f64::INFINITY);
        }
    }
    let fit = 0.5 * (a + b);
    let residual = final_at(fit)
        .map(|r| misfit(&r, r_obs))
        .unwrap_or([f64::NAN; 2]);
    let miss = final_at(mu_prev)
        .map(|r| cost(misfit(&r, r_obs)))
        .unwrap_or(f64::INFINITY);
    let trusted = cost(residual) <= 0.5 * miss; // false for NaN
    Ok(MuEstimate {
        mu: if trusted { fit } else { mu_prev },
        fit,
        trusted,
        lower_bound: None,
        residual,
        evaluations,
    })
}
