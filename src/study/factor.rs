//! The study's factors: each source of error the paper assumes away (§X), its range of levels,
//! and how a level changes the base scenario.
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check};
use crate::scenario::WorldErrors;
use crate::simulation::{FrictionMap, MAX_AMPLITUDE, TIMESTEP_RANGE};

/// A factor's level: a number, or a name for the categorical factors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Level {
    /// A numeric level.
    Number(f64),
    /// A categorical level.
    Name(String),
}

impl fmt::Display for Level {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Level::Number(x) => write!(f, "{x}"),
            Level::Name(s) => write!(f, "{s}"),
        }
    }
}

/// What a factor's levels may be.
#[derive(Debug, Clone, Copy)]
enum Domain {
    /// A number within `[lo, hi]`.
    Range(f64, f64),
    /// One of these names.
    Choice(&'static [&'static str]),
}

/// One factor: its name in study files, what it means, and its levels' domain.
#[derive(Debug, Clone, Copy)]
pub struct Factor {
    /// The name in `[[study.factor]] name = ...`.
    pub name: &'static str,
    /// What it changes.
    pub meaning: &'static str,
    domain: Domain,
}

/// Every factor `study` knows.
pub const FACTORS: [Factor; 14] = [
    Factor {
        name: "mu_ratio",
        meaning: "the world's mu_true over the planner's first mu_plan",
        domain: Domain::Range(0.25, 4.0),
    },
    Factor {
        name: "friction_map",
        meaning: "relative amplitude of mu varying smoothly over the plate (seeded)",
        domain: Domain::Range(0.0, MAX_AMPLITUDE),
    },
    Factor {
        name: "spring_error",
        meaning: "the world's spring force off by this fraction of the planner's",
        domain: Domain::Range(-0.5, 0.5),
    },
    Factor {
        name: "vision_mm",
        meaning: "sigma of the grasp measurement (mm; the angle sigma/10 deg)",
        domain: Domain::Range(0.0, 10.0),
    },
    Factor {
        name: "sensing_rate_hz",
        meaning: "the in-motion camera's rate (with a [feedback] mode)",
        domain: Domain::Range(50.0, 10000.0),
    },
    Factor {
        name: "sensing_latency_ms",
        meaning: "the in-motion camera's latency (with a [feedback] mode)",
        domain: Domain::Range(0.0, 100.0),
    },
    Factor {
        name: "gain_scale",
        meaning: "tracking bandwidth k: kp k^2, kd k (the damping ratio kept)",
        domain: Domain::Range(0.05, 4.0),
    },
    Factor {
        name: "control_rate_hz",
        meaning: "the tracking controller's rate (1/timestep divided by a whole number)",
        domain: Domain::Range(50.0, 1000.0),
    },
    Factor {
        name: "joint_damping_scale",
        meaning: "the simulated arm's joint damping over the testbed's",
        domain: Domain::Range(0.0, 100.0),
    },
    Factor {
        name: "pad_model",
        meaning: "the simulator's pad contact model",
        domain: Domain::Choice(&["sheared-sphere", "soft-sphere", "patch", "pressure-patch"]),
    },
    Factor {
        name: "timestep",
        meaning: "MuJoCo's time step (s; the 2 ms control tick in whole steps)",
        domain: Domain::Range(TIMESTEP_RANGE.0, TIMESTEP_RANGE.1),
    },
    Factor {
        name: "integrator",
        meaning: "MuJoCo's integrator of the simulated world",
        domain: Domain::Choice(&["rk4", "implicitfast"]),
    },
    Factor {
        name: "estimator",
        meaning: "the loop's mu update between iterations",
        domain: Domain::Choice(&["none", "slip", "contact"]),
    },
    Factor {
        name: "feedback_mode",
        meaning: "the in-motion feedback (grip modes with a force-controlled finger)",
        domain: Domain::Choice(&["none", "hand", "grip", "hand+grip"]),
    },
];

