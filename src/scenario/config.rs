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
//! uncertainty = 0.12 # 0-0.5: the loop keeps the plate in the pinch for μ this far below
//! first_shot = "checked"  # or "low": the first shot planned at mu_plan (1 - uncertainty)
//! [loop]
//! max_iterations = 3
//! tolerance_mm = 1.0
//! tolerance_deg = 1.0
//! estimator = "contact"  # μ and the torsion c learned; "slip" (μ only), "none" (the paper's loop)
//! c_sigma = 0.1      # 0.01-1: "contact"'s prior, c within this relative σ of the last c
//! best_effort = true # no plan to the goal: plan the nearest reachable grasp on the way
//! [noise]
//! vision_mm = 0.0    # σ of the grasp measurement (mm; the angle gets σ/10 in degrees)
//! [planner]
//! objective = "time" # or "robust"
//! margin = 0.1
//! rate = 500.0       # 500 Hz / k: every plan sample is a control tick (T1 falls on one)
//! [simulation]
//! pad_model = "sheared-sphere"  # or "soft-sphere", "patch" (7 points per pad), "pressure-patch" (docs/testbed.md)
//! timestep = 0.001
//! integrator = "rk4"  # or "implicitfast" (docs/testbed.md, "The integrator")
//! press_damping = 0.0  # N s/m on the top pad's press slide (docs/testbed.md, "The press slide")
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
//! actuation = "spring"  # or "force": the top pad's force commanded (feedback "grip")
//! force_min_n = 0.5     # the force finger's range (N) ...
//! force_max_n = 5.0
//! force_bandwidth_hz = 50.0  # ... and its first-order lag
//! [sensing]             # the plate in the hand, measured during the motion
//! rate_hz = 250.0       # 50-10000
//! latency_ms = 4.0      # 0-100; the noise is [noise] vision_mm
//! slip_sensor = false   # a pad slip sensor beside the camera (same rate and latency) ...
//! slip_noise_mm_s = 2.0 # ... its σ per velocity coordinate (mm/s; σ/10 deg/s on the angle)
//! [feedback]
//! mode = "none"         # "hand", "grip", "hand+grip" (grip needs actuation = "force")
//! bandwidth_hz = 12.0   # the corrected relative motion's natural frequency
//! reserve = 0.15        # Table I acceleration the plan leaves to the hand (0.15 in the
//!                       # hand modes, 0 otherwise)
//! [survey]              # `batch` runs a loop survey ([grasp] optional); defaults shown
//! trials = 200
//! initial_x_mm = [-12.0, 12.0]
//! initial_y_mm = [-18.0, 18.0]
//! initial_deg = [168.0, 192.0]
//! move_mm = [3.0, 20.0]   # the move's length; its direction uniform
//! move_deg = 10.0         # the turn, uniform within ±
//! mu_true_spread = 0.12   # mu_true = mu_plan (1 + u), |u| <= this
//! ```
use nalgebra::Vector3;
use serde::Deserialize;

use crate::arm::ArmConfig;
use crate::error::{Error, Result, check};
use crate::feedback::{
    Actuation, ActuationKind, FeedbackMode, FeedbackOptions, Sensing, default_reserve,
};
use crate::pinch::PinchParams;
use crate::planning::{Objective, PlanRequest, PlannerOptions};
use crate::simulation::{ExecutionOptions, Integrator, PadModel};

/// How μ is updated between iterations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// The paper's loop: μ_plan every time.
    None,
    /// Fit μ to the observed slip (the forward model driven by the executed hand motion).
    Slip,
    /// Fit μ and the pads' torsional constant c to the observed slip, and plan the next shot
    /// with both (the contact model learned from the slides, `super::learn`). The default.
    Contact,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspSection {
    initial: [f64; 3],
    goal: [f64; 3],
}

/// How a plan is kept from throwing the plate out when μ is lower than planned
/// (`[friction] first_shot`, with `uncertainty`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FirstShot {
    /// Plan at the current μ; if the model, driven by that plan's hand motion in a world at
    /// μ(1 − uncertainty), takes the plate beyond [`GUARD_GAMMA`] · γ_max, replan at
    /// μ(1 − uncertainty) (which undershoots in every world within the uncertainty).
    Checked,
    /// Plan the first shot at μ_plan(1 − uncertainty) (the paper's underestimated μ); later
    /// iterations as `checked`.
    Low,
}

