//! The contact model learned from a slide (`estimator = "contact"`; the paper's problem 6).
//!
//! The slip fit of [`super::estimate`] explains an observed slide by μ alone. A slide that
//! turns the plate also measures the pads' torsion: the soft-finger ellipsoid's torsional
//! semi-axis is `s₃ = c a μ f_N` (eq. 44), and a world whose pads resist turning more than
//! `c` says (e.g. the pressure-following patch, whose identified torsion is ~9 % above A(γ):
//! `slidegrasp identify-ls --pad-model pressure-patch`) leaves the plate short of its planned
//! heading in a way no μ reproduces. Here μ and c are fitted together: with `z = (ln μ, ln c)`
//! and the forward model's final-grasp misfit `e(z) = (Δx/1 mm, Δy/1 mm, Δθ/1°)`,
//!
//! ```text
//! min_z  |e(z)|² + ((ln c − ln c₀) / σ_c)²
//! ```
//!
//! by Levenberg–Marquardt with forward-difference Jacobians, from the μ-only fit and the prior
//! `c₀` (the c the slide was planned with: the scenario's `[gripper] c`, then the last learned
//! one). The prior row keeps c where a slide barely turns the plate (a pure translation
//! measures μ only).
use nalgebra::{Matrix2, Vector2, Vector3};

/// The prior on the torsional constant: `c₀` within the relative σ `sigma`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionPrior {
    /// c₀ (eq. 44).
    pub c: f64,
    /// Relative standard deviation of c about c₀.
    pub sigma: f64,
}

/// The fitted μ and c and the misfit `e` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFit {
    /// Friction coefficient.
    pub mu: f64,
    /// Torsional constant (eq. 44).
    pub c: f64,
    /// The forward model's misfit at (μ, c) (mm, mm, deg).
    pub e: Vector3<f64>,
}

/// Levenberg–Marquardt iterations.
const ITERATIONS: usize = 12;

/// Forward-difference step in `ln μ` and `ln c`: 2 %. The forward model's final grasp is
/// piecewise smooth in (μ, c) (each slip onset and stop lands on its integration step), with
/// jumps of ~0.1-0.3 mm between parameters 0.1 % apart; over 2 % a parameter moves the grasp
/// by millimetres and the quotient sees the slope, not the jumps.
const STEP: f64 = 0.02;

/// c is kept within these bounds (a quarter to twice the paper's 0.63).
const C_RANGE: (f64, f64) = (0.15, 1.3);

/// Fits (μ, c) from `mu0` and the prior; `misfit(μ, c)` is the forward model's signed misfit
/// against the observation, `None` where the model loses the plate. `None` if the start has
/// no misfit.
pub fn fit_mu_c(
    misfit: &(dyn Fn(f64, f64) -> Option<Vector3<f64>> + Sync),
    mu0: f64,
    prior: TorsionPrior,
) -> Option<ContactFit> {
    let prior_row = |z: &Vector2<f64>| (z.y - prior.c.ln()) / prior.sigma;
    let residual = |z: &Vector2<f64>| {
        let c = z.y.exp();
        if !(C_RANGE.0..=C_RANGE.1).contains(&c) {
            return None;
        }
        misfit(z.x.exp(), c)
    };
    let cost = |z: &Vector2<f64>, e: &Vector3<f64>| e.norm_squared() + prior_row(z).powi(2);
    let mut z = Vector2::new(mu0.ln(), prior.c.ln());
    let mut e = residual(&z)?;
    let mut lambda = 1e-3;
    for _ in 0..ITERATIONS {
        let (ex, ec) = rayon::join(
            || residual(&(z + Vector2::new(STEP, 0.0))),
            || residual(&(z + Vector2::new(0.0, STEP))),
        );
        let (Some(ex), Some(ec)) = (ex, ec) else {
            break;
        };
        let (jx, jc) = ((ex - e) / STEP, (ec - e) / STEP);
        // the normal equations of [e; prior row] in z
        let jtj = Matrix2::new(
            jx.dot(&jx),
            jx.dot(&jc),
            jc.dot(&jx),
            jc.dot(&jc) + prior.sigma.powi(-2),
        );
        let g = Vector2::new(jx.dot(&e), jc.dot(&e) + prior_row(&z) / prior.sigma);
        let mut improved = false;
        for _ in 0..6 {
            let damped = jtj + Matrix2::from_diagonal(&jtj.diagonal()) * lambda;
            let Some(step) = damped.lu().solve(&(-g)) else {
                break;
            };
            let trial = z + step;
            match residual(&trial) {
                Some(e_t) if cost(&trial, &e_t) < cost(&z, &e) => {
                    let small = step.amax() < 1e-5;
                    (z, e) = (trial, e_t);
                    lambda = (lambda / 3.0).max(1e-7);
                    improved = !small;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    Some(ContactFit {
        mu: z.x.exp(),
        c: z.y.exp(),
        e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear misfit in (ln μ, ln c) with a known minimiser: the fit finds it, and the
    /// prior pulls c towards c₀ by the weighted-least-squares amount.
    #[test]
    fn recovers_the_minimiser_of_a_linear_misfit() {
        let (mu_t, c_t) = (0.15f64, 0.70f64);
        let a = nalgebra::Matrix3x2::new(20.0, 1.0, 5.0, 2.0, 3.0, 40.0);
        let misfit =
            move |mu: f64, c: f64| Some(a * Vector2::new(mu.ln() - mu_t.ln(), c.ln() - c_t.ln()));
        let wide = TorsionPrior {
            c: 0.63,
            sigma: 1e3,
        };
        let f = fit_mu_c(&misfit, 0.16, wide).unwrap();
        assert!((f.mu / mu_t - 1.0).abs() < 1e-6, "{}", f.mu);
        assert!((f.c / c_t - 1.0).abs() < 1e-6, "{}", f.c);
        // with σ_c = 0.05 the weighted least-squares solution, solved directly
        let tight = TorsionPrior {
            c: 0.63,
            sigma: 0.05,
        };
        let f = fit_mu_c(&misfit, 0.16, tight).unwrap();
        let h = a.transpose() * a + Matrix2::new(0.0, 0.0, 0.0, 0.05f64.powi(-2));
        let rhs = Vector2::new(0.0, (0.63f64.ln() - c_t.ln()) * 0.05f64.powi(-2));
        let dz = h.lu().solve(&rhs).unwrap();
        assert!((f.mu.ln() - (mu_t.ln() + dz.x)).abs() < 1e-5);
        assert!((f.c.ln() - (c_t.ln() + dz.y)).abs() < 1e-5);
    }
}
