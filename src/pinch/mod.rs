//! The two-fingered pinch grasp (paper §VIII and Appendix B).
//!
//! Finger 1 (top) presses with uniform pressure `p₁` (eq. 28); finger 2 (bottom) carries the
//! weight with the linearly varying pressure `p₂ = C₂ + k y'` (eq. 29), where `y'` points from
//! the object CM to the pad centre at distance γ. Force and moment balance (eq. 33-34) give
//! `C₂` (eq. 35), `k` (eq. 36) and `f_N2 = −(f_g + L_S S / L)` (eq. 37), with
//! `f_N1 = L_S S / L` (eq. 27) and `f_g = −m g cos α`. The grasp holds while `p₂ ≥ 0` on the
//! whole pad, i.e. `γ ≤ γ_max = (a/4)(1 + L_S S / (f_g L))` (eq. 38).
//!
//! Sign convention (the paper's): forces along +z′; the spring load S < 0 presses finger 1 down,
//! so `f_N1 < 0`, `f_N2 > 0`, `f_g < 0`. Friction scales with the magnitudes `|f_N1|`, `f_N2`.
//!
//! [`numeric`] integrates the pad friction over the patch for every centre of rotation
//! (eq. 39-43); [`approx`] is the sheared-ellipsoid approximation `A(γ)` (eq. 44-52);
//! [`section`] cuts either through the planes of two wrench components (Fig. 22).

pub mod approx;
pub mod numeric;
mod params;
pub mod section;

pub use approx::{PinchGrasp, kappa, limit_surface, limit_surface_local};
pub use numeric::{Cor, cor_sweep, numeric_limit_surface, numeric_sliding_wrench};
pub use params::{Finger, MU_RANGE, PinchParams};
