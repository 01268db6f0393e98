//! Axes of the figures: scales (linear or log, chosen from the data's
//! span), tick positions (1, 2, 5 × 10^k; whole numbers for counts; decades
//! on log axes; one per name on a named axis) and their labels (no `-0`,
//! no `5.0`, `10⁻³`).

use super::{Axis, Plot, Scale};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// A number as text without spurious digits: `-0` and `-0.0` read `0`,
/// trailing zeros go, large and small magnitudes use `e` notation. Use it
/// for numbers in titles and legends too.
pub fn show(v: f64) -> String {
    if !v.is_finite() {
        return String::from("–");
    }
    if v == 0.0 || v.abs() < 1e-300 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let s = format!("{v:.3e}");
        return trim_exp(&s);
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 8) as usize;
    trim(&format!("{v:.digits$}"))
}

pub(super) fn trim(s: &str) -> String {
    let t = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    };
    if t == "-0" || t.is_empty() {
        "0".into()
    } else {
        t.into()
    }
}

pub(super) fn trim_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{}", trim(m), e),
        None => trim(s),
    }
}

/// A tick label of `v` on an axis with tick spacing `step`.
pub(super) fn tick_text(v: f64, step: f64) -> String {
    if v.abs() < 1e-9 * step.abs().max(1e-300) {
        return "0".into();
    }
    let big = v.abs() >= 1e6 || (step < 1e-4 && v.abs() < 1e-3);
    if big {
        let e = v.abs().log10().floor() as i32;
        let d = (e - step.log10().floor() as i32).clamp(0, 6) as usize;
        return trim_exp(&format!("{v:.d$e}"));
    }
    let d = (-(step.log10() - 1e-9).floor() as i32).clamp(0, 10) as usize;
    trim(&format!("{v:.d$}"))
}

const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// `10^e` as `10⁻³`; 1 and 10 read `1`, `10`.
pub(super) fn decade_text(e: i32) -> String {
    match e {
        0 => "1".into(),
        1 => "10".into(),
        _ => {
            let mut s = String::from("10");
            if e < 0 {
                s.push('⁻');
            }
            for c in e.unsigned_abs().to_string().chars() {
                s.push(SUPERSCRIPT[c.to_digit(10).unwrap_or(0) as usize]);
            }
            s
        }
    }
}

/// The values of one axis, finite and (for a log axis) positive.
pub(super) fn axis_values(plot: &Plot, x: bool) -> Vec<f64> {
    let mut v = Vec::new();
    for s in &plot.series {
        for (k, &(px, py)) in s.points.iter().enumerate() {
            if !(px.is_finite() && py.is_finite()) {
                continue;
            }
            if x {
                v.push(px);
            } else {
                v.push(py);
                if let Some(&e) = s.errors.get(k) {
                    if e.is_finite() {
                        v.push(py - e.abs());
                        v.push(py + e.abs());
                    }
                }
            }
        }
    }
    v
}

/// Whether an axis is logarithmic, from its setting and its data.
pub(super) fn is_log(axis: &Axis, values: &[f64]) -> bool {
    match axis.scale {
        Scale::Linear => false,
        Scale::Log => true,
        Scale::Auto => {
            if !axis.names.is_empty() || values.is_empty() {
                return false;
            }
            // whole numbers (indices, counts, iterations) stay linear
            if values.iter().all(|v| (v - v.round()).abs() < 1e-9) {
                return false;
            }
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            lo > 0.0 && hi / lo > 100.0
        }
    }
}

/// One resolved axis: range in plotting coordinates (log10 for a log axis),
/// tick positions and their labels.
#[derive(Debug, Clone)]
pub(super) struct Resolved {
    pub(super) log: bool,
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
    pub(super) labels: Vec<String>,
    pub(super) minor: Vec<f64>,
}

impl Resolved {
    pub(super) fn map(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        if self.log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    }

    pub(super) fn label(&self, t: f64) -> String {
        self.ticks
            .iter()
            .position(|&k| (k - t).abs() <= 1e-9 * (1.0 + k.abs()))
            .map(|i| self.labels[i].clone())
            .unwrap_or_default()
    }
}

/// The nice step (1, 2, 5 × 10^k) for about `n` ticks over `span`.
pub(super) fn nice_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(1e-300);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let f = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    f * p
}