/// The fraction of γ_max a plan may take the plate to in the model at μ(1 − uncertainty).
pub const GUARD_GAMMA: f64 = 0.9;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct FrictionSection {
    mu_plan: f64,
    mu_true: f64,
    uncertainty: f64,
    first_shot: FirstShot,
}

impl Default for FrictionSection {
    fn default() -> Self {
        Self {
            mu_plan: 0.16,
            mu_true: 0.16,
            uncertainty: 0.12,
            first_shot: FirstShot::Checked,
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
    c_sigma: f64,
    best_effort: bool,
}

impl Default for LoopSection {
    fn default() -> Self {
        Self {
            max_iterations: 3,
            tolerance_mm: 1.0,
            tolerance_deg: 1.0,
            estimator: Estimator::Contact,
            c_sigma: 0.1,
            best_effort: true,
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
    integrator: Integrator,
    press_damping: f64,
    kp: f64,
    kd: f64,
    settle: f64,
    hold: f64,
}

impl Default for SimulationSection {
    fn default() -> Self {
        Self {
            pad_model: PadModel::default(),
            timestep: 0.001,
            integrator: Integrator::default(),
            press_damping: crate::simulation::PRESS_DAMPING,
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
    actuation: ActuationKind,
    force_min_n: f64,
    force_max_n: f64,
    force_bandwidth_hz: f64,
}

impl Default for GripperSection {
    fn default() -> Self {
        let p = PinchParams::default();
        let a = Actuation::default();
        Self {
            l: p.l,
            l_s: p.l_s,
            s: p.s,
            a: p.a,
            c: p.c,
            actuation: a.kind,
            force_min_n: a.force_min_n,
            force_max_n: a.force_max_n,
            force_bandwidth_hz: a.force_bandwidth_hz,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SensingSection {
    rate_hz: f64,
    latency_ms: f64,
    slip_sensor: bool,
    slip_noise_mm_s: f64,
}

impl Default for SensingSection {
    fn default() -> Self {
        let s = Sensing::default();
        Self {
            rate_hz: s.rate_hz,
            latency_ms: s.latency_ms,
            slip_sensor: false,
            slip_noise_mm_s: 2.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct FeedbackSection {
    mode: FeedbackMode,
    bandwidth_hz: f64,
    reserve: Option<f64>,
}

impl Default for FeedbackSection {
    fn default() -> Self {
        Self {
            mode: FeedbackMode::None,
            bandwidth_hz: FeedbackOptions::default().bandwidth_hz,
            reserve: None,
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
#[serde(deny_unknown_fields, default)]
struct SurveySection {
    trials: usize,
    initial_x_mm: [f64; 2],
    initial_y_mm: [f64; 2],
    initial_deg: [f64; 2],
    move_mm: [f64; 2],
    move_deg: f64,
    mu_true_spread: f64,
}

impl Default for SurveySection {
    fn default() -> Self {
        Self {
            trials: 200,
            initial_x_mm: [-12.0, 12.0],
            initial_y_mm: [-18.0, 18.0],
            initial_deg: [168.0, 192.0],
            move_mm: [3.0, 20.0],
            move_deg: 10.0,
            mu_true_spread: 0.12,
        }
    }
}

/// A loop survey (`[survey]`, run by `batch`): each trial draws its initial grasp uniformly
/// from the ranges, a move of uniform length in `move_mm` in a uniform direction and a turn
/// uniform within ± `move_deg`, and `mu_true = mu_plan (1 + u)`, u uniform within ±
/// `mu_true_spread` (seeded; draws with a grasp beyond γ_max are drawn again).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveySettings {
    /// Number of trials.
    pub trials: usize,
    /// Initial x range (mm).
    pub initial_x_mm: [f64; 2],
    /// Initial y range (mm).
    pub initial_y_mm: [f64; 2],
    /// Initial angle range (deg).
    pub initial_deg: [f64; 2],
    /// Move length range (mm).
    pub move_mm: [f64; 2],
    /// Turn half-width (deg).
    pub move_deg: f64,
    /// Relative half-width of `mu_true` around `mu_plan`.
    pub mu_true_spread: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    name: Option<String>,
    #[serde(default = "default_seed")]
    seed: u64,
    #[serde(default)]
    grasp: Option<GraspSection>,
    #[serde(default)]
    survey: Option<SurveySection>,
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
    #[serde(default)]
    sensing: SensingSection,
    #[serde(default)]
    feedback: FeedbackSection,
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
    /// [`Estimator::Contact`]'s prior: the relative σ of c about the c last planned with.
    pub c_sigma: f64,
    /// The relative error of μ the loop guards against ([`FirstShot`]).
    pub uncertainty: f64,
    /// How the guard plans.
    pub first_shot: FirstShot,
    /// When no plan reaches the goal, plan and execute the nearest reachable grasp on the
    /// way ([`crate::planning::nearest_feasible_goal`]).
    pub best_effort: bool,
    /// The loop survey's ranges (`batch` runs a survey when present).
    pub survey: Option<SurveySettings>,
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
    /// MuJoCo's integrator of the simulated world.
    pub integrator: Integrator,
    /// Pad contact model of the simulated world.
    pub pad_model: PadModel,
    /// Viscous damping of the top pad's press slide (N·s/m).
    pub press_damping: f64,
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
    /// In-motion sensing, actuation and feedback.
    pub feedback: FeedbackOptions,
    /// What only the simulated world does differently (the study's world-side factors;
    /// none from a file).
    pub world: super::WorldErrors,
}

impl File {
    /// The file's sections, not yet validated.
    fn parse(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::InvalidInput {
            field: "scenario".into(),
            // toml's report quotes the offending line (so the key); keep it on one line
            value: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
            limit: "valid TOML for the schema in the README".into(),
        })
    }

    /// The grasp (given, or drawn by a survey).
    fn grasp(&self) -> Result<GraspSection> {
        match (&self.grasp, &self.survey) {
            (Some(g), _) => Ok(g.clone()),
            // a survey draws every trial's grasps; the scenario's own are its first draw's
            // stand-in, the middle of the ranges
            (None, Some(v)) => {
                let mid = |r: [f64; 2]| 0.5 * (r[0] + r[1]);
                let p = [
                    1e-3 * mid(v.initial_x_mm),
                    1e-3 * mid(v.initial_y_mm),
                    mid(v.initial_deg),
                ];
                Ok(GraspSection {
                    initial: p,
                    goal: p,
                })
            }
            (None, None) => Err(Error::InvalidInput {
                field: "grasp".into(),
                value: "missing".into(),
                limit: "a [grasp] section (initial, goal) unless the file has a [survey]".into(),
            }),
        }
    }

    /// The grasps finite, μ within range, the loop's, the noise's and the planner's settings.
    fn check_loop_and_planner(&self) -> Result<()> {
        let grasp = self.grasp()?;
        for (i, v) in grasp.initial.iter().chain(&grasp.goal).enumerate() {
            check::finite(if i < 3 { "grasp.initial" } else { "grasp.goal" }, *v)?;
        }
        let (lo, hi) = crate::pinch::MU_RANGE;
        check::within("friction.mu_plan", self.friction.mu_plan, lo, hi)?;
        check::within("friction.mu_true", self.friction.mu_true, lo, hi)?;
        check::within("friction.uncertainty", self.friction.uncertainty, 0.0, 0.5)?;
        if self.loop_.max_iterations == 0 {
            return Err(key_err("loop.max_iterations", 0.0, ">= 1"));
        }
        check::positive("loop.tolerance_mm", self.loop_.tolerance_mm)?;
        check::positive("loop.tolerance_deg", self.loop_.tolerance_deg)?;
        check::within("loop.c_sigma", self.loop_.c_sigma, 0.01, 1.0)?;
        check::non_negative("noise.vision_mm", self.noise.vision_mm)?;
        check::non_negative("planner.margin", self.planner.margin)?;
        if self.planner.margin >= 1.0 {
            return Err(key_err("planner.margin", self.planner.margin, "< 1"));
        }
        check::positive("planner.rate", self.planner.rate)?;
        // the plan's T₁ falls on one of its samples (`align_slide_start`), and that sample
        // must be a control tick
        let control = ExecutionOptions::default().control_rate;
        let per_sample = control / self.planner.rate;
        if !check::is_whole(per_sample) {
            return Err(key_err(
                "planner.rate",
                self.planner.rate,
                &format!(
                    "{control} Hz / k for a whole k (every plan sample a control tick, so T1 \
                     falls on one)"
                ),
            ));
        }
        Ok(())
    }

    /// The simulation's step (a whole number per control tick), gains and rests.
    fn check_simulation(&self) -> Result<()> {
        let control = ExecutionOptions::default().control_rate;
        let (lo, hi) = crate::simulation::TIMESTEP_RANGE;
        check::within("simulation.timestep", self.simulation.timestep, lo, hi)?;
        // the control tick (500 Hz) is a whole number of steps
        let tick = 1.0 / control;
        if !check::is_whole(tick / self.simulation.timestep) {
            return Err(key_err(
                "simulation.timestep",
                self.simulation.timestep,
                &format!("{tick} s / k for a whole k (the control tick in whole steps)"),
            ));
        }
        check::within(
            "simulation.press_damping",
            self.simulation.press_damping,
            0.0,
            crate::simulation::PRESS_DAMPING_MAX,
        )?;
        check::positive("simulation.kp", self.simulation.kp)?;
        check::non_negative("simulation.kd", self.simulation.kd)?;
        let rest = crate::simulation::MAX_REST;
        check::within("simulation.settle", self.simulation.settle, 0.0, rest)?;
        check::within("simulation.hold", self.simulation.hold, 0.0, rest)?;
        Ok(())
    }

    /// The survey's trials and ranges.
    fn check_survey(&self) -> Result<()> {
        let Some(v) = &self.survey else {
            return Ok(());
        };
        if v.trials == 0 {
            return Err(key_err("survey.trials", 0.0, ">= 1"));
        }
        for (key, r) in [
            ("survey.initial_x_mm", v.initial_x_mm),
            ("survey.initial_y_mm", v.initial_y_mm),
            ("survey.initial_deg", v.initial_deg),
            ("survey.move_mm", v.move_mm),
        ] {
            check::finite(key, r[0])?;
            check::finite(key, r[1])?;
            if r[1] < r[0] {
                return Err(key_err(
                    key,
                    r[1],
                    &format!("[lo, hi] with hi >= lo = {}", r[0]),
                ));
            }
        }
        check::within("survey.initial_deg", v.initial_deg[0], -360.0, 360.0)?;
        check::within("survey.initial_deg", v.initial_deg[1], -360.0, 360.0)?;
        check::within("survey.move_mm", v.move_mm[0], 0.0, 100.0)?;
        check::within("survey.move_mm", v.move_mm[1], 0.0, 100.0)?;
        check::within("survey.move_deg", v.move_deg, 0.0, 180.0)?;
        check::within("survey.mu_true_spread", v.mu_true_spread, 0.0, 0.9)?;
        Ok(())
    }

    /// The batch's trials and spreads.
    fn check_batch(&self) -> Result<()> {
        if self.batch.trials == 0 {
            return Err(key_err("batch.trials", 0.0, ">= 1"));
        }
        check::non_negative("batch.spread_mm", self.batch.spread_mm)?;
        check::non_negative("batch.spread_deg", self.batch.spread_deg)?;
        Ok(())
    }

    /// The object's mass, inertia and tilt, the gripper's geometry and spring.
    fn check_object_and_gripper(&self) -> Result<()> {
        check::positive("object.m", self.object.m)?;
        check::positive("object.inertia", self.object.inertia)?;
        check::finite("object.alpha_deg", self.object.alpha_deg)?;
        if self.object.alpha_deg.abs() >= 90.0 {
            return Err(key_err(
                "object.alpha_deg",
                self.object.alpha_deg,
                "within (-90, 90) degrees",
            ));
        }
        check::positive("gripper.l", self.gripper.l)?;
        check::positive("gripper.l_s", self.gripper.l_s)?;
        check::positive("gripper.a", self.gripper.a)?;
        check::positive("gripper.c", self.gripper.c)?;
        check::finite("gripper.s", self.gripper.s)?;
        if self.gripper.s >= 0.0 {
            return Err(key_err(
                "gripper.s",
                self.gripper.s,
                "< 0 N (the spring presses)",
            ));
        }
        Ok(())
    }

    /// The pinch of the object and gripper sections, at μ_plan.
    fn pinch(&self) -> PinchParams {
        PinchParams {
            m: self.object.m,
            inertia: self.object.inertia,
            alpha: self.object.alpha_deg.to_radians(),
            l: self.gripper.l,
            l_s: self.gripper.l_s,
            s: self.gripper.s,
            a: self.gripper.a,
            c: self.gripper.c,
            mu: self.friction.mu_plan,
            ..PinchParams::default()
        }
    }

    /// Both grasps within the pinch's reach, `gamma <= gamma_max` (eq. 38).
    fn check_grasps_within_reach(&self, pinch: &PinchParams) -> Result<()> {
        let gmax = pinch.gamma_max();
        let grasp = self.grasp()?;
        for (key, p) in [("grasp.initial", grasp.initial), ("grasp.goal", grasp.goal)] {
            let g = p[0].hypot(p[1]);
            if g > gmax {
                return Err(Error::InvalidInput {
                    field: key.into(),
                    value: format!("{p:?} (gamma = {} m)", check::show(g, Some(4))),
                    limit: format!("gamma <= gamma_max = {gmax:.4} m (eq. 38)"),
                });
            }
        }
        Ok(())
    }
}

/// A refusal of the pinch's parameters ([`PinchParams::validate`], which names its own
/// fields, e.g. `s` for the spring force) with the scenario key that sets the field
/// (`gripper.s`): the file's own checks come first, and this names what they let through.
fn pinch_key(e: Error) -> Error {
    const KEYS: [(&str, &str); 9] = [
        ("m", "object.m"),
        ("inertia", "object.inertia"),
        ("alpha", "object.alpha_deg"),
        ("l", "gripper.l"),
        ("l_s", "gripper.l_s"),
        ("s", "gripper.s"),
        ("a", "gripper.a"),
        ("c", "gripper.c"),
        ("mu", "friction.mu_plan"),
    ];
    match e {
        Error::InvalidInput {
            field,
            value,
            limit,
        } => Error::InvalidInput {
            field: KEYS
                .iter()
                .find(|(k, _)| *k == field)
                .map_or(field, |(_, key)| key.to_string()),
            value,
            limit,
        },
        e => e,
    }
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
        self.plan_request_reserving(r_init, mu, self.feedback.reserve)
    }

    /// [`Scenario::plan_request`] leaving the fraction `reserve` of Table I's joint
    /// accelerations unused (for the hand feedback's corrections).
    pub fn plan_request_reserving(
        &self,
        r_init: Vector3<f64>,
        mu: f64,
        reserve: f64,
    ) -> PlanRequest {
        let mut arm = self.arm.clone();
        for a in &mut arm.qdd_max {
            *a *= 1.0 - reserve;
        }
        PlanRequest {
            r_init,
            r_goal: self.goal,
            params: PinchParams { mu, ..self.pinch },
            arm,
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
        let f = File::parse(text)?;
        f.check_loop_and_planner()?;
        f.check_simulation()?;
        f.check_batch()?;
        f.check_survey()?;
        f.check_object_and_gripper()?;
        let pinch = f.pinch();
        pinch.validate().map_err(pinch_key)?;
        f.arm.validate()?;
        f.check_grasps_within_reach(&pinch)?;
        let pose = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2].to_radians());
        let feedback = FeedbackOptions {
            mode: f.feedback.mode,
            bandwidth_hz: f.feedback.bandwidth_hz,
            reserve: f
                .feedback
                .reserve
                .unwrap_or_else(|| default_reserve(f.feedback.mode)),
            sensing: Sensing {
                rate_hz: f.sensing.rate_hz,
                latency_ms: f.sensing.latency_ms,
                vision_mm: f.noise.vision_mm,
                slip_noise_mm_s: f.sensing.slip_sensor.then_some(f.sensing.slip_noise_mm_s),
            },
            actuation: Actuation {
                kind: f.gripper.actuation,
                force_min_n: f.gripper.force_min_n,
                force_max_n: f.gripper.force_max_n,
                force_bandwidth_hz: f.gripper.force_bandwidth_hz,
            },
        };
        feedback.validate()?;
        let grasp = f.grasp()?;
        Ok(Self {
            feedback,
            world: super::WorldErrors::default(),
            name: f.name.unwrap_or_else(|| name.to_string()),
            seed: f.seed,
            initial: pose(grasp.initial),
            goal: pose(grasp.goal),
            mu_plan: f.friction.mu_plan,
            mu_true: f.friction.mu_true,
            max_iterations: f.loop_.max_iterations,
            tolerance_mm: f.loop_.tolerance_mm,
            tolerance_deg: f.loop_.tolerance_deg,
            estimator: f.loop_.estimator,
            c_sigma: f.loop_.c_sigma,
            uncertainty: f.friction.uncertainty,
            first_shot: f.friction.first_shot,
            best_effort: f.loop_.best_effort,
            survey: f.survey.map(|v| SurveySettings {
                trials: v.trials,
                initial_x_mm: v.initial_x_mm,
                initial_y_mm: v.initial_y_mm,
                initial_deg: v.initial_deg,
                move_mm: v.move_mm,
                move_deg: v.move_deg,
                mu_true_spread: v.mu_true_spread,
            }),
            vision_mm: f.noise.vision_mm,
            objective: f.planner.objective,
            margin: f.planner.margin,
            rate: f.planner.rate,
            timestep: f.simulation.timestep,
            integrator: f.simulation.integrator,
            pad_model: f.simulation.pad_model,
            press_damping: f.simulation.press_damping,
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
