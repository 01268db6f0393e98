//! The figures' colours: twelve category colours, the continuous colour map
//! (viridis) and the range of a plot's colour values.

use super::Plot;
use plotters::prelude::*;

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

pub(super) fn has_colour_values(plot: &Plot) -> bool {
    plot.series
        .iter()
        .any(|s| s.value.is_some() || !s.values.is_empty())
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

pub(super) fn colour_range(plot: &Plot) -> (f64, f64) {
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

pub(super) fn mix_white(c: RGBColor, f: f64) -> RGBColor {
    let m = |a: u8| (a as f64 + f * (255.0 - a as f64)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}
