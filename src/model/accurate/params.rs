//! The parameter file of the accurate model (TOML): a full set of 132
//! parameters or deviations from the nominal ones, by name.
//!
//! ```toml
//! mode = "deviations"   # or "full": all 22 parameters of all six legs given
//! units = "in"          # unit of the lengths in this file (default: the platform's)
//!                       # angles (alpha*, theta*) are in degrees
//! [leg1]
//! a0 = 0.12             # leg1.a0: nominal + 0.12 in
//! alpha0 = 0.5          # leg1.alpha0: nominal + 0.5 deg
//! px = -0.004
//!
//! [leg4]
//! off = 0.01
//! ```
//!
//! The conventional model's parameters are top-level keys with the names
//! of Table C.1, `b1x … b6z`, `p1x … p6z`, `off1 … off6` (lengths), e.g.
//! `b2y = 0.01`; a file holds the names of one model, and the other
//! model's names are an error naming the model they belong to.
//!
//! Each `[leg<j>]` table takes the names of [`LEG_PARAMETER_NAMES`]
//! (`a0, d0, alpha0, theta0, a1, d1, alpha1, a2, d2, alpha2, alpha3, theta3,
//! a4, alpha4, a5, d5, alpha5, alpha6, px, py, pz, off`); dotted keys
//! (`leg1.a0 = 0.12`) are the same thing in TOML. Unknown names are errors
//! that give the file and line. In `"deviations"` mode a missing parameter
//! keeps its nominal value; in `"full"` mode every parameter must be given.

use super::leg::{Leg, LegParameters, LEG_PARAMETER_IS_ANGLE, LEG_PARAMETER_NAMES};
use super::{AccurateModel, LEG_PARAMETERS};
use crate::model::{ConventionalModel, KinematicModel};
use crate::platform::{line_of, Platform};
use crate::units::Unit;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Errors reading or applying a parameter file.
/// Largest |length| of a parameter file value (a full value or a
/// deviation), as a multiple of the model's characteristic length: beyond
/// it a value is not a description of this platform (issue 8, class 1).
pub const MAX_LENGTH_FACTOR: f64 = 1000.0;

pub type ParamsError = crate::input::FileError;

/// How the values of a parameter file are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ParamsMode {
    /// Values are added to the nominal parameters; missing ones are zero.
    #[default]
    Deviations,
    /// Values replace the nominal parameters; all 132 must be given.
    Full,
}

type Sp = Option<Spanned<f64>>;

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LegTable {
    a0: Sp,
    d0: Sp,
    alpha0: Sp,
    theta0: Sp,
    a1: Sp,
    d1: Sp,
    alpha1: Sp,
    a2: Sp,
    d2: Sp,
    alpha2: Sp,
    alpha3: Sp,
    theta3: Sp,
    a4: Sp,
    alpha4: Sp,
    a5: Sp,
    d5: Sp,
    alpha5: Sp,
    alpha6: Sp,
    px: Sp,
    py: Sp,
    pz: Sp,
    off: Sp,
}

impl LegTable {
    fn values(&self) -> [&Sp; LEG_PARAMETERS] {
        [
            &self.a0,
            &self.d0,
            &self.alpha0,
            &self.theta0,
            &self.a1,
            &self.d1,
            &self.alpha1,
            &self.a2,
            &self.d2,
            &self.alpha2,
            &self.alpha3,
            &self.theta3,
            &self.a4,
            &self.alpha4,
            &self.a5,
            &self.d5,
            &self.alpha5,
            &self.alpha6,
            &self.px,
            &self.py,
            &self.pz,
            &self.off,
        ]
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    mode: Option<Spanned<ParamsMode>>,
    units: Option<Spanned<Unit>>,
    // The conventional model's 42 names, Table C.1 order.
    b1x: Sp,
    b1y: Sp,
    b1z: Sp,
    b2x: Sp,
    b2y: Sp,
    b2z: Sp,
    b3x: Sp,
    b3y: Sp,
    b3z: Sp,
    b4x: Sp,
    b4y: Sp,
    b4z: Sp,
    b5x: Sp,
    b5y: Sp,
    b5z: Sp,
    b6x: Sp,
    b6y: Sp,
    b6z: Sp,
    p1x: Sp,
    p1y: Sp,
    p1z: Sp,
    p2x: Sp,
    p2y: Sp,
    p2z: Sp,
    p3x: Sp,
    p3y: Sp,
    p3z: Sp,
    p4x: Sp,
    p4y: Sp,
    p4z: Sp,
    p5x: Sp,
    p5y: Sp,
    p5z: Sp,
    p6x: Sp,
    p6y: Sp,
    p6z: Sp,
    off1: Sp,
    off2: Sp,
    off3: Sp,
    off4: Sp,
    off5: Sp,
    off6: Sp,
    leg1: Option<Spanned<LegTable>>,
    leg2: Option<Spanned<LegTable>>,
    leg3: Option<Spanned<LegTable>>,
    leg4: Option<Spanned<LegTable>>,
    leg5: Option<Spanned<LegTable>>,
    leg6: Option<Spanned<LegTable>>,
}

/// One value of the file: leg (0-based), parameter index, value as written
/// (file units, degrees) and its line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    leg: usize,
    index: usize,
    value: f64,
    line: usize,
}

