//! The loop survey (`[survey]`, run by `batch`): closed loops on seeded random regrasps in
//! worlds whose μ differs from the planner's, and what became of them.
use std::collections::BTreeMap;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

use super::batch::Spread;
use super::config::{Scenario, SurveySettings};
use super::runner::{IterationRecord, ScenarioReport, Verdict, run};
use crate::dynamics::grasp_in_degrees;
use crate::error::{Error, Result};

/// One trial of a survey.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurveyTrial {
    /// Trial index (its draw's seed is the scenario's seed + index).
    pub index: usize,
    /// Drawn initial grasp (m, m, deg).
    pub initial: [f64; 3],
    /// Drawn goal (m, m, deg).
    pub goal: [f64; 3],
    /// Drawn world μ.
    pub mu_true: f64,
    /// Whether the first iteration planned the goal itself (not a best-effort grasp short
    /// of it): the trials the targets are counted on.
    pub first_plan: bool,
    /// The loop's report (a loop that failed with an error has none).
    pub report: Option<ScenarioReport>,
    /// The error that ended the loop, if any (e.g. a plan the testbed refused).
    pub error: Option<String>,
}

/// The summary of a survey.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurveyReport {
    /// Trials run.
    pub trials: usize,
    /// Trials whose first iteration planned the goal itself.
    pub first_plan: usize,
    /// Of those, the ones within tolerance in at most `max_iterations`.
    pub success: usize,
    /// `success / first_plan`.
    pub success_rate: f64,
    /// Trials that lost the plate (all trials).
    pub grasp_lost: usize,
    /// Verdicts of the trials with a first plan, by kind.
    pub verdicts: BTreeMap<String, usize>,
    /// Why the trials without a first plan had none: the binding constraint, by kind.
    pub no_first_plan: BTreeMap<String, usize>,
    /// Iterations whose plan was replanned at μ(1 − uncertainty) by the guard.
    pub guard_replans: usize,
    /// Iterations that planned a best-effort grasp short of the goal.
    pub best_effort: usize,
    /// Final true error (mm) of the trials with a first plan.
    pub final_error_mm: Option<Spread>,
    /// Final true angle error (deg) of the trials with a first plan.
    pub final_error_deg: Option<Spread>,
    /// Per iteration: the true error after it (mm), trials with a first plan.
    pub error_mm: Vec<Option<Spread>>,
    /// Per iteration: the true angle error after it (deg), trials with a first plan.
    pub error_deg: Vec<Option<Spread>>,
    /// Planning time per iteration (ms), all iterations of all trials.
    pub plan_ms: Option<Spread>,
    /// Simulation time per iteration (ms), all iterations of all trials.
    pub sim_ms: Option<Spread>,
    /// Every trial.
    pub trial_reports: Vec<SurveyTrial>,
}

/// Trial `i`'s scenario: grasps and μ_true drawn from the survey's ranges by a generator
/// seeded with `seed + i`; draws with a grasp beyond γ_max are drawn again.
pub fn survey_trial(scenario: &Scenario, v: &SurveySettings, i: usize) -> Result<Scenario> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(scenario.seed.wrapping_add(i as u64));
    let gmax = scenario.pinch.gamma_max();
    let range = |rng: &mut rand::rngs::StdRng, r: [f64; 2]| rng.random_range(r[0]..=r[1]);
    for _ in 0..1000 {
        let initial = Vector3::new(
            1e-3 * range(&mut rng, v.initial_x_mm),
            1e-3 * range(&mut rng, v.initial_y_mm),
            range(&mut rng, v.initial_deg).to_radians(),
        );
        let length = 1e-3 * range(&mut rng, v.move_mm);
        let heading = rng.random_range(0.0..std::f64::consts::TAU);
        let turn = rng.random_range(-v.move_deg..=v.move_deg).to_radians();
        let goal = initial + Vector3::new(length * heading.cos(), length * heading.sin(), turn);
        let spread = v.mu_true_spread;
        let mu_true = scenario.mu_plan * (1.0 + rng.random_range(-spread..=spread));
        if initial.xy().norm() <= gmax && goal.xy().norm() <= gmax {
            let mut s = scenario.clone();
            s.initial = initial;
            s.goal = goal;
            s.mu_true = mu_true;
            s.seed = scenario.seed.wrapping_add(1000 + i as u64);
            s.name = format!("{}#{i}", scenario.name);
            return Ok(s);
        }
    }
    Err(Error::InvalidInput {
        field: "survey".into(),
        value: format!("{v:?}"),
        limit: format!("ranges that put the grasps within gamma_max = {gmax:.4} m"),
    })
}

/// The verdict's kind (`success`, `outside-tolerance`, `infeasible`, `grasp-lost`).
fn kind(v: &Verdict) -> String {
    match v {
        Verdict::Success => "success",
        Verdict::OutsideTolerance => "outside-tolerance",
        Verdict::Infeasible { .. } => "infeasible",
        Verdict::GraspLost { .. } => "grasp-lost",
    }
    .into()
}

