//! The sliding-regrasp motion planner (paper §VII, §IX-A).
//!
//! A plan is stick → slide → stick (§VII-A). The 15 design variables of §VII-B
//! ([`DesignVars`]) fix it: phases 1 and 3 are cubic object motions ([`Cubic`]) with the grasp
//! stuck at `r_init` and `r_goal`; phase 2 is the cubic relative motion from `r_init` to
//! `r_goal` with zero relative velocity at both ends, the hand motion following from the
//! inverse sliding dynamics ([`SlideProfile`]). The paper's equality constraints
//! `r_fᴮ(T₁) = r_init`, `r_fᴮ(T₁+T₂) = r_goal` hold by construction, so planning is an
//! inequality-constrained optimisation, solved by the SQP of [`sqp`] (the paper used fmincon's
//! SQP) coarse to fine ([`CoarseSearch`]: the starts on a coarsely sampled copy of the problem,
//! the best end point refined on the full one), with constraints sampled in time on both sides
//! of the acceleration jumps:
//!
//! * friction utilization `s(M q̈_o − g) ≤ 1 − margin` in both sticking phases (§V-B);
//! * joint positions, speeds and accelerations within Table I (with a small back-off so the
//!   densely resampled trajectory keeps the true limits), and the wrist within reach;
//! * `γ ≤ γ_max` (eq. 38), checked on `r_init` and `r_goal` (the slide is a straight segment in
//!   the grasp plane, so γ peaks at an end).
//!
//! The paper states no objective. Ours ([`Objective`]): `time` minimises `T_total` plus a small
//! joint-effort term `w Σ (q̈ᵢ/q̈ᵢ,max)² Δt`; `robust` minimises the slide time `T₂` (plus
//! `(T₁ + T₃)/500` and the effort term): the relative displacement a friction error δμ
//! causes grows like `δμ (Σf_N/m) T₂² / 2`, so a shorter, harder slide (Theorem 1's
//! `a_f ≫ a_o`) is less sensitive.
//!
//! Every returned plan passes an independent forward check: the stick/slip integrator of
//! [`crate::dynamics`] drives the object with the planned *hand* motion.

mod aggregate;
mod cubic;
mod forward;
mod guess;
mod nearest;
mod plan;
mod planner;
mod problem;
mod qp;
mod request;
mod slide;
pub mod sqp;
mod trajectory;

pub use cubic::Cubic;
pub use forward::{Excursion, excursion};
pub use nearest::{NearestGoal, nearest_feasible_goal, no_plan};
pub use plan::{ForwardCheck, Plan, PlanSample, Sensitivity, WarmStart};
pub use planner::{max_feasible_mu, plan, plan_warm};
pub use request::{CoarseSearch, Objective, PlanRequest, PlannerOptions, RATE_RANGE};
pub use slide::{SlideNodes, SlideProfile};
pub use trajectory::{DesignVars, Phase, Trajectory, TrajectoryPoint};
