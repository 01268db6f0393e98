//! SVG figures in one style, with the rules of a figure fit for a review
//! built in (plotters, no font libraries: text is written as SVG `<text>`).
//!
//! # How to use it
//!
//! ```
//! use stewart_opt::report::svg::{render, render_panels, Mark, Plot, Scale, Series};
//! // a line plot: every axis label carries its unit
//! let p = Plot::new("Volume against stroke", "stroke S (in)", "volume (in³)")
//!     .with(Series::new("volume", vec![(1.0, 2.0), (2.0, 16.0), (3.0, 54.0)]))
//!     .log_x()
//!     .log_y(); // or let the data's span choose (Scale::Auto, the default)
//! let svg = render(&p).unwrap();
//! assert!(svg.contains("stroke S (in)"));
//! // two quantities: two panels, one quantity per axis
//! let a = Plot::new("trust radius", "iteration", "radius (scaled)")
//!     .with(Series::new("radius", vec![(0.0, 1.0), (1.0, 0.1)]));
//! let b = Plot::new("violation", "iteration", "violation (relative)")
//!     .with(Series::new("violation", vec![(0.0, 1e-3), (1.0, 1e-9)]));
//! let svg = render_panels("SCP convergence", &[a, b]).unwrap();
//! assert!(svg.contains("violation (relative)"));
//! ```
//!
//! The rules, each enforced here rather than at the call sites:
//! - **Ticks** are chosen here (1, 2, 5 × 10^k) and printed without spurious
//!   digits: never `-0.0`, never `5.0` on an axis whose data are all whole
//!   numbers (counts and iterations get integer ticks automatically, or with
//!   [`Axis::counts`]).
//! - **Log axes** ([`Scale::Auto`], the default) when the data are all
//!   positive and span more than two decades; [`Plot::log_x`]/[`Plot::log_y`]
//!   and [`Plot::linear_y`] force a choice. Decade ticks read `10⁻³`.
//! - **One quantity per axis:** two quantities go in two panels of one
//!   figure ([`render_panels`]), not on one axis.
//! - **Continuous values** (a height, an error) colour points or series
//!   through a continuous colour map (viridis) with a colour bar
//!   ([`Series::with_values`], [`Series::with_value`],
//!   [`Plot::colour_label`]); **categories** take [`COLOURS`], twelve
//!   distinct colours.
//! - **Legends** are drawn outside the data, in a column to the right of
//!   the plotting area; **titles** that do not fit are set smaller or on
//!   two lines.
//! - **Discrete items** (targets, parameters, poses) are [`Mark::Points`];
//!   a parameter axis is named ([`Axis::names`]: one tick per name).
//! - **Error bars** ([`Series::with_errors`], ± half-widths) and **depth
//!   cues** in the 3-D view ([`view_3d`]: far points lighter and smaller,
//!   drawn first).
//! - Non-finite points are dropped; no NaN or inf reaches the SVG.

use super::error::ReportError;
use plotters::prelude::*;

mod axis;
#[cfg(test)]
use axis::is_log;
pub use axis::show;
use axis::{axis_values, nice_step, resolve, tick_text, ticks, Ticked};
use plotters::style::FontTransform;

/// Figure size in pixels (one panel).
pub const SIZE: (u32, u32) = (800, 600);

/// Colours of series and categories, in order: twelve distinct colours
/// (the first eight keep their meaning across figures, e.g. one per
/// constraint kind).
pub const COLOURS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(120, 60, 0),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line through the points (a continuous quantity).
    Line,
    /// A line with a dot at each point (a continuous quantity, sampled).
    LinePoints,
    /// Dots only (discrete items: targets, parameters, poses).
    Points,
}

/// A named series of `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not in the legend).
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub mark: Mark,
    /// Index into [`COLOURS`]; `None` takes the series' position in the plot.
    /// Fixed colours keep one meaning across figures (e.g. one per constraint).
    pub colour: Option<usize>,
    /// A continuous value per point, shown through the colour map (empty: none).
    pub values: Vec<f64>,
    /// One continuous value for the whole series (e.g. the height of a
    /// slice), shown through the colour map.
    pub value: Option<f64>,
    /// Half-widths of vertical error bars per point (empty: none).
    pub errors: Vec<f64>,
    /// Depth per point, 0 nearest to 1 farthest (empty: none): far points
    /// are drawn first, lighter and smaller.
    pub depth: Vec<f64>,
    /// Marker radius in pixels (0: the default, 3).
    pub size: u32,
}

