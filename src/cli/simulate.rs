//! `slidegrasp simulate` and `slidegrasp model`.
use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::{CliError, Report};
use crate::simulation::{
    ExecutionOptions, Integrator, JointReference, KEYFRAME_Q, PadModel, Testbed, TestbedParams,
    execute,
};

/// Arguments of `simulate`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// A plan CSV written by `slidegrasp plan --out`.
    #[arg(long)]
    pub plan: PathBuf,
    /// Friction coefficient of the simulated world (dimensionless).
    #[arg(long = "mu-true", default_value_t = 0.16)]
    pub mu_true: f64,
    /// Pad contact model of the simulated world.
    #[arg(long = "pad-model", value_enum, default_value_t = PadModel::default())]
    pub pad_model: PadModel,
    /// Vision noise on the measured grasp, σ in mm (0.5 is the paper's OptiTrack).
    #[arg(long = "vision-mm", default_value_t = 0.0)]
    pub vision_mm: f64,
    /// Seed of the vision noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Control rate (Hz; 500 is the paper's): 1/timestep divided by a whole number. Plan at
    /// the same rate (`plan --rate`) so that T1 falls on a tick.
    #[arg(long = "control-rate", default_value_t = 500.0)]
    pub control_rate: f64,
    /// MuJoCo time step (s; at most 0.001).
    #[arg(long, default_value_t = 0.001)]
    pub timestep: f64,
    /// MuJoCo's integrator of the simulated world.
    #[arg(long, value_enum, default_value_t = Integrator::default())]
    pub integrator: Integrator,
    /// Viscous damping of the top pad's press slide (N·s/m; docs/testbed.md, "The press
    /// slide").
    #[arg(long = "press-damping", default_value_t = crate::simulation::PRESS_DAMPING)]
    pub press_damping: f64,
    /// Write the simulated trajectory (one row per control tick) to this CSV (SI units,
    /// radians).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite `--out` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `model`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ModelArgs {
    /// Friction coefficient of the simulated pads.
    #[arg(long = "mu-true", default_value_t = 0.16)]
    pub mu_true: f64,
    /// Write the MJCF here instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite `--out` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object (with the MJCF text) on stdout.
    #[arg(long)]
    pub json: bool,
}

