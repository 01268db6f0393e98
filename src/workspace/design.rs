//! Named design variables ↔ [`Platform`]: the generalisation of the
//! parameter studies of section 2.3 that design optimisation works on.
//!
//! A [`Design`] holds the seven design quantities of an eq. (2.1) platform
//! (the radii `Rb`, `Rp`, the joint half-angles `alpha_b`, `alpha_p`, the
//! stroke `S`, and the socket tilts `tilt_b`, `tilt_p`) together with the
//! fixed data of a template platform (joint-angle limits, link diameter `D`,
//! unit, name, and `C = Lmin − S` of eqs. 2.16–2.17). [`Design::platform`]
//! is the only way from a design to a platform, so the joints, the limits and
//! the socket axes can never disagree.
//!
//! # Socket tilt (issue 9)
//!
//! The axis of base joint `i` is `n_b,i = cos(t_b)·z + sin(t_b)·h_i`, with
//! `h_i` the horizontal unit vector of leg `i`'s nominal direction (plate
//! unrotated, centre on the Z axis, every leg at mid-stroke
//! `(Lmin + Lmax)/2`, eq. 2.6); the plate axis is the same with `t_p`, in
//! {P}. So `t = 0` is the seed's normal mounting (eq. 2.5) and `t` equal to
//! the nominal tilt `atan2(run, height)` of the nominal leg is its nominal
//! mounting (eq. 2.6) exactly. `h_i` is undefined when a leg has no
//! horizontal run (base and plate joint above each other); a design with a
//! non-zero tilt is then an error.

use crate::platform::{
    Generator, JointSpec, Limits, MountingKind, MountingSpec, Platform, PlatformError,
};
use nalgebra::Vector3;
use serde::Serialize;

/// A design variable of an eq. (2.1) platform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum DesignVar {
    /// Base radius `Rb` (length unit), eq. (2.1).
    Rb,
    /// Plate radius `Rp` (length unit), eq. (2.1).
    Rp,
    /// Base joint half-angle `alpha_b` (degrees), eq. (2.1).
    AlphaB,
    /// Plate joint half-angle `alpha_p` (degrees), eq. (2.1).
    AlphaP,
    /// Stroke `S` (length unit) with `C` fixed: `Lmin = S + C`,
    /// `Lmax = 2S + C`, eqs. (2.16)–(2.17).
    Stroke,
    /// Tilt of the base sockets from the plate normal (degrees).
    TiltB,
    /// Tilt of the plate sockets from the plate normal (degrees).
    TiltP,
}

impl DesignVar {
    /// Every variable, in the order of [`Design::values`].
    pub const ALL: [DesignVar; 7] = [
        DesignVar::Rb,
        DesignVar::Rp,
        DesignVar::AlphaB,
        DesignVar::AlphaP,
        DesignVar::Stroke,
        DesignVar::TiltB,
        DesignVar::TiltP,
    ];

    /// The name used in design files (`Rb`, `alpha_b`, `S`, `tilt_b`, …).
    pub fn name(self) -> &'static str {
        match self {
            DesignVar::Rb => "Rb",
            DesignVar::Rp => "Rp",
            DesignVar::AlphaB => "alpha_b",
            DesignVar::AlphaP => "alpha_p",
            DesignVar::Stroke => "S",
            DesignVar::TiltB => "tilt_b",
            DesignVar::TiltP => "tilt_p",
        }
    }

    /// The variable of a design-file name.
    pub fn from_name(name: &str) -> Option<Self> {
        DesignVar::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Position in [`Design::values`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the variable is an angle (degrees) rather than a length.
    pub fn is_angle(self) -> bool {
        matches!(
            self,
            DesignVar::AlphaB | DesignVar::AlphaP | DesignVar::TiltB | DesignVar::TiltP
        )
    }
}

/// A design: the template platform's fixed data and the seven values.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    template: Platform,
    constant: f64,
    values: [f64; 7],
}

/// Nominal tilt (radians) of every leg of an eq. (2.1) platform with the
/// given joints and mid-stroke length, with the horizontal unit vectors
/// `h_i` (zero where a leg has no horizontal run).
fn nominal_geometry(
    b: &[Vector3<f64>; 6],
    p: &[Vector3<f64>; 6],
    l_mid: f64,
) -> ([f64; 6], [Vector3<f64>; 6]) {
    let mut tilt = [0.0; 6];
    let mut h = [Vector3::zeros(); 6];
    for i in 0..6 {
        let d = p[i] - b[i];
        let run = (d.x * d.x + d.y * d.y).sqrt();
        let height = (l_mid * l_mid - run * run).max(0.0).sqrt();
        tilt[i] = run.atan2(height);
        if run > 1e-12 * l_mid {
            h[i] = Vector3::new(d.x / run, d.y / run, 0.0);
        }
    }
    (tilt, h)
}

