//! The crate's error type. Every failure a user can cause names the field, the value and
//! the limit it broke; every numerical failure names the solver and its status.

/// Errors of slidegrasp.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A user-supplied number is out of its domain.
    #[error("invalid {field} = {value}: must be {limit}")]
    InvalidInput {
        /// The parameter, as the user spells it (flag or field name).
        field: String,
        /// The offending value, printed.
        value: String,
        /// The limit it broke, in words.
        limit: String,
    },
    /// The finger contact lies farther from the CM than the pinch can hold (eq. 38).
    #[error(
        "gamma = {gamma:.6} m exceeds gamma_max = {gamma_max:.6} m (eq. 38): the bottom pad would need negative pressure and the plate falls out of the pinch"
    )]
    GammaBeyondMax {
        /// Distance from the object CM to the pad centre (m).
        gamma: f64,
        /// The largest γ the spring can hold (m).
        gamma_max: f64,
    },
    /// The planner found no motion within the limits.
    #[error(
        "no feasible plan: {binding} is violated by {} (normalized; 0 = at its limit)",
        check::show(*violation, Some(4))
    )]
    Infeasible {
        /// The constraint that binds, named with its phase, time and limit.
        binding: String,
        /// How far it is violated at the least-violating point found.
        violation: f64,
    },
    /// A plan failed its own forward check (the model, driven by the planned hand motion,
    /// does not land where the plan says).
    #[error(
        "plan fails its forward check: final grasp off by {error_mm:.3} mm / {error_deg:.3} deg (limit {limit_mm} mm / {limit_deg} deg)"
    )]
    ForwardCheckFailed {
        /// Position error (mm).
        error_mm: f64,
        /// Orientation error (deg).
        error_deg: f64,
        /// Accepted position error (mm).
        limit_mm: f64,
        /// Accepted orientation error (deg).
        limit_deg: f64,
    },
    /// A numerical solver did not reach its tolerance.
    #[error("{solver} failed: {status}")]
    SolverFailed {
        /// Which solver.
        solver: &'static str,
        /// Its status or what went wrong.
        status: String,
    },
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Input checks shared by every entry point; each returns the value when it is valid.
pub mod check {
    use super::{Error, Result};

    /// `value` for a message, to `decimals` places (all of them if `None`), or in exponent
    /// form far from 1: 1e300 printed in full is 301 digits.
    pub fn show(value: f64, decimals: Option<usize>) -> String {
        let a = value.abs();
        let exponent = a != 0.0 && a.is_finite() && !(1e-5..1e7).contains(&a);
        match (exponent, decimals) {
            (true, Some(d)) => format!("{value:.d$e}"),
            (true, None) => format!("{value:e}"),
            (false, Some(d)) => format!("{value:.d$}"),
            (false, None) => format!("{value}"),
        }
    }

    /// `values` as `[a, b, …]`, each by [`show`].
    pub fn show_all(values: &[f64], decimals: Option<usize>) -> String {
        let shown: Vec<String> = values.iter().map(|&v| show(v, decimals)).collect();
        format!("[{}]", shown.join(", "))
    }

    fn invalid(field: &str, value: f64, limit: &str) -> Error {
        Error::InvalidInput {
            field: field.to_string(),
            value: show(value, None),
            limit: limit.to_string(),
        }
    }

    /// Whether `ratio` is a whole number ≥ 1, to 10⁻⁶ (e.g. simulation steps per control
    /// tick).
    pub fn is_whole(ratio: f64) -> bool {
        ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() <= 1e-6
    }

    /// A finite number (not NaN, not ±∞).
    pub fn finite(field: &str, value: f64) -> Result<f64> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(invalid(field, value, "a finite number"))
        }
    }

    /// A finite number > 0.
    pub fn positive(field: &str, value: f64) -> Result<f64> {
        finite(field, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(invalid(field, value, "> 0"))
        }
    }

    /// A finite number ≥ 0.
    pub fn non_negative(field: &str, value: f64) -> Result<f64> {
        finite(field, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(invalid(field, value, ">= 0"))
        }
    }

    /// A finite number within `[lo, hi]`.
    pub fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
        finite(field, value)?;
        if (lo..=hi).contains(&value) {
            Ok(value)
        } else {
            Err(invalid(field, value, &format!("within [{lo}, {hi}]")))
        }
    }

    /// A finite number that is not zero.
    pub fn nonzero(field: &str, value: f64) -> Result<f64> {
        finite(field, value)?;
        if value != 0.0 {
            Ok(value)
        } else {
            Err(invalid(field, value, "nonzero"))
        }
    }

    /// A finite number strictly above `bound` (named `bound_name` in the message).
    pub fn greater_than(field: &str, value: f64, bound_name: &str, bound: f64) -> Result<f64> {
        finite(field, value)?;
        if value > bound {
            Ok(value)
        } else {
            Err(invalid(field, value, &format!("> {bound_name} = {bound}")))
        }
    }

    /// Every component finite.
    pub fn finite_all(field: &str, values: &[f64]) -> Result<()> {
        for (i, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                finite(&format!("{field}[{i}]"), v)?;
            }
        }
        Ok(())
    }
}
