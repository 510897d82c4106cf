//! `slidegrasp study`, `study-merge` and `plot`.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;

use super::scenario::resolve_scenario;
use super::{CliError, Report};
use crate::error::Error;
use crate::study::{Row, Study, StudyOutput, merge, parse_shard, read_output, stream_study};

/// Arguments of `study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The study file: a scenario with a `[study]` section (trials, [[study.factor]] name and
    /// levels); a bare name is looked up in ./scenarios/ as for `scenario`.
    pub file: PathBuf,
    /// Trials per level (overrides `[study] trials`).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Output directory: study.json, study.csv and the figures (default: ./<study>-study).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run the K-th of N disjoint parts (cells i with i mod N = K - 1), e.g. 2/8; merge the
    /// parts' directories with `study-merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Write into an existing output directory.
    #[arg(long)]
    pub force: bool,
    /// Print study.json on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `study-merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output directory of the merged study.
    pub out: PathBuf,
    /// The shards' output directories (or their study.json files).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Write into an existing output directory.
    #[arg(long)]
    pub force: bool,
    /// Print the merged study.json on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A study's study.json (or its directory): its figures; or a scenario file (.toml, a bare
    /// name looked up in ./scenarios/): run its loop and draw the regrasp's figures (paths
    /// Fig. 11-12, joints against Table I Fig. 13, relative pose per iteration Fig. 14/16) and
    /// the pads' limit surfaces (Fig. 22), as `scenario --plot` does.
    pub report: PathBuf,
    /// Where the figures go.
    #[arg(long)]
    pub out: PathBuf,
    /// Write into an existing directory.
    #[arg(long)]
    pub force: bool,
    /// Print the files written as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Refuses an existing `dir` unless `force`.
pub(super) fn fresh_dir(dir: &Path, force: bool) -> Result<(), CliError> {
    if dir.exists() && !force {
        return Err(Error::InvalidInput {
            field: "output directory".into(),
            value: dir.display().to_string(),
            limit: "one that does not exist yet (or --force to write into it)".into(),
        }
        .into());
    }
    Ok(())
}

/// `DIR/rows.jsonl`: each row as its cell ends, one JSON object a line, flushed, so that a
/// study or shard that is stopped keeps the cells it finished.
struct RowLog {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl RowLog {
    /// Creates `dir` (if needed) and an empty `dir/rows.jsonl`.
    fn create(dir: &Path) -> Result<Self, CliError> {
        let path = dir.join("rows.jsonl");
        let file = std::fs::create_dir_all(dir)
            .and_then(|()| std::fs::File::create(&path))
            .map_err(|e| CliError::Input(format!("creating {}: {e}", path.display())))?;
        Ok(Self {
            path,
            file: Mutex::new(file),
        })
    }

