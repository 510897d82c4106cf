//! Running a study's cells: each a `batch` of the study's trials ([`run_batch_with`]), cells
//! in parallel; a cell's trial reports are reduced to its row and dropped, so memory does not
//! grow with the number of trials.
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Cell, Level, Study};
use crate::error::Result;
use crate::scenario::{ScenarioReport, Spread, run_batch_with};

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

/// The row of one cell's trials.
fn row(cell: &Cell, reports: &[ScenarioReport], success_rate: f64) -> Row {
    let k_max = cell.scenario.max_iterations;
    let spread = |v: Vec<f64>| Spread::of(&v);
    let per_iteration = |i: usize| -> Vec<Spread> {
        (1..=k_max)
            .filter_map(|k| spread(reports.iter().map(|r| error_after(r, k)[i]).collect()))
            .collect()
    };
    let all = || reports.iter().flat_map(|r| &r.iterations);
    Row {
        cell: cell.index,
        factor: cell.factor.into(),
        level: cell.level.clone(),
        trials: reports.len(),
        success_rate,
        error_mm: per_iteration(0),
        error_deg: per_iteration(1),
        iterations: spread(reports.iter().map(|r| r.iterations.len() as f64).collect()),
        plan_ms: spread(all().map(|it| it.plan_ms).collect()),
        sim_ms: spread(all().map(|it| it.sim_ms).collect()),
        failed: None,
    }
}

/// Runs one cell; a failed computation (a solver, an unstable simulation) becomes the row's
/// `failed`, so that one cell does not end the study.
fn run_cell(cell: &Cell, progress: &indicatif::ProgressBar) -> Row {
    match run_batch_with(&cell.scenario, progress) {
        Ok(b) => row(cell, &b.reports, b.success_rate),
        Err(e) => Row {
            failed: Some(e.to_string()),
            ..row(cell, &[], 0.0)
        },
    }
}

/// Runs shard `k` of `n` (1-based; `(1, 1)` is the whole study): its rows in cell order.
pub fn run_study(study: &Study, shard: (usize, usize), show_progress: bool) -> Result<Vec<Row>> {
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
        .map(|c| run_cell(c, &progress))
        .collect::<Vec<_>>();
    progress.finish_and_clear();
    Ok(rows)
}
