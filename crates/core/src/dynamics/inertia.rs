//! Body-segment inertial parameters: mass, centre of mass and inertia tensor of each segment,
//! from the tables the model names ([`linkfit_data::model::inertia`]) and the body mass.
//!
//! # Tables
//! **de Leva (1996)**, *Adjustments to Zatsiorsky–Seluyanov's segment inertia parameters*,
//! J Biomech 29:1223–1230, Table 4 (adults): mass as a fraction of body mass, centre of mass as a
//! fraction of the segment length from the proximal end point, radii of gyration as fractions of
//! the length about the sagittal (medio-lateral), transverse (antero-posterior) and longitudinal
//! axes through the centre of mass.
//!
//! | part | end points | men: mass, COM, r_sag, r_trans, r_long | women |
//! |---|---|---|---|
//! | thigh | hip centre → knee centre | 0.1416, 0.4095, 0.329, 0.329, 0.149 | 0.1478, 0.3612, 0.369, 0.364, 0.162 |
//! | shank | knee centre → ankle centre | 0.0433, 0.4395, 0.251, 0.246, 0.102 | 0.0481, 0.4352, 0.267, 0.263, 0.092 |
//! | shank-lateral-malleolus | knee centre → lateral malleolus | 0.0433, 0.4459, 0.255, 0.249, 0.103 | 0.0481, 0.4416, 0.271, 0.267, 0.093 |
//! | foot | heel → tip of the longest toe | 0.0137, 0.4415, 0.257, 0.245, 0.124 | 0.0129, 0.4014, 0.299, 0.279, 0.139 |
//!
//! **Dempster via Winter** (*Biomechanics and Motor Control of Human Movement*, Table 4.1): mass,
//! centre of mass from the proximal end, one radius of gyration about the centre of mass (for
//! rotation in the sagittal plane):
//!
//! | part | end points | mass, COM, ρ |
//! |---|---|---|
//! | thigh | greater trochanter → knee centre | 0.100, 0.433, 0.323 |
//! | shank | knee centre → medial malleolus | 0.0465, 0.433, 0.302 |
//! | foot | lateral malleolus → head of the second metatarsal | 0.0145, 0.500, 0.475 |
//!
//! Winter gives no radius about the other two axes; linkfit takes them in de Leva's (men's)
//! proportions to the sagittal radius of the same part (thigh 1 and 0.453, shank 0.980 and 0.406,
//! foot 0.953 and 0.482 for the transverse and longitudinal axes).
//!
//! (The numbers were transcribed from the publications through several independent copies that
//! agree: BMClab's tables, Visual3D's documentation, biobuddy; see the tests.)
//!
//! # Axes
//! The end points are averaged in the segment's anatomical frame over the trial (they are fixed
//! in it: landmarks, joint centres). The centre of mass lies on the line between them, at the
//! table's fraction from the proximal one. The longitudinal axis `u` is that line; the sagittal
//! axis `w` is the anatomical z (medio-lateral, flexion–extension) made orthogonal to `u`; the
//! transverse axis is `u × w`. Then `I = m L² (r_long² u uᵀ + r_sag² w wᵀ + r_trans² v vᵀ)`, in the
//! anatomical frame, about the centre of mass. Explicit values in the model replace any of mass,
//! centre of mass and tensor.

use nalgebra::{Matrix3, Vector3};

use linkfit_data::model::{BsipPart, BsipTable, InertiaDef, MassSpec, Model, Point};

/// One row of a table: mass fraction, centre of mass fraction from the proximal end, radii of
/// gyration (fractions of the length) about the sagittal, transverse and longitudinal axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableRow {
    /// Fraction of body mass.
    pub mass: f64,
    /// Centre of mass from the proximal end point, fraction of the length.
    pub com: f64,
    /// Radius of gyration about the sagittal (medio-lateral) axis, fraction of the length.
    pub r_sag: f64,
    /// About the transverse (antero-posterior) axis.
    pub r_trans: f64,
    /// About the longitudinal axis.
    pub r_long: f64,
}

const fn row(mass: f64, com: f64, r_sag: f64, r_trans: f64, r_long: f64) -> TableRow {
    TableRow {
        mass,
        com,
        r_sag,
        r_trans,
        r_long,
    }
}

