//! Drawing one panel: its layout (plotting area, label areas, the side
//! column for the legend and the colour bar), the fitted title, the axes
//! with their ticks, the series, the legend and the colour bar.

use super::axis::{axis_values, nice_step, resolve, tick_text, ticks, Ticked};
use super::colour::{colour_map, colour_range, has_colour_values, mix_white, COLOURS};
use super::{Mark, Plot, Series};
use crate::report::error::ReportError;
use plotters::prelude::*;
use plotters::style::FontTransform;

pub(super) fn err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Plot(e.to_string())
}

/// The pixel geometry of one panel: where the plotting area and the side
/// column (legend, colour bar) go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Layout {
    /// Width of the side column in pixels (0: none).
    pub(super) side: u32,
    /// Height of the x label area.
    pub(super) x_area: u32,
    /// Width of the y label area.
    pub(super) y_area: u32,
}

const LABEL_FONT: u32 = 14;
const DESC_FONT: u32 = 16;

pub(super) fn text_width(s: &str, size: u32) -> f64 {
    s.chars().count() as f64 * 0.56 * size as f64
}

pub(super) fn legend_entries(plot: &Plot) -> Vec<&Series> {
    plot.series.iter().filter(|s| !s.name.is_empty()).collect()
}

pub(super) fn layout(plot: &Plot) -> Layout {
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
pub(super) fn fit_title(title: &str, width: f64, size: u32) -> (u32, Vec<String>) {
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

pub(super) fn draw_title<DB: DrawingBackend>(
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

/// Draw one plot into `area` (the title is drawn when `caption` is given
/// at that font size).
pub(super) fn draw_plot<DB: DrawingBackend>(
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
pub(super) fn draw_side<DB: DrawingBackend>(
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
