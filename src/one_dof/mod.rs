//! The 1-DOF sliding regrasp of §III: a unit-mass object on one finger with Coulomb friction,
//! maximum friction acceleration `a_o = μ f_N`, finger acceleration limit `a_f > a_o`, and the
//! sticking acceleration `0 < a < a_o`.
//!
//! * Dynamics (§III-A/B) with `d = q_o − q_f`: while slipping `d̈ = −sgn(ḋ) a_o − q̈_f`; at
//!   `ḋ = 0` the object sticks if `|q̈_f| ≤ a_o`, else `d̈ = sgn(q̈_f) a_o − q̈_f`. (The paper
//!   prints `+sgn(ḋ) a_o` for the slipping case; friction opposes the slip, and only the minus
//!   sign reproduces its own eq. 2-3.) See [`forward`] and [`inverse`].
//! * The plan (§III-C): `q̈_f = a` for T₁, `−a_f` for T₂, `a` for T₃ + T₄, from eq. 1-5
//!   ([`plan`]); for `d_goal < 0` every acceleration changes sign.
//! * Execution against a different true friction, event-exact ([`execute`]), and iterative
//!   replanning from the measured residual (§III-D, [`iterate`]).
//! * Theorem 1 ([`theorem1`]): the admissible `a`, `ρ_min`, and the `a_f` that guarantees the
//!   error shrinks at least as fast as `ρᵏ`.

mod execute;
mod plan;
pub mod theorem1;

pub use execute::{Execution, Iteration, execute, iterate};
pub use plan::{ACCEL_RANGE, OneDofPlan, OneDofProblem, forward, inverse, plan};
