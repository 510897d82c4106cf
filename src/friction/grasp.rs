//! The grasp limit surface of n contacts (eq. 12), its support function, the friction
//! utilization of a wrench and the maximum-dissipation slip onset.
use std::sync::OnceLock;

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::contact::{Contact, Utilization, UtilizationMethod};
use super::wrench::{transform_wrench_to_body, wrench_map};
use crate::error::{Error, Result};

/// The grasp limit surface of n contacts (eq. 12) in frame 𝓑⁺.
#[derive(Debug, Clone)]
pub struct GraspLimitSurface {
    contacts: Vec<Contact>,
    g: Vec<Matrix3<f64>>,
    /// Built on first use: a sliding step needs only `Γᵢ` and `Gᵢ`, and the slip dynamics
    /// rebuild the surface at every integration stage.
    support: OnceLock<SupportData>,
}

/// The support function's factors.
#[derive(Debug, Clone)]
struct SupportData {
    /// `Bᵢ = Lᵢ⁻¹ Gᵢᵀ S` with the moment scaling `S = diag(1, 1, 1/ℓ)`: `h(S ỹ) = Σ ‖Bᵢ ỹ‖`.
    b_scaled: Vec<Matrix3<f64>>,
    /// `Bᵢ = Lᵢ⁻¹ Gᵢᵀ` unscaled, for gradients in physical units.
    b: Vec<Matrix3<f64>>,
    /// The moment scale ℓ (m) that makes force and moment components comparable.
    ell: f64,
}

const NEWTON_MAX_ITER: usize = 60;
const CERT_TOL: f64 = 1e-9;

impl GraspLimitSurface {
    /// The GLS of the given contacts; at least one contact, finite positions.
    pub fn new(contacts: Vec<Contact>) -> Result<Self> {
        if contacts.is_empty() {
            return Err(Error::InvalidInput {
                field: "contacts".into(),
                value: "0".into(),
                limit: "at least one contact".into(),
            });
        }
        if let Some((i, c)) = contacts
            .iter()
            .enumerate()
            .find(|(_, c)| !c.r_f.iter().all(|v| v.is_finite()))
        {
            crate::error::check::finite_all(&format!("contacts[{i}].r_f"), c.r_f.as_slice())?;
        }
        let g: Vec<_> = contacts.iter().map(|c| wrench_map(&c.r_f)).collect();
        Ok(Self {
            contacts,
            g,
            support: OnceLock::new(),
        })
    }

