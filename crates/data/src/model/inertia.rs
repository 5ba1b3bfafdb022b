//! Body-segment inertial parameters as a model declares them: a published table's row between
//! two of the segment's points, explicit values, or a table with some values overridden.
//!
//! ```toml
//! [segment.inertia]                    # right after the segment's own keys
//! table = "de-leva-male"               # "de-leva-female", "dempster-winter"
//! part = "thigh"                       # optional when the proximal joint has a kind
//! from = "joint(r_hip)"                # the table's proximal end point
//! to = "joint(r_knee)"                 # the table's distal end point
//! # each of these overrides the table (all three are required without a table):
//! # mass_kg = 9.0  or  mass_fraction = 0.124
//! # com = [0.0, -0.195, 0.0]           # m, in the segment's anatomical frame
//! # inertia = [0.129, 0.034, 0.136]    # kg·m² about the centre of mass, anatomical x, y, z
//! #                                    # (or six values: xx, yy, zz, xy, xz, yz)
//! ```
//!
//! The values themselves (fractions of body mass and of segment length) are computed by the
//! estimation core (`linkfit_core::dynamics::inertia`), which holds the tables; this module only
//! says what the model asks for.

use serde::Deserialize;

use super::Point;

/// A published table of body-segment inertial parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BsipTable {
    /// de Leva (1996), adjusted Zatsiorsky–Seluyanov, adult men.
    DeLevaMale,
    /// de Leva (1996), adjusted Zatsiorsky–Seluyanov, adult women.
    DeLevaFemale,
    /// Dempster (1955) as tabulated by Winter (Biomechanics and Motor Control of Human
    /// Movement, Table 4.1).
    DempsterWinter,
}

impl BsipTable {
    /// The table's name in model files: `de-leva-male`, `de-leva-female`, `dempster-winter`.
    pub fn as_str(self) -> &'static str {
        match self {
            BsipTable::DeLevaMale => "de-leva-male",
            BsipTable::DeLevaFemale => "de-leva-female",
            BsipTable::DempsterWinter => "dempster-winter",
        }
    }

    fn parse(s: &str) -> Option<BsipTable> {
        [
            BsipTable::DeLevaMale,
            BsipTable::DeLevaFemale,
            BsipTable::DempsterWinter,
        ]
        .into_iter()
        .find(|t| t.as_str() == s.trim())
    }
}

/// A row of a table: which body part, with which end points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BsipPart {
    /// Thigh. de Leva: hip centre → knee centre; Dempster/Winter: greater trochanter → knee
    /// centre (femoral condyles).
    Thigh,
    /// Shank. de Leva: knee centre → ankle centre; Dempster/Winter: knee centre → medial
    /// malleolus.
    Shank,
    /// Shank, de Leva's row from the knee centre to the lateral malleolus.
    ShankLateralMalleolus,
    /// Foot. de Leva: heel (pternion) → tip of the longest toe; Dempster/Winter: lateral
    /// malleolus (or ankle centre) → head of the second metatarsal.
    Foot,
}

impl BsipPart {
    /// The part's name in model files.
    pub fn as_str(self) -> &'static str {
        match self {
            BsipPart::Thigh => "thigh",
            BsipPart::Shank => "shank",
            BsipPart::ShankLateralMalleolus => "shank-lateral-malleolus",
            BsipPart::Foot => "foot",
        }
    }

    fn parse(s: &str) -> Option<BsipPart> {
        [
            BsipPart::Thigh,
            BsipPart::Shank,
            BsipPart::ShankLateralMalleolus,
            BsipPart::Foot,
        ]
        .into_iter()
        .find(|t| t.as_str() == s.trim())
    }
}

/// The segment's mass as given explicitly.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MassSpec {
    /// Kilograms.
    Kg(f64),
    /// A fraction of the body mass.
    Fraction(f64),
}

/// What a model says about one segment's inertial parameters (see the module documentation).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InertiaDef {
    /// The table and the row, when the parameters come from a table.
    pub table: Option<(BsipTable, BsipPart)>,
    /// The table's proximal end point (with a table).
    pub from: Option<Point>,
    /// The table's distal end point (with a table).
    pub to: Option<Point>,
    /// Mass, overriding the table's.
    pub mass: Option<MassSpec>,
    /// Centre of mass in the segment's anatomical frame (m), overriding the table's.
    pub com_m: Option<[f64; 3]>,
    /// Inertia tensor about the centre of mass in the segment's anatomical frame (kg·m²),
    /// `[xx, yy, zz, xy, xz, yz]`, overriding the table's.
    pub inertia_kg_m2: Option<[f64; 6]>,
}

/// A `[segment.inertia]` table as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InertiaFile {
    pub table: Option<String>,
    pub part: Option<String>,
    pub from: Option<String>,
    pub to: Option<String>,
    pub mass_kg: Option<f64>,
    pub mass_fraction: Option<f64>,
    pub com: Option<Vec<f64>>,
    pub inertia: Option<Vec<f64>>,
}