impl Series {
    /// A line with dots.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            mark: Mark::LinePoints,
            colour: None,
            values: Vec::new(),
            value: None,
            errors: Vec::new(),
            depth: Vec::new(),
            size: 0,
        }
    }

    /// Dots only: discrete items.
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series::new(name, points).with_mark(Mark::Points)
    }

    /// The same series in colour `COLOURS[k % 12]`.
    pub fn with_colour(mut self, k: usize) -> Self {
        self.colour = Some(k);
        self
    }

    /// The same series drawn another way.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }

    /// Colour each point by a continuous value (colour map and bar).
    pub fn with_values(mut self, values: Vec<f64>) -> Self {
        self.values = values;
        self
    }

    /// Colour the whole series by one continuous value (colour map and bar).
    pub fn with_value(mut self, value: f64) -> Self {
        self.value = Some(value);
        self
    }

    /// Markers of radius `px` pixels (e.g. small for a background cloud,
    /// large for the few items it is about).
    pub fn with_size(mut self, px: u32) -> Self {
        self.size = px;
        self
    }

    /// Vertical error bars, ± `errors[k]` at point k.
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = errors;
        self
    }
}

/// How an axis maps values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Logarithmic when every value is positive and they span more than
    /// two decades (and are not all whole numbers: indices, counts and
    /// iterations stay linear); linear otherwise.
    #[default]
    Auto,
    /// Linear.
    Linear,
    /// Logarithmic (non-positive values are dropped).
    Log,
}

/// One axis: its scale and tick rule.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// The scale.
    pub scale: Scale,
    /// Integer ticks only (counts). Also chosen automatically when every
    /// value on the axis is a whole number.
    pub counts: bool,
    /// Named positions: tick k (at value k) reads `names[k]` (parameter
    /// axes). Empty: numeric ticks.
    pub names: Vec<String>,
}

/// A 2-D plot: title, axis labels (with units) and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Caption.
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// The series (for scatter plots: one per category).
    pub series: Vec<Series>,
    /// Same scale on both axes (sections of the workspace).
    pub equal_aspect: bool,
    /// The x axis.
    pub x_axis: Axis,
    /// The y axis.
    pub y_axis: Axis,
    /// Label of the colour bar (quantity and unit), shown when a series
    /// carries continuous values.
    pub colour_label: String,
}

impl Plot {
    /// A plot without series.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_aspect: false,
            x_axis: Axis::default(),
            y_axis: Axis::default(),
            colour_label: String::new(),
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Logarithmic x axis.
    pub fn log_x(mut self) -> Self {
        self.x_axis.scale = Scale::Log;
        self
    }

    /// Logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.y_axis.scale = Scale::Log;
        self
    }

    /// Linear y axis, whatever the data's span.
    pub fn linear_y(mut self) -> Self {
        self.y_axis.scale = Scale::Linear;
        self
    }

    /// Name the x positions 0, 1, …: one tick per name (parameter axes).
    pub fn named_x(mut self, names: Vec<String>) -> Self {
        self.x_axis.names = names;
        self
    }

    /// The label of the colour bar (quantity and unit).
    pub fn colour_label(mut self, label: impl Into<String>) -> Self {
        self.colour_label = label.into();
        self
    }

    /// Same scale on both axes.
    pub fn equal(mut self) -> Self {
        self.equal_aspect = true;
        self
    }
}

fn err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Plot(e.to_string())
}

/// The pixel geometry of one panel: where the plotting area and the side
/// column (legend, colour bar) go.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout {
    /// Width of the side column in pixels (0: none).
    side: u32,
    /// Height of the x label area.
    x_area: u32,
    /// Width of the y label area.
    y_area: u32,
}

const LABEL_FONT: u32 = 14;
const DESC_FONT: u32 = 16;

fn text_width(s: &str, size: u32) -> f64 {
    s.chars().count() as f64 * 0.56 * size as f64
}