fn refuse_overwrite(path: &std::path::Path, force: bool) -> Result<(), CliError> {
    if path.exists() && !force {
        return Err(CliError::Input(format!(
            "invalid out = {}: the file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

pub(super) fn run(args: &SimulateArgs) -> Result<Report, CliError> {
    let (lo, hi) = crate::pinch::MU_RANGE;
    crate::error::check::within("mu-true", args.mu_true, lo, hi)?;
    crate::error::check::non_negative("vision-mm", args.vision_mm)?;
    let (lo, hi) = crate::planning::RATE_RANGE;
    crate::error::check::within("control-rate", args.control_rate, lo, hi)?;
    let max = crate::simulation::PRESS_DAMPING_MAX;
    crate::error::check::within("press-damping", args.press_damping, 0.0, max)?;
    if let Some(out) = &args.out {
        refuse_overwrite(out, args.force)?;
    }
    let text = std::fs::read_to_string(&args.plan)
        .map_err(|e| CliError::Input(format!("invalid plan = {}: {e}", args.plan.display())))?;
    let reference = JointReference::from_csv(&text)?;
    let params = TestbedParams {
        mu_true: args.mu_true,
        pad_model: args.pad_model,
        timestep: args.timestep,
        integrator: args.integrator,
        press_damping: args.press_damping,
        ..TestbedParams::default()
    };
    let mut tb = Testbed::new(&params)?;
    let opts = ExecutionOptions {
        vision_mm: args.vision_mm,
        seed: args.seed,
        control_rate: args.control_rate,
        ..ExecutionOptions::default()
    };
    let rep = execute(&mut tb, &reference, &opts)?;
    if let Some(out) = &args.out {
        let write = || -> std::io::Result<()> {
            let mut w = std::io::BufWriter::new(std::fs::File::create(out)?);
            writeln!(
                w,
                "t,r_x,r_y,r_theta,r_x_planned,r_y_planned,r_theta_planned,x_f,y_f,theta_f,x_f_planned,y_f_planned,theta_f_planned,q1,q2,q3,f_n_top,f_n_bottom"
            )?;
            for s in &rep.samples {
                let v: Vec<String> = std::iter::once(s.t)
                    .chain(s.r_b)
                    .chain(s.r_b_planned)
                    .chain(s.hand)
                    .chain(s.hand_planned)
                    .chain(s.q)
                    .chain(s.normal)
                    .map(|x| x.to_string())
                    .collect();
                writeln!(w, "{}", v.join(","))?;
            }
            w.flush()
        };
        write().map_err(|e| CliError::Failed(format!("writing {}: {e}", out.display())))?;
    }
    let json = json!({
        "mu_true": args.mu_true,
        "initial_r_b": rep.initial_r_b,
        "planned_final_r_b": rep.planned_final_r_b,
        "final_r_b": rep.final_r_b,
        "measured_final_r_b": rep.measured_final_r_b,
        "final_error_mm": rep.final_error_mm,
        "final_error_deg": rep.final_error_deg,
        "tracking_mean_abs": rep.tracking_mean_abs,
        "tracking_std": rep.tracking_std,
        "creep_stick1": rep.creep_stick1,
        "creep_stick2": rep.creep_stick2,
        "slide_mm": rep.slide_mm,
        "steps": rep.steps,
        "sim_ms": rep.sim_ms,
    });
    let text = format!(
        "simulated at mu_true = {}: final grasp off the plan by {:.3} mm / {:.3} deg\n\
         hand tracking |e| mean (x mm, y mm, theta deg): {:.3?}, std {:.3?}\n\
         creep stick1 {:.4?} (mm, deg), stick2 {:.4?}; slide {:.3} mm simulated vs {:.3} mm planned\n\
         {} MuJoCo steps in {:.1} ms\n",
        args.mu_true,
        rep.final_error_mm,
        rep.final_error_deg,
        rep.tracking_mean_abs,
        rep.tracking_std,
        rep.creep_stick1,
        rep.creep_stick2,
        rep.slide_mm[0],
        rep.slide_mm[1],
        rep.steps,
        rep.sim_ms
    );
    Ok(Report { json, text })
}

pub(super) fn run_model(args: &ModelArgs) -> Result<Report, CliError> {
    crate::error::check::positive("mu-true", args.mu_true)?;
    let params = TestbedParams {
        mu_true: args.mu_true,
        ..TestbedParams::default()
    };
    params.validate()?;
    let xml = params.mjcf(Some(KEYFRAME_Q));
    if let Some(out) = &args.out {
        refuse_overwrite(out, args.force)?;
        std::fs::write(out, &xml)
            .map_err(|e| CliError::Failed(format!("writing {}: {e}", out.display())))?;
    }
    let text = if args.out.is_some() {
        String::new()
    } else {
        xml.clone()
    };
    Ok(Report {
        json: json!({ "mjcf": xml }),
        text,
    })
}

/// Arguments of `identify-ls`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct IdentifyArgs {
    /// Distance γ from the plate's CM to the pad centre (m), 0 ≤ γ ≤ γ_max.
    #[arg(long, default_value_t = 0.0)]
    pub gamma: f64,
    /// Friction coefficient of the simulated pads.
    #[arg(long = "mu-true", default_value_t = 0.16)]
    pub mu_true: f64,
    /// Pad contact model of the simulated world.
    #[arg(long = "pad-model", value_enum, default_value_t = PadModel::default())]
    pub pad_model: PadModel,
    /// MuJoCo noslip iterations of the simulated world.
    #[arg(long, default_value_t = 5)]
    pub noslip: u32,
    /// MuJoCo impratio of the simulated world.
    #[arg(long, default_value_t = 10.0)]
    pub impratio: f64,
    /// MuJoCo step of the simulated world (s).
    #[arg(long, default_value_t = 0.001)]
    pub timestep: f64,
    /// MuJoCo's integrator of the simulated world.
    #[arg(long, value_enum, default_value_t = Integrator::default())]
    pub integrator: Integrator,
    /// Time constant of the probe's velocity servo (s), 0.001-0.05; the plate lags its
    /// commanded twist by τ M⁻¹ f, and each probe is compared at the twist it realized.
    #[arg(long = "servo-tau", default_value_t = 0.002)]
    pub servo_tau: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn run_identify(args: &IdentifyArgs) -> Result<Report, CliError> {
    crate::error::check::finite("gamma", args.gamma)?;
    crate::error::check::positive("mu-true", args.mu_true)?;
    let (lo, hi) = crate::simulation::SERVO_TAU_RANGE;
    crate::error::check::within("servo-tau", args.servo_tau, lo, hi)?;
    let params = TestbedParams {
        mu_true: args.mu_true,
        pad_model: args.pad_model,
        noslip_iterations: args.noslip,
        impratio: args.impratio,
        timestep: args.timestep,
        integrator: args.integrator,
        ..TestbedParams::default()
    };
    let opts = crate::simulation::ProbeOptions {
        servo_tau: args.servo_tau,
        ..crate::simulation::ProbeOptions::default()
    };
    let probes = crate::simulation::identify_limit_surface_with(&params, args.gamma, &opts)?;
    let col =
        |f: fn(&crate::simulation::LsProbe) -> f64| -> Vec<f64> { probes.iter().map(f).collect() };
    let radial = col(|p| p.radial_error);
    let dirs = col(|p| p.direction_error_deg);
    let stats = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let max_abs = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        json!({"mean": mean, "max_abs": max_abs})
    };
    let json = json!({
        "gamma": args.gamma,
        "mu_true": args.mu_true,
        "pad_model": args.pad_model,
        "timestep": args.timestep,
        "servo_tau": args.servo_tau,
        "radial_error": stats(&radial),
        "direction_error_deg": stats(&dirs),
        "numeric": {
            "radial_error": stats(&col(|p| p.numeric_radial_error)),
            "direction_error_deg": stats(&col(|p| p.numeric_direction_error_deg)),
        },
        "commanded_direction_error_deg": stats(&col(|p| p.commanded_direction_error_deg)),
        "approximation_error_deg": stats(&col(|p| p.approximation_error_deg)),
        "probes": probes,
    });
    let mut text = format!(
        "limit-surface identification at gamma = {} m, mu_true = {}\n",
        args.gamma, args.mu_true
    );
    for p in &probes {
        text.push_str(&format!(
            "  {:<40} A(gamma): radial {:+.4} direction {:6.2} deg; numeric: {:+.4} {:6.2} deg\n",
            p.kind,
            p.radial_error,
            p.direction_error_deg,
            p.numeric_radial_error,
            p.numeric_direction_error_deg
        ));
    }
    text.push_str(&format!(
        "against A(gamma) at the realized twist: radial error {}, direction error (deg) {}\n\
         against the numeric LS: radial error {}, direction error (deg) {}\n",
        stats(&radial),
        stats(&dirs),
        json["numeric"]["radial_error"],
        json["numeric"]["direction_error_deg"]
    ));
    Ok(Report { json, text })
}
