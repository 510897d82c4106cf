//! The MuJoCo testbed (§IX's robot, simulated): an MJCF model of the WAM 1/4/6 arm, the
//! spring-loaded pinch gripper and the plate ([`TestbedParams::mjcf`]), and the execution of
//! planned joint trajectories with computed-torque tracking at the paper's 500 Hz
//! ([`execute`]). MuJoCo is an independent world: it knows nothing of the planner's model
//! beyond the physical parameters, so planned vs simulated means something.

mod friction_map;
mod identify;
mod model;
mod reference;
mod testbed;

pub use friction_map::{FrictionMap, FrictionPattern, MAX_AMPLITUDE};
pub use identify::{
    LsProbe, ProbeOptions, SERVO_TAU_RANGE, identify_limit_surface, identify_limit_surface_with,
};
pub use model::{
    Integrator, KEYFRAME_Q, PRESS_DAMPING, PRESS_DAMPING_MAX, PRESSURE_PATCH_POINTS, PadModel,
    TIMESTEP_RANGE, TestbedParams, pressure_patch_points,
};
pub use reference::{JointReference, RefPoint};
pub use testbed::{
    ExecutionOptions, ExecutionReport, FeedbackSetup, MAX_REST, SimSample, Testbed, execute,
    execute_from, execute_with_feedback,
};
