//! Repeatability (§IX-C): many closed loops from randomized initial grasps, in parallel.
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

use super::config::Scenario;
use super::runner::{IterationRecord, LoopObserver, ScenarioReport, run_warm};
use crate::error::Result;
use crate::planning::{Plan, WarmStart, plan};
use crate::simulation::ExecutionReport;

/// Median, quartiles and extremes of a sample (Fig. 18/19's boxes and whiskers).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Spread {
    /// Smallest.
    pub min: f64,
    /// 25th percentile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub q3: f64,
    /// Largest.
    pub max: f64,
    /// Sample size.
    pub n: usize,
}

impl Spread {
    /// Of a non-empty sample (None if empty).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x.fract());
            v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * f
        };
        Some(Self {
            min: v[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: v[v.len() - 1],
            n: v.len(),
        })
    }
}

/// The summary of a batch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchReport {
    /// Trials run.
    pub trials: usize,
    /// Fraction that ended within tolerance.
    pub success_rate: f64,
    /// Per iteration: the final grasp error after it (mm).
    pub error_mm: Vec<Option<Spread>>,
    /// Per iteration: the final angle error after it (deg).
    pub error_deg: Vec<Option<Spread>>,
    /// Per iteration: planning time (ms).
    pub plan_ms: Vec<Option<Spread>>,
    /// Every trial's report.
    pub reports: Vec<ScenarioReport>,
}

/// Trial `i`: the initial grasp moved uniformly within the spreads by a generator seeded with
/// `seed + i`.
fn trial(scenario: &Scenario, i: usize) -> Scenario {
    let b = scenario.batch;
    let mut rng = rand::rngs::StdRng::seed_from_u64(scenario.seed.wrapping_add(i as u64));
    let d = 1e-3 * b.spread_mm;
    let jitter = Vector3::new(
        rng.random_range(-d..=d),
        rng.random_range(-d..=d),
        rng.random_range(-b.spread_deg..=b.spread_deg).to_radians(),
    );
    let mut s = scenario.clone();
    s.initial += jitter;
    s.seed = scenario.seed.wrapping_add(1000 + i as u64);
    s.name = format!("{}#{i}", scenario.name);
    s
}

/// Collects a loop's plans as warm starts.
struct Plans(Vec<WarmStart>);

impl LoopObserver for Plans {
    fn iteration(&mut self, _record: &IterationRecord, plan: &Plan, _execution: &ExecutionReport) {
        self.0.push(plan.warm_start());
    }
}

/// Runs `scenario.batch.trials` loops ([`trial`]): trial 0 first, then the others in
/// parallel; each trial's first plan warm from the nominal grasp's plan, and the others'
/// later plans warm from trial 0's of the same iteration ([`run_warm`]).
pub fn run_batch(scenario: &Scenario) -> Result<BatchReport> {
    let progress = indicatif::ProgressBar::new(scenario.batch.trials as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} trials, {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress.set_message(scenario.name.clone());
    let report = run_batch_with(scenario, &progress);
    progress.finish_and_clear();
    report
}

/// Runs the batch's trials as [`run_batch`] does, folding each trial's report into an
/// accumulator as the trial ends: `fold` adds a report, `merge` joins the accumulators of the
/// parallel workers, left before right (so a `Vec` keeps trial order). Memory holds the
/// reports of the running trials only, plus what the accumulators keep.
pub fn fold_batch<A: Send>(
    scenario: &Scenario,
    progress: &indicatif::ProgressBar,
    init: impl Fn() -> A + Sync + Send,
    fold: impl Fn(A, ScenarioReport) -> A + Sync + Send,
    merge: impl Fn(A, A) -> A + Sync + Send,
) -> Result<A> {
    // Every trial's first plan starts warm from the nominal grasp's plan (their common
    // neighbour), if it has one. Trial 0 runs first; the others start each later iteration's
    // plan warm from trial 0's plan of that iteration (nearby grasps, similar misses).
    let nominal = plan(&scenario.plan_request(scenario.initial, scenario.mu_plan))
        .ok()
        .map(|p| p.warm_start());
    let mut seen = Plans(Vec::new());
    let trial0 = run_warm(&trial(scenario, 0), &mut seen, nominal.as_slice())?;
    progress.inc(1);
    let mut starts = seen.0;
    match (nominal, starts.first_mut()) {
        (Some(n), Some(first)) => *first = n,
        (Some(n), None) => starts.push(n),
        (None, _) => {}
    }
    let first = fold(init(), trial0);
    let rest = (1..scenario.batch.trials)
        .into_par_iter()
        .try_fold(&init, |acc, i| {
            let r = run_warm(&trial(scenario, i), &mut (), &starts)?;
            progress.inc(1);
            Ok(fold(acc, r))
        })
        .try_reduce(&init, |a, b| Ok(merge(a, b)))?;
    Ok(merge(first, rest))
}

/// [`run_batch`] counting its trials on `progress` (a bar shared with other batches: `study`).
pub fn run_batch_with(
    scenario: &Scenario,
    progress: &indicatif::ProgressBar,
) -> Result<BatchReport> {
    let b = scenario.batch;
    let reports = fold_batch(
        scenario,
        progress,
        Vec::new,
        |mut v, r| {
            v.push(r);
            v
        },
        |mut left, right| {
            left.extend(right);
            left
        },
    )?;
    let max_it = reports
        .iter()
        .map(|r| r.iterations.len())
        .max()
        .unwrap_or(0);
    let per_iteration = |f: &dyn Fn(&IterationRecord) -> f64| -> Vec<Option<Spread>> {
        (0..max_it)
            .map(|k| {
                Spread::of(
                    &reports
                        .iter()
                        .filter_map(|r| r.iterations.get(k).map(f))
                        .collect::<Vec<_>>(),
                )
            })
            .collect()
    };
    Ok(BatchReport {
        trials: b.trials,
        success_rate: reports.iter().filter(|r| r.success).count() as f64 / b.trials as f64,
        error_mm: per_iteration(&|it| it.error[0]),
        error_deg: per_iteration(&|it| it.error[1]),
        plan_ms: per_iteration(&|it| it.plan_ms),
        reports,
    })
}
