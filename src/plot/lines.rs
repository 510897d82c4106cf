//! Panels of curves against a continuous x (time series, paths, limit-surface sections) in a
//! grid under a title: the regrasp and limit-surface figures' drawing.
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, FONT, legend, plot_err, save};
use crate::error::Result;

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Stroke {
    /// A line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A dot per point, unconnected.
    Dots,
}

/// One curve of a panel.
pub(super) struct Curve {
    pub(super) name: String,
    pub(super) points: Vec<(f64, f64)>,
    pub(super) color: RGBAColor,
    pub(super) stroke: Stroke,
}

/// A panel of curves against a continuous x, with optional horizontal limit lines.
pub(super) struct LinePanel {
    pub(super) title: String,
    pub(super) x_desc: String,
    pub(super) y_desc: String,
    pub(super) curves: Vec<Curve>,
    pub(super) limits: Vec<f64>,
    /// Where the legend goes.
    pub(super) legend_at: SeriesLabelPosition,
}

/// One panel: its limit lines (dashed, black) under its curves, and the legend.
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
        match c.stroke {
            Stroke::Solid => chart.draw_series(LineSeries::new(c.points.clone(), style))?,
            Stroke::Dashed => {
                chart.draw_series(DashedLineSeries::new(c.points.clone(), 5, 4, style))?
            }
            Stroke::Dots => {
                chart.draw_series(c.points.iter().map(|&p| Circle::new(p, 2, color.filled())))?
            }
        }
        .label(&c.name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    legend(&mut chart, p.legend_at.clone())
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
pub(super) fn save_lines(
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
