//! The unit table: every unit a script may write, with its SI factor and dimension.
//!
//! A dimension is the vector of exponents of the FMI 2.0 `BaseUnit` (kg, m, s, A, K, mol, cd,
//! rad). Radians are a base dimension, as in FMI, so `rad` and `m` are not interchangeable.

/// Exponents of kg, m, s, A, K, mol, cd, rad.
pub type Dim = [i32; 8];

pub const DIMENSIONLESS: Dim = [0; 8];
const KG: usize = 0;
const M: usize = 1;
const S: usize = 2;
const RAD: usize = 7;

const fn dim(kg: i32, m: i32, s: i32, rad: i32) -> Dim {
    let mut d = [0; 8];
    d[KG] = kg;
    d[M] = m;
    d[S] = s;
    d[RAD] = rad;
    d
}

/// A unit: value_SI = factor * value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub factor: f64,
    pub dim: Dim,
    pub quantity: &'static str,
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The table documented in `docs/dsl.md`.
pub const UNITS: &[UnitDef] = &[
    u("m", 1.0, dim(0, 1, 0, 0), "length"),
    u("cm", 0.01, dim(0, 1, 0, 0), "length"),
    u("mm", 0.001, dim(0, 1, 0, 0), "length"),
    u("km", 1000.0, dim(0, 1, 0, 0), "length"),
    u("rad", 1.0, dim(0, 0, 0, 1), "angle"),
    u("mrad", 0.001, dim(0, 0, 0, 1), "angle"),
    u("deg", DEG, dim(0, 0, 0, 1), "angle"),
    u("s", 1.0, dim(0, 0, 1, 0), "time"),
    u("ms", 1e-3, dim(0, 0, 1, 0), "time"),
    u("us", 1e-6, dim(0, 0, 1, 0), "time"),
    u("min", 60.0, dim(0, 0, 1, 0), "time"),
    u("Hz", 1.0, dim(0, 0, -1, 0), "frequency"),
    u("kHz", 1000.0, dim(0, 0, -1, 0), "frequency"),
    u("1/s", 1.0, dim(0, 0, -1, 0), "frequency"),
    u("N", 1.0, dim(1, 1, -2, 0), "force"),
    u("kN", 1000.0, dim(1, 1, -2, 0), "force"),
    u("kg", 1.0, dim(1, 0, 0, 0), "mass"),
    u("g", 1e-3, dim(1, 0, 0, 0), "mass"),
    u("m/s", 1.0, dim(0, 1, -1, 0), "velocity"),
    u("cm/s", 0.01, dim(0, 1, -1, 0), "velocity"),
    u("mm/s", 0.001, dim(0, 1, -1, 0), "velocity"),
    u("rad/s", 1.0, dim(0, 0, -1, 1), "angular velocity"),
    u("deg/s", DEG, dim(0, 0, -1, 1), "angular velocity"),
    u("m/s2", 1.0, dim(0, 1, -2, 0), "acceleration"),
    u("rad/s2", 1.0, dim(0, 0, -2, 1), "angular acceleration"),
    u("kg.m2", 1.0, dim(1, 2, 0, 0), "moment of inertia"),
    u("g.cm2", 1e-7, dim(1, 2, 0, 0), "moment of inertia"),
    u("N.m", 1.0, dim(1, 2, -2, 0), "torque"),
    u("N/m", 1.0, dim(1, 0, -2, 0), "stiffness"),
    u("N.s/m", 1.0, dim(1, 0, -1, 0), "damping"),
    u("m2", 1.0, dim(0, 2, 0, 0), "area"),
    u("rad2", 1.0, dim(0, 0, 0, 2), "angle squared"),
    u("N2", 1.0, dim(2, 2, -4, 0), "force squared"),
    u("1", 1.0, DIMENSIONLESS, "dimensionless"),
    u("%", 0.01, DIMENSIONLESS, "ratio"),
    u("dB", 1.0, DIMENSIONLESS, "level in decibels"),
];

const fn u(name: &'static str, factor: f64, dim: Dim, quantity: &'static str) -> UnitDef {
    UnitDef {
        name,
        factor,
        dim,
        quantity,
    }
}

pub fn lookup(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}

/// Human form of a dimension, e.g. `kg·m·s^-2`.
pub fn describe(d: &Dim) -> String {
    if let Some(u) = UNITS.iter().find(|u| u.factor == 1.0 && &u.dim == d) {
        return format!("{} ({})", u.quantity, u.name);
    }
    const NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    let parts: Vec<String> = d
        .iter()
        .zip(NAMES)
        .filter(|(e, _)| **e != 0)
        .map(|(e, n)| {
            if *e == 1 {
                n.to_string()
            } else {
                format!("{n}^{e}")
            }
        })
        .collect();
    if parts.is_empty() {
        "dimensionless".into()
    } else {
        parts.join("·")
    }
}

pub fn scale(d: &Dim, k: i32) -> Dim {
    let mut o = *d;
    for e in &mut o {
        *e *= k;
    }
    o
}

pub fn sub(a: &Dim, b: &Dim) -> Dim {
    let mut o = *a;
    for (x, y) in o.iter_mut().zip(b) {
        *x -= y;
    }
    o
}

/// The SI factor, offset and dimension of a variable's declared unit: from the table, else from
/// the FMU's own `UnitDefinitions` (value_SI = factor * value + offset).
pub fn of_variable_unit(md: &fmi2_md::ModelDescription, unit: &str) -> Option<(f64, f64, Dim)> {
    if let Some(u) = lookup(unit) {
        return Some((u.factor, 0.0, u.dim));
    }
    let def = md
        .unit_definitions
        .as_ref()?
        .units
        .iter()
        .find(|u| u.name == unit)?;
    let b = def.base_unit.as_ref()?;
    let e = |x: Option<i32>| x.unwrap_or(0);
    Some((
        b.factor.unwrap_or(1.0),
        b.offset.unwrap_or(0.0),
        [
            e(b.kg),
            e(b.m),
            e(b.s),
            e(b.a),
            e(b.k),
            e(b.mol),
            e(b.cd),
            e(b.rad),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees_convert_to_radians() {
        let d = lookup("deg").unwrap();
        assert!((30.0 * d.factor - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
        assert_eq!(d.dim, lookup("rad").unwrap().dim);
    }

    #[test]
    fn unit_names_are_unique_and_derived_units_are_consistent() {
        for (i, a) in UNITS.iter().enumerate() {
            assert!(
                UNITS[i + 1..].iter().all(|b| b.name != a.name),
                "{}",
                a.name
            );
        }
        // N = kg·m/s², so N/kg must be m/s2.
        let n = lookup("N").unwrap().dim;
        let kg = lookup("kg").unwrap().dim;
        assert_eq!(sub(&n, &kg), lookup("m/s2").unwrap().dim);
        assert_eq!(
            scale(&lookup("rad").unwrap().dim, 2),
            lookup("rad2").unwrap().dim
        );
    }

    #[test]
    fn angle_and_length_are_different_dimensions() {
        assert_ne!(lookup("m").unwrap().dim, lookup("rad").unwrap().dim);
        assert_eq!(describe(&lookup("ms").unwrap().dim), "time (s)");
    }
}