/// The factor named `name`.
pub fn factor(name: &str) -> Result<Factor> {
    FACTORS
        .iter()
        .find(|f| f.name == name)
        .copied()
        .ok_or_else(|| Error::InvalidInput {
            field: "study.factor.name".into(),
            value: format!("{name:?}"),
            limit: format!(
                "one of {}",
                FACTORS.map(|f| f.name).join(", ") // every factor, so the line names them
            ),
        })
}

/// Sets `key` (`section.name`) in a scenario's TOML table.
fn set(table: &mut toml::Table, key: &str, value: toml::Value) {
    let (section, name) = key.split_once('.').unwrap_or(("", key));
    let sec = table
        .entry(section)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = sec {
        t.insert(name.into(), value);
    }
}

/// A number at `key` of the base scenario's table, or `default`.
fn get(table: &toml::Table, key: &str, default: f64) -> f64 {
    let (section, name) = key.split_once('.').unwrap_or(("", key));
    table
        .get(section)
        .and_then(|s| s.get(name))
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .unwrap_or(default)
}

impl Factor {
    /// Checks `level` against the factor's domain.
    pub fn check(&self, level: &Level) -> Result<()> {
        let field = format!("study.factor.{} level", self.name);
        match (self.domain, level) {
            (Domain::Range(lo, hi), Level::Number(x)) => {
                check::within(&field, *x, lo, hi)?;
            }
            (Domain::Choice(names), Level::Name(s)) if names.contains(&s.as_str()) => {}
            (Domain::Range(lo, hi), Level::Name(s)) => {
                return Err(Error::InvalidInput {
                    field,
                    value: format!("{s:?}"),
                    limit: format!("a number within [{lo}, {hi}]"),
                });
            }
            (Domain::Choice(names), l) => {
                return Err(Error::InvalidInput {
                    field,
                    value: format!("{l}"),
                    limit: format!("one of {}", names.join(", ")),
                });
            }
        }
        Ok(())
    }

    /// Applies `level` (checked) to the base scenario's TOML `table` (the planner's and the
    /// loop's settings, validated when the scenario is parsed) and to the world-side errors.
    pub fn apply(
        &self,
        level: &Level,
        table: &mut toml::Table,
        world: &mut WorldErrors,
        seed: u64,
    ) {
        use toml::Value::{Float, String as Str};
        let x = match level {
            Level::Number(x) => *x,
            Level::Name(_) => f64::NAN,
        };
        let name = || match level {
            Level::Name(s) => s.clone(),
            Level::Number(x) => x.to_string(),
        };
        match self.name {
            "mu_ratio" => {
                let mu_plan = get(table, "friction.mu_plan", 0.16);
                set(table, "friction.mu_true", Float(mu_plan * x));
            }
            "friction_map" => {
                world.friction_map = (x > 0.0).then_some(FrictionMap { amplitude: x, seed });
            }
            "spring_error" => world.spring_error = x,
            "vision_mm" => set(table, "noise.vision_mm", Float(x)),
            "sensing_rate_hz" => set(table, "sensing.rate_hz", Float(x)),
            "sensing_latency_ms" => set(table, "sensing.latency_ms", Float(x)),
            "gain_scale" => {
                let (kp, kd) = (
                    get(table, "simulation.kp", 2500.0),
                    get(table, "simulation.kd", 100.0),
                );
                set(table, "simulation.kp", Float(kp * x * x));
                set(table, "simulation.kd", Float(kd * x));
            }
            "control_rate_hz" => world.control_rate = x,
            "joint_damping_scale" => world.damping_scale = x,
            "pad_model" => set(table, "simulation.pad_model", Str(name())),
            "timestep" => set(table, "simulation.timestep", Float(x)),
            "integrator" => set(table, "simulation.integrator", Str(name())),
            "estimator" => set(table, "loop.estimator", Str(name())),
            "feedback_mode" => {
                let mode = name();
                if mode.contains("grip") {
                    set(table, "gripper.actuation", Str("force".into()));
                }
                set(table, "feedback.mode", Str(mode));
            }
            _ => unreachable!("FACTORS names every factor"),
        }
    }
}
