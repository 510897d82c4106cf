//! `slidegrasp plan`.
use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use nalgebra::{DMatrix, Vector3};
use serde_json::json;

use super::{CliError, Report};
use crate::arm::ArmConfig;
use crate::dynamics::grasp_in_degrees;
use crate::error::Error;
use crate::pinch::PinchParams;
use crate::planning::{
    ForwardCheck, Objective, Plan, PlanRequest, PlannerOptions, WarmStart, max_feasible_mu,
    nearest_feasible_goal, plan, plan_warm,
};

/// Arguments of `plan`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct PlanArgs {
    /// Initial grasp r_init: finger relative to the plate, body frame, "x_m,y_m,theta_deg".
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pose)]
    pub init: [f64; 3],
    /// Goal grasp r_goal, "x_m,y_m,theta_deg".
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pose)]
    pub goal: [f64; 3],
    /// Friction coefficient used for planning (Table II: 0.16).
    #[arg(long, default_value_t = 0.16)]
    pub mu: f64,
    /// What to optimise: time (T_total) or robust (short slide, less μ-sensitive).
    #[arg(long, value_enum, default_value_t = Objective::Time)]
    pub objective: Objective,
    /// Friction margin: sticking phases keep utilization <= 1 - margin.
    #[arg(long, default_value_t = 0.1)]
    pub margin: f64,
    /// Output sampling rate (Hz).
    #[arg(long, default_value_t = 500.0)]
    pub rate: f64,
    /// Start the samples at the motion's start instead of after the lead-in rest that puts
    /// T1 on a sample instant (a controller ticking at --rate then switches to the slide's
    /// acceleration exactly at T1).
    #[arg(long = "no-align")]
    pub no_align: bool,
    /// Write the sampled plan to this CSV (SI units, radians).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite `--out` if it exists.
    #[arg(long)]
    pub force: bool,
    /// Also find the largest μ for which this regrasp is feasible (bisection on [--mu, 1]).
    #[arg(long = "max-mu")]
    pub max_mu: bool,
    /// Start the search from an earlier plan's solution (the `warm_start` of a `plan --json`
    /// output saved to this file), then from the cold starts if that fails: for a nearby
    /// grasp or μ it plans in a fraction of the iterations.
    #[arg(long = "warm-from")]
    pub warm_from: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Reads the `warm_start` of a `plan --json` output.
fn read_warm_start(path: &PathBuf) -> Result<WarmStart, CliError> {
    let field = format!("warm-from = {}", path.display());
    let bad = |what: String| CliError::Input(format!("invalid {field}: {what}"));
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("not the JSON of `slidegrasp plan --json` ({e})")))?;
    let w = &v["warm_start"];
    let numbers = |x: &serde_json::Value, what: &str| -> Result<Vec<f64>, CliError> {
        x.as_array()
            .and_then(|a| {
                a.iter()
                    .map(serde_json::Value::as_f64)
                    .collect::<Option<Vec<_>>>()
            })
            .ok_or_else(|| bad(format!("warm_start.{what} is not an array of numbers")))
    };
    let vars = numbers(&w["vars"], "vars")?;
    let rows = w["hessian"]
        .as_array()
        .ok_or_else(|| bad("warm_start.hessian is not an array of rows".into()))?
        .iter()
        .map(|r| numbers(r, "hessian"))
        .collect::<Result<Vec<_>, _>>()?;
    let ncols = rows.first().map_or(0, Vec::len);
    if rows.iter().any(|r| r.len() != ncols) {
        return Err(bad(
            "warm_start.hessian has rows of different lengths".into()
        ));
    }
    let hessian = DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]);
    Ok(WarmStart::new(
        &format!("{field}: warm_start"),
        &vars,
        hessian,
    )?)
}

/// Parses "x,y,deg" into `[x, y, deg]`.
fn parse_pose(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected x_m,y_m,theta_deg (three numbers), got {s:?}"
        ));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| format!("{p:?} is not a number"))?;
        if !o.is_finite() {
            return Err(format!("{p:?} is not finite"));
        }
    }
    Ok(out)
}

fn pose(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2].to_radians())
}

fn check_json(c: &Result<ForwardCheck, String>) -> serde_json::Value {
    match c {
        Ok(f) => {
            json!({"error_mm": f.error_mm, "error_deg": f.error_deg, "final_r_b": f.final_r_b})
        }
        Err(e) => json!({"failed": e}),
    }
}