impl Design {
    /// The design of an eq. (2.1) platform: its radii, angles and stroke,
    /// and the tilts of its mounting (0 for normal, the nominal tilt for
    /// nominal; explicit axes must be of the tilt form above, else error).
    pub fn from_platform(platform: &Platform) -> Result<Self, PlatformError> {
        let Some(g) = platform.generator() else {
            return Err(PlatformError::invalid(
                "geometry",
                "a design needs an eq. (2.1) platform (Rb, Rp, alpha_b, alpha_p), not explicit joints",
            ));
        };
        let lim = platform.limits();
        let stroke = lim.l_max - lim.l_min;
        let constant = lim.l_min - stroke;
        let (b, p) = g.joints();
        let (nominal, h) = nominal_geometry(&b, &p, 0.5 * (lim.l_min + lim.l_max));
        let tilt_of = |axes: &[Vector3<f64>; 6], field: &str| -> Result<f64, PlatformError> {
            let t = axes[0].z.clamp(-1.0, 1.0).acos();
            for i in 0..6 {
                let want = Vector3::z() * t.cos() + h[i] * t.sin();
                if (axes[i] - want).norm() > 1e-6 {
                    return Err(PlatformError::invalid(
                        format!("joints.{field}{}", i + 1),
                        "is not of the design's tilt form cos(t)·z + sin(t)·h_i with one tilt t for all six joints",
                    ));
                }
            }
            Ok(t)
        };
        let (tb, tp) = match platform.mounting() {
            MountingKind::Normal => (0.0, 0.0),
            MountingKind::Nominal => (nominal[0], nominal[0]),
            MountingKind::Explicit => (
                tilt_of(platform.base_directions(), "nb")?,
                tilt_of(platform.plate_directions(), "np")?,
            ),
        };
        Ok(Design {
            template: platform.clone(),
            constant,
            values: [
                g.rb,
                g.rp,
                g.alpha_b.to_degrees(),
                g.alpha_p.to_degrees(),
                stroke,
                tb.to_degrees(),
                tp.to_degrees(),
            ],
        })
    }

    /// All seven values (file units: lengths, degrees), in [`DesignVar::ALL`] order.
    pub fn values(&self) -> [f64; 7] {
        self.values
    }

    /// One value.
    pub fn get(&self, v: DesignVar) -> f64 {
        self.values[v.index()]
    }

    /// `C = Lmin − S` of eq. (2.16), fixed by the template.
    pub fn constant(&self) -> f64 {
        self.constant
    }

    /// The same design with one value changed.
    pub fn with(&self, v: DesignVar, value: f64) -> Self {
        let mut d = self.clone();
        d.values[v.index()] = value;
        d
    }

    /// The same design with the values of `vars` set from `x`.
    pub fn with_values(&self, vars: &[DesignVar], x: &[f64]) -> Self {
        let mut d = self.clone();
        for (v, &xi) in vars.iter().zip(x) {
            d.values[v.index()] = xi;
        }
        d
    }

    /// The nominal tilt (degrees) of this design's legs, eq. (2.6).
    pub fn nominal_tilt(&self) -> f64 {
        let [rb, rp, ab, ap, s, ..] = self.values;
        let g = Generator {
            rb,
            rp,
            alpha_b: ab.to_radians(),
            alpha_p: ap.to_radians(),
        };
        let (b, p) = g.joints();
        let l_mid = 0.5 * ((s + self.constant) + (2.0 * s + self.constant));
        nominal_geometry(&b, &p, l_mid).0[0].to_degrees()
    }

    /// The validated platform of this design (the only way to one).
    /// Both tilts zero give the normal mounting, otherwise explicit axes.
    pub fn platform(&self) -> Result<Platform, PlatformError> {
        let [rb, rp, ab, ap, s, tb, tp] = self.values;
        if !self.values.iter().all(|v| v.is_finite()) {
            return Err(PlatformError::invalid(
                "design",
                "has a non-finite design variable",
            ));
        }
        let g = Generator {
            rb,
            rp,
            alpha_b: ab.to_radians(),
            alpha_p: ap.to_radians(),
        };
        let lim = Limits {
            l_min: s + self.constant,
            l_max: 2.0 * s + self.constant,
            ..self.template.limits()
        };
        let mounting = if tb == 0.0 && tp == 0.0 {
            MountingSpec::Normal
        } else {
            let (b, p) = g.joints();
            let (_, h) = nominal_geometry(&b, &p, 0.5 * (lim.l_min + lim.l_max));
            if h.iter().any(|h| h.norm() == 0.0) {
                return Err(PlatformError::invalid(
                    "design.tilt_b",
                    "a leg has no horizontal run, so its tilt direction is undefined",
                ));
            }
            let axes = |t: f64| {
                let t = t.to_radians();
                h.map(|h| (Vector3::z() * t.cos() + h * t.sin()).normalize())
            };
            MountingSpec::Explicit(axes(tb), axes(tp))
        };
        Platform::new(
            self.template.name().to_string(),
            self.template.units(),
            JointSpec::Generated(g),
            lim,
            mounting,
        )
    }
}