/// A parsed parameter file, not yet applied to a platform.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsFile {
    /// Full model or deviations.
    pub mode: ParamsMode,
    /// Unit of the lengths in the file (`None`: the platform's).
    pub units: Option<Unit>,
    file: PathBuf,
    entries: Vec<Entry>,
    /// Values given by conventional names (`index` in Table C.1 order).
    conventional: Vec<Entry>,
    /// Line of each `[leg<j>]` table, for "missing" errors in full mode.
    leg_lines: [Option<usize>; 6],
}

impl ParamsFile {
    /// Read and parse a parameter file.
    pub fn from_file(path: &Path) -> Result<Self, ParamsError> {
        Self::from_toml_str(&crate::input::read_text(path)?, path)
    }

    /// Parse parameter TOML; `file` is used in error messages.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ParamsError> {
        let raw: RawFile = crate::input::from_toml(text, file)?;
        let tables = [
            &raw.leg1, &raw.leg2, &raw.leg3, &raw.leg4, &raw.leg5, &raw.leg6,
        ];
        let mut entries = Vec::new();
        let conventional: [&Sp; 42] = [
            &raw.b1x, &raw.b1y, &raw.b1z, &raw.b2x, &raw.b2y, &raw.b2z, &raw.b3x, &raw.b3y,
            &raw.b3z, &raw.b4x, &raw.b4y, &raw.b4z, &raw.b5x, &raw.b5y, &raw.b5z, &raw.b6x,
            &raw.b6y, &raw.b6z, &raw.p1x, &raw.p1y, &raw.p1z, &raw.p2x, &raw.p2y, &raw.p2z,
            &raw.p3x, &raw.p3y, &raw.p3z, &raw.p4x, &raw.p4y, &raw.p4z, &raw.p5x, &raw.p5y,
            &raw.p5z, &raw.p6x, &raw.p6y, &raw.p6z, &raw.off1, &raw.off2, &raw.off3, &raw.off4,
            &raw.off5, &raw.off6,
        ];
        let mut conventional_entries = Vec::new();
        for (index, v) in conventional.iter().enumerate() {
            if let Some(v) = v {
                conventional_entries.push(Entry {
                    leg: 0,
                    index,
                    value: *v.get_ref(),
                    line: line_of(text, v.span().start),
                });
            }
        }
        let mut leg_lines = [None; 6];
        for (leg, t) in tables.iter().enumerate() {
            let Some(t) = t else { continue };
            leg_lines[leg] = Some(line_of(text, t.span().start));
            for (index, v) in t.get_ref().values().iter().enumerate() {
                if let Some(v) = v {
                    entries.push(Entry {
                        leg,
                        index,
                        value: *v.get_ref(),
                        line: line_of(text, v.span().start),
                    });
                }
            }
        }
        Ok(ParamsFile {
            mode: raw.mode.map(|m| m.into_inner()).unwrap_or_default(),
            units: raw.units.map(|u| u.into_inner()),
            file: file.to_path_buf(),
            entries,
            conventional: conventional_entries,
            leg_lines,
        })
    }

    /// Number of values given in the file.
    pub fn len(&self) -> usize {
        self.entries.len() + self.conventional.len()
    }

    /// Whether the file gives no value.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty() && self.conventional.is_empty()
    }

    /// Apply the file to the conventional model `model` (lengths in
    /// `model_units`): only the conventional names `b1x … p6z, off1 … off6`
    /// are allowed; in deviations mode they are added to the model's nominal
    /// parameters, in full mode all 42 must be given.
    pub fn apply_conventional(
        &self,
        model: &ConventionalModel,
        model_units: Unit,
    ) -> Result<ConventionalModel, ParamsError> {
        if let Some(e) = self.entries.first() {
            return Err(self.invalid(
                &format!("leg{}.{}", e.leg + 1, LEG_PARAMETER_NAMES[e.index]),
                Some(e.line),
                "is a parameter of the accurate model; choose the accurate model, or use the conventional names b1x … p6z, off1 … off6".into(),
            ));
        }
        let names = model.parameter_names();
        let length = self.units.unwrap_or(model_units).factor_to(model_units);
        let mut values = match self.mode {
            ParamsMode::Deviations => KinematicModel::nominal_parameters(model),
            ParamsMode::Full => nalgebra::DVector::zeros(42),
        };
        let mut given = [false; 42];
        for e in &self.conventional {
            if !e.value.is_finite() {
                return Err(self.invalid(
                    &names[e.index],
                    Some(e.line),
                    format!("must be a finite number (got {})", e.value),
                ));
            }
            let bound = MAX_LENGTH_FACTOR * KinematicModel::characteristic_length(model);
            if (e.value * length).abs() > bound {
                return Err(self.invalid(
                    &names[e.index],
                    Some(e.line),
                    format!(
                        "{} is not a plausible length for this platform (|value| <= {} = {MAX_LENGTH_FACTOR} x its size)",
                        crate::input::show(e.value),
                        crate::input::show(bound / length)
                    ),
                ));
            }
            match self.mode {
                ParamsMode::Deviations => values[e.index] += e.value * length,
                ParamsMode::Full => values[e.index] = e.value * length,
            }
            given[e.index] = true;
        }
        if self.mode == ParamsMode::Full {
            if let Some(k) = given.iter().position(|g| !g) {
                return Err(self.invalid(
                    &names[k],
                    None,
                    "is missing: mode = \"full\" needs all 42 conventional parameters".into(),
                ));
            }
        }
        model
            .with_parameters(&values)
            .map_err(|e| self.invalid("parameters", None, e.to_string()))
    }

    /// The accurate model of `platform` with this file's parameters.
    pub fn apply(&self, platform: &Platform) -> Result<AccurateModel, ParamsError> {
        self.apply_to(&AccurateModel::new(platform), platform.units())
    }

    /// Apply the file to a model whose lengths are in `model_units`: in
    /// deviations mode to its nominal parameters, in full mode replacing
    /// them. The nominal parameters of the result are the model's.
    pub fn apply_to(
        &self,
        model: &AccurateModel,
        model_units: Unit,
    ) -> Result<AccurateModel, ParamsError> {
        if let Some(e) = self.conventional.first() {
            return Err(self.invalid(
                &ConventionalModel::from_parts(Default::default(), Default::default(), [0.0; 6])
                    .parameter_names()[e.index],
                Some(e.line),
                "is a parameter of the conventional model; choose the conventional model, or use the accurate names leg<j>.<name>".into(),
            ));
        }
        let length = self.units.unwrap_or(model_units).factor_to(model_units);
        let mut given = [[false; LEG_PARAMETERS]; 6];
        let mut values: [[f64; LEG_PARAMETERS]; 6] = match self.mode {
            ParamsMode::Deviations => model.nominal_parameters().map(|p| p.to_array()),
            ParamsMode::Full => [[0.0; LEG_PARAMETERS]; 6],
        };
        for e in &self.entries {
            let field = format!("leg{}.{}", e.leg + 1, LEG_PARAMETER_NAMES[e.index]);
            if !e.value.is_finite() {
                return Err(self.invalid(
                    &field,
                    Some(e.line),
                    format!("must be a finite number (got {})", e.value),
                ));
            }
            let v = if LEG_PARAMETER_IS_ANGLE[e.index] {
                if e.value.abs() > 360.0 {
                    return Err(self.invalid(
                        &field,
                        Some(e.line),
                        format!(
                            "{} degrees is not a plausible angle (|value| <= 360)",
                            crate::input::show(e.value)
                        ),
                    ));
                }
                e.value.to_radians()
            } else {
                let bound = MAX_LENGTH_FACTOR * KinematicModel::characteristic_length(model);
                if (e.value * length).abs() > bound {
                    return Err(self.invalid(
                        &field,
                        Some(e.line),
                        format!(
                            "{} is not a plausible length for this platform (|value| <= {} = {MAX_LENGTH_FACTOR} x its size)",
                            crate::input::show(e.value),
                            crate::input::show(bound / length)
                        ),
                    ));
                }
                e.value * length
            };
            match self.mode {
                ParamsMode::Deviations => values[e.leg][e.index] += v,
                ParamsMode::Full => values[e.leg][e.index] = v,
            }
            given[e.leg][e.index] = true;
        }
        if self.mode == ParamsMode::Full {
            for (leg, g) in given.iter().enumerate() {
                if let Some(k) = g.iter().position(|g| !g) {
                    return Err(self.invalid(
                        &format!("leg{}.{}", leg + 1, LEG_PARAMETER_NAMES[k]),
                        self.leg_lines[leg],
                        "is missing: mode = \"full\" needs all 22 parameters of each of [leg1] .. [leg6]".to_string(),
                    ));
                }
            }
        }
        let mut legs = [LegParameters::from_array(&values[0]); 6];
        for (leg, v) in values.iter().enumerate() {
            legs[leg] = LegParameters::from_array(v);
            Leg::new(legs[leg]).map_err(|e| {
                self.invalid(
                    &format!("leg{}", leg + 1),
                    self.leg_lines[leg],
                    e.to_string(),
                )
            })?;
        }
        AccurateModel::from_legs(*model.nominal_parameters(), legs)
            .map(|m| m.with_ik_options(model.ik))
            .map_err(|e| self.invalid("leg", None, e.to_string()))
    }

    fn invalid(&self, field: &str, line: Option<usize>, message: String) -> ParamsError {
        ParamsError::Invalid {
            file: self.file.clone(),
            field: field.to_string(),
            line,
            message,
        }
    }
}

