//! Sticking and sliding dynamics of a grasped laminar object (paper §VI).
//!
//! The object pose is `q_o = [x, y, θ]` (world 𝓦), the hand's contact centre is
//! `q_f = q_o + r_f` (§IV) and the grasp configuration in the body frame is
//! `r_f = T(θ) r_fᴮ` (eq. 18), differentiated in eq. 19-20 ([`relative`]).
//!
//! * Sticking (eq. 13): `M q̈_o = Σ Gᵢ fᵢ + g` with the object moving rigidly with the hand; the
//!   grasp holds while the wrench it needs, `w = M q̈_o − g`, has friction utilization ≤ 1
//!   ([`sticking`]).
//! * Sliding (eq. 14-17): the relative velocity at each contact `vᵢ = q̇_fᵢ − Gᵢᵀ q̇_o` (eq. 14)
//!   sets the friction `Γᵢ(vᵢ)` (eq. 10), so `q̈_o = M⁻¹[Σ Gᵢ Γᵢ(vᵢ) + g]` (eq. 16) and
//!   `r̈_f = q̈_f − q̈_o` (eq. 15, 17). The inverse problem solves eq. 17 and 20 for the hand
//!   acceleration that produces a desired `r̈_fᴮ` ([`sliding`]).
//! * [`integrator`] advances the object under a prescribed hand motion, deciding stick or slip
//!   from the model: slip onsets by maximum dissipation, re-sticking located inside the step.
//!
//! All fingers sit on one rigid hand (§VII), so one relative twist ν (hand relative to
//! object, taken at the object CM, world axes) gives every contact's slip: `vᵢ = Gᵢᵀ ν`.

mod hand;
pub mod integrator;
pub mod relative;
pub mod sliding;
pub mod sticking;

pub use hand::{HandState, HandTrajectory, PiecewiseConstantAccel, SampledHand};
pub use integrator::{ContactMode, IntegratorOptions, Sample, Simulation, SlipEvent, simulate};
pub use relative::{RelativeMotion, T, grasp_error, grasp_in_degrees, wrap_angle};
pub use sliding::{SlidingAccel, forward_sliding, inverse_sliding, relative_twist};
pub use sticking::{ObjectState, StickingRequirement, sticking_wrench, stuck_object};

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::error::Result;
use crate::friction::GraspLimitSurface;

/// What the dynamics need to know about a grasp.
pub trait GraspModel {
    /// `M = diag(m, m, I)` (eq. 13).
    fn mass_matrix(&self) -> Matrix3<f64>;
    /// In-plane gravity wrench `g` (eq. 13).
    fn gravity(&self) -> Vector3<f64>;
    /// The grasp limit surface in 𝓑⁺ when the hand's contact centre sits at `r_f` from the
    /// object CM (world axes) with hand orientation `theta_f`. Errors when the grasp cannot hold
    /// the object at all there (e.g. γ > γ_max).
    fn limit_surface(&self, r_f: &Vector2<f64>, theta_f: f64) -> Result<GraspLimitSurface>;
    /// The friction wrench on the object (𝓑⁺) while the hand slides with twist ν relative to
    /// it at that configuration: [`GraspLimitSurface::sliding_wrench`] of
    /// [`GraspModel::limit_surface`], which a model may compute without building the surface
    /// (the slip dynamics need it at every integration stage).
    fn sliding_wrench(
        &self,
        r_f: &Vector2<f64>,
        theta_f: f64,
        nu: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        Ok(self.limit_surface(r_f, theta_f)?.sliding_wrench(nu))
    }
}
