//! The paper's figures of one closed loop, from its executions: the hand and plate paths
//! planned and simulated with the slide marked (Fig. 11-12), the joints' positions, speeds and
//! accelerations against Table I's limits (Fig. 13), and the relative pose planned vs
//! simulated per iteration (Fig. 14/16).
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::lines::{Curve, LinePanel, Stroke, save_lines};
use crate::arm::ArmConfig;
use crate::error::Result;
use crate::planning::Plan;
use crate::scenario::{IterationRecord, LoopObserver};
use crate::simulation::{ExecutionReport, SimSample};

/// Collects each iteration's execution samples (the loop's observer).
#[derive(Default)]
pub struct RegraspRecorder {
    /// Per iteration: its samples and the plan's slide interval `[T1, T1 + T2]`.
    pub iterations: Vec<(Vec<SimSample>, [f64; 2])>,
}

impl LoopObserver for RegraspRecorder {
    fn iteration(&mut self, _r: &IterationRecord, plan: &Plan, execution: &ExecutionReport) {
        let t1 = plan.vars.t1;
        let samples = execution.samples.iter().filter(|s| s.t >= 0.0).copied();
        self.iterations
            .push((samples.collect(), [t1, t1 + plan.vars.t2]));
    }
}

fn color(k: usize) -> RGBAColor {
    Palette99::pick(k).to_rgba()
}

/// Fig. 14/16: the relative pose `r_fᴮ` (x, y in mm, θ in deg) planned (dashed) and simulated
/// against time, per iteration.
fn relative_pose(rec: &RegraspRecorder, dir: &Path, name: &str) -> Result<[PathBuf; 2]> {
    let unit = [
        ("x (mm)", 1e3),
        ("y (mm)", 1e3),
        ("theta (deg)", 180.0 / std::f64::consts::PI),
    ];
    let panels: Vec<LinePanel> = unit
        .iter()
        .enumerate()
        .map(|(i, (what, scale))| LinePanel {
            title: format!("relative pose {what}"),
            x_desc: "t (s)".into(),
            y_desc: (*what).into(),
            limits: vec![],
            legend_at: SeriesLabelPosition::MiddleRight,
            curves: rec
                .iterations
                .iter()
                .enumerate()
                .flat_map(|(k, (s, _))| {
                    let pts = |f: &dyn Fn(&SimSample) -> f64| -> Vec<(f64, f64)> {
                        s.iter().map(|x| (x.t, scale * f(x))).collect()
                    };
                    [
                        Curve {
                            name: format!("iteration {} planned", k + 1),
                            points: pts(&|x| x.r_b_planned[i]),
                            color: color(k),
                            stroke: Stroke::Dashed,
                        },
                        Curve {
                            name: format!("iteration {} simulated", k + 1),
                            points: pts(&|x| x.r_b[i]),
                            color: color(k),
                            stroke: Stroke::Solid,
                        },
                    ]
                })
                .collect(),
        })
        .collect();
    let title = format!("{name}: relative pose planned (dashed) vs simulated (Fig. 14/16)");
    save_lines(dir, "relative_pose", &title, &panels, 3)
}