impl AccurateModel {
    /// The accurate model of `platform` with the parameters of `path`.
    pub fn from_params_file(platform: &Platform, path: &Path) -> Result<Self, ParamsError> {
        ParamsFile::from_file(path)?.apply(platform)
    }

    /// This model as a parameter file. `model_units` is the unit of the
    /// model's lengths and `file_units` the unit to write them in; angles
    /// are written in degrees. In deviations mode only parameters that
    /// differ from nominal are written.
    pub fn to_params_toml(&self, mode: ParamsMode, model_units: Unit, file_units: Unit) -> String {
        let f = model_units.factor_to(file_units);
        let actual = self.parameters();
        let nominal = self.nominal_vector();
        let mut s = String::new();
        let mode_name = match mode {
            ParamsMode::Deviations => "deviations",
            ParamsMode::Full => "full",
        };
        let _ = writeln!(
            s,
            "# Accurate-model parameters (22 a leg); lengths in {file_units}, angles in degrees."
        );
        let _ = writeln!(s, "mode = \"{mode_name}\"");
        let _ = writeln!(s, "units = \"{file_units}\"");
        for leg in 0..6 {
            let mut body = String::new();
            for (k, name) in LEG_PARAMETER_NAMES.iter().enumerate() {
                let i = leg * LEG_PARAMETERS + k;
                let v = match mode {
                    ParamsMode::Full => actual[i],
                    ParamsMode::Deviations => actual[i] - nominal[i],
                };
                if mode == ParamsMode::Deviations && v == 0.0 {
                    continue;
                }
                let shown = if LEG_PARAMETER_IS_ANGLE[k] {
                    v.to_degrees()
                } else {
                    v * f
                };
                let _ = writeln!(body, "{name} = {shown:?}");
            }
            if !body.is_empty() {
                let _ = writeln!(s, "\n[leg{}]\n{body}", leg + 1);
            }
        }
        s
    }
}