    /// Appends `row` as one line.
    fn append(&self, row: &Row) -> Result<(), Error> {
        let line = serde_json::to_string(row).map_err(|e| Error::SolverFailed {
            solver: "JSON",
            status: e.to_string(),
        })?;
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        writeln!(file, "{line}").map_err(|e| Error::InvalidInput {
            field: self.path.display().to_string(),
            value: e.to_string(),
            limit: "a writable file".into(),
        })
    }
}

/// Writes the output and its figures into `dir`; the report shows its table.
fn finish(out: &StudyOutput, dir: &Path) -> Result<Report, CliError> {
    out.write(dir)?;
    let mut files = vec![dir.join("study.json"), dir.join("study.csv")];
    files.extend(crate::plot::study_figures(out, dir)?);
    let mut text = table(out);
    for f in &files {
        text.push_str(&format!("wrote {}\n", f.display()));
    }
    let json = serde_json::to_value(out).map_err(|e| CliError::Failed(e.to_string()))?;
    Ok(Report { json, text })
}

/// The rows and the budget for a terminal.
fn table(out: &StudyOutput) -> String {
    let mut t = format!(
        "study {} (shard {}/{}): {} trials per level, up to {} iterations, {:.0} s\n\
         factor               level          success  final mm: median [q1, q3]   deg: median [q1, q3]\n",
        out.study, out.shard[0], out.shard[1], out.trials, out.max_iterations, out.wall_s
    );
    for r in &out.rows {
        let cells = match (r.ultimate(), &r.failed) {
            (_, Some(why)) => format!("failed: {why}"),
            (Some((mm, deg)), None) => format!(
                "{:7.2} [{:6.2}, {:6.2}]     {:6.2} [{:5.2}, {:5.2}]",
                mm.median, mm.q1, mm.q3, deg.median, deg.q1, deg.q3
            ),
            (None, None) => "no trials".into(),
        };
        t.push_str(&format!(
            "{:<20} {:<14} {:5.0} %   {cells}\n",
            r.factor,
            r.level.to_string(),
            100.0 * r.success_rate
        ));
    }
    if let Some(top) = out.budget.first() {
        t.push_str(&format!(
            "dominant factor: {} (median final error {:.2}-{:.2} mm over its levels, worst at {})\n",
            top.factor, top.median_mm[0], top.median_mm[1], top.worst_level
        ));
    }
    t
}

/// Runs a study (or one shard of it) and writes its directory.
pub(super) fn run_study_cli(args: &StudyArgs) -> Result<Report, CliError> {
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or((1, 1));
    let file = resolve_scenario(&args.file);
    let text = std::fs::read_to_string(&file)
        .map_err(|e| CliError::Input(format!("reading {}: {e}", file.display())))?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "study".into());
    let study = Study::from_toml(&text, &name, args.trials)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{name}-study")));
    fresh_dir(&dir, args.force)?;
    let log = RowLog::create(&dir)?;
    let t0 = Instant::now();
    let rows = stream_study(&study, shard, !args.json, &|r| log.append(r))?;
    let out = StudyOutput::new(&study, shard, rows, t0.elapsed().as_secs_f64());
    finish(&out, &dir)
}

/// Merges shard directories into the whole study's and redraws its figures.
pub(super) fn run_merge_cli(args: &MergeArgs) -> Result<Report, CliError> {
    let shards = args
        .shards
        .iter()
        .map(|p| Ok((p.display().to_string(), read_output(p)?)))
        .collect::<Result<Vec<_>, Error>>()?;
    let merged = merge(&shards)?;
    fresh_dir(&args.out, args.force)?;
    finish(&merged, &args.out)
}

/// Redraws a study's figures from its study.json, or runs a scenario and draws its regrasp.
pub(super) fn run_plot_cli(args: &PlotArgs) -> Result<Report, CliError> {
    let is_scenario = args.report.extension().is_some_and(|e| e == "toml")
        || (!args.report.exists() && resolve_scenario(&args.report) != args.report);
    let draw = |dir: &Path| -> Result<Vec<PathBuf>, CliError> {
        if is_scenario {
            Ok(plot_scenario(&args.report, dir)?)
        } else {
            Ok(crate::plot::study_figures(
                &read_output(&args.report)?,
                dir,
            )?)
        }
    };
    if !is_scenario {
        read_output(&args.report)?;
    }
    fresh_dir(&args.out, args.force)?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::Input(format!("creating {}: {e}", args.out.display())))?;
    let files = draw(&args.out)?;
    let text = files
        .iter()
        .map(|f| format!("wrote {}\n", f.display()))
        .collect();
    let json = serde_json::json!({ "files": files });
    Ok(Report { json, text })
}

/// Runs the scenario `file` recording its executions and draws its figures into `dir`.
fn plot_scenario(file: &Path, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let file = resolve_scenario(file);
    let text = std::fs::read_to_string(&file).map_err(|e| Error::InvalidInput {
        field: file.display().to_string(),
        value: e.to_string(),
        limit: "a readable scenario file".into(),
    })?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let scenario = crate::scenario::Scenario::from_toml(&text, &name)?;
    let mut rec = crate::plot::RegraspRecorder::default();
    crate::scenario::run(&scenario, &mut rec)?;
    crate::plot::scenario_figures(&rec, &scenario, dir)
}
