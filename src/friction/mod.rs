//! Frictional limit surfaces (paper §V).
//!
//! A soft-finger patch contact resists any frictional wrench `f = [f_x, f_y, m_z]ᵀ`
//! (force and moment about the patch centre, frame 𝓕⁺) inside its limit surface, the ellipsoid
//!
//! ```text
//! fᵀ A f = 1                                   (6)
//! ```
//!
//! While the finger slides with relative twist `v` (finger relative to the object, eq. 14),
//! maximum dissipation puts the friction wrench where `v` is the outward normal:
//!
//! ```text
//! f_c = Γ(v) = A⁻¹ v / √(vᵀ A⁻¹ v)             (10)
//! ```
//!
//! The wrench map `G(r_f)` of eq. 11 carries a wrench from 𝓕ᵢ⁺ to the object frame 𝓑⁺, and the
//! grasp limit surface of n contacts is the boundary of the Minkowski sum of the mapped sets,
//! `GLS = ∂{Σ Gᵢ fᵢ : fᵢ ∈ LSᵢ}` (eq. 12). Its support function is
//! `h(y) = Σᵢ √(yᵀ Gᵢ Aᵢ⁻¹ Gᵢᵀ y)` and its gradient `∇h(ν) = Σᵢ Gᵢ Γᵢ(Gᵢᵀ ν)` is the friction
//! the grasp exerts while the hand slides with twist ν relative to the object.
//!
//! The *friction utilization* of a wrench `w` is its gauge with respect to the GLS,
//! `s(w) = min { s ≥ 0 : Σ Gᵢ fᵢ = w, ‖Lᵢ fᵢ‖ ≤ s }` with `Aᵢ = LᵢᵀLᵢ`: the grasp sticks iff
//! `s(w) ≤ 1`. It is computed two ways that are tested against each other:
//! [`UtilizationMethod::Socp`], the SOCP solved by clarabel (the general reference), and
//! [`UtilizationMethod::DualNewton`], Newton's method on the dual `s(w) = max_y wᵀy / h(y)`
//! (a smooth convex problem in two variables), certified by rebuilding the primal forces.

mod contact;
mod ellipsoid;
mod grasp;
mod socp;
mod wrench;

pub use contact::{Contact, Utilization, UtilizationMethod};
pub use ellipsoid::EllipsoidLs;
pub(crate) use ellipsoid::ellipsoid_gamma;
pub use grasp::GraspLimitSurface;
// for the SQP's subproblems that its own QP solver fails on (planning::qp)
pub(crate) use socp::{Accuracy, solve_conic};
pub use wrench::{transform_wrench_to_body, wrench_map};