fn has_colour_values(plot: &Plot) -> bool {
    plot.series
        .iter()
        .any(|s| s.value.is_some() || !s.values.is_empty())
}

fn legend_entries(plot: &Plot) -> Vec<&Series> {
    plot.series.iter().filter(|s| !s.name.is_empty()).collect()
}

fn layout(plot: &Plot) -> Layout {
    let legend = legend_entries(plot)
        .iter()
        .map(|s| text_width(&s.name, LABEL_FONT) + 42.0)
        .fold(0.0, f64::max);
    let bar = if has_colour_values(plot) {
        let l = plot
            .colour_label
            .split_whitespace()
            .map(|w| text_width(w, 13))
            .fold(0.0, f64::max);
        (95.0f64).max(l + 10.0)
    } else {
        0.0
    };
    let side = legend.max(bar).min(300.0).ceil() as u32;
    let names = plot
        .x_axis
        .names
        .iter()
        .map(|s| text_width(s, 11))
        .fold(0.0, f64::max);
    Layout {
        side: if side > 0 { side + 10 } else { 0 },
        x_area: if plot.x_axis.names.is_empty() {
            50
        } else {
            (names + 30.0).clamp(50.0, 140.0) as u32
        },
        y_area: 72,
    }
}

/// The title, fitted to `width` pixels: its font size and one or two lines.
fn fit_title(title: &str, width: f64, size: u32) -> (u32, Vec<String>) {
    for s in [size, size - 2, size - 4] {
        if text_width(title, s) <= width {
            return (s, vec![title.to_string()]);
        }
    }
    let s = size - 4;
    // two lines, broken at the space nearest the middle
    let chars: Vec<char> = title.chars().collect();
    let mid = chars.len() / 2;
    let cut = (0..chars.len())
        .filter(|&i| chars[i] == ' ')
        .min_by_key(|&i| (i as i64 - mid as i64).abs())
        .unwrap_or(mid);
    let a: String = chars[..cut].iter().collect();
    let b: String = chars[cut..].iter().collect();
    (s, vec![a.trim().to_string(), b.trim().to_string()])
}

fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    size: u32,
) -> Result<u32, ReportError> {
    let (w, _) = area.dim_in_pixel();
    let (s, lines) = fit_title(title, w as f64 - 30.0, size);
    let style = TextStyle::from(("sans-serif", s).into_font())
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ))
        .color(&BLACK);
    let mut y = 8;
    for l in &lines {
        area.draw(&Text::new(l.clone(), ((w / 2) as i32, y), style.clone()))
            .map_err(|e| err(format!("{e:?}")))?;
        y += s as i32 + 5;
    }
    Ok(y as u32 + 4)
}

/// Viridis at `t` in [0, 1].
pub fn colour_map(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    RGBColor(
        mix(V[i].0, V[i + 1].0),
        mix(V[i].1, V[i + 1].1),
        mix(V[i].2, V[i + 1].2),
    )
}

fn colour_range(plot: &Plot) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &plot.series {
        for &v in s.values.iter().chain(s.value.iter()) {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + hi.abs()) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo, hi)
}

