//! Figures (PNG and SVG) with plotters: a study's panels of median lines with quartile bars,
//! and one loop's figures ([`scenario_figures`]: the regrasp's and the limit surfaces'). Text is
//! drawn with DejaVu Sans embedded in the binary (ab_glyph), so no system font library is
//! needed; PNG is encoded by the `png` crate from plotters' RGB buffer.
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::scenario::Spread;
use crate::study::StudyOutput;

mod limit_surface;
mod lines;
mod regrasp;
pub use limit_surface::limit_surface_figure;
pub use regrasp::{RegraspRecorder, regrasp_figures};

/// One line: a median per x position with its quartiles.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// `(x index, spread)`.
    pub points: Vec<(usize, Spread)>,
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// The x positions' labels (position i at x = i).
    pub x_labels: Vec<String>,
    /// x axis description.
    pub x_desc: String,
    /// y axis description.
    pub y_desc: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// A figure: a title over a grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
}

const FONT: &str = "sans-serif";
const COLUMNS: usize = 4;
const PANEL_PX: (u32, u32) = (360, 260);

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // the embedded font parses (a constant), so this cannot fail at run time
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::SolverFailed {
        solver: "plotters",
        status: e.to_string(),
    }
}

/// Something drawn the same onto either backend.
trait Draw {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

impl Draw for Figure {
    /// The grid of panels and the title.
    fn size(&self) -> (u32, u32) {
        let cols = self.panels.len().clamp(1, COLUMNS) as u32;
        let rows = self.panels.len().div_ceil(COLUMNS).max(1) as u32;
        (cols * PANEL_PX.0, rows * PANEL_PX.1 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(plot_err)?;
        let area = root.titled(&self.title, (FONT, 22)).map_err(plot_err)?;
        let cols = self.panels.len().clamp(1, COLUMNS);
        let rows = self.panels.len().div_ceil(COLUMNS).max(1);
        for (a, p) in area.split_evenly((rows, cols)).iter().zip(&self.panels) {
            draw_panel(a, p).map_err(plot_err)?;
        }
        root.present().map_err(plot_err)
    }
}

impl Figure {
    /// Writes `dir/stem.png` and `dir/stem.svg`; returns their paths.
    pub fn save(&self, dir: &Path, stem: &str) -> Result<[PathBuf; 2]> {
        save(self, dir, stem)
    }
}

/// Writes `figure` as `dir/stem.png` and `dir/stem.svg`; returns their paths.
fn save(figure: &impl Draw, dir: &Path, stem: &str) -> Result<[PathBuf; 2]> {
    register_font();
    let (w, h) = figure.size();
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    figure.draw(&BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area())?;
    let mut svg = String::new();
    figure.draw(&SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area())?;
    let png_path = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));
    let write = |p: &Path, bytes: &[u8]| {
        std::fs::write(p, bytes).map_err(|e| Error::InvalidInput {
            field: p.display().to_string(),
            value: e.to_string(),
            limit: "a writable directory".into(),
        })
    };
    write(&png_path, &encode_png(&rgb, w, h)?)?;
    write(&svg_path, svg.as_bytes())?;
    Ok([png_path, svg_path])
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(plot_err)?;
    writer.write_image_data(rgb).map_err(plot_err)?;
    writer.finish().map_err(plot_err)?;
    Ok(out)
}

/// One panel: per series, quartile bars and the median line, side by side at each x.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let n = p.x_labels.len().max(1) as f64;
    let y_max = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|(_, q)| q.q3))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(48)
        .build_cartesian_2d(-0.5..n - 0.5, 0.0..y_max)?;
    let label = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 {
            p.x_labels.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_labels(p.x_labels.len() + 1)
        .x_label_formatter(&label)
        .x_desc(&p.x_desc)
        .y_desc(&p.y_desc)
        .label_style((FONT, 12))
        .light_line_style(WHITE)
        .draw()?;
    let m = p.series.len();
    for (j, s) in p.series.iter().enumerate() {
        let color = Palette99::pick(j).to_rgba();
        let dx = (j as f64 - (m as f64 - 1.0) / 2.0) * 0.08;
        let at = |x: usize| x as f64 + dx;
        chart.draw_series(s.points.iter().map(|(x, q)| {
            PathElement::new(vec![(at(*x), q.q1), (at(*x), q.q3)], color.stroke_width(2))
        }))?;
        chart
            .draw_series(LineSeries::new(
                s.points.iter().map(|(x, q)| (at(*x), q.median)),
                color.stroke_width(2),
            ))?
            .label(&s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        chart.draw_series(
            s.points
                .iter()
                .map(|(x, q)| Circle::new((at(*x), q.median), 3, color.filled())),
        )?;
    }
    if m > 1 {
        legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
    }
    Ok(())
}

/// A chart with numeric axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The series' legend, framed, over the chart at `at`.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    at: SeriesLabelPosition,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(at)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 11))
        .draw()
}

