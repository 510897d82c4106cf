//! The world-side errors of a scenario: what the simulated testbed does differently from the
//! nominal one the planner assumes (the study's spring, friction-map, damping and control-rate
//! factors). A scenario file has none of them; `study` sets them.
use super::config::Scenario;
use crate::simulation::{ExecutionOptions, FrictionMap, TestbedParams};

/// What only the simulated world does differently.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldErrors {
    /// The world's spring force relative to the planner's: `S_world = S (1 + spring_error)`.
    pub spring_error: f64,
    /// μ varying over the plate around μ_true.
    pub friction_map: Option<FrictionMap>,
    /// The simulated arm's joint damping relative to the testbed's default.
    pub damping_scale: f64,
    /// The tracking controller's rate (Hz).
    pub control_rate: f64,
}

impl Default for WorldErrors {
    fn default() -> Self {
        Self {
            spring_error: 0.0,
            friction_map: None,
            damping_scale: 1.0,
            control_rate: ExecutionOptions::default().control_rate,
        }
    }
}

impl Scenario {
    /// The simulated world: the scenario's pinch, arm, μ_true, step and pads, with its
    /// [`WorldErrors`].
    pub fn testbed_params(&self) -> TestbedParams {
        let w = self.world;
        let d = TestbedParams::default();
        TestbedParams {
            pinch: crate::pinch::PinchParams {
                s: self.pinch.s * (1.0 + w.spring_error),
                ..self.pinch
            },
            mu_true: self.mu_true,
            arm: self.arm.clone(),
            timestep: self.timestep,
            integrator: self.integrator,
            pad_model: self.pad_model,
            press_damping: self.press_damping,
            joint_damping: d.joint_damping.map(|c| c * w.damping_scale),
            friction_map: w.friction_map,
            ..d
        }
    }
}