fn mix_white(c: RGBColor, f: f64) -> RGBColor {
    let m = |a: u8| (a as f64 + f * (255.0 - a as f64)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// Draw one plot into `area` (the title is drawn when `caption` is given
/// at that font size).
fn draw_plot<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &Plot,
    caption: Option<u32>,
    side: Option<u32>,
) -> Result<(), ReportError> {
    if plot.x_label.trim().is_empty() || plot.y_label.trim().is_empty() {
        return Err(ReportError::Plot(format!(
            "figure `{}`: every axis needs a label",
            plot.title
        )));
    }
    let area = match caption {
        Some(size) => {
            let h = draw_title(area, &plot.title, size)?;
            area.split_vertically(h).1
        }
        None => area.clone(),
    };
    let mut lay = layout(plot);
    if let Some(s) = side {
        // panels of one figure share the side column, so their x axes align
        lay.side = s;
    }
    let (w, h) = area.dim_in_pixel();
    let (main, side) = if lay.side > 0 {
        let (m, s) = area.split_horizontally(w.saturating_sub(lay.side));
        (m, Some(s))
    } else {
        (area.clone(), None)
    };
    let (mw, _) = main.dim_in_pixel();
    let px = (mw as f64 - lay.y_area as f64 - 30.0).max(50.0);
    let py = (h as f64 - lay.x_area as f64 - 30.0).max(50.0);
    let mut rx = resolve(&plot.x_axis, &axis_values(plot, true), px);
    let mut ry = resolve(&plot.y_axis, &axis_values(plot, false), py);
    if plot.equal_aspect && !rx.log && !ry.log {
        // widen the narrower range so one unit has the same length on both axes
        let (wx, wy) = (rx.hi - rx.lo, ry.hi - ry.lo);
        let ratio = px / py;
        if wx / wy < ratio {
            let c = 0.5 * (rx.lo + rx.hi);
            rx.lo = c - 0.5 * wy * ratio;
            rx.hi = c + 0.5 * wy * ratio;
            ticks(&plot.x_axis, &axis_values(plot, true), px, &mut rx);
        } else {
            let c = 0.5 * (ry.lo + ry.hi);
            ry.lo = c - 0.5 * wx / ratio;
            ry.hi = c + 0.5 * wx / ratio;
            ticks(&plot.y_axis, &axis_values(plot, false), py, &mut ry);
        }
    }
    let xr = Ticked::of(&rx);
    let yr = Ticked::of(&ry);
    let mut chart = ChartBuilder::on(&main)
        .margin(15)
        .margin_top(8)
        .x_label_area_size(lay.x_area)
        .y_label_area_size(lay.y_area)
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    let xf = |v: &f64| rx.label(*v);
    let yf = |v: &f64| ry.label(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", LABEL_FONT))
        .axis_desc_style(("sans-serif", DESC_FONT))
        .bold_line_style(RGBColor(0, 0, 0).mix(0.12))
        .light_line_style(RGBColor(0, 0, 0).mix(0.04));
    if !plot.x_axis.names.is_empty() {
        mesh.x_label_style(
            ("sans-serif", 11)
                .into_font()
                .transform(FontTransform::Rotate90),
        );
    }
    mesh.draw().map_err(err)?;
    let (c0, c1) = colour_range(plot);
    let cmap = |v: f64| colour_map((v - c0) / (c1 - c0));
    let mut deep: Vec<(f64, (f64, f64), RGBColor)> = Vec::new();
    for (k, s) in plot.series.iter().enumerate() {
        let base = match s.value {
            Some(v) => cmap(v),
            None => COLOURS[s.colour.unwrap_or(k) % COLOURS.len()],
        };
        let pts: Vec<(usize, (f64, f64))> = s
            .points
            .iter()
            .enumerate()
            .filter_map(|(i, &(x, y))| Some((i, (rx.map(x)?, ry.map(y)?))))
            .collect();
        let colour_of = |i: usize| {
            s.values
                .get(i)
                .filter(|v| v.is_finite())
                .map(|&v| cmap(v))
                .unwrap_or(base)
        };
        if matches!(s.mark, Mark::Line | Mark::LinePoints) {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| p.1),
                    base.stroke_width(2),
                ))
                .map_err(err)?;
        }
        for &(i, p) in &pts {
            if let Some(&e) = s.errors.get(i) {
                if e.is_finite() && e > 0.0 {
                    let y = s.points[i].1;
                    let (a, b) = (ry.map(y - e), ry.map(y + e));
                    let a = a.unwrap_or(ry.lo);
                    let b = b.unwrap_or(ry.hi);
                    let c = colour_of(i);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(p.0, a), (p.0, b)],
                            c.stroke_width(1),
                        )))
                        .map_err(err)?;
                    let dx = 0.008 * (rx.hi - rx.lo);
                    for y in [a, b] {
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(p.0 - dx, y), (p.0 + dx, y)],
                                c.stroke_width(1),
                            )))
                            .map_err(err)?;
                    }
                }
            }
        }
        if s.mark == Mark::Line {
            continue;
        }
        if !s.depth.is_empty() {
            for &(i, p) in &pts {
                deep.push((s.depth.get(i).copied().unwrap_or(0.0), p, colour_of(i)));
            }
            continue;
        }
        let r = if s.size > 0 { s.size } else { 3 };
        chart
            .draw_series(
                pts.iter()
                    .map(|&(i, p)| Circle::new(p, r, colour_of(i).filled())),
            )
            .map_err(err)?;
    }
    if !deep.is_empty() {
        // far first: nearer points cover farther ones
        deep.sort_by(|a, b| b.0.total_cmp(&a.0));
        chart
            .draw_series(deep.iter().map(|&(d, p, c)| {
                let d = d.clamp(0.0, 1.0);
                let r = if d > 0.66 {
                    1
                } else if d > 0.33 {
                    2
                } else {
                    3
                };
                Circle::new(p, r, mix_white(c, 0.7 * d).filled())
            }))
            .map_err(err)?;
    }
    if let Some(side) = side {
        draw_side(&side, plot, (c0, c1))?;
    }
    Ok(())
}

