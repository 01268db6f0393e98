//! SVG figures in one style (plotters, no font libraries: text is written as
//! SVG `<text>` elements): line plots of several named series with a
//! legend, scatter plots coloured by category, and a projected 3-D view.

use super::ReportError;
use plotters::prelude::*;

/// Figure size in pixels.
pub const SIZE: (u32, u32) = (800, 600);

/// Colours of series and categories, in order.
pub const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line through the points.
    Line,
    /// A line with a dot at each point.
    LinePoints,
    /// Dots only.
    Points,
}

/// A named series of `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub mark: Mark,
    /// Index into [`COLOURS`]; `None` takes the series' position in the plot.
    /// Fixed colours keep one meaning across figures (e.g. one per constraint).
    pub colour: Option<usize>,
}

impl Series {
    /// A line with dots.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            mark: Mark::LinePoints,
            colour: None,
        }
    }

    /// The same series in colour `COLOURS[k % 8]`.
    pub fn with_colour(mut self, k: usize) -> Self {
        self.colour = Some(k);
        self
    }

    /// The same series drawn another way.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }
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
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

fn err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Plot(e.to_string())
}

/// Fraction of the plot height the legend box takes.
fn legend_height(plot: &Plot) -> f64 {
    (0.045 + 0.038 * plot.series.len() as f64).min(0.6)
}

/// The corner of the plotting area where the legend covers the least data:
/// the one whose box (40 % of the width, [`legend_height`] high) holds the
/// fewest points and segment quarter points; upper right on a tie. Also
/// returns how many it covers there.
fn legend_corner(
    plot: &Plot,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> (SeriesLabelPosition, usize) {
    let fw = 0.4;
    let fh = legend_height(plot);
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let inside = |(x, y): (f64, f64), right: bool, upper: bool| {
        let u = (x - x0) / (x1 - x0);
        let v = (y - y0) / (y1 - y0);
        (if right { u >= 1.0 - fw } else { u <= fw })
            && (if upper { v >= 1.0 - fh } else { v <= fh })
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, right, upper) in corners {
        let mut n = 0;
        for s in &plot.series {
            let pts = &s.points;
            n += pts.iter().filter(|&&p| inside(p, right, upper)).count();
            if s.mark != Mark::Points {
                for w in pts.windows(2) {
                    for f in [0.25, 0.5, 0.75] {
                        let p = (
                            w[0].0 + f * (w[1].0 - w[0].0),
                            w[0].1 + f * (w[1].1 - w[0].1),
                        );
                        n += inside(p, right, upper) as usize;
                    }
                }
            }
        }
        if n < best.0 {
            best = (n, pos);
        }
    }
    (best.1, best.0)
}

fn bounds(plot: &Plot) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &plot.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
            }
        }
    }
    if !b.0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |lo: f64, hi: f64| {
        let w = (hi - lo).max(1e-9 * (1.0 + hi.abs()));
        (lo - 0.05 * w, hi + 0.05 * w)
    };
    let (x0, x1) = pad(b.0, b.1);
    let (y0, y1) = pad(b.2, b.3);
    if plot.equal_aspect {
        // widen the narrower range so one unit has the same length on both
        // axes of the plotting area (about 700 × 500 pixels)
        let (w, h) = (x1 - x0, y1 - y0);
        let ratio = 700.0 / 500.0;
        if w / h < ratio {
            let c = 0.5 * (x0 + x1);
            return (c - 0.5 * h * ratio, c + 0.5 * h * ratio, y0, y1);
        }
        let c = 0.5 * (y0 + y1);
        return (x0, x1, c - 0.5 * w / ratio, c + 0.5 * w / ratio);
    }
    (x0, x1, y0, y1)
}