/// The row of `table` for `part` (see the module documentation).
pub fn table_row(table: BsipTable, part: BsipPart) -> TableRow {
    use BsipPart::*;
    use BsipTable::*;
    match (table, part) {
        (DeLevaMale, Thigh) => row(0.1416, 0.4095, 0.329, 0.329, 0.149),
        (DeLevaMale, Shank) => row(0.0433, 0.4395, 0.251, 0.246, 0.102),
        (DeLevaMale, ShankLateralMalleolus) => row(0.0433, 0.4459, 0.255, 0.249, 0.103),
        (DeLevaMale, Foot) => row(0.0137, 0.4415, 0.257, 0.245, 0.124),
        (DeLevaFemale, Thigh) => row(0.1478, 0.3612, 0.369, 0.364, 0.162),
        (DeLevaFemale, Shank) => row(0.0481, 0.4352, 0.267, 0.263, 0.092),
        (DeLevaFemale, ShankLateralMalleolus) => row(0.0481, 0.4416, 0.271, 0.267, 0.093),
        (DeLevaFemale, Foot) => row(0.0129, 0.4014, 0.299, 0.279, 0.139),
        (DempsterWinter, p) => {
            let (mass, com, rho) = match p {
                Thigh => (0.100, 0.433, 0.323),
                Shank | ShankLateralMalleolus => (0.0465, 0.433, 0.302),
                Foot => (0.0145, 0.500, 0.475),
            };
            let m = table_row(DeLevaMale, p);
            row(
                mass,
                com,
                rho,
                rho * m.r_trans / m.r_sag,
                rho * m.r_long / m.r_sag,
            )
        }
    }
}

/// A segment's inertial parameters, in its anatomical frame (the frame of the kinematics it is
/// computed on).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentInertia {
    /// The segment.
    pub segment: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass (m), in the segment's frame.
    pub com_m: [f64; 3],
    /// Inertia tensor about the centre of mass (kg·m²), in the segment's frame, row-major.
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// The length between the table's end points (m), with a table.
    pub length_m: Option<f64>,
    /// Where the values came from (`de-leva-male thigh`, `explicit`, …).
    pub source: String,
}

impl SegmentInertia {
    /// The centre of mass as a vector (m, segment frame).
    pub fn com(&self) -> Vector3<f64> {
        Vector3::from(self.com_m)
    }

    /// The tensor as a matrix (kg·m², segment frame, about the centre of mass).
    pub fn tensor(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.inertia_kg_m2[i][j])
    }
}

/// Computes a segment's parameters from its declaration. `mean_local` gives a point's mean
/// position in the segment's frame (m), or why it has none; `body_mass_kg` is the subject's.
pub fn segment_inertia(
    name: &str,
    def: &InertiaDef,
    body_mass_kg: f64,
    mean_local: &dyn Fn(&Point) -> Result<Vector3<f64>, String>,
) -> Result<SegmentInertia, String> {
    let mut mass = None;
    let mut com = None;
    let mut tensor = None;
    let mut length = None;
    let mut source = String::from("explicit");
    if let (Some((table, part)), Some(from), Some(to)) = (def.table, &def.from, &def.to) {
        let r = table_row(table, part);
        let p = mean_local(from).map_err(|w| format!("inertia from = {from}: {w}"))?;
        let d = mean_local(to).map_err(|w| format!("inertia to = {to}: {w}"))?;
        let l = (d - p).norm();
        if l < 0.02 {
            return Err(format!(
                "the inertia end points {from} and {to} are {:.1} mm apart (a segment needs a length)",
                l * 1e3
            ));
        }
        let u = (d - p) / l;
        let z = Vector3::z();
        let mut w = z - u * u.dot(&z);
        if w.norm() < 0.3 {
            // The long axis is near the frame's z: take x as the sagittal reference instead.
            let x = Vector3::x();
            w = x - u * u.dot(&x);
        }
        let w = w.normalize();
        let v = u.cross(&w);
        // Per kilogram: the radii of gyration scale with the length, the tensor with the mass
        // (an explicit mass keeps the table's radii).
        let t = (u * u.transpose() * r.r_long.powi(2)
            + w * w.transpose() * r.r_sag.powi(2)
            + v * v.transpose() * r.r_trans.powi(2))
            * (l * l);
        mass = Some(r.mass * body_mass_kg);
        com = Some(p + (d - p) * r.com);
        tensor = Some(t);
        length = Some(l);
        source = format!("{} {}", table.as_str(), part.as_str());
    }
    let mut overridden = Vec::new();
    match def.mass {
        Some(MassSpec::Kg(m)) => {
            mass = Some(m);
            overridden.push("mass");
        }
        Some(MassSpec::Fraction(x)) => {
            mass = Some(x * body_mass_kg);
            overridden.push("mass");
        }
        None => {}
    }
    if let Some(c) = def.com_m {
        com = Some(Vector3::from(c));
        overridden.push("centre of mass");
    }
    if let (Some(t), Some(m)) = (tensor.as_mut(), mass) {
        *t *= m;
    }
    if let Some([xx, yy, zz, xy, xz, yz]) = def.inertia_kg_m2 {
        tensor = Some(Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz));
        overridden.push("inertia");
    }
    if def.table.is_some() && !overridden.is_empty() {
        source.push_str(&format!(" ({} given)", overridden.join(", ")));
    }
    let (Some(mass), Some(com), Some(tensor)) = (mass, com, tensor) else {
        return Err("incomplete inertial parameters".into());
    };
    Ok(SegmentInertia {
        segment: name.to_string(),
        mass_kg: mass,
        com_m: [com.x, com.y, com.z],
        inertia_kg_m2: std::array::from_fn(|i| std::array::from_fn(|j| tensor[(i, j)])),
        length_m: length,
        source,
    })
}

