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
mod colour;
mod draw;
mod plot;
mod view3d;

pub use axis::show;
#[cfg(test)]
use axis::{axis_values, is_log, tick_text};
use colour::has_colour_values;
pub use colour::{colour_map, COLOURS};
use draw::{draw_plot, draw_title, err, layout};
#[cfg(test)]
use draw::{fit_title, text_width};
pub use plot::{Axis, Mark, Plot, Scale, Series, SIZE};
pub use view3d::{view_3d, Cloud};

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
