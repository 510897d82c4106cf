//! Theorem 1 (§III-D, App. A): convergence of iterated 1-DOF regrasps under a friction
//! uncertainty `μ ∈ [μ₀(1−ε), μ₀(1+ε)]`, `0 < ε < 2/3`, with `a_o = μ₀ f_N`.
use crate::error::{Error, Result, check};

fn check_eps(eps: f64) -> Result<f64> {
    check::positive("epsilon", eps)?;
    if eps >= 2.0 / 3.0 {
        return Err(Error::InvalidInput {
            field: "epsilon".into(),
            value: check::show(eps, None),
            limit: "< 2/3 (Theorem 1)".into(),
        });
    }
    Ok(eps)
}

/// The admissible sticking acceleration: `max(0, a_o(2ε−1)) < a < a_o(1−ε)`.
pub fn a_range(eps: f64, a_o: f64) -> Result<(f64, f64)> {
    check_eps(eps)?;
    check::positive("a-o", a_o)?;
    Ok(((a_o * (2.0 * eps - 1.0)).max(0.0), a_o * (1.0 - eps)))
}

fn check_a(eps: f64, a_o: f64, a: f64) -> Result<()> {
    let (lo, hi) = a_range(eps, a_o)?;
    check::finite("a", a)?;
    if !(a > lo && a < hi) {
        return Err(Error::InvalidInput {
            field: "a".into(),
            value: check::show(a, None),
            limit: format!("in ({lo}, {hi}) for epsilon = {eps} (Theorem 1)"),
        });
    }
    Ok(())
}

/// The fastest guaranteed rate, `ρ_min = a_o ε / (a + a_o(1−ε))`.
pub fn rho_min(eps: f64, a_o: f64, a: f64) -> Result<f64> {
    check_a(eps, a_o, a)?;
    Ok(a_o * eps / (a + a_o * (1.0 - eps)))
}

/// The smallest `a_f` that guarantees the rate ρ:
/// `a_f ≥ a_o[a_o(1−ε) + a(ε/ρ + 1)] / (a − a_o[ε(1 + 1/ρ) − 1])`.
pub fn a_f_min(eps: f64, a_o: f64, a: f64, rho: f64) -> Result<f64> {
    let rmin = rho_min(eps, a_o, a)?;
    check::finite("rho", rho)?;
    if !(rho > rmin && rho < 1.0) {
        return Err(Error::InvalidInput {
            field: "rho".into(),
            value: check::show(rho, None),
            limit: format!("in (rho_min = {rmin}, 1)"),
        });
    }
    Ok(a_o * (a_o * (1.0 - eps) + a * (eps / rho + 1.0))
        / (a - a_o * (eps * (1.0 + 1.0 / rho) - 1.0)))
}

/// The rate ρ that a given `a_f` guarantees (the inverse of [`a_f_min`]):
/// `ρ = a_o ε (a + a_f) / (a_f(a + a_o(1−ε)) − a_o(a_o(1−ε) + a))`; `None` if `a_f` is too
/// small to guarantee any ρ < 1.
pub fn rho_guaranteed(eps: f64, a_o: f64, a: f64, a_f: f64) -> Result<Option<f64>> {
    check_a(eps, a_o, a)?;
    check::greater_than("a-f", a_f, "a-o", a_o)?;
    let den = a_f * (a + a_o * (1.0 - eps)) - a_o * (a_o * (1.0 - eps) + a);
    let rho = a_o * eps * (a + a_f) / den;
    Ok((den > 0.0 && rho < 1.0).then_some(rho))
}