    fn support_data(&self) -> &SupportData {
        self.support.get_or_init(|| {
            let b: Vec<_> = self
                .contacts
                .iter()
                .zip(&self.g)
                .map(|(c, g)| c.ls.l_inv() * g.transpose())
                .collect();
            let first = self.contacts[0].ls.a_inv();
            let ell = (first[(2, 2)] / (0.5 * (first[(0, 0)] + first[(1, 1)]))).sqrt();
            let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / ell));
            let b_scaled = b.iter().map(|b| b * s).collect();
            SupportData { b_scaled, b, ell }
        })
    }

    /// The contacts.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Support function `h(y) = max_{f ∈ GLS} yᵀf = Σᵢ √(yᵀ Gᵢ Aᵢ⁻¹ Gᵢᵀ y)`.
    pub fn support(&self, y: &Vector3<f64>) -> f64 {
        self.support_data().b.iter().map(|b| (b * y).norm()).sum()
    }

    /// The friction wrench on the object (frame 𝓑⁺) while the hand slides with twist ν
    /// relative to the object, `ν` taken at the object CM: `Σᵢ Gᵢ Γᵢ(Gᵢᵀ ν) = ∇h(ν)`
    /// (eq. 10, 14, 17 with all fingers on one rigid hand).
    pub fn sliding_wrench(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        self.contacts
            .iter()
            .zip(&self.g)
            .map(|(c, g)| transform_wrench_to_body(&c.r_f, &c.ls.gamma(&(g.transpose() * nu))))
            .sum()
    }

    /// Friction utilization of `w` (frame 𝓑⁺) by the dual Newton method, falling back to the
    /// clarabel SOCP if Newton cannot certify its answer. Errors only if both fail.
    pub fn utilization(&self, w: &Vector3<f64>) -> Result<Utilization> {
        self.utilization_with(w, UtilizationMethod::DualNewton)
            .or_else(|_| self.utilization_with(w, UtilizationMethod::Socp))
    }

    /// Friction utilization of `w` by the chosen method, with no fallback.
    pub fn utilization_with(
        &self,
        w: &Vector3<f64>,
        method: UtilizationMethod,
    ) -> Result<Utilization> {
        crate::error::check::finite_all("wrench", w.as_slice())?;
        if w.norm() == 0.0 {
            return Ok(Utilization {
                s: 0.0,
                forces: vec![Vector3::zeros(); self.contacts.len()],
                gradient: Vector3::zeros(),
                method,
            });
        }
        match method {
            UtilizationMethod::DualNewton => self.utilization_dual_newton(w),
            UtilizationMethod::Socp => super::socp::utilization_socp(&self.contacts, w),
        }
    }

    fn scale(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / self.support_data().ell))
    }

    /// `min h(y) s.t. wᵀy = 1`; then `s = 1/h(y*)` and `fᵢ = s Γᵢ(Gᵢᵀ y*)`.
    fn utilization_dual_newton(&self, w: &Vector3<f64>) -> Result<Utilization> {
        let fail = |status: String| Error::SolverFailed {
            solver: "dual Newton (friction utilization)",
            status,
        };
        let SupportData { b_scaled, ell, .. } = self.support_data();
        // Scaled wrench w̃ = S w pairs with ỹ = S⁻¹ y: wᵀy = w̃ᵀỹ.
        let w_s = Vector3::new(w.x, w.y, w.z / ell);
        let w_norm = w_s.norm();
        let u = w_s / w_norm;
        let (n1, n2) = orthonormal_complement(&u);
        let y_of = |z: &Vector2<f64>| u + n1 * z.x + n2 * z.y;
        let h_of = |y: &Vector3<f64>| -> f64 { b_scaled.iter().map(|b| (b * y).norm()).sum() };
        let z = minimize_on_plane(b_scaled, &u, &n1, &n2)
            .ok_or_else(|| fail(format!("no convergence in {NEWTON_MAX_ITER} iterations")))?;
        let y_s = y_of(&z);
        let h = h_of(&y_s);
        // y = S ỹ / |w̃| satisfies wᵀy = 1 and h(y) = h(ỹ)/|w̃|.
        let s = w_norm / h;
        let y = self.scale() * y_s;
        let forces: Vec<Vector3<f64>> = self
            .contacts
            .iter()
            .zip(&self.g)
            .map(|(c, g)| c.ls.gamma(&(g.transpose() * y)) * s)
            .collect();
        let rebuilt: Vector3<f64> = self
            .contacts
            .iter()
            .zip(&forces)
            .map(|(c, f)| transform_wrench_to_body(&c.r_f, f))
            .sum();
        // Compare in the scaled units, where force and moment residuals weigh alike.
        let scale = w_norm;
        let residual_scaled =
            Vector3::new(rebuilt.x - w.x, rebuilt.y - w.y, (rebuilt.z - w.z) / ell);
        let certified = residual_scaled.norm() <= CERT_TOL * scale; // false for NaN too
        if !certified {
            return Err(fail(format!(
                "primal certificate residual {:.3e} (relative) above {CERT_TOL:e}",
                residual_scaled.norm() / scale
            )));
        }
        Ok(Utilization {
            s,
            forces,
            gradient: y * (s / w_norm),
            method: UtilizationMethod::DualNewton,
        })
    }

    /// Hessian of the support function at ν ≠ 0: `Σ Bᵢᵀ (I − b̂b̂ᵀ) Bᵢ / ‖bᵢ‖`, `bᵢ = Bᵢν`.
    fn support_hessian(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        self.support_data()
            .b
            .iter()
            .map(|b| {
                let bi = b * nu;
                let n = bi.norm();
                b.transpose() * ((Matrix3::identity() - bi * bi.transpose() / (n * n)) / n) * b
            })
            .sum()
    }

    /// [`GraspLimitSurface::slip_onset`] by the projection SOCP alone (the reference the
    /// Newton method is tested against).
    pub fn slip_onset_socp(
        &self,
        m: &Matrix3<f64>,
        w_req: &Vector3<f64>,
    ) -> Result<Option<Vector3<f64>>> {
        if self.utilization(w_req)?.s <= 1.0 {
            return Ok(None);
        }
        let m_inv = m.try_inverse().ok_or_else(|| Error::SolverFailed {
            solver: "slip onset",
            status: "singular mass matrix".into(),
        })?;
        let f = super::socp::project_socp(&self.contacts, &m_inv, w_req)?;
        Ok(Some(m_inv * (w_req - f)))
    }

    /// Slip onset by maximum dissipation. `m` is the object mass matrix `diag(m, m, I)` and
    /// `w_req` the wrench sticking would need (eq. 13: `w_req = M q̈_o,stick − g`).
    ///
    /// Returns `None` when the grasp sticks (`s(w_req) ≤ 1`). Otherwise returns the initial
    /// relative acceleration Δ (hand relative to object, twist at the CM), the unique solution
    /// of `M Δ + ∇h(Δ) = w_req`, i.e. the minimiser of `½ΔᵀMΔ + h(Δ) − w_reqᵀΔ`: the friction
    /// `∇h(Δ)` is the point of the GLS nearest to `w_req` in the `M⁻¹` metric, and the slip
    /// starts along its outward normal.
    pub fn slip_onset(
        &self,
        m: &Matrix3<f64>,
        w_req: &Vector3<f64>,
    ) -> Result<Option<Vector3<f64>>> {
        let util = self.utilization(w_req)?;
        if util.s <= 1.0 {
            return Ok(None);
        }
        let fail = |status: String| Error::SolverFailed {
            solver: "slip onset (maximum dissipation Newton)",
            status,
        };
        let m_inv = m
            .try_inverse()
            .ok_or_else(|| fail("singular mass matrix".into()))?;
        // Newton starts from the first-order solution Δ₁ = t ν*: along the surface's normal
        // at w/s (the dual optimum ν* ∝ ∇s), the length from the equation dotted with ν*
        // (Euler: ν*ᵀ∇h(ν*) = h(ν*), and wᵀν* = s h(ν*)). Its direction is right to an angle
        // O(s − 1), so it is also the answer where s − 1 is at the rounding level and the
        // equation cannot be resolved (the start m⁻¹(w − w/s) and the SOCP's projection
        // then gave a slip of round-off size in an arbitrary direction).
        let nu = util.gradient;
        let first = nu * ((util.s - 1.0) * self.support(&nu) / nu.dot(&(m * nu)));
        if let Some(d) = self.onset_newton(m, &m_inv, w_req, first) {
            return Ok(Some(d));
        }
        // Newton stalled: the projection SOCP is the reference (slower, always convex); its
        // answer is polished by Newton when possible.
        let f = super::socp::project_socp(&self.contacts, &m_inv, w_req)?;
        let d = m_inv * (w_req - f);
        if d.norm() == 0.0 {
            return Err(fail(
                "projection returned zero slip for an outside wrench".into(),
            ));
        }
        if let Some(d) = self.onset_newton(m, &m_inv, w_req, d) {
            return Ok(Some(d));
        }
        // neither converged: the one that better satisfies M Δ + ∇h(Δ) = w_req
        let residual = |d: &Vector3<f64>| (m * d + self.sliding_wrench(d) - w_req).norm();
        Ok(Some(if residual(&first) <= residual(&d) {
            first
        } else {
            d
        }))
    }

    /// Newton with backtracking on `½ΔᵀMΔ + h(Δ) − wᵀΔ` from `d`; `None` unless stationary
    /// to 1e-8 relative.
    fn onset_newton(
        &self,
        m: &Matrix3<f64>,
        m_inv: &Matrix3<f64>,
        w_req: &Vector3<f64>,
        mut d: Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let objective = |d: &Vector3<f64>| 0.5 * d.dot(&(m * d)) + self.support(d) - w_req.dot(d);
        let scale = w_req.norm();
        for _ in 0..NEWTON_MAX_ITER {
            let grad = m * d + self.sliding_wrench(&d) - w_req;
            if grad.norm() <= 1e-13 * scale {
                return Some(d);
            }
            let hess = m + self.support_hessian(&d);
            let step = hess
                .cholesky()
                .map(|c| -c.solve(&grad))
                .unwrap_or(-m_inv * grad);
            let f0 = objective(&d);
            let slope = grad.dot(&step);
            // At the rounding level of the objective take the full Newton step (quadratic
            // convergence); otherwise backtrack (Armijo).
            if -slope <= 1e-12 * f0.abs() && (d + step).norm() > 0.0 {
                d += step;
                continue;
            }
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..50 {
                let trial = d + step * t;
                if trial.norm() > 0.0 && objective(&trial) <= f0 + 1e-4 * t * slope {
                    d = trial;
                    moved = true;
                    break;
                }
                t *= 0.5;
            }
            if !moved {
                break;
            }
        }
        let grad = m * d + self.sliding_wrench(&d) - w_req;
        (grad.norm() <= 1e-8 * scale).then_some(d)
    }
}