impl ConventionalModel {
    /// This model as a parameter file with the conventional names (lengths
    /// converted from `model_units` to `file_units`). In deviations mode
    /// only parameters that differ from nominal are written.
    pub fn to_params_toml(&self, mode: ParamsMode, model_units: Unit, file_units: Unit) -> String {
        let f = model_units.factor_to(file_units);
        let actual = self.parameters();
        let nominal = KinematicModel::nominal_parameters(self);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Conventional-model parameters (Table C.1 names); lengths in {file_units}."
        );
        let _ = writeln!(
            s,
            "mode = \"{}\"",
            match mode {
                ParamsMode::Deviations => "deviations",
                ParamsMode::Full => "full",
            }
        );
        let _ = writeln!(s, "units = \"{file_units}\"");
        for (k, name) in self.parameter_names().iter().enumerate() {
            let v = match mode {
                ParamsMode::Full => actual[k],
                ParamsMode::Deviations => actual[k] - nominal[k],
            };
            if mode == ParamsMode::Deviations && v == 0.0 {
                continue;
            }
            let _ = writeln!(s, "{name} = {:?}", v * f);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ParamsFile, ParamsError> {
        ParamsFile::from_toml_str(text, Path::new("p.toml"))
    }

    #[test]
    fn deviations_are_added_in_file_units_and_degrees() {
        let platform = Platform::standard(); // inches
        let f = parse("mode = \"deviations\"\nunits = \"ft\"\n[leg2]\na0 = 0.5\nalpha3 = 1.0\n")
            .unwrap();
        assert_eq!(f.len(), 2);
        let m = f.apply(&platform).unwrap();
        let d = m.deviations();
        assert!((d[LEG_PARAMETERS] - 6.0).abs() < 1e-12);
        assert!((d[LEG_PARAMETERS + 10] - 1f64.to_radians()).abs() < 1e-15);
        assert_eq!(d.iter().filter(|v| **v != 0.0).count(), 2);
    }

    #[test]
    fn unknown_name_is_an_error_with_its_line() {
        let e = parse("[leg1]\na0 = 0.1\na3 = 0.2\n").unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("p.toml:3:"), "{s}");
        assert!(s.contains("a3"), "{s}");
        let e = parse("[leg7]\na0 = 0.1\n").unwrap_err().to_string();
        assert!(e.contains("leg7"), "{e}");
    }