pub(super) fn resolve(axis: &Axis, values: &[f64], pixels: f64) -> Resolved {
    let log = is_log(axis, values);
    let mapped: Vec<f64> = values
        .iter()
        .filter(|v| !log || **v > 0.0)
        .map(|&v| if log { v.log10() } else { v })
        .collect();
    let (mut lo, mut hi) = if mapped.is_empty() {
        (0.0, 1.0)
    } else {
        (
            mapped.iter().copied().fold(f64::INFINITY, f64::min),
            mapped.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    if !axis.names.is_empty() {
        lo = lo.min(0.0);
        hi = hi.max(axis.names.len() as f64 - 1.0);
    }
    let w = (hi - lo).max(if log {
        0.3
    } else {
        1e-9 * (1.0 + hi.abs().max(lo.abs()))
    });
    let mid = 0.5 * (lo + hi);
    let (lo, hi) = if hi - lo < w {
        (mid - 0.5 * w, mid + 0.5 * w)
    } else {
        (lo, hi)
    };
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut r = Resolved {
        log,
        lo,
        hi,
        ticks: Vec::new(),
        labels: Vec::new(),
        minor: Vec::new(),
    };
    ticks(axis, values, pixels, &mut r);
    r
}

/// Fill the ticks of a resolved axis over its current range.
pub(super) fn ticks(axis: &Axis, values: &[f64], pixels: f64, r: &mut Resolved) {
    r.ticks.clear();
    r.labels.clear();
    r.minor.clear();
    let (lo, hi) = (r.lo, r.hi);
    if !axis.names.is_empty() {
        let n = axis.names.len();
        let every = (n as f64 / (pixels / 13.0).max(1.0)).ceil().max(1.0) as usize;
        for (k, name) in axis.names.iter().enumerate().step_by(every) {
            r.ticks.push(k as f64);
            r.labels.push(name.clone());
        }
        return;
    }
    let n = (pixels / 90.0).clamp(3.0, 8.0);
    if r.log {
        let (a, b) = (lo.ceil() as i32, hi.floor() as i32);
        if b > a {
            let every = (((b - a) as f64) / n).ceil().max(1.0) as i32;
            // decades a multiple of `every` (10⁻⁶, 10⁻³, 1 rather than 10⁻⁷, 10⁻⁴, …)
            let mut e = a.div_euclid(every) * every;
            if e < a {
                e += every;
            }
            while e <= b {
                r.ticks.push(e as f64);
                r.labels.push(decade_text(e));
                e += every;
            }
            if every == 1 {
                for d in (a - 1)..=b {
                    for m in 2..10 {
                        let t = d as f64 + (m as f64).log10();
                        if t > lo && t < hi {
                            r.minor.push(t);
                        }
                    }
                }
            }
        } else {
            // less than two decades: 1, 2, 5 × 10^k
            for d in (lo.floor() as i32)..=(hi.ceil() as i32) {
                for m in [1.0, 2.0, 5.0] {
                    let t = d as f64 + f64::log10(m);
                    if t >= lo && t <= hi {
                        r.ticks.push(t);
                        let v = m * 10f64.powi(d);
                        r.labels.push(if (-3..=4).contains(&d) {
                            show(v)
                        } else if m == 1.0 {
                            decade_text(d)
                        } else {
                            format!("{m}×{}", decade_text(d))
                        });
                    }
                }
            }
            if r.ticks.len() < 2 {
                let step = nice_step(10f64.powf(hi) - 10f64.powf(lo), n);
                let mut t = (10f64.powf(lo) / step).ceil() * step;
                while t <= 10f64.powf(hi) {
                    r.ticks.push(t.log10());
                    r.labels.push(tick_text(t, step));
                    t += step;
                }
            }
        }
        return;
    }
    let whole = axis.counts
        || (!values.is_empty()
            && values
                .iter()
                .all(|v| (v - v.round()).abs() < 1e-9 && v.abs() < 1e9));
    let mut step = nice_step(hi - lo, n);
    if whole {
        step = step.max(1.0).round();
    }
    let mut k = (lo / step).ceil();
    while k * step <= hi + 1e-12 * step {
        let t = k * step;
        r.ticks.push(t);
        r.labels.push(tick_text(t, step));
        k += 1.0;
    }
}

/// A linear coordinate with the ticks chosen here (plotters' own
/// `WithKeyPoints` has no value formatter for `f64`).
#[derive(Debug, Clone)]
pub(super) struct Ticked {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ticked {
    pub(super) fn of(r: &Resolved) -> Self {
        Ticked {
            lo: r.lo,
            hi: r.hi,
            bold: r.ticks.clone(),
            light: r.minor.clone(),
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v - self.lo) / (self.hi - self.lo);
        let f = if f.is_finite() {
            f.clamp(-10.0, 10.0)
        } else {
            0.0
        };
        limit.0 + (f * (limit.1 - limit.0) as f64 + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}
