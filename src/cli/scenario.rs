//! `slidegrasp scenario`.
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::{CliError, Report};
use crate::plot::RegraspRecorder;
use crate::recording::RerunObserver;
use crate::scenario::{LoopObserver, Scenario, ScenarioReport, Verdict, run};

/// Arguments of `scenario`.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// The scenario file (TOML; see scenarios/ and the README for the schema). A bare name
    /// that is not a file in the working directory is looked up in ./scenarios/ (`repos.toml`
    /// or `repos`: scenarios/repos.toml).
    pub file: PathBuf,
    /// Also write the report (per-iteration table, success, final errors) as JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Overwrite `--report` if it exists, write into an existing `--plot` directory.
    #[arg(long)]
    pub force: bool,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Draw the loop's figures into this directory (created; an existing one needs --force):
    /// paths (Fig. 11-12), joints (Fig. 13), relative pose (Fig. 14/16), limit surfaces
    /// (Fig. 22), PNG and SVG, as `plot SCENARIO.toml --out DIR` does.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Do not write the default recording (next to --report, else ./<scenario>.rrd).
    #[arg(long = "no-record")]
    pub no_record: bool,
    /// Where the Rerun recording goes (without any of these: a file, see --no-record).
    #[command(flatten)]
    pub rerun: rerun::clap::RerunArgs,
}