    #[test]
    fn full_mode_requires_every_parameter() {
        let e = parse("mode = \"full\"\n[leg1]\na0 = 3.0\n")
            .unwrap()
            .apply(&Platform::standard())
            .unwrap_err();
        let s = e.to_string();
        assert!(s.contains("leg1.d0") && s.contains("p.toml:2"), "{s}");
    }

    #[test]
    fn non_finite_value_is_rejected() {
        let e = parse("[leg3]\n\npx = inf\n")
            .unwrap()
            .apply(&Platform::standard())
            .unwrap_err();
        let s = e.to_string();
        assert!(s.contains("leg3.px") && s.contains(":3:"), "{s}");
    }

    #[test]
    fn conventional_names_read_and_write_back() {
        let platform = Platform::standard();
        let nominal = ConventionalModel::new(&platform);
        let f = parse("units = \"ft\"\nb2y = 0.5\noff6 = -0.25\n").unwrap();
        let m = f.apply_conventional(&nominal, Unit::In).unwrap();
        let d = m.deviations();
        assert!((d[4] - 6.0).abs() < 1e-12 && (d[41] + 3.0).abs() < 1e-12);
        assert_eq!(d.iter().filter(|v| **v != 0.0).count(), 2);
        for mode in [ParamsMode::Deviations, ParamsMode::Full] {
            let text = m.to_params_toml(mode, Unit::In, Unit::Mm);
            let back = parse(&text)
                .unwrap()
                .apply_conventional(&nominal, Unit::In)
                .unwrap();
            assert!(
                (back.parameters() - m.parameters()).amax() < 1e-12,
                "{mode:?}"
            );
        }
        // Names of the other model are errors that say which model they belong to.
        let e = f.apply(&platform).unwrap_err().to_string();
        assert!(
            e.contains("b2y") && e.contains("p.toml:2") && e.contains("conventional"),
            "{e}"
        );
        let e = parse("[leg1]\na0 = 1.0\n")
            .unwrap()
            .apply_conventional(&nominal, Unit::In)
            .unwrap_err()
            .to_string();
        assert!(e.contains("leg1.a0") && e.contains("accurate"), "{e}");
        let e = parse("b7x = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("b7x"), "{e}");
    }

    #[test]
    fn written_files_read_back() {
        let platform = Platform::standard();
        let nominal = AccurateModel::new(&platform);
        let mut delta = nalgebra::DVector::zeros(super::super::PARAMETERS);
        for k in 0..delta.len() {
            delta[k] = 1e-3 * ((k as f64) * 0.37).sin();
        }
        let model = nominal.with_deviations(&delta).unwrap();
        for mode in [ParamsMode::Deviations, ParamsMode::Full] {
            let text = model.to_params_toml(mode, Unit::In, Unit::Mm);
            let back = parse(&text).unwrap().apply(&platform).unwrap();
            let err = (back.parameters() - model.parameters()).amax();
            assert!(err < 1e-13, "{mode:?}: {err}");
        }
    }
}
