//! Friction estimation from an observed slip (`estimator = "slip"`).
//!
//! The forward model (the stick/slip integrator of [`crate::dynamics`]) is driven by the
//! *executed* hand motion from the measured initial grasp; μ is the value for which it ends
//! at the measured final grasp: a log-spaced scan of the misfit
//! `e(μ) = (Δx/1 mm, Δy/1 mm, Δθ/1°)` (its nine simulations run in parallel), then
//! Gauss–Newton on `|e|²` with the Jacobian `de/dμ` by secant through the two latest points,
//! kept inside the scan's bracket (a 1-D least-squares fit; ~5 simulations where a
//! golden-section search took 16). A run that did not slip only
//! bounds μ from below: the smallest μ at which the model holds the plate stuck through the
//! planned motion (the executed one tracked it to a fraction of a millimetre, and its sampled
//! accelerations are too noisy for this), `μ* = μ · max_t s(w(t))` since the utilization
//! scales as 1/μ; the estimate is then raised 25 % past that bound. A fit that leaves more
//! than a quarter of the miss unexplained is not trusted and μ is kept (see [`MuEstimate`]).
//!
//! The normal force is not estimated: sliding friction is μ times the pad pressures, and a
//! change of the spring force moves the final grasp along the very line a change of μ does
//! (cos 0.99999 on the §IX-A plan, tests/estimate.rs), so one observed grasp fixes the product
//! only. The fitted μ is the effective one at the nominal normal forces.
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

use super::learn::{TorsionPrior, fit_mu_c};
use crate::dynamics::{
    HandTrajectory, IntegratorOptions, SampledHand, simulate, sticking_wrench, wrap_angle,
};
use crate::error::{Result, check};
use crate::pinch::{PinchGrasp, PinchParams};

/// The estimate and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MuEstimate {
    /// The μ to plan with next: the fit if it is trusted, else the previous μ.
    pub mu: f64,
    /// The best-fitting μ (or 1.25 μ* without slip).
    pub fit: f64,
    /// The fitted torsional constant c (eq. 44) when the contact model was learned and the
    /// fit is trusted ([`estimate_contact`]); `None` for the μ-only fit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c: Option<f64>,
    /// Whether the fit explains at least three quarters of the deviation: the cost of the
    /// residual is at most a quarter of both the observed miss of the plan (`r_obs` against
    /// `r_planned`) and the model's miss at the previous μ under the executed motion. A fit
    /// that does not is a model mismatch μ cannot absorb (e.g. torsional friction), and
    /// raising μ on it risks a plan that needs more friction than the world has, so μ is kept.
    /// Measured over the scenarios: fits that led the loop to the goal left ≤ 20 % of the
    /// miss; rotation.toml's first fit left 43 % (11.6 mm / 9.5° miss) at μ = 0.245 in a 0.17
    /// world, and the next plan was infeasible at that μ.
    pub trusted: bool,
    /// When no slip was seen: the lower bound μ* (and `mu` = 1.25 μ*).
    pub lower_bound: Option<f64>,
    /// Misfit of the model at `fit` (mm, deg).
    pub residual: [f64; 2],
    /// Forward simulations run.
    pub evaluations: usize,
}

/// Estimates μ from the executed hand motion `hand`, the grasp `r0` measured before and `r_obs`
/// after it; `planned` is the planned hand motion, which was to end at `r_planned`, and
/// `mu_prev` the μ it was planned with.
pub fn estimate_mu(
    params: &PinchParams,
    hand: &SampledHand,
    planned: &dyn HandTrajectory,
    r0: &Vector3<f64>,
    r_obs: &Vector3<f64>,
    r_planned: &Vector3<f64>,
    mu_prev: f64,
) -> Result<MuEstimate> {
    estimate_contact(params, hand, planned, r0, r_obs, r_planned, mu_prev, None)
}

