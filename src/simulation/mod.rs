//! The MuJoCo testbed (§IX's robot, simulated): an MJCF model of the WAM 1/4/6 arm, the
//! spring-loaded pinch gripper and the plate ([`TestbedParams::mjcf`]), and the execution of
//! planned joint trajectories with computed-torque tracking at the paper's 500 Hz
//! ([`execute`]). MuJoCo is an independent world: it knows nothing of the planner's model
//! beyond the physical parameters, so planned vs simulated means something.

mod identify;
mod model;
mod reference;
mod testbed;

pub use identify::{LsProbe, identify_limit_surface};
pub use model::{KEYFRAME_Q, PadModel, TIMESTEP_RANGE, TestbedParams};
pub use reference::{JointReference, RefPoint};
pub use testbed::{
    ExecutionOptions, ExecutionReport, FeedbackSetup, MAX_REST, SimSample, Testbed, execute,
    execute_from, execute_with_feedback,
};