/// The derivative of a platform's geometry with respect to one design
/// variable: joints, socket axes and leg-length limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryDerivative {
    /// `∂b_i/∂θ` in {B}.
    pub base_joints: [Vector3<f64>; 6],
    /// `∂p_i/∂θ` in {P}.
    pub plate_joints: [Vector3<f64>; 6],
    /// `∂n_b,i/∂θ` in {B}.
    pub base_axes: [Vector3<f64>; 6],
    /// `∂n_p,i/∂θ` in {P}.
    pub plate_axes: [Vector3<f64>; 6],
    /// `∂Lmin/∂θ`.
    pub l_min: f64,
    /// `∂Lmax/∂θ`.
    pub l_max: f64,
}

impl Design {
    /// `∂(b, p, n_b, n_p, Lmin, Lmax)/∂θ` for each variable of `vars`, per
    /// unit of the variable as it is in files (length unit or degree).
    ///
    /// Computed by central differences of the explicit map
    /// [`Design::platform`] (step `1e-6` of the variable's scale): that map
    /// is a smooth closed-form composition (eq. 2.1, eqs. 2.16–2.17 and the
    /// tilt form) with no quadrature in it, so the differences are exact to
    /// about `1e-10` — unlike differences of the volume, which the adaptive
    /// quadrature makes noisy. The constraints' own partials are in closed
    /// form (see [`super::gradient`]).
    pub fn geometry_derivatives(
        &self,
        vars: &[DesignVar],
    ) -> Result<Vec<GeometryDerivative>, PlatformError> {
        vars.iter()
            .map(|&v| {
                let x = self.get(v);
                let h = if v.is_angle() {
                    1e-5
                } else {
                    1e-6 * x.abs().max(1e-3)
                };
                let a = self.with(v, x + h).platform()?;
                let b = self.with(v, x - h).platform()?;
                let d = |pa: &[Vector3<f64>; 6], pb: &[Vector3<f64>; 6]| {
                    std::array::from_fn(|i| (pa[i] - pb[i]) / (2.0 * h))
                };
                Ok(GeometryDerivative {
                    base_joints: d(a.base_joints(), b.base_joints()),
                    plate_joints: d(a.plate_joints(), b.plate_joints()),
                    base_axes: d(a.base_directions(), b.base_directions()),
                    plate_axes: d(a.plate_directions(), b.plate_directions()),
                    l_min: (a.limits().l_min - b.limits().l_min) / (2.0 * h),
                    l_max: (a.limits().l_max - b.limits().l_max) / (2.0 * h),
                })
            })
            .collect()
    }

    /// The distances between neighbouring joints of eq. (2.1), each kind
    /// once: base 1–2 (`2Rb sin(60° − αb)`), base 6–1 (`2Rb sin αb`), and the
    /// same on the plate. Each is smooth in the design, unlike their minimum.
    pub fn joint_distances(&self) -> [f64; 4] {
        let [rb, rp, ab, ap, ..] = self.values;
        let g = Generator {
            rb,
            rp,
            alpha_b: ab.to_radians(),
            alpha_p: ap.to_radians(),
        };
        let (b, p) = g.joints();
        [
            (b[0] - b[1]).norm(),
            (b[5] - b[0]).norm(),
            (p[0] - p[1]).norm(),
            (p[5] - p[0]).norm(),
        ]
    }

    /// Smallest distance between neighbouring joints on either plate
    /// (the `joint_gap` constraint of issue 9), with the base distances
    /// first: `(base, plate)`.
    pub fn joint_gaps(&self) -> (f64, f64) {
        let [rb, rp, ab, ap, ..] = self.values;
        let g = Generator {
            rb,
            rp,
            alpha_b: ab.to_radians(),
            alpha_p: ap.to_radians(),
        };
        let (b, p) = g.joints();
        let gap = |x: &[Vector3<f64>; 6]| {
            (0..6)
                .map(|i| (x[i] - x[(i + 1) % 6]).norm())
                .fold(f64::INFINITY, f64::min)
        };
        (gap(&b), gap(&p))
    }
}