/// Fig. 13: the first iteration's joint positions, speeds and accelerations (finite
/// differences of the simulated speeds) with Table I's limits (dashed).
fn joints(rec: &RegraspRecorder, arm: &ArmConfig, dir: &Path, name: &str) -> Result<[PathBuf; 2]> {
    let Some((s, _)) = rec.iterations.first() else {
        return save_lines(dir, "joints", name, &[], 1);
    };
    let qdd: Vec<[f64; 3]> = s
        .windows(2)
        .map(|w| std::array::from_fn(|j| (w[1].qd[j] - w[0].qd[j]) / (w[1].t - w[0].t)))
        .collect();
    let mut panels = Vec::new();
    for j in 0..3 {
        let rows = [
            ("position", "q (rad)", [arm.q_min[j], arm.q_max[j]], {
                s.iter().map(|x| (x.t, x.q[j])).collect::<Vec<_>>()
            }),
            ("speed", "qd (rad/s)", [-arm.qd_max[j], arm.qd_max[j]], {
                s.iter().map(|x| (x.t, x.qd[j])).collect()
            }),
            (
                "acceleration",
                "qdd (rad/s^2)",
                [-arm.qdd_max[j], arm.qdd_max[j]],
                { s.iter().zip(&qdd).map(|(x, a)| (x.t, a[j])).collect() },
            ),
        ];
        for (what, unit, limits, points) in rows {
            panels.push(LinePanel {
                title: format!("joint {} {what}", j + 1),
                x_desc: "t (s)".into(),
                y_desc: unit.into(),
                limits: limits.to_vec(),
                legend_at: SeriesLabelPosition::MiddleRight,
                curves: vec![Curve {
                    name: format!("joint {} {what}", j + 1),
                    points,
                    color: color(j),
                    stroke: Stroke::Solid,
                }],
            });
        }
    }
    let title = format!("{name}: joints of iteration 1 and Table I limits (Fig. 13)");
    save_lines(dir, "joints", &title, &panels, 3)
}

/// Fig. 11-12: the hand's path planned (dashed) and simulated in the plane, and the plate's
/// (the hand pose composed with the grasp), the slide's part drawn in its own colour.
fn paths(rec: &RegraspRecorder, dir: &Path, name: &str) -> Result<[PathBuf; 2]> {
    let Some((s, [t1, t2])) = rec.iterations.first() else {
        return save_lines(dir, "paths", name, &[], 1);
    };
    // the plate's CM in the world: hand position minus R(θ_hand − r_θ) r_xy
    let plate = |h: [f64; 3], r: [f64; 3]| {
        let a = h[2] - r[2];
        let (sn, c) = a.sin_cos();
        (
            1e3 * (h[0] - (c * r[0] - sn * r[1])),
            1e3 * (h[1] - (sn * r[0] + c * r[1])),
        )
    };
    let part = |lo: f64, hi: f64, f: &dyn Fn(&SimSample) -> (f64, f64)| -> Vec<(f64, f64)> {
        s.iter().filter(|x| x.t >= lo && x.t <= hi).map(f).collect()
    };
    let end = f64::INFINITY;
    let hand = |x: &SimSample| (1e3 * x.hand[0], 1e3 * x.hand[1]);
    let plate_sim = |x: &SimSample| plate(x.hand, x.r_b);
    let curves = vec![
        Curve {
            name: "hand planned".into(),
            points: part(0.0, end, &|x| {
                (1e3 * x.hand_planned[0], 1e3 * x.hand_planned[1])
            }),
            color: BLACK.to_rgba(),
            stroke: Stroke::Dashed,
        },
        Curve {
            name: "hand simulated".into(),
            points: part(0.0, end, &hand),
            color: color(0),
            stroke: Stroke::Solid,
        },
        Curve {
            name: "plate simulated".into(),
            points: part(0.0, end, &plate_sim),
            color: color(1),
            stroke: Stroke::Solid,
        },
        Curve {
            name: "plate while the plan slides".into(),
            points: part(*t1, *t2, &plate_sim),
            color: color(2),
            stroke: Stroke::Solid,
        },
    ];
    let panel = LinePanel {
        title: "paths in the plane (x, y)".into(),
        x_desc: "x (mm)".into(),
        y_desc: "y (mm)".into(),
        limits: vec![],
        legend_at: SeriesLabelPosition::MiddleRight,
        curves,
    };
    let title = format!("{name}: hand and plate paths, iteration 1 (Fig. 11-12)");
    save_lines(dir, "paths", &title, &[panel], 1)
}

/// Draws a loop's figures into `dir`: `paths`, `joints` and `relative_pose`.
pub fn regrasp_figures(
    rec: &RegraspRecorder,
    arm: &ArmConfig,
    dir: &Path,
    name: &str,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    files.extend(paths(rec, dir, name)?);
    files.extend(joints(rec, arm, dir, name)?);
    files.extend(relative_pose(rec, dir, name)?);
    Ok(files)
}
