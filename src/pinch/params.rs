//! Pinch-grasp parameters (Table II) and the pressure model, eq. 21 and 27-38.
use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// Which pad of the pinch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Finger {
    /// The top finger on the spring-loaded hinge: uniform pressure (eq. 28).
    One,
    /// The bottom finger fixed to the hand: linear pressure (eq. 29).
    Two,
}

/// The object and gripper of §VIII, defaults from Table II. SI units, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PinchParams {
    /// Object mass m (kg).
    pub m: f64,
    /// Object inertia about its CM, I (kg·m²).
    pub inertia: f64,
    /// Tilt α of the motion plane from horizontal (rad).
    pub alpha: f64,
    /// Gravity g (m/s²).
    pub g: f64,
    /// Gripper arm length L (m).
    pub l: f64,
    /// Spring location L_S (m).
    pub l_s: f64,
    /// Spring load S (N), negative when pressing (Table II: −7 N).
    pub s: f64,
    /// Contact patch radius a (m).
    pub a: f64,
    /// Coulomb friction coefficient μ used by the model.
    pub mu: f64,
    /// Torsional constant c of the soft-finger ellipsoid, `s₃ = c a μ |f_N|` (eq. 44; 0.63
    /// from the paper's ref. \[25\]).
    pub c: f64,
}

impl Default for PinchParams {
    fn default() -> Self {
        Self {
            m: 0.049,
            inertia: 2.78e-4,
            alpha: 0.0,
            g: 9.8,
            l: 0.17,
            l_s: 0.05,
            s: -7.0,
            a: 0.0254,
            mu: 0.16,
            c: 0.63,
        }
    }
}

/// The friction coefficients the model accepts: wider than any pad material's. Far beyond it
/// the limit-surface matrices (entries ∝ (μ f_N)⁻², eq. 44) leave f64's range (μ = 10³⁰⁰
/// would end in a bare "not positive definite" from the SOCP).
pub const MU_RANGE: (f64, f64) = (1e-3, 10.0);

