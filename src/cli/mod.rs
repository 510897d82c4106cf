//! The `slidegrasp` command line. Every subcommand prints a human-readable report, or with
//! `--json` exactly one JSON object on stdout; diagnostics go to stderr. Exit codes: 0 done,
//! 1 a computation failed, 2 bad input.
use clap::{Parser, Subcommand};

use crate::error::Error;

mod limit_surface;
mod one_dof;
mod plan;
mod scenario;
mod simulate;
mod study;

/// Dynamic in-hand sliding regrasps (Shi et al., IEEE T-RO 2017).
///
/// Units: SI throughout (m, s, kg, N, rad) unless a flag says otherwise.
#[derive(Debug, Parser)]
#[command(name = "slidegrasp", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// §III: plan a 1-DOF sliding regrasp (eq. 1-5), execute it against a true friction and
    /// replan from the residual (§III-D). Accelerations in m/s² (unit mass), distances in m.
    OneDof(one_dof::OneDofArgs),
    /// §VIII/App. B: a pad's ellipsoidal limit surface A(γ) (eq. 44-52) against the numerically
    /// integrated one (eq. 39-43), for the Table II pinch grasp.
    LimitSurface(limit_surface::LimitSurfaceArgs),
    /// §VII/§IX-A: plan the stick-slide-stick hand motion of the 3R arm that slides the grasp
    /// from --init to --goal (finger relative to plate, body frame: metres, metres, degrees).
    Plan(plan::PlanArgs),
    /// §IX in MuJoCo: execute a plan CSV on the simulated WAM 1/4/6 arm and pinch gripper
    /// (500 Hz control by default) and compare the simulated final grasp with the planned one
    /// (mm, deg).
    Simulate(simulate::SimulateArgs),
    /// Print (or write) the testbed's MJCF model, with a keyframe holding the plate at rest.
    Model(simulate::ModelArgs),
    /// Identify the pads' limit surface in MuJoCo: steady relative twists against a still hand,
    /// time-averaged friction wrench vs A(γ) and the integrated LS at the realized twist.
    IdentifyLs(simulate::IdentifyArgs),
    /// §IX-B: the closed loop on a scenario file: plan, execute in MuJoCo, measure, estimate μ,
    /// replan, until within tolerance. Exit 0 within tolerance, 1 outside it or infeasible.
    Scenario(scenario::ScenarioArgs),
    /// §IX-C: repeatability, many closed loops from randomized initial grasps in parallel;
    /// per-iteration error and planning-time quartiles. Exit 0 when every trial succeeds.
    Batch(scenario::BatchArgs),
    /// §X's error budget: sweep each source of error (friction, spring force, sensing,
    /// tracking, contact model, the loop) over its levels, N seeded batch trials per level in
    /// parallel; writes study.json, study.csv and figures. Exit 0 when it ran.
    Study(study::StudyArgs),
    /// Merge `study --shard K/N` outputs into the whole study's rows and redraw its figures.
    StudyMerge(study::MergeArgs),
    /// Redraw a study's figures (PNG and SVG) from its study.json.
    Plot(study::PlotArgs),
}

/// Errors that end a command, with their exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: exit code 2.
    #[error("{0}")]
    Input(String),
    /// A computation failed: exit code 1.
    #[error("{0}")]
    Failed(String),
}

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        match e {
            Error::SolverFailed { .. }
            | Error::Infeasible { .. }
            | Error::ForwardCheckFailed { .. } => CliError::Failed(e.to_string()),
            _ => CliError::Input(e.to_string()),
        }
    }
}

/// What a command produced: the JSON object and its human-readable rendering.
pub struct Report {
    /// The machine-readable result.
    pub json: serde_json::Value,
    /// The same for a terminal.
    pub text: String,
}

/// Runs the CLI on `args` (including the program name); returns the process exit code.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    use clap::{CommandFactory, FromArgMatches};
    let parsed = Cli::command()
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, m)));
    let (cli, matches) = match parsed {
        Ok(v) => v,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    print!("{e}");
                    0
                }
                _ => {
                    // clap's first paragraph, on one line (it lists missing arguments below).
                    let msg = e.to_string();
                    let head: Vec<&str> = msg
                        .lines()
                        .take_while(|l| !l.trim().is_empty())
                        .map(str::trim)
                        .collect();
                    eprintln!("{} (see --help)", head.join(" "));
                    2
                }
            };
        }
    };
    let explicit_rerun = matches.subcommand_matches("scenario").is_some_and(|m| {
        ["save", "spawn", "connect", "stdout"]
            .iter()
            .any(|id| m.value_source(id) == Some(clap::parser::ValueSource::CommandLine))
    });
    let done = |r: Result<Report, CliError>| r.map(|rep| (rep, true));
    let (result, json) = match &cli.command {
        Command::OneDof(a) => (done(one_dof::run(a)), a.json),
        Command::LimitSurface(a) => (done(limit_surface::run(a)), a.json),
        Command::Plan(a) => (plan::run(a), a.json),
        Command::Simulate(a) => (done(simulate::run(a)), a.json),
        Command::Model(a) => (done(simulate::run_model(a)), a.json),
        Command::IdentifyLs(a) => (done(simulate::run_identify(a)), a.json),
        Command::Scenario(a) => (scenario::run_scenario(a, explicit_rerun), a.json),
        Command::Batch(a) => (scenario::run_batch_cli(a), a.json),
        Command::Study(a) => (done(study::run_study_cli(a)), a.json),
        Command::StudyMerge(a) => (done(study::run_merge_cli(a)), a.json),
        Command::Plot(a) => (done(study::run_plot_cli(a)), a.json),
    };
    match result {
        Ok((report, ok)) => {
            if json {
                println!("{}", report.json);
            } else {
                print!("{}", report.text);
            }
            if ok { 0 } else { 1 }
        }
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                CliError::Input(_) => 2,
                CliError::Failed(_) => 1,
            }
        }
    }
}