/// Total mass (kg) of the segments of `model` that declare inertial parameters, as fractions of
/// a body of `body_mass_kg` (for the check that the model does not weigh more than the body).
pub fn declared_fraction(model: &Model) -> f64 {
    model
        .segments
        .iter()
        .filter_map(|s| s.inertia.as_ref())
        .map(|d| match (d.mass, d.table) {
            (Some(MassSpec::Fraction(x)), _) => x,
            (None, Some((t, p))) => table_row(t, p).mass,
            _ => 0.0,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn de_leva_thigh_of_a_72_6_kg_man() {
        // 0.1416 × 72.6 = 10.28 kg; COM 40.95 % of a 0.45 m thigh below the hip; I about the
        // flexion axis m (0.329 L)².
        let def = InertiaDef {
            table: Some((BsipTable::DeLevaMale, BsipPart::Thigh)),
            from: Some(Point::Joint("hip".into())),
            to: Some(Point::Joint("knee".into())),
            mass: None,
            com_m: None,
            inertia_kg_m2: None,
        };
        let pts = |p: &Point| match p {
            Point::Joint(j) if j == "hip" => Ok(Vector3::zeros()),
            _ => Ok(Vector3::new(0.0, -0.45, 0.0)),
        };
        let s = segment_inertia("thigh", &def, 72.6, &pts).unwrap();
        assert!((s.mass_kg - 10.28016).abs() < 1e-9);
        assert!((s.com_m[1] + 0.4095 * 0.45).abs() < 1e-12);
        let i = s.tensor();
        let izz = 10.28016 * (0.329 * 0.45f64).powi(2);
        let iyy = 10.28016 * (0.149 * 0.45f64).powi(2);
        assert!((i[(2, 2)] - izz).abs() < 1e-12 && (i[(0, 0)] - izz).abs() < 1e-12);
        assert!((i[(1, 1)] - iyy).abs() < 1e-12);
        assert!(i[(0, 1)].abs() < 1e-15);
        assert_eq!(s.source, "de-leva-male thigh");
    }

    #[test]
    fn a_foot_along_x_has_its_long_axis_along_x() {
        let r = table_row(BsipTable::DeLevaFemale, BsipPart::Foot);
        let def = InertiaDef {
            table: Some((BsipTable::DeLevaFemale, BsipPart::Foot)),
            from: Some(Point::Marker("HEEL".into())),
            to: Some(Point::Marker("TOE".into())),
            mass: Some(MassSpec::Kg(1.0)),
            com_m: None,
            inertia_kg_m2: None,
        };
        let pts = |p: &Point| match p {
            Point::Marker(m) if m == "HEEL" => Ok(Vector3::new(0.0, -0.03, 0.0)),
            _ => Ok(Vector3::new(0.25, -0.03, 0.0)),
        };
        let s = segment_inertia("foot", &def, 60.0, &pts).unwrap();
        assert_eq!(s.mass_kg, 1.0);
        let i = s.tensor();
        assert!((i[(0, 0)] - (r.r_long * 0.25f64).powi(2)).abs() < 1e-12);
        assert!((i[(2, 2)] - (r.r_sag * 0.25f64).powi(2)).abs() < 1e-12);
        assert!((i[(1, 1)] - (r.r_trans * 0.25f64).powi(2)).abs() < 1e-12);
        assert!((s.com_m[0] - 0.4014 * 0.25).abs() < 1e-12);
        assert!(s.source.contains("mass given"));
    }

    #[test]
    fn dempster_takes_de_leva_proportions_for_the_other_axes() {
        let r = table_row(BsipTable::DempsterWinter, BsipPart::Shank);
        assert_eq!((r.mass, r.com, r.r_sag), (0.0465, 0.433, 0.302));
        assert!((r.r_long - 0.302 * 0.102 / 0.251).abs() < 1e-15);
    }
}
