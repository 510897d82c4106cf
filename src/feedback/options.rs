//! What the in-motion loop senses, how the top finger is actuated, and which feedback runs.
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};

/// Which corrections run during the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FeedbackMode {
    /// Open loop: the planned joint motion and the spring's force, as the paper executed.
    #[default]
    #[serde(rename = "none")]
    None,
    /// The hand's acceleration is corrected from the measured relative motion.
    #[serde(rename = "hand")]
    Hand,
    /// The top pad's normal force is modulated so that the plate feels the planned friction.
    #[serde(rename = "grip")]
    Grip,
    /// Both: the grip takes the friction error, the hand what the grip cannot.
    #[serde(rename = "hand+grip")]
    HandGrip,
}

impl FeedbackMode {
    /// The name a scenario file uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Hand => "hand",
            Self::Grip => "grip",
            Self::HandGrip => "hand+grip",
        }
    }

    /// Whether the hand motion is corrected.
    pub fn hand(self) -> bool {
        matches!(self, Self::Hand | Self::HandGrip)
    }

    /// Whether the normal force is modulated.
    pub fn grip(self) -> bool {
        matches!(self, Self::Grip | Self::HandGrip)
    }
}

/// How the top pad is pressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuationKind {
    /// Table II's spring: a constant force `(L_S/L)|S|`.
    #[default]
    Spring,
    /// A force-controlled finger: the commanded force through a first-order lag.
    Force,
}

/// The top finger's actuation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Actuation {
    /// Spring or force control.
    pub kind: ActuationKind,
    /// Smallest commandable normal force (N).
    pub force_min_n: f64,
    /// Largest commandable normal force (N).
    pub force_max_n: f64,
    /// Bandwidth of the force loop (Hz): the lag's time constant is `1/(2π f)`.
    pub force_bandwidth_hz: f64,
}

impl Default for Actuation {
    fn default() -> Self {
        Self {
            kind: ActuationKind::Spring,
            force_min_n: 0.5,
            force_max_n: 5.0,
            force_bandwidth_hz: 50.0,
        }
    }
}

/// Range of the sensing rate (Hz).
pub const SENSING_RATE_RANGE: (f64, f64) = (50.0, 10_000.0);
/// Range of the sensing latency (ms).
pub const LATENCY_RANGE: (f64, f64) = (0.0, 100.0);

/// The in-motion measurement of the plate's pose relative to the hand (vision).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sensing {
    /// Measurements per second.
    pub rate_hz: f64,
    /// Delay from the instant a pose is measured to the instant the controller has it (ms).
    pub latency_ms: f64,
    /// σ of each measured position coordinate (mm; the angle gets σ/10 in degrees).
    pub vision_mm: f64,
    /// A pad slip sensor beside the camera, if any: the relative velocity at the contact,
    /// measured with the camera's rate and latency, σ on each velocity coordinate (mm/s;
    /// the angular rate gets σ/10 in degrees per second).
    pub slip_noise_mm_s: Option<f64>,
}

impl Default for Sensing {
    fn default() -> Self {
        Self {
            rate_hz: 250.0,
            latency_ms: 4.0,
            vision_mm: 0.0,
            slip_noise_mm_s: None,
        }
    }
}

/// The feedback controller's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeedbackOptions {
    /// Which corrections run.
    pub mode: FeedbackMode,
    /// Natural frequency of the corrected relative motion's error dynamics (Hz).
    pub bandwidth_hz: f64,
    /// Fraction of Table I's joint accelerations the plan leaves unused, so that the hand
    /// correction has authority; the execution may use all of Table I.
    pub reserve: f64,
    /// The sensing.
    pub sensing: Sensing,
    /// The finger.
    pub actuation: Actuation,
}

impl Default for FeedbackOptions {
    fn default() -> Self {
        Self {
            mode: FeedbackMode::None,
            bandwidth_hz: 12.0,
            reserve: 0.0,
            sensing: Sensing::default(),
            actuation: Actuation::default(),
        }
    }
}

/// The default `reserve` for a mode: the hand modes keep 15 % of Table I's accelerations.
pub fn default_reserve(mode: FeedbackMode) -> f64 {
    if mode.hand() { 0.15 } else { 0.0 }
}

fn bad(field: &str, value: f64, limit: &str) -> Error {
    Error::InvalidInput {
        field: field.into(),
        value: check::show(value, None),
        limit: limit.into(),
    }
}

impl FeedbackOptions {
    /// Checks every field; errors name the scenario key (`prefix` is prepended to the
    /// section, e.g. `""` for a scenario file).
    pub fn validate(&self) -> Result<&Self> {
        let (lo, hi) = SENSING_RATE_RANGE;
        check::within("sensing.rate_hz", self.sensing.rate_hz, lo, hi)?;
        let (lo, hi) = LATENCY_RANGE;
        check::within("sensing.latency_ms", self.sensing.latency_ms, lo, hi)?;
        check::non_negative("noise.vision_mm", self.sensing.vision_mm)?;
        if let Some(s) = self.sensing.slip_noise_mm_s {
            check::non_negative("sensing.slip_noise_mm_s", s)?;
        }
        check::within("feedback.bandwidth_hz", self.bandwidth_hz, 0.1, 100.0)?;
        check::within("feedback.reserve", self.reserve, 0.0, 0.5)?;
        let a = &self.actuation;
        check::positive("gripper.force_min_n", a.force_min_n)?;
        check::finite("gripper.force_max_n", a.force_max_n)?;
        if a.force_min_n > a.force_max_n {
            return Err(bad(
                "gripper.force_min_n",
                a.force_min_n,
                &format!("<= gripper.force_max_n = {}", a.force_max_n),
            ));
        }
        check::within(
            "gripper.force_bandwidth_hz",
            a.force_bandwidth_hz,
            0.1,
            10_000.0,
        )?;
        if self.mode.grip() && a.kind != ActuationKind::Force {
            return Err(Error::InvalidInput {
                field: "feedback.mode".into(),
                value: self.mode.name().into(),
                limit: "a grip mode needs gripper.actuation = \"force\" (a spring cannot be \
                        modulated)"
                    .into(),
            });
        }
        Ok(self)
    }
}
