//! The platform file's TOML schema (the module docs of [`super`] show one)
//! and its translation into [`Platform::new`]'s arguments, recording the
//! line of every key so that a [`PlatformError`] found after parsing becomes
//! a [`FileError`] naming the file, the line and the key.

use super::{Generator, JointSpec, Limits, MountingKind, MountingSpec, Platform, PlatformError};
use crate::input::{self, line_of, FileError, MAX_LENGTH};
use crate::units::Unit;
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;
use toml::Spanned;

type Sp<T> = Option<Spanned<T>>;

/// The platform TOML schema (see the module docs).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlatformFile {
    name: Spanned<String>,
    units: Spanned<Unit>,
    geometry: GeometrySection,
    limits: LimitsSection,
    #[serde(default)]
    joints: JointsSection,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometrySection {
    #[serde(rename = "Rb")]
    rb: Sp<f64>,
    #[serde(rename = "Rp")]
    rp: Sp<f64>,
    alpha_b: Sp<f64>,
    alpha_p: Sp<f64>,
    b1: Sp<[f64; 3]>,
    b2: Sp<[f64; 3]>,
    b3: Sp<[f64; 3]>,
    b4: Sp<[f64; 3]>,
    b5: Sp<[f64; 3]>,
    b6: Sp<[f64; 3]>,
    p1: Sp<[f64; 3]>,
    p2: Sp<[f64; 3]>,
    p3: Sp<[f64; 3]>,
    p4: Sp<[f64; 3]>,
    p5: Sp<[f64; 3]>,
    p6: Sp<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsSection {
    #[serde(rename = "Lmin")]
    l_min: Sp<f64>,
    #[serde(rename = "Lmax")]
    l_max: Sp<f64>,
    #[serde(rename = "S")]
    stroke: Sp<f64>,
    #[serde(rename = "C")]
    constant: Sp<f64>,
    theta_b_max: Spanned<f64>,
    theta_p_max: Spanned<f64>,
    #[serde(rename = "D")]
    link_diameter: Spanned<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointsSection {
    mounting: Sp<MountingKind>,
    nb1: Sp<[f64; 3]>,
    nb2: Sp<[f64; 3]>,
    nb3: Sp<[f64; 3]>,
    nb4: Sp<[f64; 3]>,
    nb5: Sp<[f64; 3]>,
    nb6: Sp<[f64; 3]>,
    np1: Sp<[f64; 3]>,
    np2: Sp<[f64; 3]>,
    np3: Sp<[f64; 3]>,
    np4: Sp<[f64; 3]>,
    np5: Sp<[f64; 3]>,
    np6: Sp<[f64; 3]>,
}

/// Records the line of every field read, so that validation errors raised
/// after parsing can still name the line.
struct Lines<'a> {
    text: &'a str,
    map: HashMap<String, usize>,
}

impl<'a> Lines<'a> {
    fn take<T: Clone>(&mut self, field: &str, v: &Spanned<T>) -> T {
        self.map
            .insert(field.to_string(), line_of(self.text, v.span().start));
        v.get_ref().clone()
    }
    fn opt<T: Clone>(&mut self, field: &str, v: &Sp<T>) -> Option<T> {
        v.as_ref().map(|s| self.take(field, s))
    }
    fn vec6(
        &mut self,
        section: &str,
        prefix: &str,
        vs: [&Sp<[f64; 3]>; 6],
    ) -> Result<Option<[Vector3<f64>; 6]>, PlatformError> {
        let got: Vec<Option<[f64; 3]>> = vs
            .iter()
            .enumerate()
            .map(|(i, v)| self.opt(&format!("{section}.{prefix}{}", i + 1), v))
            .collect();
        let n = got.iter().filter(|g| g.is_some()).count();
        if n == 0 {
            return Ok(None);
        }
        if let Some(i) = got.iter().position(|g| g.is_none()) {
            return Err(PlatformError::invalid(
                format!("{section}.{prefix}{}", i + 1),
                format!("is missing: give all six of {prefix}1..{prefix}6 or none"),
            ));
        }
        Ok(Some(std::array::from_fn(|i| {
            let a = got[i].unwrap_or_default();
            Vector3::new(a[0], a[1], a[2])
        })))
    }
}

impl PlatformFile {
    pub(super) fn into_platform(self, text: &str, file: &Path) -> Result<Platform, FileError> {
        let mut lines = Lines {
            text,
            map: HashMap::new(),
        };
        let result = self.build(&mut lines);
        result.map_err(|e| {
            let line = lines.map.get(&e.field).copied().or_else(|| {
                // a field about a whole group (e.g. geometry.b2 from "geometry.b")
                let section = e.field.split('.').next().unwrap_or("");
                lines
                    .map
                    .iter()
                    .filter(|(k, _)| k.starts_with(section))
                    .map(|(_, l)| *l)
                    .min()
            });
            e.in_file(file, line)
        })
    }

    fn build(&self, lines: &mut Lines) -> Result<Platform, PlatformError> {
        let name = lines.take("name", &self.name);
        let units = lines.take("units", &self.units);
        let g = &self.geometry;
        let rb = lines.opt("geometry.Rb", &g.rb);
        let rp = lines.opt("geometry.Rp", &g.rp);
        let ab = lines.opt("geometry.alpha_b", &g.alpha_b);
        let ap = lines.opt("geometry.alpha_p", &g.alpha_p);
        let b = lines.vec6("geometry", "b", [&g.b1, &g.b2, &g.b3, &g.b4, &g.b5, &g.b6])?;
        let p = lines.vec6("geometry", "p", [&g.p1, &g.p2, &g.p3, &g.p4, &g.p5, &g.p6])?;
        let any_gen = rb.is_some() || rp.is_some() || ab.is_some() || ap.is_some();
        let joints = match (any_gen, b, p) {
            (true, None, None) => {
                let need = |f: &str, v: Option<f64>| {
                    v.ok_or_else(|| {
                        PlatformError::invalid(
                            format!("geometry.{f}"),
                            "is missing: eq. (2.1) needs Rb, Rp, alpha_b and alpha_p",
                        )
                    })
                };
                JointSpec::Generated(Generator {
                    rb: need("Rb", rb)?,
                    rp: need("Rp", rp)?,
                    alpha_b: need("alpha_b", ab)?.to_radians(),
                    alpha_p: need("alpha_p", ap)?.to_radians(),
                })
            }
            (false, Some(b), Some(p)) => JointSpec::Explicit(b, p),
            (true, _, _) => {
                return Err(PlatformError::invalid(
                    "geometry",
                    "give either Rb, Rp, alpha_b, alpha_p (eq. 2.1) or explicit b1..b6 and p1..p6, not both",
                ))
            }
            (false, None, _) => {
                return Err(PlatformError::invalid(
                    "geometry.b1",
                    "is missing: give Rb, Rp, alpha_b, alpha_p (eq. 2.1) or explicit b1..b6 and p1..p6",
                ))
            }
            (false, Some(_), None) => {
                return Err(PlatformError::invalid(
                    "geometry.p1",
                    "is missing: explicit joints need all of p1..p6 as well as b1..b6",
                ))
            }
        };

        let l = &self.limits;
        let lmin = lines.opt("limits.Lmin", &l.l_min);
        let lmax = lines.opt("limits.Lmax", &l.l_max);
        let s = lines.opt("limits.S", &l.stroke);
        let c = lines.opt("limits.C", &l.constant);
        let (l_min, l_max) = match (lmin, lmax, s, c) {
            (Some(a), Some(b), None, None) => (a, b),
            (None, None, Some(s), Some(c)) => {
                input::length("limits.S", s, MAX_LENGTH, "")?;
                input::in_range("limits.C", c, -MAX_LENGTH, MAX_LENGTH, "")?;
                if s + c <= 0.0 {
                    return Err(PlatformError::invalid(
                        "limits.C",
                        format!(
                            "gives Lmin = S + C = {} <= 0 (eq. 2.16); Lmin must be > 0",
                            s + c
                        ),
                    ));
                }
                (s + c, 2.0 * s + c) // eqs. (2.16)-(2.17)
            }
            (Some(_), _, Some(_), _)
            | (Some(_), _, _, Some(_))
            | (_, Some(_), Some(_), _)
            | (_, Some(_), _, Some(_)) => {
                return Err(PlatformError::invalid(
                    "limits",
                    "give either Lmin and Lmax, or S and C (eqs. 2.16-2.17), not both",
                ))
            }
            (Some(_), None, _, _) => {
                return Err(PlatformError::invalid(
                    "limits.Lmax",
                    "is missing (Lmin is given)",
                ))
            }
            (None, Some(_), _, _) => {
                return Err(PlatformError::invalid(
                    "limits.Lmin",
                    "is missing (Lmax is given)",
                ))
            }
            (None, None, Some(_), None) => {
                return Err(PlatformError::invalid(
                    "limits.C",
                    "is missing (S is given)",
                ))
            }
            (None, None, None, Some(_)) => {
                return Err(PlatformError::invalid(
                    "limits.S",
                    "is missing (C is given)",
                ))
            }
            (None, None, None, None) => {
                return Err(PlatformError::invalid(
                    "limits.Lmin",
                    "is missing: give Lmin and Lmax, or S and C",
                ))
            }
        };
        let limits = Limits {
            l_min,
            l_max,
            theta_b_max: lines
                .take("limits.theta_b_max", &l.theta_b_max)
                .to_radians(),
            theta_p_max: lines
                .take("limits.theta_p_max", &l.theta_p_max)
                .to_radians(),
            link_diameter: lines.take("limits.D", &l.link_diameter),
        };

        let j = &self.joints;
        let kind = lines
            .opt("joints.mounting", &j.mounting)
            .unwrap_or(MountingKind::Normal);
        let nb = lines.vec6(
            "joints",
            "nb",
            [&j.nb1, &j.nb2, &j.nb3, &j.nb4, &j.nb5, &j.nb6],
        )?;
        let np = lines.vec6(
            "joints",
            "np",
            [&j.np1, &j.np2, &j.np3, &j.np4, &j.np5, &j.np6],
        )?;
        let mounting = match (kind, nb, np) {
            (MountingKind::Explicit, Some(nb), Some(np)) => MountingSpec::Explicit(nb, np),
            (MountingKind::Explicit, None, _) => {
                return Err(PlatformError::invalid(
                    "joints.nb1",
                    "is missing: mounting = \"explicit\" needs nb1..nb6 and np1..np6",
                ))
            }
            (MountingKind::Explicit, _, None) => {
                return Err(PlatformError::invalid(
                    "joints.np1",
                    "is missing: mounting = \"explicit\" needs nb1..nb6 and np1..np6",
                ))
            }
            (_, Some(_), _) | (_, _, Some(_)) => {
                return Err(PlatformError::invalid(
                    "joints.mounting",
                    "explicit directions nb*/np* are only allowed with mounting = \"explicit\"",
                ))
            }
            (MountingKind::Normal, None, None) => MountingSpec::Normal,
            (MountingKind::Nominal, None, None) => MountingSpec::Nominal,
        };
        Platform::new(name, units, joints, limits, mounting)
    }
}

/// Platforms from files: parsed here, validated by [`Platform::new`].
impl Platform {
    /// Read and validate a platform file.
    pub fn from_file(path: &Path) -> Result<Self, FileError> {
        Self::from_toml_str(&input::read_text(path)?, path)
    }

    /// Parse and validate platform TOML; `file` is used in error messages.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, FileError> {
        let raw: PlatformFile = input::from_toml(text, file)?;
        raw.into_platform(text, file)
    }
}
