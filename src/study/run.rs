//! Running a study's cells: each a `batch` of the study's trials ([`fold_batch`]), cells in
//! parallel; each trial's report is reduced into its cell's sample as the trial ends and
//! dropped, and each cell's row is handed on (`on_row`) as the cell ends.
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Cell, Level, Study};
use crate::error::Result;
use crate::scenario::{ScenarioReport, Spread, fold_batch};

/// One factor at one level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The cell's index in the study.
    pub cell: usize,
    /// The factor.
    pub factor: String,
    /// Its level.
    pub level: Level,
    /// Trials run.
    pub trials: usize,
    /// Fraction of the trials that ended within tolerance.
    pub success_rate: f64,
    /// After iteration k (1-based, index k − 1): the true final grasp error (mm) over all
    /// trials, a trial that stopped earlier counted with its error when it stopped.
    pub error_mm: Vec<Spread>,
    /// … and the angle error (deg).
    pub error_deg: Vec<Spread>,
    /// Iterations used (none without trials).
    pub iterations: Option<Spread>,
    /// Planning time per plan (ms; none if nothing was planned).
    pub plan_ms: Option<Spread>,
    /// Simulation time per execution (ms).
    pub sim_ms: Option<Spread>,
    /// Why the cell has no result (a trial's computation failed), if it has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
}

impl Row {
    /// The ultimate error (mm, deg medians and their quartiles): after the last iteration.
    pub fn ultimate(&self) -> Option<(Spread, Spread)> {
        Some((*self.error_mm.last()?, *self.error_deg.last()?))
    }

    /// The row without its timings, which differ from run to run: the part that a shard and
    /// the whole study give alike.
    pub fn without_timings(&self) -> Row {
        Row {
            plan_ms: None,
            sim_ms: None,
            ..self.clone()
        }
    }
}

/// The error after iteration `k` (1-based): the last iteration at or before it, or the
/// error the trial started with if it never executed (its final error then).
fn error_after(r: &ScenarioReport, k: usize) -> [f64; 2] {
    match r
        .iterations
        .get(..k.min(r.iterations.len()))
        .and_then(<[_]>::last)
    {
        Some(it) => it.error,
        None => [r.final_error_mm, r.final_error_deg],
    }
}

/// A cell's trials as they end: of each trial only the values whose quartiles its row
/// reports (8 bytes each, about 2k + 3 per trial of up to k iterations), not its report.
#[derive(Debug, Default)]
struct Sample {
    trials: usize,
    successes: usize,
    /// Per iteration k: the errors after it (mm, deg).
    error: Vec<[Vec<f64>; 2]>,
    iterations: Vec<f64>,
    plan_ms: Vec<f64>,
    sim_ms: Vec<f64>,
}

impl Sample {
    /// Adds one trial of a loop of at most `k_max` iterations.
    fn add(mut self, r: &ScenarioReport, k_max: usize) -> Self {
        self.error.resize_with(k_max, Default::default);
        for (k, e) in self.error.iter_mut().enumerate() {
            let [mm, deg] = error_after(r, k + 1);
            e[0].push(mm);
            e[1].push(deg);
        }
        self.trials += 1;
        self.successes += usize::from(r.success);
        self.iterations.push(r.iterations.len() as f64);
        self.plan_ms
            .extend(r.iterations.iter().map(|it| it.plan_ms));
        self.sim_ms.extend(r.iterations.iter().map(|it| it.sim_ms));
        self
    }

    /// Both samples' values.
    fn merge(mut self, other: Self) -> Self {
        if self.error.len() < other.error.len() {
            self.error.resize_with(other.error.len(), Default::default);
        }
        for (e, o) in self.error.iter_mut().zip(other.error) {
            let [mm, deg] = o;
            e[0].extend(mm);
            e[1].extend(deg);
        }
        self.trials += other.trials;
        self.successes += other.successes;
        self.iterations.extend(other.iterations);
        self.plan_ms.extend(other.plan_ms);
        self.sim_ms.extend(other.sim_ms);
        self
    }

    /// The cell's row (quartiles do not depend on the order the trials ended in).
    fn row(&self, cell: &Cell) -> Row {
        let per_iteration = |i: usize| -> Vec<Spread> {
            self.error
                .iter()
                .filter_map(|e| Spread::of(&e[i]))
                .collect()
        };
        Row {
            cell: cell.index,
            factor: cell.factor.into(),
            level: cell.level.clone(),
            trials: self.trials,
            success_rate: if self.trials == 0 {
                0.0
            } else {
                self.successes as f64 / self.trials as f64
            },
            error_mm: per_iteration(0),
            error_deg: per_iteration(1),
            iterations: Spread::of(&self.iterations),
            plan_ms: Spread::of(&self.plan_ms),
            sim_ms: Spread::of(&self.sim_ms),
            failed: None,
        }
    }
}

/// Runs one cell, each trial reduced into the cell's [`Sample`] as it ends; a failed
/// computation (a solver, an unstable simulation) becomes the row's `failed`, so that one
/// cell does not end the study.
fn run_cell(cell: &Cell, progress: &indicatif::ProgressBar) -> Row {
    let k_max = cell.scenario.max_iterations;
    let sample = fold_batch(
        &cell.scenario,
        progress,
        Sample::default,
        |s, r| s.add(&r, k_max),
        Sample::merge,
    );
    match sample {
        Ok(s) => s.row(cell),
        Err(e) => Row {
            failed: Some(e.to_string()),
            ..Sample::default().row(cell)
        },
    }
}

/// Runs shard `k` of `n` (1-based; `(1, 1)` is the whole study): its rows in cell order.
pub fn run_study(study: &Study, shard: (usize, usize), show_progress: bool) -> Result<Vec<Row>> {
    stream_study(study, shard, show_progress, &|_| Ok(()))
}

/// [`run_study`] handing each row to `on_row` as its cell ends (in the order cells end), so
/// that a shard writes its rows as it goes.
pub fn stream_study(
    study: &Study,
    shard: (usize, usize),
    show_progress: bool,
    on_row: &(dyn Fn(&Row) -> Result<()> + Sync),
) -> Result<Vec<Row>> {
    let (k, n) = shard;
    let cells: Vec<Cell> = study
        .cells()?
        .into_iter()
        .filter(|c| c.index % n == k - 1)
        .collect();
    let total = (cells.len() * study.trials) as u64;
    let progress = if show_progress {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} trials, {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress.set_message(format!("study {} shard {k}/{n}", study.name));
    let rows = cells
        .par_iter()
        .map(|c| {
            let row = run_cell(c, &progress);
            on_row(&row)?;
            Ok(row)
        })
        .collect::<Result<Vec<_>>>();
    progress.finish_and_clear();
    rows
}
