//! `slidegrasp scenario`.
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::{CliError, Report};
use crate::scenario::{Scenario, ScenarioReport, Verdict, run};

/// Arguments of `scenario`.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// The scenario file (TOML; see scenarios/ and the README for the schema).
    pub file: PathBuf,
    /// Also write the report (per-iteration table, success, final errors) as JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Overwrite `--report` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs a scenario; the exit code follows the verdict (0 within tolerance, 1 otherwise).
pub(super) fn run_scenario(args: &ScenarioArgs) -> Result<(Report, bool), CliError> {
    let text = std::fs::read_to_string(&args.file)
        .map_err(|e| CliError::Input(format!("invalid scenario = {}: {e}", args.file.display())))?;
    let name = args
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let scenario = Scenario::from_toml(&text, &name)?;
    if let Some(path) = &args.report
        && path.exists()
        && !args.force
    {
        return Err(CliError::Input(format!(
            "invalid report = {}: the file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    let report = run(&scenario, &mut ())?;
    let json = serde_json::to_value(&report).map_err(|e| CliError::Failed(e.to_string()))?;
    if let Some(path) = &args.report {
        std::fs::write(
            path,
            serde_json::to_string_pretty(&json).unwrap_or_default(),
        )
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", path.display())))?;
    }
    let text = table(&scenario, &report);
    let ok = report.success;
    Ok((
        Report {
            json: json!(json),
            text,
        },
        ok,
    ))
}

fn table(s: &Scenario, r: &ScenarioReport) -> String {
    let mut t = format!(
        "scenario {}: mu_plan {} -> world mu_true {}, estimator {:?}, tolerance {} mm / {} deg\n\
         iter  initial r_B (mm, mm, deg)      simulated final (mm, mm, deg)   error mm   deg   mu used  mu est   plan ms  sim ms\n",
        r.name, s.mu_plan, s.mu_true, s.estimator, s.tolerance_mm, s.tolerance_deg
    );
    for it in &r.iterations {
        let f = |p: [f64; 3]| format!("{:+7.2} {:+7.2} {:7.2}", 1e3 * p[0], 1e3 * p[1], p[2]);
        t.push_str(&format!(
            "{:>4}  {}   {}   {:8.3} {:6.3}  {:7.4}  {:7.4}  {:7.0} {:7.0}\n",
            it.iteration,
            f(it.initial),
            f(it.simulated_final),
            it.error[0],
            it.error[1],
            it.mu_plan,
            it.mu_estimate,
            it.plan_ms,
            it.sim_ms
        ));
    }
    t.push_str(&match &r.verdict {
        Verdict::Success => format!("success: final error {:.3} mm / {:.3} deg\n", r.final_error_mm, r.final_error_deg),
        Verdict::OutsideTolerance => format!("outside tolerance after {} iterations: final error {:.3} mm / {:.3} deg\n", r.iterations.len(), r.final_error_mm, r.final_error_deg),
        Verdict::Infeasible { mu, mu_at_least: Some(b), reason } => format!("infeasible at the estimated mu >= {b:.4} (no slip observed; planned with {mu:.4}): {reason}\n"),
        Verdict::Infeasible { mu, mu_at_least: None, reason } => format!("infeasible at the estimated mu = {mu:.4}: {reason}\n"),
    });
    t
}