/// The rows of `out` grouped by factor, in cell order.
fn by_factor(out: &StudyOutput) -> Vec<(&str, Vec<&crate::study::Row>)> {
    let mut groups: Vec<(&str, Vec<&crate::study::Row>)> = Vec::new();
    for r in &out.rows {
        match groups.iter_mut().find(|(f, _)| *f == r.factor) {
            Some((_, v)) => v.push(r),
            None => groups.push((&r.factor, vec![r])),
        }
    }
    groups
}

/// The ultimate error (after the last iteration) against the level, one panel per factor;
/// `deg` for the angle, else the position.
pub fn ultimate_figure(out: &StudyOutput, deg: bool) -> Figure {
    let (what, unit) = if deg {
        ("angle", "deg")
    } else {
        ("position", "mm")
    };
    let panels = by_factor(out)
        .into_iter()
        .map(|(factor, rows)| Panel {
            title: factor.to_string(),
            x_labels: rows.iter().map(|r| r.level.to_string()).collect(),
            x_desc: "level".into(),
            y_desc: format!("final error ({unit})"),
            series: vec![Series {
                name: "median, quartiles".into(),
                points: rows
                    .iter()
                    .enumerate()
                    .filter_map(|(i, r)| {
                        r.ultimate().map(|(mm, dg)| (i, if deg { dg } else { mm }))
                    })
                    .collect(),
            }],
        })
        .collect();
    Figure {
        title: format!(
            "{}: final {what} error after {} iterations ({} trials per level)",
            out.study, out.max_iterations, out.trials
        ),
        panels,
    }
}

/// The position error after each iteration, one line per level, one panel per factor.
pub fn iteration_figure(out: &StudyOutput) -> Figure {
    let panels = by_factor(out)
        .into_iter()
        .map(|(factor, rows)| Panel {
            title: factor.to_string(),
            x_labels: (1..=out.max_iterations).map(|k| k.to_string()).collect(),
            x_desc: "iteration".into(),
            y_desc: "error (mm)".into(),
            series: rows
                .iter()
                .map(|r| Series {
                    name: r.level.to_string(),
                    points: r.error_mm.iter().copied().enumerate().collect(),
                })
                .collect(),
        })
        .collect();
    Figure {
        title: format!(
            "{}: position error after each iteration (median, quartiles)",
            out.study
        ),
        panels,
    }
}

/// Draws a loop's figures into `dir` from its recorded executions: the regrasp's
/// ([`regrasp_figures`]: Fig. 11-14/16) and the scenario's limit surfaces
/// ([`limit_surface_figure`]: Fig. 22); returns the files written.
pub fn scenario_figures(
    rec: &RegraspRecorder,
    scenario: &crate::scenario::Scenario,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let mut files = regrasp_figures(rec, &scenario.arm, dir, &scenario.name)?;
    files.extend(limit_surface_figure(scenario, dir)?);
    Ok(files)
}

/// Draws a study's figures into `dir`: `ultimate_mm`, `ultimate_deg` and `iterations`, each
/// as PNG and SVG; returns the files written.
pub fn study_figures(out: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    files.extend(ultimate_figure(out, false).save(dir, "ultimate_mm")?);
    files.extend(ultimate_figure(out, true).save(dir, "ultimate_deg")?);
    files.extend(iteration_figure(out).save(dir, "iterations")?);
    Ok(files)
}
