//! Coherent SI units shared by the kit's models, for their [`ModelDef::units`](crate::ModelDef)
//! lists: `static UNITS: &[UnitDef] = &[units::N, units::KG, units::M, ...];`. The name is what
//! the variables' `unit` attributes refer to; the list's order is the order in the XML.

use crate::UnitDef;

/// newton, kg·m·s⁻²
pub const N: UnitDef = UnitDef::si("N", 1, 1, -2, 0);
/// joule, kg·m²·s⁻²
pub const J: UnitDef = UnitDef::si("J", 1, 2, -2, 0);
/// kilogram
pub const KG: UnitDef = UnitDef::si("kg", 1, 0, 0, 0);
/// moment of inertia, kg·m²
pub const KG_M2: UnitDef = UnitDef::si("kg.m2", 1, 2, 0, 0);
/// metre
pub const M: UnitDef = UnitDef::si("m", 0, 1, 0, 0);
/// metre per second
pub const M_PER_S: UnitDef = UnitDef::si("m/s", 0, 1, -1, 0);
/// metre per second squared
pub const M_PER_S2: UnitDef = UnitDef::si("m/s2", 0, 1, -2, 0);
/// radian
pub const RAD: UnitDef = UnitDef::si("rad", 0, 0, 0, 1);
/// radian per second
pub const RAD_PER_S: UnitDef = UnitDef::si("rad/s", 0, 0, -1, 1);
/// second
pub const S: UnitDef = UnitDef::si("s", 0, 0, 1, 0);