/// Render a plot to an SVG string.
pub fn render(plot: &Plot) -> Result<String, ReportError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (x0, x1, y0, mut y1) = bounds(plot);
        let (mut corner, covered) = legend_corner(plot, (x0, x1, y0, y1));
        if covered > 0 && !plot.equal_aspect && !plot.series.is_empty() {
            // Every corner holds data: raise the top so the legend sits above it.
            y1 = y0 + (y1 - y0) / (1.0 - legend_height(plot));
            corner = SeriesLabelPosition::UpperRight;
        }
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(plot.x_label.as_str())
            .y_desc(plot.y_label.as_str())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(err)?;
        for (k, s) in plot.series.iter().enumerate() {
            let colour = COLOURS[s.colour.unwrap_or(k) % COLOURS.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            match s.mark {
                Mark::Line | Mark::LinePoints => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                        .map_err(err)?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                        });
                    if s.mark == Mark::LinePoints {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                            .map_err(err)?;
                    }
                }
                Mark::Points => {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 2, colour.filled())))
                        .map_err(err)?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
                }
            }
        }
        if !plot.series.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(corner)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(out)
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

/// A simple 3-D view: points projected orthographically after turning by
/// `azimuth_deg` about Z and tilting by `elevation_deg`, drawn as a scatter
/// plot coloured by category (no hidden-surface removal).
pub fn view_3d(
    title: &str,
    clouds: &[Cloud],
    azimuth_deg: f64,
    elevation_deg: f64,
    unit: &str,
) -> Result<String, ReportError> {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    let project = |p: &[f64; 3]| {
        // screen x along the turned x axis, screen y up the tilted z axis
        let x = ca * p[0] + sa * p[1];
        let depth = -sa * p[0] + ca * p[1];
        (x, ce * p[2] - se * depth)
    };
    let mut plot = Plot::new(
        title,
        format!("screen x ({unit}; view azimuth {azimuth_deg}°)"),
        format!("screen y ({unit}; elevation {elevation_deg}°)"),
    );
    plot.equal_aspect = true;
    for c in clouds {
        plot.series.push(Series {
            colour: c.colour,
            ..Series::new(c.name.clone(), c.points.iter().map(project).collect())
                .with_mark(Mark::Points)
        });
    }
    render(&plot)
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
        let texts: Vec<String> = svg
            .split("<text")
            .skip(1)
            .map(|t| {
                t.split('>')
                    .nth(1)
                    .unwrap_or("")
                    .split('<')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_string()
            })
            .collect();
        assert!(
            texts.iter().any(|t| t == "a") && texts.iter().any(|t| t == "b"),
            "legend entries: {texts:?}"
        );
        assert!(svg.contains("<polyline") && svg.contains("<circle"));
    }

    #[test]
    fn legend_goes_where_the_data_is_not() {
        // a line rising to the upper right leaves the upper left free
        let rising = Plot::new("t", "x", "y").with(Series::new(
            "a",
            (0..=20).map(|k| (k as f64, k as f64)).collect(),
        ));
        let b = bounds(&rising);
        assert!(matches!(
            legend_corner(&rising, b).0,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));
        // a flat line high up leaves the lower corners free
        let high = Plot::new("t", "x", "y")
            .with(Series::new(
                "a",
                (0..=20).map(|k| (k as f64, 10.0)).collect(),
            ))
            .with(Series::new("b", vec![(0.0, 0.0), (20.0, 0.5)]).with_mark(Mark::Points));
        let b = bounds(&high);
        // both lower corners hold one point: the first of them in the order of preference
        assert!(matches!(
            legend_corner(&high, b).0,
            SeriesLabelPosition::LowerRight
        ));
        let empty_upper_left = Plot::new("t", "x", "y").with(
            Series::new("a", vec![(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]).with_mark(Mark::Points),
        );
        let b = bounds(&empty_upper_left);
        assert!(matches!(
            legend_corner(&empty_upper_left, b).0,
            SeriesLabelPosition::UpperLeft
        ));
    }

    #[test]
    fn view_3d_projects_every_point() {
        let c = Cloud {
            name: "dome".into(),
            points: vec![[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            colour: Some(3),
        };
        let svg = view_3d("v", &[c], 30.0, 20.0, "in").unwrap();
        assert!(svg.matches("<circle").count() >= 3);
        // the fixed colour (COLOURS[3] = #FF7F0E) is used, not the first one
        assert!(
            svg.to_uppercase().contains("#FF7F0E"),
            "fixed colour missing"
        );
        assert!(!svg.to_uppercase().contains("#1F77B4"));
    }
}
