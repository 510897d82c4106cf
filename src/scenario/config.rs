//! The scenario file (TOML). Every section and key is optional except `[grasp]`; the defaults
//! are Table I/II. Unknown keys and out-of-range values are errors that name the key.
//!
//! ```toml
//! seed = 1
//! [grasp]            # finger relative to the plate, body frame: [x_m, y_m, theta_deg]
//! initial = [-0.011, -0.022, 164.0]
//! goal = [0.0, 0.0, 180.0]
//! [friction]
//! mu_plan = 0.16     # the planner's first μ (Table II)
//! mu_true = 0.15     # the simulated world's μ
//! [loop]
//! max_iterations = 3
//! tolerance_mm = 1.0
//! tolerance_deg = 1.0
//! estimator = "slip" # or "none" (the paper's loop)
//! [noise]
//! vision_mm = 0.0    # σ of the grasp measurement (mm; the angle gets σ/10 in degrees)
//! [planner]
//! objective = "time" # or "robust"
//! margin = 0.1
//! rate = 500.0       # 500 Hz / k: every plan sample is a control tick (T1 falls on one)
//! [simulation]
//! pad_model = "soft-sphere"  # or "patch" (7 points per pad)
//! timestep = 0.001
//! kp = 2500.0
//! kd = 100.0
//! settle = 0.3
//! hold = 0.3
//! [object]
//! m = 0.049
//! inertia = 2.78e-4
//! alpha_deg = 0.0    # tilt of the motion plane
//! [gripper]
//! l = 0.17
//! l_s = 0.05
//! s = -7.0
//! a = 0.0254
//! c = 0.63
//! ```
use nalgebra::Vector3;
use serde::Deserialize;

use crate::arm::ArmConfig;
use crate::error::{Error, Result, check};
use crate::pinch::PinchParams;
use crate::planning::{Objective, PlanRequest, PlannerOptions};
use crate::simulation::{ExecutionOptions, PadModel};

