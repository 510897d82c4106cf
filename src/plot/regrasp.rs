//! The paper's figures of one closed loop, from its executions: the hand and plate paths
//! planned and simulated with the slide marked (Fig. 11-12), the joints' positions, speeds and
//! accelerations against Table I's limits (Fig. 13), and the relative pose planned vs
//! simulated per iteration (Fig. 14/16).
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, FONT, legend, plot_err, save};
use crate::arm::ArmConfig;
use crate::error::Result;
use crate::planning::Plan;
use crate::scenario::{IterationRecord, LoopObserver};
use crate::simulation::{ExecutionReport, SimSample};

/// One curve of a time-series panel.
struct Curve {
    name: String,
    points: Vec<(f64, f64)>,
    color: RGBAColor,
    dashed: bool,
}

/// A panel of curves against a continuous x, with optional horizontal limit lines.
struct LinePanel {
    title: String,
    x_desc: String,
    y_desc: String,
    curves: Vec<Curve>,
    limits: Vec<f64>,
}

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

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &LinePanel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pts = || p.curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
        (a.min(q.0), b.max(q.0))
    });
    let ys = pts().map(|q| q.1).chain(p.limits.iter().copied());
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let pad = ((y1 - y0) * 0.08).max(1e-6);
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(&p.x_desc)
        .y_desc(&p.y_desc)
        .label_style((FONT, 12))
        .light_line_style(WHITE)
        .draw()?;
    for &l in &p.limits {
        chart.draw_series(DashedLineSeries::new(
            [(x0, l), (x1, l)],
            6,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))?;
    }
    for c in &p.curves {
        let style = c.color.stroke_width(2);
        let color = c.color;
        if c.dashed {
            chart.draw_series(DashedLineSeries::new(c.points.clone(), 5, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(c.points.clone(), style))?
        }
        .label(&c.name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    legend(&mut chart)
}

/// Panels of curves in a grid under a title.
struct LineFigure<'a> {
    title: &'a str,
    panels: &'a [LinePanel],
    cols: usize,
}

impl Draw for LineFigure<'_> {
    fn size(&self) -> (u32, u32) {
        // a lone panel (the paths) gets room for its title and a readable path
        if self.panels.len() <= 1 {
            return (760, 560);
        }
        let rows = self.panels.len().div_ceil(self.cols);
        (self.cols as u32 * 420, rows as u32 * 280 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(plot_err)?;
        let area = root.titled(self.title, (FONT, 20)).map_err(plot_err)?;
        let rows = self.panels.len().div_ceil(self.cols).max(1);
        for (a, p) in area.split_evenly((rows, self.cols)).iter().zip(self.panels) {
            draw_lines(a, p).map_err(plot_err)?;
        }
        root.present().map_err(plot_err)
    }
}

/// Draws `panels` in a grid of `cols` columns under `title` into `dir/stem.{png,svg}`.
fn save_lines(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[LinePanel],
    cols: usize,
) -> Result<[PathBuf; 2]> {
    save(
        &LineFigure {
            title,
            panels,
            cols,
        },
        dir,
        stem,
    )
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
                            dashed: true,
                        },
                        Curve {
                            name: format!("iteration {} simulated", k + 1),
                            points: pts(&|x| x.r_b[i]),
                            color: color(k),
                            dashed: false,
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
                curves: vec![Curve {
                    name: format!("joint {} {what}", j + 1),
                    points,
                    color: color(j),
                    dashed: false,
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
            dashed: true,
        },
        Curve {
            name: "hand simulated".into(),
            points: part(0.0, end, &hand),
            color: color(0),
            dashed: false,
        },
        Curve {
            name: "plate simulated".into(),
            points: part(0.0, end, &plate_sim),
            color: color(1),
            dashed: false,
        },
        Curve {
            name: "plate while the plan slides".into(),
            points: part(*t1, *t2, &plate_sim),
            color: color(2),
            dashed: false,
        },
    ];
    let panel = LinePanel {
        title: "paths in the plane (x, y)".into(),
        x_desc: "x (mm)".into(),
        y_desc: "y (mm)".into(),
        limits: vec![],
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
