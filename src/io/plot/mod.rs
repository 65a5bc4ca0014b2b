//! SVG figures a person can read: a grid of panels, each with a title, axis labels, tick
//! labels, a legend, line or point series and shaded bands (e.g. reference mean ± SD).
//!
//! Text is written as SVG `<text>` elements, so the `ttf` feature of `plotters` is not needed.
//! Without it, plotters lays text out with a built-in size estimate, and the SVG viewer renders
//! the glyphs with its own `sans-serif` font.
//!
//! Robustness:
//! - A panel with no data gets the range 0..1, or its fixed ranges.
//! - A constant series has its zero range padded.
//! - Points whose coordinates are not finite are skipped; a line is broken at them.
//! - Lines are clipped to a fixed range.
//! - Series or bands whose arrays differ in length, and fixed ranges that are not finite
//!   increasing intervals, are errors, not panics.
//!
//! The parts: this file (the figure model, rendering, drawing a panel), `axes.rs` (ranges,
//! ticks and their labels), `clip.rs` (clipping lines and bands to a panel), `tests.rs`.

use std::path::Path;

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;

use super::{IoError, file_error};

mod axes;
pub mod bars;
mod clip;
#[cfg(test)]
mod tests;

use axes::*;
use clip::*;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A solid line, 2 px wide.
    #[default]
    Solid,
    /// A dashed line, 2 px wide.
    Dashed,
    /// A dotted line (2 px dots), 2 px wide.
    Dotted,
    /// A line of long dashes, 2 px wide.
    LongDashed,
    /// Filled circles of radius 3 px, not joined.
    Points,
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// In a strip below the axes, outside the data (entries in rows, wrapped to the
    /// panel's width).
    #[default]
    Below,
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    /// No legend.
    Hidden,
}

/// The colours that series and bands use, by index (taken modulo the length). This is the
/// Okabe–Ito palette, which stays distinguishable for the common colour-vision deficiencies.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

fn palette(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Dash and gap lengths [px] of a broken line style.
fn dash_pattern(style: Style) -> (u32, u32) {
    match style {
        Style::Dotted => (2, 4),
        Style::LongDashed => (14, 5),
        _ => (6, 4),
    }
}

/// One curve (or point cloud) in a panel. `x` and `y` must have the same length.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend text. An empty name gives no legend entry.
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: Style,
    /// An index into [`PALETTE`].
    pub colour: usize,
}

impl Series {
    /// A solid series in colour 0.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style: Style::Solid,
            colour: 0,
        }
    }

    /// The same series drawn in `style`.
    pub fn with_style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The same series in palette colour `colour`.
    pub fn with_colour(mut self, colour: usize) -> Self {
        self.colour = colour;
        self
    }
}

/// A shaded region between `lower` and `upper` over `x`, e.g. a reference mean ± 1 SD. The
/// three arrays must have the same length. The band is drawn beneath all series.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The legend text. An empty name gives no legend entry.
    pub name: String,
    pub x: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// An index into [`PALETTE`]. The fill is this colour at 20 % opacity, the two edges
    /// thin lines of it at 60 %, so that the band stays visible in greyscale print.
    pub colour: usize,
}

impl Band {
    /// A band in colour 6 (black, so grey once it is shaded).
    pub fn new(name: impl Into<String>, x: Vec<f64>, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            lower,
            upper,
            colour: 6,
        }
    }

    /// The band `mean ± k·sd`.
    pub fn mean_sd(name: impl Into<String>, x: Vec<f64>, mean: &[f64], sd: &[f64], k: f64) -> Self {
        let lower = mean.iter().zip(sd).map(|(m, s)| m - k * s).collect();
        let upper = mean.iter().zip(sd).map(|(m, s)| m + k * s).collect();
        Self::new(name, x, lower, upper)
    }

    /// The same band in palette colour `colour`.
    pub fn with_colour(mut self, colour: usize) -> Self {
        self.colour = colour;
        self
    }
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
    /// A fixed x range `(min, max)`. `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// A fixed y range `(min, max)`. `None` fits the data, with 5 % padding.
    pub y_range: Option<(f64, f64)>,
    /// The distance between x ticks. `None` picks a round step (1, 2, 2.5 or 5 × 10^k).
    pub x_tick_step: Option<f64>,
    /// The distance between y ticks. `None` picks a round step.
    pub y_tick_step: Option<f64>,
    pub legend: LegendPosition,
    /// Draw x and y to the same scale (one unit is as long on both axes): the ranges are
    /// widened about their centres to fill the plotting area. For geometry (a crank circle
    /// must be a circle).
    pub equal_aspect: bool,
}