/// A path like `path` that does not exist yet (`name.rrd`, `name-1.rrd`, …).
fn fresh(path: PathBuf) -> PathBuf {
    if !path.exists() {
        return path;
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    (1..)
        .map(|k| path.with_file_name(format!("{stem}-{k}.rrd")))
        .find(|p| !p.exists())
        .unwrap_or(path)
}

/// The directory a bare scenario name is looked up in (relative to the working directory).
const SCENARIO_DIR: &str = "scenarios";

/// The file `file` names: itself if it exists or has a directory part, else the first of
/// `scenarios/<file>` and `scenarios/<file>.toml` (without an extension) that exists, else
/// `file` (whose read then fails with the system's message).
pub fn resolve_scenario(file: &Path) -> PathBuf {
    let bare = file.parent().is_none_or(|p| p.as_os_str().is_empty());
    if file.exists() || !bare {
        return file.to_path_buf();
    }
    let dir = Path::new(SCENARIO_DIR);
    let mut candidates = vec![dir.join(file)];
    if file.extension().is_none() {
        candidates.push(dir.join(file).with_extension("toml"));
    }
    candidates
        .into_iter()
        .find(|p| p.is_file())
        .unwrap_or_else(|| file.to_path_buf())
}

/// Reads and validates a scenario file (a bare name found by [`resolve_scenario`], which
/// stderr then names); refuses an existing `report` unless `force`.
fn load(file: &Path, report: Option<&Path>, force: bool) -> Result<Scenario, CliError> {
    let resolved = resolve_scenario(file);
    if resolved != file {
        eprintln!(
            "scenario: {} ({} is not a file here)",
            resolved.display(),
            file.display()
        );
    }
    let file = resolved.as_path();
    let text = std::fs::read_to_string(file)
        .map_err(|e| CliError::Input(format!("invalid scenario = {}: {e}", file.display())))?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let scenario = Scenario::from_toml(&text, &name)?;
    if let Some(path) = report
        && path.exists()
        && !force
    {
        return Err(CliError::Input(format!(
            "invalid report = {}: the file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(scenario)
}

/// Serializes `report` and writes it to `path` if given.
fn save_json<T: serde::Serialize>(
    report: &T,
    path: Option<&Path>,
) -> Result<serde_json::Value, CliError> {
    let json = serde_json::to_value(report).map_err(|e| CliError::Failed(e.to_string()))?;
    if let Some(path) = path {
        std::fs::write(
            path,
            serde_json::to_string_pretty(&json).unwrap_or_default(),
        )
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", path.display())))?;
    }
    Ok(json)
}

/// Runs a scenario; the exit code follows the verdict (0 within tolerance, 1 otherwise).
/// `rerun_explicit` tells whether the user chose a Rerun sink (--save/--spawn/--connect/--stdout).
pub(super) fn run_scenario(
    args: &ScenarioArgs,
    rerun_explicit: bool,
) -> Result<(Report, bool), CliError> {
    let scenario = load(&args.file, args.report.as_deref(), args.force)?;
    if let Some(dir) = &args.plot {
        super::study::fresh_dir(dir, args.force)?;
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Input(format!("invalid plot = {}: {e}", dir.display())))?;
    }
    let mut figures = RegraspRecorder::default();
    let mut no_figures = ();
    let plotting: &mut dyn LoopObserver = if args.plot.is_some() {
        &mut figures
    } else {
        &mut no_figures
    };
    let recording = if rerun_explicit {
        let (rec, guard) = args
            .rerun
            .init("slidegrasp")
            .map_err(|e| CliError::Failed(format!("rerun: {e}")))?;
        Some((rec, Some(guard), None))
    } else if args.no_record {
        None
    } else {
        let path = fresh(match &args.report {
            Some(r) => r.with_extension("rrd"),
            None => PathBuf::from(format!("{}.rrd", scenario.name)),
        });
        let rec = rerun::RecordingStreamBuilder::new("slidegrasp")
            .save(&path)
            .map_err(|e| CliError::Failed(format!("rerun: {e}")))?;
        Some((rec, None, Some(path)))
    };
    let (report, recorded) = match recording {
        Some((rec, _guard, path)) => {
            let mut observer = RerunObserver::new(rec, scenario.arm.clone(), scenario.pinch);
            let report = run(&scenario, &mut (&mut observer, &mut *plotting))?;
            observer
                .stream()
                .flush_blocking()
                .map_err(|e| CliError::Failed(format!("rerun: {e}")))?;
            (report, path)
        }
        None => (run(&scenario, plotting)?, None),
    };
    if let Some(p) = &recorded {
        eprintln!("recording: {}", p.display());
    }
    if let Some(dir) = &args.plot {
        for f in crate::plot::scenario_figures(&figures, &scenario, dir)? {
            eprintln!("figure: {}", f.display());
        }
    }
    let json = save_json(&report, args.report.as_deref())?;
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
        Verdict::GraspLost { measured, gamma, gamma_max } => format!("grasp lost: the plate left the pinch (measured r_B = [{:.4} m, {:.4} m, {:.1} deg], gamma = {gamma:.4} m > gamma_max = {gamma_max:.4} m)\n", measured[0], measured[1], measured[2]),
    });
    t
}

/// Arguments of `batch`.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// A scenario file with a `[batch]` section (trials, spread_mm, spread_deg); a bare name
    /// is looked up in ./scenarios/ as for `scenario`.
    pub file: PathBuf,
    /// Also write the batch report as JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Overwrite `--report` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs a repeatability batch, or a loop survey if the file has a `[survey]`; exit 0 when
/// every trial (of a survey: with a first plan) ended within tolerance.
pub(super) fn run_batch_cli(args: &BatchArgs) -> Result<(Report, bool), CliError> {
    let scenario = load(&args.file, args.report.as_deref(), args.force)?;
    if let Some(v) = scenario.survey {
        let report = crate::scenario::run_survey(&scenario, &v)?;
        let json = save_json(&report, args.report.as_deref())?;
        let ok = report.success == report.first_plan;
        return Ok((
            Report {
                json,
                text: survey_text(&scenario, &report),
            },
            ok,
        ));
    }
    let report = crate::scenario::run_batch(&scenario)?;
    let json = save_json(&report, args.report.as_deref())?;
    let mut t = format!(
        "batch {}: {} trials, success rate {:.0} %\n",
        scenario.name,
        report.trials,
        100.0 * report.success_rate
    );
    t.push_str("iter  error mm: min / q1 / median / q3 / max          plan ms: median (min-max)\n");
    for (k, (e, p)) in report.error_mm.iter().zip(&report.plan_ms).enumerate() {
        if let (Some(e), Some(p)) = (e, p) {
            t.push_str(&format!(
                "{:>4}  {:6.2} / {:6.2} / {:6.2} / {:6.2} / {:6.2}  (n={})   {:6.0} ({:.0}-{:.0})\n",
                k + 1, e.min, e.q1, e.median, e.q3, e.max, e.n, p.median, p.min, p.max
            ));
        }
    }
    let ok = report.success_rate == 1.0;
    Ok((Report { json, text: t }, ok))
}

/// A survey's summary as text: counts, verdicts, error quantiles per iteration, times.
fn survey_text(s: &Scenario, r: &crate::scenario::SurveyReport) -> String {
    let mut t = format!(
        "survey {}: {} trials, {} with a first plan; {} of those within {} mm / {} deg in <= {} \
         iterations ({:.1} %); grasp lost: {}\n",
        s.name,
        r.trials,
        r.first_plan,
        r.success,
        s.tolerance_mm,
        s.tolerance_deg,
        s.max_iterations,
        100.0 * r.success_rate,
        r.grasp_lost
    );
    let list = |m: &std::collections::BTreeMap<String, usize>| {
        m.iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    t.push_str(&format!("verdicts (first plan): {}\n", list(&r.verdicts)));
    t.push_str(&format!(
        "no first plan, binding: {}\n",
        list(&r.no_first_plan)
    ));
    t.push_str(&format!(
        "guard replans: {}, best-effort plans: {}\n",
        r.guard_replans, r.best_effort
    ));
    t.push_str("iter  error mm: min / q1 / median / q3 / max (n)   deg: median / max\n");
    for (k, (e, d)) in r.error_mm.iter().zip(&r.error_deg).enumerate() {
        if let (Some(e), Some(d)) = (e, d) {
            t.push_str(&format!(
                "{:>4}  {:6.2} / {:6.2} / {:6.2} / {:6.2} / {:6.2} (n={})   {:5.2} / {:5.2}\n",
                k + 1,
                e.min,
                e.q1,
                e.median,
                e.q3,
                e.max,
                e.n,
                d.median,
                d.max
            ));
        }
    }
    if let Some(e) = &r.final_error_mm {
        t.push_str(&format!(
            "final error mm: median {:.3}, q3 {:.3}, max {:.3}\n",
            e.median, e.q3, e.max
        ));
    }
    for (name, sp) in [("plan", &r.plan_ms), ("simulation", &r.sim_ms)] {
        if let Some(p) = sp {
            t.push_str(&format!(
                "{name} ms per iteration: median {:.0} ({:.0}-{:.0})\n",
                p.median, p.min, p.max
            ));
        }
    }
    t
}
