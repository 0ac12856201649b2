//! What every FMI version's modelDescription writes the same way: the SI base-unit
//! exponents of the units the variable tables use (`<UnitDefinitions>`), and a Real
//! as an XML attribute.

use crate::model::Model;

/// Names of the base units of [`UNITS`]' exponents, in their order.
pub const BASE_UNITS: [&str; 4] = ["kg", "m", "s", "rad"];

/// SI base-unit exponents (kg, m, s, rad) of the units this project uses.
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m/(rad.s)", [1, 2, -3, -1]),
    ("J", [1, 2, -2, 0]),
    ("kg", [1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("m", [0, 1, 0, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("s", [0, 0, 1, 0]),
    ("rad.s", [0, 0, 1, 1]),
    ("1/s", [0, 0, -1, 0]),
    ("1", [0, 0, 0, 0]),
];

/// The `BaseUnit` attributes of `unit` (exponent names and values, zeros left out), or
/// `None` for a unit [`UNITS`] does not know.
pub fn base_unit(unit: &str) -> Option<Vec<(&'static str, String)>> {
    let (_, exps) = UNITS.iter().find(|(u, _)| *u == unit)?;
    Some(
        exps.iter()
            .zip(BASE_UNITS)
            .filter(|(e, _)| **e != 0)
            .map(|(e, n)| (n, e.to_string()))
            .collect(),
    )
}

/// The units the variables of `M` use, sorted, each once.
pub fn units_used<M: Model>() -> Vec<&'static str> {
    let mut units: Vec<&'static str> = M::variables().iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    units
}

/// Formats a Real the way it is written in XML: integers without a fraction, others in
/// Rust's shortest round-trip form (`0.018`, `1e-8`).
pub fn fmt_real(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x:?}")
    }
}