impl Panel {
    /// A panel against crank angle: x label `"crank angle [deg]"`, x range 0–360, ticks every
    /// 90°. The y range fits the data.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: "crank angle [deg]".to_owned(),
            y_label: y_label.into(),
            series: Vec::new(),
            bands: Vec::new(),
            x_range: Some((0.0, 360.0)),
            y_range: None,
            x_tick_step: Some(90.0),
            y_tick_step: None,
            legend: LegendPosition::Below,
            equal_aspect: false,
        }
    }

    /// Replaces the crank-angle x axis with another one.
    pub fn with_x_axis(
        mut self,
        label: impl Into<String>,
        range: Option<(f64, f64)>,
        tick_step: Option<f64>,
    ) -> Self {
        self.x_label = label.into();
        self.x_range = range;
        self.x_tick_step = tick_step;
        self
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a band (builder style).
    pub fn with_band(mut self, band: Band) -> Self {
        self.bands.push(band);
        self
    }
}

/// A figure: a title over a grid of panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    /// A smaller line under the title (e.g. the numerical method and mesh); empty for none.
    pub caption: String,
    pub panels: Vec<Panel>,
    /// The number of panel columns (at least 1, and no more than the number of panels).
    pub columns: usize,
    /// The size of each panel in pixels (width, height).
    pub panel_size: (u32, u32),
}

impl Figure {
    /// A figure with 2 columns of 480 × 320 px panels.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            caption: String::new(),
            panels: Vec::new(),
            columns: 2,
            panel_size: (480, 320),
        }
    }

    /// Sets the number of columns (builder style).
    pub fn with_columns(mut self, columns: usize) -> Self {
        self.columns = columns;
        self
    }

    /// Sets the caption line under the title (builder style).
    pub fn with_caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }

    /// Adds a panel (builder style).
    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }
}

const FONT: &str = "sans-serif";
const FIGURE_TITLE_HEIGHT: u32 = 40;
const FIGURE_CAPTION_HEIGHT: u32 = 24;

/// Renders `figure` to SVG text.
pub fn render_svg(figure: &Figure) -> Result<String, IoError> {
    let layouts = figure
        .panels
        .iter()
        .map(PanelLayout::new)
        .collect::<Result<Vec<_>, _>>()?;
    let n = figure.panels.len();
    let columns = figure.columns.clamp(1, n.max(1));
    let rows = n.div_ceil(columns);
    let (pw, ph) = (figure.panel_size.0.max(100), figure.panel_size.1.max(80));
    let title_h = if figure.title.is_empty() {
        0
    } else {
        FIGURE_TITLE_HEIGHT
    } + if figure.caption.is_empty() {
        0
    } else {
        FIGURE_CAPTION_HEIGHT
    };
    let width = pw * columns as u32;
    let height = (ph * rows as u32 + title_h).max(1);

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut body = if figure.title.is_empty() {
            root.clone()
        } else {
            root.titled(&figure.title, (FONT, 26)).map_err(plot_err)?
        };
        if !figure.caption.is_empty() {
            body = body
                .titled(
                    &figure.caption,
                    (FONT, 15).into_font().color(&BLACK.mix(0.7)),
                )
                .map_err(plot_err)?;
        }
        if n > 0 {
            let cells = body.split_evenly((rows, columns));
            for ((panel, layout), cell) in figure.panels.iter().zip(&layouts).zip(&cells) {
                draw_panel(cell, panel, layout)?;
            }
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Renders `figure` and writes it to `path` (replacing the file). The parent directory must
/// exist.
pub fn write_svg(path: impl AsRef<Path>, figure: &Figure) -> Result<(), IoError> {
    let path = path.as_ref();
    let svg = render_svg(figure)?;
    std::fs::write(path, svg).map_err(|e| file_error(path, e))
}

fn plot_err<E: std::fmt::Display>(e: E) -> IoError {
    IoError::Plot(e.to_string())
}

/// What a legend entry shows beside its text.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mark {
    /// A band's fill swatch (palette colour).
    Band(usize),
    /// A series' line or point, in its style and palette colour.
    Line(Style, usize),
}

/// The named bands and series of a panel, in drawing order.
fn legend_entries(panel: &Panel) -> Vec<(String, Mark)> {
    panel
        .bands
        .iter()
        .filter(|b| !b.name.is_empty())
        .map(|b| (b.name.clone(), Mark::Band(b.colour)))
        .chain(
            panel
                .series
                .iter()
                .filter(|s| !s.name.is_empty())
                .map(|s| (s.name.clone(), Mark::Line(s.style, s.colour))),
        )
        .collect()
}

/// Height of one row of the legend strip [px].
const LEGEND_ROW_PX: i32 = 20;
/// Estimated advance of one character of the 14 px legend font [px] (plotters lays out text
/// without the font's metrics; this errs wide so that entries do not overlap).
const LEGEND_CHAR_PX: f64 = 7.6;
/// Width of an entry's mark and the gap to its text [px].
const LEGEND_MARK_PX: i32 = 26;
/// Space between entries in a row [px].
const LEGEND_GAP_PX: i32 = 18;
/// The strip starts under the plotting area (after the y label area and margin).
const LEGEND_LEFT_PX: i32 = 72;

/// The entries of the legend strip laid out in rows that fit `width` px: (entry, x) per row.
fn legend_rows(entries: &[(String, Mark)], width: i32) -> Vec<Vec<(usize, i32)>> {
    let mut rows: Vec<Vec<(usize, i32)>> = Vec::new();
    let mut x = LEGEND_LEFT_PX;
    for (k, (name, _)) in entries.iter().enumerate() {
        let w = LEGEND_MARK_PX + (name.chars().count() as f64 * LEGEND_CHAR_PX).ceil() as i32;
        if rows.is_empty() || (x + w > width && x > LEGEND_LEFT_PX) {
            rows.push(Vec::new());
            x = LEGEND_LEFT_PX;
        }
        rows.last_mut().expect("a row").push((k, x));
        x += w + LEGEND_GAP_PX;
    }
    rows
}

/// Draw an entry's mark with its left end at (x, y) (pixels of `area`).
fn draw_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    mark: Mark,
    x: i32,
    y: i32,
) -> Result<(), IoError> {
    match mark {
        Mark::Band(c) => {
            area.draw(&Rectangle::new(
                [(x, y - 6), (x + 20, y + 6)],
                palette(c).mix(0.2).filled(),
            ))
            .map_err(plot_err)?;
            for yy in [y - 6, y + 6] {
                area.draw(&PathElement::new(
                    vec![(x, yy), (x + 20, yy)],
                    palette(c).mix(0.6),
                ))
                .map_err(plot_err)?;
            }
        }
        Mark::Line(Style::Points, c) => {
            area.draw(&Circle::new((x + 10, y), 3, palette(c).filled()))
                .map_err(plot_err)?;
        }
        Mark::Line(style, c) => {
            let line = palette(c).stroke_width(2);
            let dashes: &[(i32, i32)] = match style {
                Style::Dashed => &[(0, 7), (12, 20)],
                Style::Dotted => &[(0, 2), (6, 8), (12, 14), (18, 20)],
                Style::LongDashed => &[(0, 13)],
                _ => &[(0, 20)],
            };
            for &(a, b) in dashes {
                area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], line))
                    .map_err(plot_err)?;
            }
        }
    }
    Ok(())
}