/// Newton with backtracking on `z ↦ h(u + n₁z₁ + n₂z₂)`, `h(ỹ) = Σ ‖Bᵢỹ‖` over the `b_scaled`
/// factors: the dual `min h(y) s.t. wᵀy = 1` on the plane through `u = w/|w|` spanned by its
/// orthonormal complement. `None` unless the gradient vanishes to 1e-13 of h.
fn minimize_on_plane(
    b_scaled: &[Matrix3<f64>],
    u: &Vector3<f64>,
    n1: &Vector3<f64>,
    n2: &Vector3<f64>,
) -> Option<Vector2<f64>> {
    let y_of = |z: &Vector2<f64>| u + n1 * z.x + n2 * z.y;
    let h_of = |y: &Vector3<f64>| -> f64 { b_scaled.iter().map(|b| (b * y).norm()).sum() };
    let nmat = nalgebra::Matrix3x2::from_columns(&[*n1, *n2]);
    let mut z = Vector2::zeros();
    for _ in 0..NEWTON_MAX_ITER {
        let y = y_of(&z);
        let mut grad = Vector3::zeros();
        let mut hess = Matrix3::zeros();
        let mut h = 0.0;
        for b in b_scaled {
            let bi = b * y;
            let n = bi.norm();
            h += n;
            grad += b.transpose() * bi / n;
            let p = (Matrix3::identity() - bi * bi.transpose() / (n * n)) / n;
            hess += b.transpose() * p * b;
        }
        let g = nmat.transpose() * grad;
        let hz: Matrix2<f64> = nmat.transpose() * hess * nmat;
        if g.norm() <= 1e-13 * h {
            return Some(z);
        }
        let step = match hz.cholesky() {
            Some(ch) => -ch.solve(&g),
            None => -g,
        };
        let slope = g.dot(&step);
        // Near the optimum the predicted decrease drops below the rounding of h: take the
        // full Newton step there (quadratic convergence), else backtrack (Armijo).
        if -slope <= 1e-12 * h {
            z += step;
            continue;
        }
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial = z + step * t;
            if h_of(&y_of(&trial)) <= h + 1e-4 * t * slope {
                z = trial;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}

/// Two unit vectors completing `u` to an orthonormal basis.
fn orthonormal_complement(u: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let pick = if u.x.abs() < 0.6 {
        Vector3::x()
    } else if u.y.abs() < 0.6 {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let n1 = (pick - u * u.dot(&pick)).normalize();
    (n1, u.cross(&n1))
}