/// [`estimate_mu`], and with `c_sigma` the contact model learned from the slide: where the
/// plate slid, μ and the torsional constant c fitted together from the slip fit's μ
/// ([`fit_mu_c`]; the prior is the model the plan used, `params.c`, within the relative σ
/// `c_sigma`). The estimate's `c` is the fitted c when the fit is trusted.
#[allow(clippy::too_many_arguments)]
pub fn estimate_contact(
    params: &PinchParams,
    hand: &SampledHand,
    planned: &dyn HandTrajectory,
    r0: &Vector3<f64>,
    r_obs: &Vector3<f64>,
    r_planned: &Vector3<f64>,
    mu_prev: f64,
    c_sigma: Option<f64>,
) -> Result<MuEstimate> {
    check::positive("mu_prev", mu_prev)?;
    let model = ForwardModel::new(params, hand, r0, r_obs);
    let observed = misfit(&signed(r_obs, r0));
    if observed[0] < 0.2 && observed[1] < 0.2 {
        // no slip: the friction the planned motion needs to keep the plate stuck at r0
        let bound = mu_prev * worst_utilization(params, planned, r0, mu_prev)?;
        let mu = 1.25 * bound;
        let residual = model
            .misfit(mu, params.c)
            .map_or([f64::NAN; 2], |e| misfit(&e));
        return Ok(MuEstimate {
            mu,
            fit: mu,
            c: None,
            trusted: true,
            lower_bound: Some(bound),
            residual,
            evaluations: model.evaluations(),
        });
    }
    let (mu_fit, e_fit) = fit_mu(&model, mu_prev);
    let learned = c_sigma.and_then(|sigma| {
        let prior = TorsionPrior { c: params.c, sigma };
        fit_mu_c(&|mu, c| model.misfit(mu, c), mu_fit, prior)
    });
    let (fit, c, e) = match learned {
        Some(f) => (f.mu, Some(f.c), Some(f.e)),
        None => (mu_fit, None, e_fit),
    };
    let residual = e.map_or([f64::NAN; 2], |e| misfit(&e));
    let trusted = explains(&model, mu_prev, r_planned, residual);
    Ok(MuEstimate {
        mu: if trusted { fit } else { mu_prev },
        fit,
        c: c.filter(|_| trusted),
        trusted,
        lower_bound: None,
        residual,
        evaluations: model.evaluations(),
    })
}

/// The μ of least misfit at the model's c, and its misfit: a log-spaced scan around `mu_prev`
/// (in parallel), then [`gauss_newton`] within the scan's bracket.
fn fit_mu(model: &ForwardModel, mu_prev: f64) -> (f64, Option<Vector3<f64>>) {
    let residual_at = |mu: f64| model.misfit(mu, model.params.c);
    let grid: Vec<f64> = (0..9)
        .map(|k| mu_prev * 0.5 * 6f64.powf(k as f64 / 8.0))
        .collect();
    let scan: Vec<Option<Vector3<f64>>> = grid.par_iter().map(|&mu| residual_at(mu)).collect();
    let norm = |e: &Option<Vector3<f64>>| e.map_or(f64::INFINITY, |e| e.norm());
    let best = (0..grid.len())
        .min_by(|&a, &b| norm(&scan[a]).total_cmp(&norm(&scan[b])))
        .unwrap_or(0);
    gauss_newton(&residual_at, &grid, &scan, best)
}

/// Whether a fit's `residual` explains three quarters of the deviation ([`MuEstimate::trusted`]):
/// the model's miss at the plan's (μ, c) under the executed motion, or the observed miss of
/// the plan (`r_obs` against `r_planned`), whichever is smaller.
fn explains(
    model: &ForwardModel,
    mu_prev: f64,
    r_planned: &Vector3<f64>,
    residual: [f64; 2],
) -> bool {
    let deviation = signed(model.r_obs, r_planned).norm();
    let miss = model
        .misfit(mu_prev, model.params.c)
        .map_or(f64::INFINITY, |e| e.norm())
        .min(deviation);
    residual[0].hypot(residual[1]) <= 0.25 * miss // false for NaN
}

/// The forward model driven by the executed hand motion from the measured initial grasp, and
/// the observation it is fitted to; counts its simulations.
struct ForwardModel<'a> {
    params: &'a PinchParams,
    hand: &'a SampledHand,
    r0: &'a Vector3<f64>,
    r_obs: &'a Vector3<f64>,
    evaluations: AtomicUsize,
}

impl<'a> ForwardModel<'a> {
    fn new(
        params: &'a PinchParams,
        hand: &'a SampledHand,
        r0: &'a Vector3<f64>,
        r_obs: &'a Vector3<f64>,
    ) -> Self {
        Self {
            params,
            hand,
            r0,
            r_obs,
            evaluations: AtomicUsize::new(0),
        }
    }