/// The ranges of `layout` widened about their centres so that one unit has the same length
/// in pixels on both axes of a `w` × `h` px plotting area.
fn equal_aspect_ranges(x: (f64, f64), y: (f64, f64), w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (ux, uy) = ((x.1 - x.0) / w.max(1.0), (y.1 - y.0) / h.max(1.0));
    let widen = |r: (f64, f64), span: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - 0.5 * span, c + 0.5 * span)
    };
    if ux > uy {
        (x, widen(y, ux * h))
    } else {
        (widen(x, uy * w), y)
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    layout: &PanelLayout,
) -> Result<(), IoError> {
    let (area_w, area_h) = area.dim_in_pixel();
    let entries = legend_entries(panel);
    let below = panel.legend == LegendPosition::Below && !entries.is_empty();
    let rows = if below {
        legend_rows(&entries, area_w as i32 - 16)
    } else {
        Vec::new()
    };
    let strip_h = if below {
        rows.len() as i32 * LEGEND_ROW_PX + 4
    } else {
        0
    };
    let (plot_area, strip) = area.split_vertically((area_h as i32 - strip_h).max(40));
    // An equal-aspect panel draws its title itself, so that the plotting area's size is known
    // before the chart is built (plotting area = area − margins − label areas).
    let (chart_area, own_title) = if panel.equal_aspect && !panel.title.is_empty() {
        (
            plot_area
                .titled(&panel.title, (FONT, 19))
                .map_err(plot_err)?,
            true,
        )
    } else {
        (plot_area.clone(), false)
    };
    let equal_layout;
    let layout = if panel.equal_aspect {
        let (w, h) = chart_area.dim_in_pixel();
        let (x, y) = equal_aspect_ranges(
            layout.x,
            layout.y,
            w as f64 - 8.0 - 16.0 - 64.0,
            h as f64 - 8.0 - 8.0 - 42.0,
        );
        let mut fixed = panel.clone();
        fixed.x_range = Some(x);
        fixed.y_range = Some(y);
        fixed.x_tick_step = None;
        fixed.y_tick_step = None;
        fixed.equal_aspect = false;
        equal_layout = PanelLayout::new(&fixed)?;
        &equal_layout
    } else {
        layout
    };
    if below {
        for (r, row) in rows.iter().enumerate() {
            let y = r as i32 * LEGEND_ROW_PX + LEGEND_ROW_PX / 2;
            for &(k, x) in row {
                draw_mark(&strip, entries[k].1, x, y)?;
                strip
                    .draw(&Text::new(
                        entries[k].0.clone(),
                        (x + LEGEND_MARK_PX, y - 8),
                        (FONT, 14),
                    ))
                    .map_err(plot_err)?;
            }
        }
    }
    let mut builder = ChartBuilder::on(&chart_area);
    builder
        .margin(8)
        .margin_right(16)
        .x_label_area_size(42)
        .y_label_area_size(64);
    if !panel.title.is_empty() && !own_title {
        builder.caption(&panel.title, (FONT, 19));
    }
    let mut chart = builder
        .build_cartesian_2d(
            TickAxis::new(layout.x, layout.x_ticks.clone()),
            TickAxis::new(layout.y, layout.y_ticks.clone()),
        )
        .map_err(plot_err)?;

    let (xf, yf) = (layout.x_format, layout.y_format);
    let x_fmt = move |v: &f64| tick_label(*v, xf);
    let y_fmt = move |v: &f64| tick_label(*v, yf);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(TRANSPARENT)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(plot_err)?;

    let mut any_legend = false;
    for band in &panel.bands {
        let fill = palette(band.colour).mix(0.2).filled();
        for poly in band_polygons(band, layout.x, layout.y) {
            chart
                .draw_series(std::iter::once(Polygon::new(poly, fill)))
                .map_err(plot_err)?;
        }
        // The edges, so that the band survives greyscale print.
        let edge = palette(band.colour).mix(0.6).stroke_width(1);
        for bound in [&band.lower, &band.upper] {
            let points: Vec<(f64, f64)> =
                band.x.iter().copied().zip(bound.iter().copied()).collect();
            for run in clipped_runs(&points, layout.x, layout.y) {
                chart
                    .draw_series(LineSeries::new(run, edge))
                    .map_err(plot_err)?;
            }
        }
        if !band.name.is_empty() && !below {
            any_legend = true;
            chart
                .draw_series(std::iter::empty::<Polygon<(f64, f64)>>())
                .map_err(plot_err)?
                .label(band.name.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill));
        }
    }

    for series in &panel.series {
        let colour = palette(series.colour);
        let line = colour.stroke_width(2);
        let points: Vec<(f64, f64)> = series
            .x
            .iter()
            .copied()
            .zip(series.y.iter().copied())
            .collect();
        match series.style {
            Style::Solid => {
                for run in clipped_runs(&points, layout.x, layout.y) {
                    chart
                        .draw_series(LineSeries::new(run, line))
                        .map_err(plot_err)?;
                }
            }
            Style::Dashed | Style::Dotted | Style::LongDashed => {
                let (dash, gap) = dash_pattern(series.style);
                for run in clipped_runs(&points, layout.x, layout.y) {
                    chart
                        .draw_series(DashedLineSeries::new(run, dash, gap, line))
                        .map_err(plot_err)?;
                }
            }
            Style::Points => {
                let inside = points.into_iter().filter(|&(x, y)| {
                    x.is_finite()
                        && y.is_finite()
                        && (layout.x.0..=layout.x.1).contains(&x)
                        && (layout.y.0..=layout.y.1).contains(&y)
                });
                chart
                    .draw_series(inside.map(|p| Circle::new(p, 3, colour.filled())))
                    .map_err(plot_err)?;
            }
        }
        if series.name.is_empty() || below {
            continue;
        }
        any_legend = true;
        let anno = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(plot_err)?;
        anno.label(series.name.as_str());
        match series.style {
            Style::Solid => {
                anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], line));
            }
            Style::Dashed => {
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (7, 0)], line)
                        + PathElement::new(vec![(12, 0), (20, 0)], line)
                });
            }
            Style::Dotted => {
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (2, 0)], line)
                        + PathElement::new(vec![(6, 0), (8, 0)], line)
                        + PathElement::new(vec![(12, 0), (14, 0)], line)
                        + PathElement::new(vec![(18, 0), (20, 0)], line)
                });
            }
            Style::LongDashed => {
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y)) + PathElement::new(vec![(0, 0), (13, 0)], line)
                });
            }
            Style::Points => {
                anno.legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            }
        }
    }

    let position = match panel.legend {
        LegendPosition::Below => return Ok(()),
        LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
        LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
        LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
        LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
        LegendPosition::Hidden => return Ok(()),
    };
    if any_legend {
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 14))
            .draw()
            .map_err(plot_err)?;
    }
    Ok(())
}