/// Checks a segment's inertia table. `part_from_joint` is the part its proximal joint's kind
/// implies (hip → thigh, knee → shank, ankle → foot); `point` parses and checks a point of the
/// segment (as for anatomical frames).
pub(crate) fn check(
    f: &InertiaFile,
    part_from_joint: Option<BsipPart>,
    point: &dyn Fn(&str, &str) -> Result<Point, String>,
) -> Result<InertiaDef, String> {
    let table = f
        .table
        .as_deref()
        .map(|t| {
            BsipTable::parse(t).ok_or_else(|| {
                format!(
                    "table {t:?} is not one of \"de-leva-male\", \"de-leva-female\", \"dempster-winter\""
                )
            })
        })
        .transpose()?;
    let part = f
        .part
        .as_deref()
        .map(|p| {
            BsipPart::parse(p).ok_or_else(|| {
                format!(
                    "part {p:?} is not one of \"thigh\", \"shank\", \"shank-lateral-malleolus\", \"foot\""
                )
            })
        })
        .transpose()?;
    if table.is_none() && part.is_some() {
        return Err("part is given without a table".into());
    }
    if table == Some(BsipTable::DempsterWinter) && part == Some(BsipPart::ShankLateralMalleolus) {
        return Err(
            "Dempster/Winter has no shank row to the lateral malleolus (use part = \"shank\")"
                .into(),
        );
    }
    let mass = match (f.mass_kg, f.mass_fraction) {
        (Some(_), Some(_)) => return Err("give mass_kg or mass_fraction, not both".into()),
        (Some(m), None) if m.is_finite() && m > 0.0 => Some(MassSpec::Kg(m)),
        (None, Some(x)) if x.is_finite() && x > 0.0 && x < 1.0 => Some(MassSpec::Fraction(x)),
        (Some(m), None) => return Err(format!("mass_kg must be a positive number, not {m}")),
        (None, Some(x)) => {
            return Err(format!(
                "mass_fraction must be between 0 and 1 (a fraction of the body mass), not {x}"
            ))
        }
        (None, None) => None,
    };
    let com_m = match &f.com {
        None => None,
        Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => Some([v[0], v[1], v[2]]),
        Some(v) => {
            return Err(format!(
                "com must be three finite numbers (m, in the segment's anatomical frame), not {v:?}"
            ))
        }
    };
    let inertia_kg_m2 = match &f.inertia {
        None => None,
        Some(v) if v.iter().any(|x| !x.is_finite()) => {
            return Err(format!("inertia has a value that is not a number: {v:?}"))
        }
        Some(v) if v.len() == 3 => Some([v[0], v[1], v[2], 0.0, 0.0, 0.0]),
        Some(v) if v.len() == 6 => Some([v[0], v[1], v[2], v[3], v[4], v[5]]),
        Some(v) => {
            return Err(format!(
                "inertia needs 3 values (principal moments about the anatomical x, y, z, kg·m²) or 6 (xx, yy, zz, xy, xz, yz), not {}",
                v.len()
            ))
        }
    };
    if let Some(i) = inertia_kg_m2 {
        check_tensor(&i)?;
    }
    let (from, to) = match (&f.from, &f.to) {
        (Some(a), Some(b)) => (Some(point("from", a)?), Some(point("to", b)?)),
        (None, None) => (None, None),
        _ => return Err("from and to go together (the table's two end points)".into()),
    };
    let table = match table {
        Some(t) => {
            let part = part.or(part_from_joint).ok_or_else(|| {
                "part is missing and the segment's proximal joint has no kind to infer it from (add part = \"thigh\", \"shank\" or \"foot\")".to_string()
            })?;
            if from.is_none() {
                return Err(format!(
                    "table {} needs the segment's two end points: from = ... and to = ... (for a {} of {}: {})",
                    t.as_str(),
                    part.as_str(),
                    t.as_str(),
                    endpoints(t, part)
                ));
            }
            Some((t, part))
        }
        None => {
            let missing: Vec<&str> = [
                (mass.is_none(), "mass_kg or mass_fraction"),
                (com_m.is_none(), "com"),
                (inertia_kg_m2.is_none(), "inertia"),
            ]
            .iter()
            .filter(|m| m.0)
            .map(|m| m.1)
            .collect();
            if !missing.is_empty() {
                return Err(format!(
                    "without a table, give {} (or table = \"de-leva-male\" ...)",
                    missing.join(", ")
                ));
            }
            if from.is_some() {
                return Err("from and to are a table's end points; there is no table".into());
            }
            None
        }
    };
    Ok(InertiaDef {
        table,
        from,
        to,
        mass,
        com_m,
        inertia_kg_m2,
    })
}

/// The end points a table's row is measured between, in words.
pub fn endpoints(table: BsipTable, part: BsipPart) -> &'static str {
    match (table, part) {
        (BsipTable::DempsterWinter, BsipPart::Thigh) => {
            "greater trochanter to knee centre (femoral condyles)"
        }
        (BsipTable::DempsterWinter, BsipPart::Shank) => "knee centre to medial malleolus",
        (BsipTable::DempsterWinter, BsipPart::Foot) => {
            "lateral malleolus (or ankle centre) to the head of the second metatarsal"
        }
        (_, BsipPart::Thigh) => "hip centre to knee centre",
        (_, BsipPart::Shank) => "knee centre to ankle centre",
        (_, BsipPart::ShankLateralMalleolus) => "knee centre to lateral malleolus",
        (_, BsipPart::Foot) => "heel to the tip of the longest toe",
    }
}

