//! `slidegrasp limit-surface`.
use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::{CliError, Report};
use crate::pinch::{
    Finger, PinchParams, cor_sweep, kappa, limit_surface_local, numeric_limit_surface,
};

/// Arguments of `limit-surface`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct LimitSurfaceArgs {
    /// Distance γ from the object CM to the pad centre (m), 0 ≤ γ ≤ γ_max (eq. 38).
    #[arg(long)]
    pub gamma: f64,
    /// Friction coefficient μ (dimensionless; Table II plans with 0.16).
    #[arg(long, default_value_t = 0.16)]
    pub mu: f64,
    /// Pad radius a (m), Table II: 0.0254.
    #[arg(long, default_value_t = 0.0254)]
    pub radius: f64,
    /// Object mass m (kg), Table II: 0.049.
    #[arg(long, default_value_t = 0.049)]
    pub mass: f64,
    /// Which pad: 1 (top, uniform pressure) or 2 (bottom, linear pressure).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub finger: u8,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the numerically integrated points (N, N, N·m in frame F′) to this CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite `--out` if it exists.
    #[arg(long)]
    pub force: bool,
}

pub(super) fn run(args: &LimitSurfaceArgs) -> Result<Report, CliError> {
    let params = PinchParams {
        mu: args.mu,
        a: args.radius,
        m: args.mass,
        ..PinchParams::default()
    };
    crate::error::check::positive("radius", args.radius)?;
    crate::error::check::positive("mass", args.mass)?;
    crate::error::check::positive("mu", args.mu)?;
    params.validate()?;
    crate::error::check::finite("gamma", args.gamma)?;
    let finger = if args.finger == 1 {
        Finger::One
    } else {
        Finger::Two
    };
    let ls = limit_surface_local(&params, finger, args.gamma)?;
    let points = numeric_limit_surface(&params, finger, args.gamma, &cor_sweep(params.a))?;
    let radial: Vec<f64> = points.iter().map(|f| ls.radius(f) - 1.0).collect();
    let mean = radial.iter().sum::<f64>() / radial.len() as f64;
    let min = radial.iter().copied().fold(f64::INFINITY, f64::min);
    let max = radial.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if let Some(path) = &args.out {
        if path.exists() && !args.force {
            return Err(CliError::Input(format!(
                "invalid out = {}: the file exists; pass --force to overwrite it",
                path.display()
            )));
        }
        let write = || -> std::io::Result<()> {
            let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
            writeln!(w, "f_x,f_y,m_z,radial_error")?;
            for (f, e) in points.iter().zip(&radial) {
                writeln!(w, "{},{},{},{}", f.x, f.y, f.z, e)?;
            }
            w.flush()
        };
        write().map_err(|e| CliError::Failed(format!("writing {}: {e}", path.display())))?;
    }
    let a = ls.a();
    let a_matrix: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| a[(i, j)]).collect())
        .collect();
    let f_n = params.normal_force(finger);
    let k = kappa(&params, finger, args.gamma);
    let json = json!({
        "gamma": args.gamma,
        "gamma_max": params.gamma_max(),
        "finger": args.finger,
        "mu": args.mu,
        "f_n": f_n,
        "kappa": k,
        "a_matrix": a_matrix,
        "fit": { "mean": mean, "min": min, "max": max },
        "points": points.len(),
    });
    let text = format!(
        "pad {} at gamma = {} m (gamma_max = {:.6} m), mu = {}\n\
         f_n = {:.6} N, kappa = {:.6e} m\n\
         A (frame F', eq. 50) =\n  {:?}\n  {:?}\n  {:?}\n\
         radial error sqrt(f^T A f) - 1 over {} numeric points: mean {:+.4}, min {:+.4}, max {:+.4}\n",
        args.finger,
        args.gamma,
        params.gamma_max(),
        args.mu,
        f_n,
        k,
        a_matrix[0],
        a_matrix[1],
        a_matrix[2],
        points.len(),
        mean,
        min,
        max
    );
    Ok(Report { json, text })
}
