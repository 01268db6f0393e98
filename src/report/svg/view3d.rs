//! The 3-D view: point clouds projected orthographically, with a depth cue.

use super::axis::show;
use super::{render, Plot, Scale, Series};
use crate::report::error::ReportError;

/// A category of 3-D points for [`view_3d`].
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// Legend entry.
    pub name: String,
    /// The points.
    pub points: Vec<[f64; 3]>,
    /// Index into [`COLOURS`](super::COLOURS) (see [`Series::colour`]).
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
