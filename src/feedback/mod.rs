//! Feedback during the slide (the paper's open problem 5, §X): the plate's pose in the hand
//! measured while it moves, a force-controlled top finger, and a controller that corrects
//! the hand's acceleration and the normal force so that the slide lands where it was planned
//! although the world's μ is not the plan's.
//!
//! * [`VisionSensor`]: the relative pose at `[sensing] rate_hz`, `latency_ms` late, with the
//!   scenario's vision noise (seeded).
//! * [`ForceFinger`]: `[gripper] actuation = "force"`, the commanded force through a
//!   first-order lag of `force_bandwidth_hz`, within `force_min_n..force_max_n`.
//! * [`RelativeMotionFilter`]: a Kalman filter on the deviation from the planned relative
//!   motion and the friction ratio ρ = μ_true/μ_plan ([`filter`](self) docs give the model).
//! * [`SlideController`]: the correction laws; [`FeedbackSummary`] is what it reports.
//! * [`ModelWorld`]: the planner's own sliding dynamics stepped under a corrected hand
//!   motion, a plant for testing the controller apart from MuJoCo.
//!
//! The execution in MuJoCo ([`crate::simulation::execute_with_feedback`]) owns the
//! controller's state; nothing here is global.

mod controller;
mod filter;
mod model_world;
mod options;
mod reference;
mod sensing;

pub use controller::{
    ACCEL_NOISE, Command, FeedbackSample, FeedbackSummary, HOLD_MARGIN, SlideController,
};
pub use filter::{Estimate, FilterNoise, RelativeMotionFilter, StepInput};
pub use model_world::{ModelRun, ModelWorld, run_model_world};
pub use options::{
    Actuation, ActuationKind, FeedbackMode, FeedbackOptions, LATENCY_RANGE, SENSING_RATE_RANGE,
    Sensing, default_reserve,
};
pub use reference::{ReferencePoint, SlideReference};
pub use sensing::{ForceFinger, Measurement, VisionSensor, world_relative};