/// A symmetric tensor `[xx, yy, zz, xy, xz, yz]` is an inertia tensor: positive principal
/// moments that satisfy the triangle inequality (checked on the diagonal, with tolerance, and
/// positive definiteness through the leading minors).
fn check_tensor(i: &[f64; 6]) -> Result<(), String> {
    let [xx, yy, zz, xy, xz, yz] = *i;
    let m2 = xx * yy - xy * xy;
    let m3 = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
    if !(xx > 0.0 && m2 > 0.0 && m3 > 0.0) {
        return Err(format!(
            "inertia {i:?} is not positive definite (kg·m² about the centre of mass)"
        ));
    }
    let tol = 1e-9 * (xx + yy + zz);
    if xx > yy + zz + tol || yy > xx + zz + tol || zz > xx + yy + tol {
        return Err(format!(
            "inertia {i:?}: one principal moment exceeds the sum of the other two, which no body has"
        ));
    }
    Ok(())
}

impl InertiaDef {
    /// The `[segment.inertia]` table in the model file format.
    pub fn to_toml(&self) -> String {
        let q = super::file::quote;
        let mut out = String::from("\n[segment.inertia]\n");
        if let Some((t, p)) = self.table {
            out.push_str(&format!("table = {}\n", q(t.as_str())));
            out.push_str(&format!("part = {}\n", q(p.as_str())));
        }
        if let (Some(a), Some(b)) = (&self.from, &self.to) {
            out.push_str(&format!("from = {}\n", q(&a.to_string())));
            out.push_str(&format!("to = {}\n", q(&b.to_string())));
        }
        match self.mass {
            Some(MassSpec::Kg(m)) => out.push_str(&format!("mass_kg = {m:?}\n")),
            Some(MassSpec::Fraction(x)) => out.push_str(&format!("mass_fraction = {x:?}\n")),
            None => {}
        }
        if let Some(c) = self.com_m {
            out.push_str(&format!("com = [{:?}, {:?}, {:?}]\n", c[0], c[1], c[2]));
        }
        if let Some(i) = self.inertia_kg_m2 {
            let v: Vec<String> = i.iter().map(|x| format!("{x:?}")).collect();
            out.push_str(&format!("inertia = [{}]\n", v.join(", ")));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(text: &str) -> InertiaFile {
        toml::from_str(text).unwrap()
    }

    fn point(_: &str, s: &str) -> Result<Point, String> {
        crate::model::file::parse_point_or_joint(s)
    }

    #[test]
    fn a_table_needs_its_end_points_and_a_part() {
        let ok = check(
            &file("table = \"de-leva-male\"\nfrom = \"joint(hip)\"\nto = \"joint(knee)\""),
            Some(BsipPart::Thigh),
            &point,
        )
        .unwrap();
        assert_eq!(ok.table, Some((BsipTable::DeLevaMale, BsipPart::Thigh)));
        let e = check(
            &file("table = \"de-leva-male\""),
            Some(BsipPart::Thigh),
            &point,
        )
        .unwrap_err();
        assert!(e.contains("from = ... and to = ..."), "{e}");
        let e = check(
            &file("table = \"de-leva-male\"\nfrom = \"A\"\nto = \"B\""),
            None,
            &point,
        )
        .unwrap_err();
        assert!(e.contains("part is missing"), "{e}");
        let e = check(&file("table = \"winter\""), None, &point).unwrap_err();
        assert!(e.contains("\"dempster-winter\""), "{e}");
    }

    #[test]
    fn explicit_values_are_complete_and_physical() {
        let ok = check(
            &file("mass_kg = 9.0\ncom = [0, -0.2, 0]\ninertia = [0.13, 0.034, 0.136]"),
            None,
            &point,
        )
        .unwrap();
        assert_eq!(ok.mass, Some(MassSpec::Kg(9.0)));
        let e = check(&file("mass_kg = 9.0"), None, &point).unwrap_err();
        assert!(e.contains("com, inertia"), "{e}");
        let e = check(
            &file("mass_kg = 9.0\ncom = [0, 0, 0]\ninertia = [1.0, 0.1, 0.1]"),
            None,
            &point,
        )
        .unwrap_err();
        assert!(e.contains("exceeds"), "{e}");
        let e = check(
            &file("mass_fraction = 14\ncom = [0, 0, 0]\ninertia = [1, 1, 1]"),
            None,
            &point,
        )
        .unwrap_err();
        assert!(e.contains("between 0 and 1"), "{e}");
        let e = check(
            &file("mass_kg = 1\ncom = [0, 0]\ninertia = [1, 1, 1]"),
            None,
            &point,
        )
        .unwrap_err();
        assert!(e.contains("three finite numbers"), "{e}");
    }
}