    /// The signed misfit of the model's final grasp at (μ, c) against the observation;
    /// `None` where the model loses the plate.
    fn misfit(&self, mu: f64, c: f64) -> Option<Vector3<f64>> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let opts = IntegratorOptions {
            step: 5e-4,
            sample_interval: 1.0,
        };
        let model = PinchGrasp::new(PinchParams {
            mu,
            c,
            ..*self.params
        })
        .ok()?;
        let r = simulate(&model, self.hand, self.r0, &opts).ok()?.final_r_b;
        Some(signed(&r, self.r_obs))
    }

    fn evaluations(&self) -> usize {
        self.evaluations.load(Ordering::Relaxed)
    }
}

/// The signed misfit (Δx/1 mm, Δy/1 mm, Δθ/1°) of `r` against `target`.
fn signed(r: &Vector3<f64>, target: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        1e3 * (r.x - target.x),
        1e3 * (r.y - target.y),
        wrap_angle(r.z - target.z).to_degrees(),
    )
}

/// A signed misfit's (mm, deg).
fn misfit(e: &Vector3<f64>) -> [f64; 2] {
    [e.xy().norm(), e.z.abs()]
}

/// The largest friction utilization of the sticking plate at `r0` along the planned hand
/// motion (sampled at 1 ms), at `mu_prev`: μ_prev times it is the least μ that holds it.
fn worst_utilization(
    params: &PinchParams,
    planned: &dyn HandTrajectory,
    r0: &Vector3<f64>,
    mu_prev: f64,
) -> Result<f64> {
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
    Ok(worst)
}

/// Gauss–Newton with a secant Jacobian on `residual_at` within the scan's bracket around its
/// best point `best`, from there and its better neighbour: the μ of least misfit and its
/// residual.
fn gauss_newton(
    residual_at: &impl Fn(f64) -> Option<Vector3<f64>>,
    grid: &[f64],
    scan: &[Option<Vector3<f64>>],
    best: usize,
) -> (f64, Option<Vector3<f64>>) {
    let norm = |e: &Option<Vector3<f64>>| e.map_or(f64::INFINITY, |e| e.norm());
    let (lo, hi) = (
        grid[best.saturating_sub(1)],
        grid[(best + 1).min(grid.len() - 1)],
    );
    let mut fit = grid[best];
    let mut e_fit = scan[best];
    if let Some(e0) = e_fit {
        let neighbour = [
            best.checked_sub(1),
            (best + 1 < grid.len()).then_some(best + 1),
        ]
        .into_iter()
        .flatten()
        .min_by(|&a, &b| norm(&scan[a]).total_cmp(&norm(&scan[b])));
        let (mut mu_a, mut e_a) = (grid[best], e0);
        let (mut mu_b, mut e_b) = match neighbour.and_then(|k| scan[k].map(|e| (grid[k], e))) {
            Some(p) => p,
            None => (
                grid[best] * 1.01,
                residual_at(grid[best] * 1.01).unwrap_or(e0),
            ),
        };
        for _ in 0..8 {
            let j = (e_b - e_a) / (mu_b - mu_a);
            let jj = j.norm_squared();
            if jj.is_nan() || jj <= 0.0 {
                break;
            }
            let (mu_c, e_c) = if e_a.norm() < e_b.norm() {
                (mu_a, e_a)
            } else {
                (mu_b, e_b)
            };
            let mut next = (mu_c - j.dot(&e_c) / jj).clamp(lo, hi);
            // where the model loses the plate (no final grasp), step back towards mu_c
            let mut e_next = None;
            for _ in 0..6 {
                if (next - mu_c).abs() <= 1e-5 * mu_c {
                    break;
                }
                e_next = residual_at(next);
                if e_next.is_some() {
                    break;
                }
                next = 0.5 * (next + mu_c);
            }
            let Some(e_next) = e_next else {
                break;
            };
            (mu_a, e_a, mu_b, e_b) = (mu_c, e_c, next, e_next);
            if e_next.norm() < e_fit.map_or(f64::INFINITY, |e| e.norm()) {
                fit = next;
                e_fit = Some(e_next);
            }
        }
    }
    (fit, e_fit)
}
