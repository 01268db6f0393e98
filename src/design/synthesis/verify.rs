//! The dense check of a design at a set of poses with the project's
//! constraint checker ([`crate::constraints::check`], the one `check` uses).

#[allow(unused_imports)]
use super::*;

/// The check of `platform` at `poses` with the project's checker.
pub fn verify(platform: &Platform, poses: &[TaskPose]) -> Verification {
    struct One {
        fails: bool,
        worst: (f64, String),
        inter: Option<f64>,
    }
    let ones: Vec<One> = poses
        .par_iter()
        .map(|tp| {
            let rep = check(platform, &tp.pose);
            let mut worst = (f64::INFINITY, String::new());
            let mut inter: Option<f64> = None;
            let mut fails = false;
            for m in &rep.margins {
                if m.kind == ConstraintKind::Interference {
                    inter = Some(inter.map_or(m.relative, |x: f64| x.min(m.relative)));
                    continue;
                }
                fails |= !m.holds();
                if m.relative < worst.0 {
                    worst = (m.relative, m.name());
                }
            }
            One {
                fails,
                worst,
                inter,
            }
        })
        .collect();
    let mut v = Verification {
        poses: poses.len(),
        failing: 0,
        min_relative_margin: f64::INFINITY,
        worst: String::new(),
        interference_failing: 0,
        min_interference_margin: None,
    };
    for (o, tp) in ones.iter().zip(poses) {
        v.failing += o.fails as usize;
        if o.worst.0 < v.min_relative_margin {
            v.min_relative_margin = o.worst.0;
            v.worst = format!("{} at {}", o.worst.1, tp.describe());
        }
        if let Some(x) = o.inter {
            v.interference_failing += (x < 0.0) as usize;
            v.min_interference_margin = Some(v.min_interference_margin.map_or(x, |y| y.min(x)));
        }
    }
    if !v.min_relative_margin.is_finite() {
        v.min_relative_margin = 0.0;
    }
    v
}

/// The first task sample failing a leg or joint constraint at `z`.
pub(super) fn first_failure(
    platform: &Platform,
    poses: &[TaskPose],
) -> Option<(usize, String, f64)> {
    poses.iter().enumerate().find_map(|(k, tp)| {
        let rep = check(platform, &tp.pose);
        rep.margins
            .iter()
            .filter(|m| m.kind != ConstraintKind::Interference && !m.holds())
            .min_by(|a, b| a.relative.total_cmp(&b.relative))
            .map(|m| (k, m.name(), m.margin))
    })
}
