//! `slidegrasp one-dof`.
use clap::Args;
use serde_json::json;

use super::{CliError, Report};
use crate::one_dof::{OneDofProblem, iterate, plan, theorem1};

/// Arguments of `one-dof`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct OneDofArgs {
    /// Finger acceleration limit a_f (m/s²), > a_o.
    #[arg(long = "a-f")]
    pub a_f: f64,
    /// Planned friction acceleration a_o = μ₀ f_N (m/s², unit mass), > a.
    #[arg(long = "a-o")]
    pub a_o: f64,
    /// Sticking-phase finger acceleration a (m/s²), > 0.
    #[arg(long = "a")]
    pub a: f64,
    /// Desired relative displacement d_goal = q_o − q_f at the end (m), nonzero, either sign.
    #[arg(long = "d-goal")]
    pub d_goal: f64,
    /// True friction over planned friction, μ/μ₀ (1 = exact model).
    #[arg(long = "mu-ratio", default_value_t = 1.0)]
    pub mu_ratio: f64,
    /// Number of plan-execute iterations (§III-D).
    #[arg(long, default_value_t = 1)]
    pub iterations: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn run(args: &OneDofArgs) -> Result<Report, CliError> {
    let problem = OneDofProblem {
        a_f: args.a_f,
        a_o: args.a_o,
        a: args.a,
        d_goal: args.d_goal,
    };
    crate::error::check::positive("mu-ratio", args.mu_ratio)?;
    if args.iterations == 0 {
        return Err(CliError::Input(
            "invalid iterations = 0: must be >= 1".into(),
        ));
    }
    let p = plan(&problem)?;
    let its = iterate(&problem, args.mu_ratio, args.iterations)?;
    let eps = (args.mu_ratio - 1.0).abs();
    let theorem = if eps > 0.0 && eps < 2.0 / 3.0 {
        let range = theorem1::a_range(eps, args.a_o)?;
        let rho_min = theorem1::rho_min(eps, args.a_o, args.a).ok();
        let rho = theorem1::rho_guaranteed(eps, args.a_o, args.a, args.a_f)
            .ok()
            .flatten();
        Some(json!({
            "epsilon": eps,
            "a_range": [range.0, range.1],
            "rho_min": rho_min,
            "rho_guaranteed": rho,
        }))
    } else {
        None
    };
    let residuals: Vec<f64> = its.iter().map(|i| i.residual).collect();
    let json = json!({
        "t1": p.t1, "t2": p.t2, "t3": p.t3, "t4": p.t4, "total": p.total(),
        "iterations": residuals,
        "executions": its,
        "theorem1": theorem,
    });
    let mut text = format!(
        "1-DOF plan (eq. 5): T1 = {:.6} s, T2 = {:.6} s, T3 = {:.6} s, T4 = {:.6} s (total {:.6} s)\n",
        p.t1,
        p.t2,
        p.t3,
        p.t4,
        p.total()
    );
    text.push_str("iter   d_goal (m)      achieved (m)    residual (m)\n");
    for (k, it) in its.iter().enumerate() {
        text.push_str(&format!(
            "{:>4}   {:+.6e}   {:+.6e}   {:+.6e}\n",
            k + 1,
            it.d_goal,
            it.execution.d_actual,
            it.residual
        ));
    }
    if let Some(t) = json.get("theorem1").filter(|t| !t.is_null()) {
        text.push_str(&format!("Theorem 1: {t}\n"));
    }
    Ok(Report { json, text })
}