fn write_csv(plan: &Plan, path: &PathBuf, force: bool) -> Result<(), CliError> {
    if path.exists() && !force {
        return Err(CliError::Input(format!(
            "invalid out = {}: the file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    let write = || -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(
            w,
            "t,phase,x_o,y_o,theta_o,x_f,y_f,theta_f,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,r_x,r_y,r_theta,utilization"
        )?;
        for s in &plan.samples {
            let j = &s.joints;
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                s.t,
                s.phase.name(),
                s.q_o.x,
                s.q_o.y,
                s.q_o.z,
                s.q_f.x,
                s.q_f.y,
                s.q_f.z,
                j.q.x,
                j.q.y,
                j.q.z,
                j.qd.x,
                j.qd.y,
                j.qd.z,
                j.qdd.x,
                j.qdd.y,
                j.qdd.z,
                s.r_b.x,
                s.r_b.y,
                s.r_b.z,
                s.utilization.map(|u| u.to_string()).unwrap_or_default()
            )?;
        }
        w.flush()
    };
    write().map_err(|e| CliError::Failed(format!("writing {}: {e}", path.display())))
}

/// The plan's report, and whether there is a plan (`false`: the `--json` verdict of a goal
/// without one, exit code 1).
pub(super) fn run(args: &PlanArgs) -> Result<(Report, bool), CliError> {
    let req = args.request()?;
    if let Some(path) = &args.out
        && path.exists()
        && !args.force
    {
        return Err(CliError::Input(format!(
            "invalid out = {}: the file exists; pass --force to overwrite it",
            path.display()
        )));
    }
    let warm = args.warm_from.as_ref().map(read_warm_start).transpose()?;
    let max_mu = if args.max_mu {
        let (mu, why) = max_feasible_mu(&req, args.mu.min(0.05), 1.0, 0.0025)?;
        Some(json!({"max_mu": mu, "beyond": why}))
    } else {
        None
    };
    let planned = match &warm {
        Some(w) => plan_warm(&req, w),
        None => plan(&req),
    };
    let p = match planned {
        Ok(p) => p,
        Err(e) => return no_plan(args, &req, e, max_mu),
    };
    if let Some(path) = &args.out {
        write_csv(&p, path, args.force)?;
    }
    let json = plan_json(args, &p, &max_mu);
    let text = plan_text(args, &p, &max_mu);
    Ok((Report { json, text }, true))
}

impl PlanArgs {
    /// The planning request of the command line's grasps, μ and options; refuses a μ or
    /// rate that is not positive (the planner checks the rest, [`PlanRequest::validate`]).
    pub fn request(&self) -> Result<PlanRequest, CliError> {
        crate::error::check::positive("mu", self.mu)?;
        crate::error::check::positive("rate", self.rate)?;
        Ok(PlanRequest {
            r_init: pose(self.init),
            r_goal: pose(self.goal),
            params: PinchParams {
                mu: self.mu,
                ..PinchParams::default()
            },
            arm: ArmConfig::default(),
            options: PlannerOptions {
                objective: self.objective,
                margin: self.margin,
                rate: self.rate,
                align_slide_start: !self.no_align,
                ..PlannerOptions::default()
            },
        })
    }
}

/// The nearest goal on the way that plans ([`nearest_feasible_goal`], 6 bisections: within
/// 1/64 of the way), as JSON (null if none of the tried ones plans) and as a sentence.
fn nearest_goal(req: &PlanRequest) -> Result<(serde_json::Value, String), CliError> {
    Ok(match nearest_feasible_goal(req, 6)? {
        Some(n) => {
            let g = grasp_in_degrees(&n.goal);
            let t = n.plan.vars.t1 + n.plan.vars.t2 + n.plan.vars.t3;
            (
                json!({"goal": g, "fraction": n.fraction, "shortfall_mm": n.shortfall[0],
                    "shortfall_deg": n.shortfall[1], "t_total": t}),
                format!(
                    "; the nearest goal on the way that plans: {:.4},{:.4},{:.2} ({:.0} % of \
                     the way, {:.2} mm / {:.2} deg short)",
                    g[0],
                    g[1],
                    g[2],
                    100.0 * n.fraction,
                    n.shortfall[0],
                    n.shortfall[1]
                ),
            )
        }
        None => (
            serde_json::Value::Null,
            "; no goal on the way plans either".into(),
        ),
    })
}

/// A goal without a plan: with --json, an infeasible goal or a failed forward check gets a
/// JSON verdict with the nearest goal on the way that plans (the message still goes to
/// stderr, and the exit code is 1); otherwise the error, with the largest feasible μ if it
/// was asked for.
fn no_plan(
    args: &PlanArgs,
    req: &PlanRequest,
    e: Error,
    max_mu: Option<serde_json::Value>,
) -> Result<(Report, bool), CliError> {
    let message = |e: &Error| match &max_mu {
        Some(m) => format!("{e}; largest feasible: {m}"),
        None => e.to_string(),
    };
    let verdict = |e: &Error, mut json: serde_json::Value| {
        let (nearest, sentence) = nearest_goal(req)?;
        let text = message(e) + &sentence;
        eprintln!("error: {text}");
        json["error"] = text.clone().into();
        json["max_mu"] = max_mu.clone().unwrap_or_default();
        json["nearest_goal"] = nearest;
        Ok((Report { json, text }, false))
    };
    match e {
        Error::Infeasible {
            ref binding,
            violation,
        } if args.json => verdict(
            &e,
            json!({"status": "infeasible", "binding": binding, "violation": violation}),
        ),
        Error::ForwardCheckFailed {
            error_mm,
            error_deg,
            ..
        } if args.json => verdict(
            &e,
            json!({"status": "forward-check-failed",
                "forward_error_mm": error_mm, "forward_error_deg": error_deg}),
        ),
        Error::Infeasible { .. } if max_mu.is_some() => Err(CliError::Failed(message(&e))),
        e => Err(e.into()),
    }
}

/// The plan as one JSON object.
fn plan_json(args: &PlanArgs, p: &Plan, max_mu: &Option<serde_json::Value>) -> serde_json::Value {
    let s = &p.sensitivity;
    let warm_out = p.warm_start();
    json!({
        "status": p.status,
        "objective": args.objective,
        "t1": p.vars.t1, "t2": p.vars.t2, "t3": p.vars.t3,
        "t_total": p.vars.t1 + p.vars.t2 + p.vars.t3,
        "lead_in": p.lead_in,
        "solve_ms": p.solve_ms,
        "optimize_ms": p.optimize_ms,
        "iterations": p.iterations,
        "refine_iterations": p.refine_iterations,
        "evaluations": p.evaluations,
        "starts": p.starts,
        "warm_from": args.warm_from.as_ref().map(|f| f.display().to_string()),
        "max_utilization": p.max_utilization,
        "max_joint_speed_ratio": p.max_joint_ratio[0],
        "max_joint_accel_ratio": p.max_joint_ratio[1],
        "forward_error_mm": p.forward.error_mm,
        "forward_error_deg": p.forward.error_deg,
        "sensitivity": {
            "delta": s.delta,
            "mu_minus": check_json(&s.mu_minus),
            "mu_plus": check_json(&s.mu_plus),
            "d_r_final_d_mu": s.d_r_final_d_mu,
            "normal_minus": check_json(&s.normal_minus),
            "normal_plus": check_json(&s.normal_plus),
        },
        "max_mu": max_mu,
        "vars": p.vars.to_vec(),
        "warm_start": {
            "vars": warm_out.vars().to_vec(),
            "hessian": warm_out.hessian().row_iter()
                .map(|r| r.iter().copied().collect::<Vec<f64>>())
                .collect::<Vec<_>>(),
        },
        "paper": {"t1": 0.64, "t2": 0.29, "t3": 1.33},
    })
}

/// The plan for a terminal.
fn plan_text(args: &PlanArgs, p: &Plan, max_mu: &Option<serde_json::Value>) -> String {
    let s = &p.sensitivity;
    let e = |c: &Result<ForwardCheck, String>| match c {
        Ok(f) => format!("{:.2} mm / {:.2} deg", f.error_mm, f.error_deg),
        Err(e) => format!("failed: {e}"),
    };
    format!(
        "plan ({:?}, mu = {}): T1 = {:.3} s, T2 = {:.3} s, T3 = {:.3} s (paper: 0.64 / 0.29 / 1.33 s)\n\
         solved in {:.1} ms ({} SQP iterations + {} refining, {} evaluations, {} starts{}); max utilization {:.3}\n\
         forward check: {:.4} mm / {:.4} deg\n\
         mu -{d}%: {}; mu +{d}%: {}\n\
         normal force -{d}%: {}; +{d}%: {}\n{}",
        args.objective,
        args.mu,
        p.vars.t1,
        p.vars.t2,
        p.vars.t3,
        p.solve_ms,
        p.iterations,
        p.refine_iterations,
        p.evaluations,
        p.starts,
        args.warm_from
            .as_ref()
            .map(|f| format!(", the first warm from {}", f.display()))
            .unwrap_or_default(),
        p.max_utilization,
        p.forward.error_mm,
        p.forward.error_deg,
        e(&s.mu_minus),
        e(&s.mu_plus),
        e(&s.normal_minus),
        e(&s.normal_plus),
        max_mu
            .as_ref()
            .map(|m| format!("largest feasible mu: {m}\n"))
            .unwrap_or_default(),
        d = s.delta * 100.0,
    )
}
