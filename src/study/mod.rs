//! The error budget (§X): a base scenario and factors, each swept over its levels with N
//! seeded trials per level (randomized initial grasps as in `batch`); one row per factor and
//! level with the success rate and the final-error quartiles after each iteration.
//!
//! A study file is a scenario file with a `[study]` section:
//!
//! ```toml
//! [grasp]
//! initial = [-0.011, -0.022, 164.0]
//! goal = [0.0, 0.0, 180.0]
//! [study]
//! trials = 20              # per level (`--trials` overrides)
//! [[study.factor]]
//! name = "mu_ratio"
//! levels = [0.8, 0.9, 1.0, 1.1, 1.25]
//! ```
//!
//! Cell `i` is the i-th (factor, level) pair in file order; shard K/N runs the cells with
//! `i mod N = K − 1`. Every cell runs the same trials (the base seed: the same initial grasps
//! and noise draws at every level), so shards give the rows of the whole study.
mod factor;
mod output;
mod run;

pub use factor::{FACTORS, Factor, Level, factor};
pub use output::{Budget, StudyOutput, merge, read_output};
pub use run::{Row, run_study, stream_study};

use serde::Deserialize;

use crate::error::{Error, Result, check};
use crate::scenario::{Scenario, WorldErrors};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FactorSection {
    name: String,
    levels: Vec<Level>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudySection {
    #[serde(default = "default_trials")]
    trials: usize,
    factor: Vec<FactorSection>,
}

fn default_trials() -> usize {
    20
}

/// The trials per level a study may ask for.
pub const MAX_TRIALS: usize = 100_000;

/// One factor swept over its levels.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The factor.
    pub factor: Factor,
    /// Its levels, in file order.
    pub levels: Vec<Level>,
}

/// A parsed and validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Its name (the file stem).
    pub name: String,
    /// Trials per level.
    pub trials: usize,
    /// The factors.
    pub sweeps: Vec<Sweep>,
    /// Identifies the study (base scenario, factors, trials): shards of one study share it.
    pub fingerprint: String,
    base: toml::Table,
    base_scenario: Scenario,
}

/// One (factor, level) of a study: its index and scenario.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Position in the study's cells.
    pub index: usize,
    /// The factor's name.
    pub factor: &'static str,
    /// The level.
    pub level: Level,
    /// The base scenario at this level, with the study's trials.
    pub scenario: Scenario,
}

/// FNV-1a (64 bit) of `text`, in hex.
fn fingerprint(text: &str) -> String {
    let h = text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{h:016x}")
}

fn parse_table(text: &str) -> Result<toml::Table> {
    text.parse::<toml::Table>()
        .map_err(|e| Error::InvalidInput {
            field: "study".into(),
            value: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
            limit: "valid TOML: a scenario with a [study] section".into(),
        })
}

impl Study {
    /// Parses a study file's text; `trials` overrides `[study] trials`. Every cell's scenario
    /// is built and validated here, so a bad level fails before anything runs.
    pub fn from_toml(text: &str, name: &str, trials: Option<usize>) -> Result<Self> {
        let mut base = parse_table(text)?;
        let section = base.remove("study").ok_or_else(|| Error::InvalidInput {
            field: "study".into(),
            value: "missing".into(),
            limit: "a [study] section with [[study.factor]] entries".into(),
        })?;
        let section: StudySection =
            section
                .try_into()
                .map_err(|e: toml::de::Error| Error::InvalidInput {
                    field: "study".into(),
                    value: e.message().split_whitespace().collect::<Vec<_>>().join(" "),
                    limit: "trials = N and [[study.factor]] name = ..., levels = [...]".into(),
                })?;
        let trials = trials.unwrap_or(section.trials);
        if trials == 0 || trials > MAX_TRIALS {
            return Err(Error::InvalidInput {
                field: "study trials".into(),
                value: trials.to_string(),
                limit: format!("within [1, {MAX_TRIALS}]"),
            });
        }
        let sweeps = section
            .factor
            .iter()
            .map(|f| {
                let factor = factor::factor(&f.name)?;
                if f.levels.is_empty() {
                    return Err(Error::InvalidInput {
                        field: format!("study.factor.{} levels", f.name),
                        value: "[]".into(),
                        limit: "at least one level".into(),
                    });
                }
                f.levels.iter().try_for_each(|l| factor.check(l))?;
                Ok(Sweep {
                    factor,
                    levels: f.levels.clone(),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let base_scenario = Scenario::from_toml(&base.to_string(), name)?;
        let print = format!("{base}|{trials}|{:?}", section.factor);
        let study = Self {
            name: name.into(),
            trials,
            sweeps,
            fingerprint: fingerprint(&print),
            base,
            base_scenario,
        };
        study.cells()?;
        Ok(study)
    }

    /// The base scenario.
    pub fn base(&self) -> &Scenario {
        &self.base_scenario
    }

    /// The number of cells (factor, level pairs).
    pub fn cell_count(&self) -> usize {
        self.sweeps.iter().map(|s| s.levels.len()).sum()
    }

    /// Every cell, in order, each scenario validated.
    pub fn cells(&self) -> Result<Vec<Cell>> {
        let pairs = self
            .sweeps
            .iter()
            .flat_map(|s| s.levels.iter().map(move |l| (s.factor, l)));
        pairs
            .enumerate()
            .map(|(index, (f, level))| self.cell(index, f, level))
            .collect()
    }

    fn cell(&self, index: usize, f: Factor, level: &Level) -> Result<Cell> {
        let mut table = self.base.clone();
        let mut world = WorldErrors::default();
        f.apply(level, &mut table, &mut world, self.base_scenario.seed);
        let name = format!("{}={level}", f.name);
        let mut s = Scenario::from_toml(&table.to_string(), &name).map_err(|e| match e {
            Error::InvalidInput {
                field,
                value,
                limit,
            } => Error::InvalidInput {
                field: format!("study.factor.{} level {level}: {field}", f.name),
                value,
                limit,
            },
            e => e,
        })?;
        s.name = name;
        s.world = world;
        s.batch.trials = self.trials;
        let per_tick = 1.0 / (world.control_rate * s.timestep);
        if !check::is_whole(per_tick) {
            return Err(Error::InvalidInput {
                field: format!("study.factor.{} level", f.name),
                value: format!("{level}"),
                limit: format!(
                    "1/timestep divided by a whole number: {} Hz / k",
                    1.0 / s.timestep
                ),
            });
        }
        Ok(Cell {
            index,
            factor: f.name,
            level: level.clone(),
            scenario: s,
        })
    }
}

/// `K/N`: the K-th of N disjoint parts (1 ≤ K ≤ N).
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let bad = |limit: &str| Error::InvalidInput {
        field: "--shard".into(),
        value: text.into(),
        limit: limit.into(),
    };
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| bad("K/N with whole numbers 1 <= K <= N"))?;
    let (k, n): (usize, usize) = match (k.trim().parse(), n.trim().parse()) {
        (Ok(k), Ok(n)) => (k, n),
        _ => return Err(bad("K/N with whole numbers 1 <= K <= N")),
    };
    if n == 0 || k == 0 || k > n {
        return Err(bad(&format!("K/N with 1 <= K <= N (K = {k}, N = {n})")));
    }
    Ok((k, n))
}