/// How μ is updated between iterations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// The paper's loop: μ_plan every time.
    None,
    /// Fit μ to the observed slip (the forward model driven by the executed hand motion).
    Slip,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspSection {
    initial: [f64; 3],
    goal: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct FrictionSection {
    mu_plan: f64,
    mu_true: f64,
}

impl Default for FrictionSection {
    fn default() -> Self {
        Self {
            mu_plan: 0.16,
            mu_true: 0.16,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct LoopSection {
    max_iterations: usize,
    tolerance_mm: f64,
    tolerance_deg: f64,
    estimator: Estimator,
}

impl Default for LoopSection {
    fn default() -> Self {
        Self {
            max_iterations: 3,
            tolerance_mm: 1.0,
            tolerance_deg: 1.0,
            estimator: Estimator::Slip,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct NoiseSection {
    vision_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct PlannerSection {
    objective: Objective,
    margin: f64,
    rate: f64,
}

impl Default for PlannerSection {
    fn default() -> Self {
        Self {
            objective: Objective::Time,
            margin: 0.1,
            rate: 500.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SimulationSection {
    pad_model: PadModel,
    timestep: f64,
    kp: f64,
    kd: f64,
    settle: f64,
    hold: f64,
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            pad_model: PadModel::SoftSphere,
            timestep: 0.001,
            kp: 2500.0,
            kd: 100.0,
            settle: 0.3,
            hold: 0.3,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ObjectSection {
    m: f64,
    inertia: f64,
    alpha_deg: f64,
}

impl Default for ObjectSection {
    fn default() -> Self {
        let p = PinchParams::default();
        Self {
            m: p.m,
            inertia: p.inertia,
            alpha_deg: p.alpha.to_degrees(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct GripperSection {
    l: f64,
    l_s: f64,
    s: f64,
    a: f64,
    c: f64,
}

impl Default for GripperSection {
    fn default() -> Self {
        let p = PinchParams::default();
        Self {
            l: p.l,
            l_s: p.l_s,
            s: p.s,
            a: p.a,
            c: p.c,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct BatchSection {
    trials: usize,
    spread_mm: f64,
    spread_deg: f64,
}

impl Default for BatchSection {
    fn default() -> Self {
        Self {
            trials: 10,
            spread_mm: 3.0,
            spread_deg: 3.0,
        }
    }
}

/// Repeatability batches (§IX-C): `[batch] trials = 10, spread_mm = 3, spread_deg = 3`; each
/// trial starts from the initial grasp moved uniformly within ± the spreads (seeded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchSettings {
    /// Number of trials.
    pub trials: usize,
    /// Half-width of the initial-position spread (mm).
    pub spread_mm: f64,
    /// Half-width of the initial-angle spread (deg).
    pub spread_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    name: Option<String>,
    #[serde(default = "default_seed")]
    seed: u64,
    grasp: GraspSection,
    #[serde(default)]
    friction: FrictionSection,
    #[serde(default, rename = "loop")]
    loop_: LoopSection,
    #[serde(default)]
    noise: NoiseSection,
    #[serde(default)]
    planner: PlannerSection,
    #[serde(default)]
    simulation: SimulationSection,
    #[serde(default)]
    object: ObjectSection,
    #[serde(default)]
    gripper: GripperSection,
    #[serde(default)]
    arm: ArmConfig,
    #[serde(default)]
    batch: BatchSection,
}

fn default_seed() -> u64 {
    1
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Its name (the file stem unless `name` is given).
    pub name: String,
    /// Seed of the vision noise.
    pub seed: u64,
    /// Initial grasp (m, m, rad).
    pub initial: Vector3<f64>,
    /// Goal grasp (m, m, rad).
    pub goal: Vector3<f64>,
    /// The planner's first μ.
    pub mu_plan: f64,
    /// The world's μ.
    pub mu_true: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Success tolerance (mm).
    pub tolerance_mm: f64,
    /// Success tolerance (deg).
    pub tolerance_deg: f64,
    /// μ update rule.
    pub estimator: Estimator,
    /// Vision noise σ (mm).
    pub vision_mm: f64,
    /// Planner objective.
    pub objective: Objective,
    /// Friction margin.
    pub margin: f64,
    /// Plan sampling rate (Hz): the 500 Hz control rate divided by a whole number, so that
    /// T₁, which the planner puts on a sample, falls on a control tick.
    pub rate: f64,
    /// Simulation step (s).
    pub timestep: f64,
    /// Pad contact model of the simulated world.
    pub pad_model: PadModel,
    /// Tracking gains.
    pub gains: [f64; 2],
    /// Settle and hold times (s).
    pub settle_hold: [f64; 2],
    /// Plate and gripper (μ = mu_plan).
    pub pinch: PinchParams,
    /// The arm.
    pub arm: ArmConfig,
    /// Repeatability settings (used by `batch`).
    pub batch: BatchSettings,
}

fn key_err(key: &str, value: f64, limit: &str) -> Error {
    Error::InvalidInput {
        field: key.into(),
        value: check::show(value, None),
        limit: limit.into(),
    }
}

impl Scenario {
    /// The planning request of one loop iteration: from grasp `r_init` to the goal, at `mu`,
    /// with the scenario's arm, object and planner settings.
    pub fn plan_request(&self, r_init: Vector3<f64>, mu: f64) -> PlanRequest {
        PlanRequest {
            r_init,
            r_goal: self.goal,
            params: PinchParams { mu, ..self.pinch },
            arm: self.arm.clone(),
            options: PlannerOptions {
                objective: self.objective,
                margin: self.margin,
                rate: self.rate,
                ..PlannerOptions::default()
            },
        }
    }

    /// Parses and validates TOML text; `name` is used unless the file names itself.
    pub fn from_toml(text: &str, name: &str) -> Result<Self> {
        let f: File = toml::from_str(text).map_err(|e| Error::InvalidInput {
            field: "scenario".into(),
            // toml's report quotes the offending line (so the key); keep it on one line
            value: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
            limit: "valid TOML for the schema in the README".into(),
        })?;
        for (i, v) in f.grasp.initial.iter().chain(&f.grasp.goal).enumerate() {
            check::finite(if i < 3 { "grasp.initial" } else { "grasp.goal" }, *v)?;
        }
        let (lo, hi) = crate::pinch::MU_RANGE;
        check::within("friction.mu_plan", f.friction.mu_plan, lo, hi)?;
        check::within("friction.mu_true", f.friction.mu_true, lo, hi)?;
        if f.loop_.max_iterations == 0 {
            return Err(key_err("loop.max_iterations", 0.0, ">= 1"));
        }
        check::positive("loop.tolerance_mm", f.loop_.tolerance_mm)?;
        check::positive("loop.tolerance_deg", f.loop_.tolerance_deg)?;
        check::non_negative("noise.vision_mm", f.noise.vision_mm)?;
        check::non_negative("planner.margin", f.planner.margin)?;
        if f.planner.margin >= 1.0 {
            return Err(key_err("planner.margin", f.planner.margin, "< 1"));
        }
        check::positive("planner.rate", f.planner.rate)?;
        // the plan's T₁ falls on one of its samples (`align_slide_start`), and that sample
        // must be a control tick
        let control = ExecutionOptions::default().control_rate;
        let per_sample = control / f.planner.rate;
        if !check::is_whole(per_sample) {
            return Err(key_err(
                "planner.rate",
                f.planner.rate,
                &format!(
                    "{control} Hz / k for a whole k (every plan sample a control tick, so T1 \
                     falls on one)"
                ),
            ));
        }
        let (lo, hi) = crate::simulation::TIMESTEP_RANGE;
        check::within("simulation.timestep", f.simulation.timestep, lo, hi)?;
        // the control tick (500 Hz) is a whole number of steps
        let tick = 1.0 / control;
        if !check::is_whole(tick / f.simulation.timestep) {
            return Err(key_err(
                "simulation.timestep",
                f.simulation.timestep,
                &format!("{tick} s / k for a whole k (the control tick in whole steps)"),
            ));
        }
        check::positive("simulation.kp", f.simulation.kp)?;
        check::non_negative("simulation.kd", f.simulation.kd)?;
        let rest = crate::simulation::MAX_REST;
        check::within("simulation.settle", f.simulation.settle, 0.0, rest)?;
        check::within("simulation.hold", f.simulation.hold, 0.0, rest)?;
        if f.batch.trials == 0 {
            return Err(key_err("batch.trials", 0.0, ">= 1"));
        }
        check::non_negative("batch.spread_mm", f.batch.spread_mm)?;
        check::non_negative("batch.spread_deg", f.batch.spread_deg)?;
        check::positive("object.m", f.object.m)?;
        check::positive("object.inertia", f.object.inertia)?;
        check::finite("object.alpha_deg", f.object.alpha_deg)?;
        if f.object.alpha_deg.abs() >= 90.0 {
            return Err(key_err(
                "object.alpha_deg",
                f.object.alpha_deg,
                "within (-90, 90) degrees",
            ));
        }
        check::positive("gripper.l", f.gripper.l)?;
        check::positive("gripper.l_s", f.gripper.l_s)?;
        check::positive("gripper.a", f.gripper.a)?;
        check::positive("gripper.c", f.gripper.c)?;
        check::finite("gripper.s", f.gripper.s)?;
        if f.gripper.s >= 0.0 {
            return Err(key_err(
                "gripper.s",
                f.gripper.s,
                "< 0 N (the spring presses)",
            ));
        }
        let pinch = PinchParams {
            m: f.object.m,
            inertia: f.object.inertia,
            alpha: f.object.alpha_deg.to_radians(),
            l: f.gripper.l,
            l_s: f.gripper.l_s,
            s: f.gripper.s,
            a: f.gripper.a,
            c: f.gripper.c,
            mu: f.friction.mu_plan,
            ..PinchParams::default()
        };
        pinch.validate()?;
        f.arm.validate()?;
        let pose = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2].to_radians());
        let gmax = pinch.gamma_max();
        for (key, p) in [
            ("grasp.initial", f.grasp.initial),
            ("grasp.goal", f.grasp.goal),
        ] {
            let g = p[0].hypot(p[1]);
            if g > gmax {
                return Err(Error::InvalidInput {
                    field: key.into(),
                    value: format!("{p:?} (gamma = {} m)", check::show(g, Some(4))),
                    limit: format!("gamma <= gamma_max = {gmax:.4} m (eq. 38)"),
                });
            }
        }
        Ok(Self {
            name: f.name.unwrap_or_else(|| name.to_string()),
            seed: f.seed,
            initial: pose(f.grasp.initial),
            goal: pose(f.grasp.goal),
            mu_plan: f.friction.mu_plan,
            mu_true: f.friction.mu_true,
            max_iterations: f.loop_.max_iterations,
            tolerance_mm: f.loop_.tolerance_mm,
            tolerance_deg: f.loop_.tolerance_deg,
            estimator: f.loop_.estimator,
            vision_mm: f.noise.vision_mm,
            objective: f.planner.objective,
            margin: f.planner.margin,
            rate: f.planner.rate,
            timestep: f.simulation.timestep,
            pad_model: f.simulation.pad_model,
            gains: [f.simulation.kp, f.simulation.kd],
            settle_hold: [f.simulation.settle, f.simulation.hold],
            pinch,
            arm: f.arm,
            batch: BatchSettings {
                trials: f.batch.trials,
                spread_mm: f.batch.spread_mm,
                spread_deg: f.batch.spread_deg,
            },
        })
    }
}