/// The binding constraint of a planner message, without its phase, time and figures: e.g.
/// "joint 3 acceleration" of "… (joint 3 acceleration in slide at t = 0.1 s …)".
fn binding_kind(reason: &str) -> String {
    let lower = reason.to_lowercase();
    for key in [
        "acceleration",
        "velocity",
        "position",
        "utilization",
        "workspace",
        "gamma",
        "forward check",
    ] {
        if let Some(at) = lower.find(key) {
            let head = &lower[..at];
            let joint = head
                .rfind("joint ")
                .filter(|&j| at - j < 12)
                .map(|j| lower[j..j + 7].to_string());
            return match joint {
                Some(j) => format!("{j} {key}"),
                None => key.to_string(),
            };
        }
    }
    "other".into()
}

/// Why trial `t` had no first plan (its first best-effort record's binding, or its verdict).
fn why_no_first_plan(r: &ScenarioReport) -> String {
    match (r.iterations.first(), &r.verdict) {
        (Some(it), _) => it
            .best_effort
            .as_ref()
            .map_or_else(|| "other".into(), |b| binding_kind(&b.binding)),
        (None, Verdict::Infeasible { reason, .. }) => binding_kind(reason),
        (None, v) => kind(v),
    }
}

/// Runs the survey's trials ([`survey_trial`]) in parallel (rayon, cold plans) with a
/// progress bar, and summarizes them.
pub fn run_survey(scenario: &Scenario, v: &SurveySettings) -> Result<SurveyReport> {
    let progress = indicatif::ProgressBar::new(v.trials as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} trials, {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress.set_message(scenario.name.clone());
    let trials = (0..v.trials)
        .into_par_iter()
        .map(|i| {
            let s = survey_trial(scenario, v, i)?;
            let outcome = run(&s, &mut ());
            progress.inc(1);
            // a first plan exists if the first iteration planned the goal itself; a loop
            // that failed with an error counts as one with a first plan (against the rate)
            let first_plan = outcome.as_ref().map_or(true, |r| {
                r.iterations
                    .first()
                    .is_some_and(|it| it.best_effort.is_none())
            });
            let (report, error) = match outcome {
                Ok(r) => (Some(r), None),
                Err(e) => (None, Some(e.to_string())),
            };
            Ok(SurveyTrial {
                index: i,
                initial: grasp_in_degrees(&s.initial),
                goal: grasp_in_degrees(&s.goal),
                mu_true: s.mu_true,
                first_plan,
                report,
                error,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    progress.finish_and_clear();
    Ok(summarize(trials))
}

/// The survey's counts and spreads.
fn summarize(trials: Vec<SurveyTrial>) -> SurveyReport {
    let planned: Vec<&ScenarioReport> = trials
        .iter()
        .filter(|t| t.first_plan)
        .filter_map(|t| t.report.as_ref())
        .collect();
    let mut verdicts = BTreeMap::new();
    for r in &planned {
        *verdicts.entry(kind(&r.verdict)).or_insert(0) += 1;
    }
    let errors = trials.iter().filter(|t| t.error.is_some()).count();
    if errors > 0 {
        verdicts.insert("error".into(), errors);
    }
    let mut no_first_plan = BTreeMap::new();
    for r in trials
        .iter()
        .filter(|t| !t.first_plan)
        .filter_map(|t| t.report.as_ref())
    {
        *no_first_plan.entry(why_no_first_plan(r)).or_insert(0) += 1;
    }
    let reports = || trials.iter().filter_map(|t| t.report.as_ref());
    let all_iterations = || reports().flat_map(|r| &r.iterations);
    let count = |f: &dyn Fn(&IterationRecord) -> bool| all_iterations().filter(|it| f(it)).count();
    let max_it = planned
        .iter()
        .map(|r| r.iterations.len())
        .max()
        .unwrap_or(0);
    let per_iteration = |i: usize| -> Vec<Option<Spread>> {
        (0..max_it)
            .map(|k| {
                let v: Vec<f64> = planned
                    .iter()
                    .filter_map(|r| r.iterations.get(k).map(|it| it.error[i]))
                    .collect();
                Spread::of(&v)
            })
            .collect()
    };
    let success = verdicts.get("success").copied().unwrap_or(0);
    let of = |f: &dyn Fn(&ScenarioReport) -> f64| {
        Spread::of(&planned.iter().map(|r| f(r)).collect::<Vec<_>>())
    };
    SurveyReport {
        trials: trials.len(),
        first_plan: planned.len() + errors,
        success,
        success_rate: success as f64 / (planned.len() + errors).max(1) as f64,
        grasp_lost: reports()
            .filter(|r| matches!(r.verdict, Verdict::GraspLost { .. }))
            .count(),
        verdicts,
        no_first_plan,
        guard_replans: count(&|it| it.guard.as_ref().is_some_and(|g| g.replanned)),
        best_effort: count(&|it| it.best_effort.is_some()),
        final_error_mm: of(&|r| r.final_error_mm),
        final_error_deg: of(&|r| r.final_error_deg),
        error_mm: per_iteration(0),
        error_deg: per_iteration(1),
        plan_ms: Spread::of(&all_iterations().map(|it| it.plan_ms).collect::<Vec<_>>()),
        sim_ms: Spread::of(&all_iterations().map(|it| it.sim_ms).collect::<Vec<_>>()),
        trial_reports: trials,
    }
}