impl PinchParams {
    /// Checks every field; errors name the field and its limit.
    pub fn validate(&self) -> Result<&Self> {
        check::positive("m", self.m)?;
        check::positive("inertia", self.inertia)?;
        check::finite("alpha", self.alpha)?;
        if self.alpha.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(Error::InvalidInput {
                field: "alpha".into(),
                value: check::show(self.alpha, None),
                limit: "|alpha| < pi/2 rad (the plate must lie on the bottom finger)".into(),
            });
        }
        check::positive("g", self.g)?;
        check::positive("l", self.l)?;
        check::positive("l_s", self.l_s)?;
        check::finite("s", self.s)?;
        check::positive("a", self.a)?;
        check::within("mu", self.mu, MU_RANGE.0, MU_RANGE.1)?;
        check::positive("c", self.c)?;
        if self.s >= 0.0 {
            return Err(Error::InvalidInput {
                field: "s".into(),
                value: check::show(self.s, None),
                limit: "< 0 N (the spring presses finger 1 onto the plate)".into(),
            });
        }
        if self.f_n2() <= 0.0 {
            return Err(Error::InvalidInput {
                field: "s".into(),
                value: check::show(self.s, None),
                limit: format!(
                    "a load with f_N2 = -(f_g + L_S S/L) > 0; it gives {} N",
                    self.f_n2()
                ),
            });
        }
        Ok(self)
    }

    /// Out-of-plane gravity on the object, `f_g = −m g cos α` (§VIII-A; −0.480 N for Table II).
    pub fn f_g(&self) -> f64 {
        -self.m * self.g * self.alpha.cos()
    }

    /// In-plane gravity wrench `g = [0, −m g sin α, 0]` in 𝓑⁺ (eq. 13).
    pub fn gravity_in_plane(&self) -> Vector3<f64> {
        Vector3::new(0.0, -self.m * self.g * self.alpha.sin(), 0.0)
    }

    /// Mass matrix `M = diag(m, m, I)` (eq. 13).
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(self.m, self.m, self.inertia))
    }

    /// Normal force of finger 1, `f_N1 = (L_S / L) S` (eq. 27); negative (presses down).
    pub fn f_n1(&self) -> f64 {
        self.l_s / self.l * self.s
    }

    /// Normal force of finger 2, `f_N2 = −(f_g + L_S S / L)` (eq. 37); positive.
    pub fn f_n2(&self) -> f64 {
        -(self.f_g() + self.f_n1())
    }

    /// Magnitude of the normal force on `finger`.
    pub fn normal_force(&self, finger: Finger) -> f64 {
        match finger {
            Finger::One => self.f_n1().abs(),
            Finger::Two => self.f_n2(),
        }
    }

    /// `C₂ = −(f_g + L_S S / L) / (π a²)` (eq. 35), Pa.
    pub fn c2(&self) -> f64 {
        -(self.f_g() + self.f_n1()) / (std::f64::consts::PI * self.a * self.a)
    }

    /// `k = 4 f_g γ / (π a⁴)` (eq. 36), Pa/m.
    pub fn k(&self, gamma: f64) -> f64 {
        4.0 * self.f_g() * gamma / (std::f64::consts::PI * self.a.powi(4))
    }

    /// Pressure of finger 1 at `r` (frame 𝓕′), eq. 28 (signed as the paper: negative).
    pub fn p1(&self, r: &Vector2<f64>) -> f64 {
        if r.norm() <= self.a {
            self.f_n1() / (std::f64::consts::PI * self.a * self.a)
        } else {
            0.0
        }
    }

    /// Pressure of finger 2 at `r` (frame 𝓕′) for pad distance γ, eq. 29.
    pub fn p2(&self, gamma: f64, r: &Vector2<f64>) -> f64 {
        if r.norm() <= self.a {
            self.c2() + self.k(gamma) * r.y
        } else {
            0.0
        }
    }

    /// Pressure magnitude on `finger` at `r` (frame 𝓕′), the weight of the friction integrals.
    pub fn pressure(&self, finger: Finger, gamma: f64, r: &Vector2<f64>) -> f64 {
        match finger {
            Finger::One => self.p1(r).abs(),
            Finger::Two => self.p2(gamma, r),
        }
    }

    /// `γ_max = (a/4)(1 + L_S S / (f_g L))` (eq. 38): beyond it `p₂ < 0` at the pad edge B.
    pub fn gamma_max(&self) -> f64 {
        0.25 * self.a * (1.0 + self.l_s * self.s / (self.f_g() * self.l))
    }

    /// The spring load bound of eq. 21 at distance γ: the grasp holds iff
    /// `S ≤ (f_g L / L_S)(4γ/a − 1)`. The paper prints `S ≥ …`, which reads as a bound on the
    /// magnitudes: with its own sign convention (S < 0, f_g < 0) the inequality from
    /// `p₂(r_B) ≥ 0` is `≤`, i.e. `|S| ≥ |f_g| (L/L_S)(4γ/a − 1)`.
    pub fn spring_bound(&self, gamma: f64) -> f64 {
        self.f_g() * self.l / self.l_s * (4.0 * gamma / self.a - 1.0)
    }

    /// Errors unless `0 ≤ γ ≤ γ_max`.
    pub fn check_gamma(&self, gamma: f64) -> Result<f64> {
        gamma_within(gamma, self.gamma_max())
    }
}

/// [`PinchParams::check_gamma`] against a known `gamma_max` (a model that keeps it).
pub(crate) fn gamma_within(gamma: f64, gamma_max: f64) -> Result<f64> {
    check::non_negative("gamma", gamma)?;
    if gamma > gamma_max {
        return Err(Error::GammaBeyondMax { gamma, gamma_max });
    }
    Ok(gamma)
}
