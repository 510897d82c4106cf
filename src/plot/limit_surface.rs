//! Fig. 22: the pads' limit surfaces, the sheared ellipsoid A(γ) the planner uses (eq. 44-52)
//! against the numerically integrated one (eq. 39-43), as sections through the planes of two
//! wrench components ([`crate::pinch::section`]), normalized like the paper's; and both
//! pads' surfaces against the simulated pads' identified wrenches (`identify-ls`).
use std::path::{Path, PathBuf};

use clap::ValueEnum;
use nalgebra::Vector3;
use plotters::prelude::*;

use super::lines::{Curve, LinePanel, Stroke, save_lines};
use crate::error::Result;
use crate::pinch::section::{model_wrench, numeric_wrench, section};
use crate::pinch::{Finger, PinchParams};
use crate::scenario::Scenario;
use crate::simulation::{LsProbe, identify_limit_surface};

/// Points per section.
const POINTS: usize = 48;
/// A probe is drawn in a section when its normalized out-of-plane component is below this.
const NEAR_PLANE: f64 = 0.1;
/// The sections: the wrench component that is zero and the two drawn, `(zero, x, y)`.
const PLANES: [(usize, usize, usize); 3] = [(2, 0, 1), (1, 0, 2), (0, 1, 2)];
const NAMES: [&str; 3] = ["f_x", "f_y", "m_z"];

/// The pad distances drawn for pad 2: the scenario's goal and initial grasps' and γ_max.
fn gammas(s: &Scenario) -> Vec<f64> {
    let mut g = vec![
        s.goal.xy().norm(),
        s.initial.xy().norm(),
        s.pinch.gamma_max(),
    ];
    g.sort_by(f64::total_cmp);
    g.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
    g
}

/// One source's points, per plane of [`PLANES`].
struct Source {
    name: String,
    points: [Vec<Vector3<f64>>; 3],
    color: RGBAColor,
    stroke: Stroke,
}

/// One row of three sections, normalized by `scale`.
struct Row {
    label: String,
    scale: Vector3<f64>,
    sources: Vec<Source>,
}

impl Row {
    /// The normalized axis of component k.
    fn axis(&self, k: usize) -> String {
        let unit = if k == 2 { "mu f_N a" } else { "mu f_N" };
        format!("{} / ({unit})", NAMES[k])
    }

    fn panels(&self) -> Vec<LinePanel> {
        let n = |w: &Vector3<f64>, k: usize| w[k] / self.scale[k];
        PLANES
            .iter()
            .enumerate()
            .map(|(i, &(zero, x, y))| LinePanel {
                title: format!("{}: {} = 0", self.label, NAMES[zero]),
                x_desc: self.axis(x),
                y_desc: self.axis(y),
                limits: vec![],
                legend_at: SeriesLabelPosition::MiddleMiddle,
                curves: self
                    .sources
                    .iter()
                    .map(|src| Curve {
                        name: src.name.clone(),
                        points: src.points[i].iter().map(|w| (n(w, x), n(w, y))).collect(),
                        color: src.color,
                        stroke: src.stroke,
                    })
                    .collect(),
            })
            .collect()
    }
}

/// The sections of A(γ) (green line) and of the integrated surface (blue dots) of
/// `fingers` at γ.
fn model_and_numeric(p: &PinchParams, fingers: &[Finger], gamma: f64) -> Result<[Source; 2]> {
    let model = model_wrench(p, fingers, gamma)?;
    let numeric = numeric_wrench(p, fingers, gamma);
    let mut m: [Vec<Vector3<f64>>; 3] = Default::default();
    let mut q: [Vec<Vector3<f64>>; 3] = Default::default();
    for (i, &(zero, _, _)) in PLANES.iter().enumerate() {
        m[i] = section(&model, zero, p.a, POINTS)?;
        // closed: the first point again at the end
        m[i].push(m[i][0]);
        q[i] = section(&numeric, zero, p.a, POINTS)?;
    }
    Ok([
        Source {
            name: "A(gamma), eq. 44-52".into(),
            points: m,
            color: GREEN.mix(0.9),
            stroke: Stroke::Solid,
        },
        Source {
            name: "integrated, eq. 39-43".into(),
            points: q,
            color: BLUE.mix(0.9),
            stroke: Stroke::Dots,
        },
    ])
}

/// The simulated pads' measured wrenches within [`NEAR_PLANE`] of each plane.
fn probes_near(probes: &[LsProbe], scale: &Vector3<f64>, pad_model: &str) -> Source {
    let near = |zero: usize| -> Vec<Vector3<f64>> {
        probes
            .iter()
            .map(|q| Vector3::from(q.measured))
            .filter(|w| (w[zero] / scale[zero]).abs() < NEAR_PLANE)
            .collect()
    };
    Source {
        name: format!("simulated {pad_model} (identify-ls)"),
        points: PLANES.map(|(zero, _, _)| near(zero)),
        color: RED.mix(0.9),
        stroke: Stroke::Dots,
    }
}

/// Pad 2 at each of [`gammas`] (Fig. 22), then both pads at the initial grasp's γ with the
/// simulated pads' wrenches near each plane.
fn rows(s: &Scenario) -> Result<Vec<Row>> {
    let p = s.pinch;
    let mut rows = Vec::new();
    for gamma in gammas(s) {
        let f = p.mu * p.f_n2();
        rows.push(Row {
            label: format!("pad 2, gamma {:.1} mm", 1e3 * gamma),
            scale: Vector3::new(f, f, f * p.a),
            sources: model_and_numeric(&p, &[Finger::Two], gamma)?.into(),
        });
    }
    let tb = s.testbed_params();
    let world = PinchParams {
        mu: tb.mu_true,
        ..tb.pinch
    };
    let gamma = s.initial.xy().norm();
    let f = world.mu * (world.f_n1().abs() + world.f_n2());
    let scale = Vector3::new(f, f, f * world.a);
    let pad_model = tb
        .pad_model
        .to_possible_value()
        .map_or_else(String::new, |v| v.get_name().to_string());
    let mut sources: Vec<Source> =
        model_and_numeric(&world, &[Finger::One, Finger::Two], gamma)?.into();
    sources.push(probes_near(
        &identify_limit_surface(&tb, gamma)?,
        &scale,
        &pad_model,
    ));
    rows.push(Row {
        label: format!("both pads, gamma {:.1} mm", 1e3 * gamma),
        scale,
        sources,
    });
    Ok(rows)
}

/// Draws `limit_surface.{png,svg}` into `dir` for `scenario`'s pinch: pad 2's sections at
/// the goal's, the initial grasp's and the largest pad distance, and both pads' at the
/// initial grasp's against the simulated pads (the scenario's pad model and μ_true).
pub fn limit_surface_figure(scenario: &Scenario, dir: &Path) -> Result<[PathBuf; 2]> {
    let panels: Vec<LinePanel> = rows(scenario)?.iter().flat_map(Row::panels).collect();
    let title = format!(
        "{}: limit surfaces, A(gamma) vs integrated vs simulated (Fig. 22; normalized)",
        scenario.name
    );
    save_lines(dir, "limit_surface", &title, &panels, 3)
}