/// The legend (top) and the colour bar (below it) in the side column.
fn draw_side<DB: DrawingBackend>(
    side: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &Plot,
    (c0, c1): (f64, f64),
) -> Result<(), ReportError> {
    let e = |e| err(format!("{e:?}"));
    let entries = legend_entries(plot);
    let font = ("sans-serif", LABEL_FONT).into_font().color(&BLACK);
    let mut y = 20i32;
    for s in &entries {
        let k = plot
            .series
            .iter()
            .position(|t| std::ptr::eq(t, *s))
            .unwrap_or(0);
        let c = match s.value {
            Some(v) => colour_map((v - c0) / (c1 - c0)),
            None if !s.values.is_empty() => colour_map(0.5),
            None => COLOURS[s.colour.unwrap_or(k) % COLOURS.len()],
        };
        if s.mark != Mark::Points {
            side.draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2)))
                .map_err(e)?;
        }
        if s.mark != Mark::Line {
            side.draw(&Circle::new((16, y), 3, c.filled())).map_err(e)?;
        }
        side.draw(&Text::new(s.name.clone(), (36, y - 8), font.clone()))
            .map_err(e)?;
        y += 22;
    }
    if !has_colour_values(plot) {
        return Ok(());
    }
    // the colour bar: label, then a vertical gradient with ticks
    let (_, h) = side.dim_in_pixel();
    let mut top = y + 14;
    let small = ("sans-serif", 13).into_font().color(&BLACK);
    let label = if plot.colour_label.is_empty() {
        "value".to_string()
    } else {
        plot.colour_label.clone()
    };
    // wrap the label at spaces to the column width
    let (sw, _) = side.dim_in_pixel();
    let mut line = String::new();
    let mut lines = Vec::new();
    for wd in label.split_whitespace() {
        if !line.is_empty() && text_width(&format!("{line} {wd}"), 13) > sw as f64 - 8.0 {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(wd);
    }
    lines.push(line);
    for l in lines {
        side.draw(&Text::new(l, (4, top), small.clone()))
            .map_err(e)?;
        top += 16;
    }
    top += 6;
    let bottom = (h as i32 - 60).max(top + 60);
    let n = 64;
    for i in 0..n {
        let y0 = bottom - (bottom - top) * i / n;
        let y1 = bottom - (bottom - top) * (i + 1) / n;
        side.draw(&Rectangle::new(
            [(4, y1), (22, y0)],
            colour_map((i as f64 + 0.5) / n as f64).filled(),
        ))
        .map_err(e)?;
    }
    side.draw(&Rectangle::new(
        [(4, top), (22, bottom)],
        BLACK.stroke_width(1),
    ))
    .map_err(e)?;
    let step = nice_step(c1 - c0, 5.0);
    let mut k = (c0 / step).ceil();
    while k * step <= c1 + 1e-12 * step {
        let v = k * step;
        let y = bottom - ((v - c0) / (c1 - c0) * (bottom - top) as f64).round() as i32;
        side.draw(&PathElement::new(
            vec![(22, y), (27, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        side.draw(&Text::new(tick_text(v, step), (30, y - 7), small.clone()))
            .map_err(e)?;
        k += 1.0;
    }
    Ok(())
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Put the figure's title and its axes into the SVG as `<title>` and
/// `<desc>` (read by screen readers and by the figure tests): one line
/// `x: LABEL | y: LABEL` per panel.
fn describe(svg: String, title: &str, panels: &[&Plot]) -> String {
    let Some(end) = svg.find('>').map(|i| i + 1) else {
        return svg;
    };
    let mut meta = format!("\n<title>{}</title>\n<desc>", escape(title));
    for (k, p) in panels.iter().enumerate() {
        if k > 0 {
            meta.push('\n');
        }
        meta.push_str(&format!(
            "x: {} | y: {}",
            escape(&p.x_label),
            escape(&p.y_label)
        ));
        if has_colour_values(p) {
            meta.push_str(&format!(" | colour: {}", escape(&p.colour_label)));
        }
    }
    meta.push_str("</desc>");
    format!("{}{meta}{}", &svg[..end], &svg[end..])
}

/// The axis labels of a figure, from its `<desc>` (see [`render`]):
/// `(x, y)` per panel.
pub fn axes_of(svg: &str) -> Vec<(String, String)> {
    let Some(d) = svg
        .split_once("<desc>")
        .and_then(|(_, r)| r.split_once("</desc>"))
        .map(|(d, _)| d)
    else {
        return Vec::new();
    };
    d.lines()
        .filter_map(|l| {
            let mut parts = l.split(" | ");
            let x = parts.next()?.strip_prefix("x: ")?;
            let y = parts.next()?.strip_prefix("y: ")?;
            Some((x.to_string(), y.to_string()))
        })
        .collect()
}

/// Render a plot to an SVG string.
pub fn render(plot: &Plot) -> Result<String, ReportError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw_plot(&root, plot, Some(22), None)?;
        root.present().map_err(err)?;
    }
    Ok(describe(out, &plot.title, &[plot]))
}

/// Render several plots as panels of one figure, stacked top to bottom
/// under one title (each panel keeps its own title, labels and legend):
/// the way to show two quantities against one x without mixing them on
/// one axis.
pub fn render_panels(title: &str, panels: &[Plot]) -> Result<String, ReportError> {
    let mut out = String::new();
    {
        let n = panels.len().max(1) as u32;
        let height = 60 + n * (SIZE.1 / 2).max(280);
        let root = SVGBackend::with_string(&mut out, (SIZE.0, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let h = draw_title(&root, title, 22)?;
        let body = root.split_vertically(h).1;
        let side = panels.iter().map(|p| layout(p).side).max().unwrap_or(0);
        for (area, plot) in body
            .split_evenly((panels.len().max(1), 1))
            .iter()
            .zip(panels)
        {
            draw_plot(area, plot, Some(17), Some(side))?;
        }
        root.present().map_err(err)?;
    }
    Ok(describe(out, title, &panels.iter().collect::<Vec<_>>()))
}

/// A category of 3-D points for [`view_3d`].
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// Legend entry.
    pub name: String,
    /// The points.
    pub points: Vec<[f64; 3]>,
    /// Index into [`COLOURS`] (see [`Series::colour`]).
    pub colour: Option<usize>,
}

/// A 3-D view: points projected orthographically after turning by
/// `azimuth_deg` about Z and tilting by `elevation_deg`, coloured by
/// category, with a depth cue (far points lighter and smaller, drawn
/// first, so near ones cover them).
pub fn view_3d(
    title: &str,
    clouds: &[Cloud],
    azimuth_deg: f64,
    elevation_deg: f64,
    unit: &str,
) -> Result<String, ReportError> {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    // screen x along the turned x axis, screen y up the tilted z axis;
    // depth grows away from the viewer
    let project = |p: &[f64; 3]| {
        let x = ca * p[0] + sa * p[1];
        let d = -sa * p[0] + ca * p[1];
        ((x, ce * p[2] - se * d), ce * d + se * p[2])
    };
    let depths: Vec<f64> = clouds
        .iter()
        .flat_map(|c| c.points.iter().map(|p| project(p).1))
        .collect();
    let lo = depths.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut plot = Plot::new(
        title,
        format!("screen x ({unit}); view azimuth {}°", show(azimuth_deg)),
        format!("screen y ({unit}); elevation {}°", show(elevation_deg)),
    );
    plot.equal_aspect = true;
    plot.x_axis.scale = Scale::Linear;
    plot.y_axis.scale = Scale::Linear;
    for c in clouds {
        let (pts, depth): (Vec<(f64, f64)>, Vec<f64>) = c
            .points
            .iter()
            .map(|p| {
                let (s, d) = project(p);
                (s, (d - lo) / span)
            })
            .unzip();
        let mut s = Series::points(c.name.clone(), pts);
        s.colour = c.colour;
        s.depth = depth;
        plot.series.push(s);
    }
    render(&plot)
}

/// The texts of an SVG (the contents of its `<text>` elements).
pub fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            t.split_once('>')
                .map(|(_, r)| r.split('<').next().unwrap_or("").trim().to_string())
                .unwrap_or_default()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_lines_legend_and_labels() {
        let plot = Plot::new("t", "x (in)", "V (in³)")
            .with(Series::new("a", vec![(0.0, 1.0), (1.0, 2.0)]))
            .with(Series::new("b", vec![(0.0, 0.0), (1.0, 3.0)]).with_mark(Mark::Points));
        let svg = render(&plot).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("x (in)") && svg.contains("V (in³)"));
        let texts = texts(&svg);
        assert!(
            texts.iter().any(|t| t == "a") && texts.iter().any(|t| t == "b"),
            "legend entries: {texts:?}"
        );
        assert!(svg.contains("<polyline") && svg.contains("<circle"));
    }

    /// The x coordinate of the `<text>` element whose content is `s`.
    fn text_x(svg: &str, s: &str) -> Option<f64> {
        svg.split("<text").skip(1).find_map(|t| {
            let (attrs, rest) = t.split_once('>')?;
            (rest.split('<').next()?.trim() == s).then(|| {
                let a = attrs.split("x=\"").nth(1)?;
                a.split('"').next()?.parse().ok()
            })?
        })
    }

    #[test]
    fn legend_sits_outside_the_plotting_area() {
        // data fill the whole area: the legend goes right of it, past the
        // rightmost x tick label
        let plot = Plot::new("t", "x (in)", "y (in)").with(Series::new(
            "the legend entry",
            (0..=20).map(|k| (k as f64, (k * k) as f64)).collect(),
        ));
        let svg = render(&plot).unwrap();
        let legend = text_x(&svg, "the legend entry").unwrap();
        let tick = text_x(&svg, "20").unwrap();
        assert!(
            legend > tick + 10.0,
            "legend at {legend}, last tick at {tick}"
        );
        let lay = layout(&plot);
        assert!(legend >= (SIZE.0 - lay.side) as f64, "{legend}");
    }

    #[test]
    fn ticks_are_clean() {
        // no -0, no 5.0 on a count axis, decimals only as needed
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(-1e-17), "-1e-17");
        assert_eq!(show(5.0), "5");
        assert_eq!(show(0.01475), "0.01475");
        assert_eq!(tick_text(-1e-17, 0.5), "0");
        assert_eq!(tick_text(2.5, 0.5), "2.5");
        assert_eq!(tick_text(3.0, 1.0), "3");
        let it = Plot::new("t", "iteration", "cost (in²)").with(Series::new(
            "c",
            (0..6).map(|k| (k as f64, 1.0 + k as f64 * 0.1)).collect(),
        ));
        let svg = render(&it).unwrap();
        let t = texts(&svg);
        assert!(t.iter().any(|s| s == "5"), "{t:?}");
        assert!(!t
            .iter()
            .any(|s| s == "5.0" || s == "0.5" || s == "-0" || s.starts_with("-0.0")));
        // a centred range symmetric about 0 has a 0 tick, never -0
        let sym = Plot::new("t", "x (in)", "y (in)")
            .with(Series::points("p", vec![(-1.5, -1.0), (1.5, 1.0)]));
        let t = texts(&render(&sym).unwrap());
        let negative_zero = |s: &String| s.starts_with('-') && s.parse::<f64>() == Ok(0.0);
        assert!(
            t.iter().any(|s| s == "0") && !t.iter().any(negative_zero),
            "{t:?}"
        );
    }

    #[test]
    fn log_axes_follow_the_span() {
        let wide: Vec<(f64, f64)> = (0..8).map(|k| (k as f64, 10f64.powi(-k))).collect();
        let narrow: Vec<(f64, f64)> = (0..8).map(|k| (k as f64, 1.0 + k as f64)).collect();
        let p = Plot::new("t", "iteration", "violation (relative)").with(Series::new("v", wide));
        let ys = axis_values(&p, false);
        assert!(is_log(&p.y_axis, &ys));
        let t = texts(&render(&p).unwrap());
        assert!(t.iter().any(|s| s == "10⁻⁶"), "{t:?}");
        let q = Plot::new("t", "iteration", "y (in)").with(Series::new("v", narrow));
        assert!(!is_log(&q.y_axis, &axis_values(&q, false)));
        // forced log on a log-log fit: the fit and the data are straight
        let f = Plot::new("t", "S (in)", "V (in³)")
            .with(Series::new("v", vec![(0.5, 0.1), (3.0, 30.0)]))
            .log_x()
            .log_y();
        let t = texts(&render(&f).unwrap());
        assert!(t.iter().any(|s| s == "1" || s == "10"), "{t:?}");
    }

    #[test]
    fn continuous_values_get_a_colour_bar_and_categories_distinct_colours() {
        let p = Plot::new("t", "x (in)", "y (in)")
            .with(
                Series::points("grid", vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
                    .with_values(vec![0.1, 0.2, 0.3]),
            )
            .colour_label("rms dl (mm)");
        let svg = render(&p).unwrap();
        assert!(svg.contains("rms dl (mm)"));
        assert!(svg.matches("<rect").count() >= 64, "colour bar");
        // the two ends of the map appear as point colours
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        let up = svg.to_uppercase();
        assert!(up.contains(&hex(colour_map(0.0))) && up.contains(&hex(colour_map(1.0))));
        for (i, a) in COLOURS.iter().enumerate() {
            for b in &COLOURS[i + 1..] {
                let d = (a.0 as f64 - b.0 as f64).powi(2)
                    + (a.1 as f64 - b.1 as f64).powi(2)
                    + (a.2 as f64 - b.2 as f64).powi(2);
                assert!(d.sqrt() > 60.0, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn named_axes_error_bars_and_panels() {
        let names: Vec<String> = (1..=6).map(|k| format!("off{k}")).collect();
        let p = Plot::new("t", "parameter", "error (in)")
            .with(
                Series::points(
                    "identified − actual",
                    (0..6).map(|k| (k as f64, 0.001)).collect(),
                )
                .with_errors(vec![0.0005; 6]),
            )
            .named_x(names);
        let svg = render(&p).unwrap();
        let t = texts(&svg);
        assert!(
            t.iter().any(|s| s == "off1") && t.iter().any(|s| s == "off6"),
            "{t:?}"
        );
        assert!(svg.matches("<polyline").count() + svg.matches("<path").count() >= 6);
        let two = render_panels("two", &[p.clone(), p.clone().linear_y()]).unwrap();
        assert_eq!(texts(&two).iter().filter(|s| *s == "error (in)").count(), 2);
        assert_eq!(
            axes_of(&two),
            vec![("parameter".to_string(), "error (in)".to_string()); 2]
        );
        // an axis without a label is refused
        assert!(render(&Plot::new("t", "", "y (in)")).is_err());
    }

    #[test]
    fn long_titles_fit() {
        let long = "a title far too long to fit on one line of the figure, with many words in it, and more";
        let (s, lines) = fit_title(long, 770.0, 22);
        assert!(lines.len() == 2 && lines.iter().all(|l| text_width(l, s) <= 770.0));
    }

    #[test]
    fn view_3d_projects_every_point_with_depth() {
        let c = Cloud {
            name: "dome".into(),
            points: vec![[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            colour: Some(3),
        };
        let svg = view_3d("v", &[c], 30.0, 20.0, "in").unwrap();
        assert!(svg.matches("<circle").count() >= 3);
        // the fixed colour (COLOURS[3] = #FF7F0E) is used for the legend
        // and the nearest point; farther ones are lighter
        assert!(
            svg.to_uppercase().contains("#FF7F0E"),
            "fixed colour missing"
        );
        assert!(!svg.to_uppercase().contains("#1F77B4"));
        let radii: std::collections::BTreeSet<&str> = svg
            .split("r=\"")
            .skip(1)
            .filter_map(|t| t.split('"').next())
            .collect();
        assert!(radii.len() >= 2, "depth changes the size: {radii:?}");
    }
}
