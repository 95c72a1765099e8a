//! The per-step fast paths of [`crate::instance`]: what `fmi2SetReal`, `fmi2GetReal` and the
//! finite check after `fmi2DoStep` need to know about each Real, precomputed from the
//! [`ModelDef`] once per instance into flat tables indexed by value reference.
//!
//! Why: a master calls these three functions for every instance at every communication step.
//! The general checks walk the definition (`Var` → `Kind` → causality/variability match, a
//! message built lazily) per value and scan every Real of the store after a step; for the
//! plant and controller that was about as much work as the controller's LQR law itself. The
//! tables answer "is this call certainly fine?" in a few instructions per value. When the
//! answer is no, the instance falls back to the general path, which finds the same problem and
//! reports it with the same message — so the tables only ever decide *how fast* a call
//! succeeds, never *whether* it does.

use crate::instance::{allowed, State};
use crate::model::{Kind, ModelDef};
use fmi2_md::{Causality, Variability};

/// What may be done with one Real value reference.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RealRule {
    /// States (bit mask of [`State`]) in which `fmi2SetReal` may set it; 0: never (or no such
    /// value reference).
    settable_in: u8,
    /// Declared range; ±∞ when open.
    min: f64,
    max: f64,
}

const UNKNOWN: RealRule = RealRule {
    settable_in: 0,
    min: f64::NAN,
    max: f64::NAN,
};

/// The precomputed tables of one model's Reals.
#[derive(Debug, Clone)]
pub(crate) struct RealAccess {
    /// Per value reference.
    rules: Vec<RealRule>,
    /// Per value reference: is there a Real with it?
    known: Vec<bool>,
    /// Every value reference below this one is a Real (the usual dense numbering): checking a
    /// reference is then one comparison.
    dense_below: u32,
    /// Value-reference ranges of the Reals a step computes (every causality but input,
    /// parameter and fixed calculated parameter), merged where adjacent: the only Reals a step
    /// can make non-finite. Inputs and parameters hold start values (checked finite by
    /// [`ModelDef::check`]) or values `fmi2SetReal` accepted (finite); fixed calculated
    /// parameters are set at initialization, where the kit checks every Real; a model's
    /// `do_step` writes only what it computes.
    computed: Vec<(usize, usize)>,
}

impl RealAccess {
    pub(crate) fn of(def: &ModelDef) -> RealAccess {
        let n = def.space_sizes()[0];
        let mut rules = vec![UNKNOWN; n];
        let mut known = vec![false; n];
        let mut computed: Vec<(usize, usize)> = Vec::new();
        let mut computed_vrs: Vec<usize> = Vec::new();
        for v in def.variables {
            let Kind::Real { min, max, .. } = v.kind else {
                continue;
            };
            let i = v.vr as usize;
            known[i] = true;
            let before_end_of_init = State::Instantiated as u8 | State::InitializationMode as u8;
            let settable_in = match (v.causality, v.variability) {
                (_, Variability::Constant) => 0,
                (Causality::Input, _) => allowed::SET,
                (Causality::Parameter, Variability::Tunable) => allowed::SET,
                (Causality::Parameter, _) => before_end_of_init,
                _ => 0,
            };
            rules[i] = RealRule {
                settable_in,
                min: min.unwrap_or(f64::NEG_INFINITY),
                max: max.unwrap_or(f64::INFINITY),
            };
            // A fixed calculated parameter is computed at initialization (checked there with
            // every Real) and cannot change in a step.
            let fixed_after_init = v.causality == Causality::CalculatedParameter
                && v.variability != Variability::Tunable;
            if !matches!(v.causality, Causality::Input | Causality::Parameter) && !fixed_after_init
            {
                computed_vrs.push(i);
            }
        }
        computed_vrs.sort_unstable();
        computed_vrs.dedup();
        for i in computed_vrs {
            match computed.last_mut() {
                Some((_, end)) if *end == i => *end = i + 1,
                _ => computed.push((i, i + 1)),
            }
        }
        let dense_below = known.iter().position(|k| !k).unwrap_or(known.len()) as u32;
        RealAccess {
            rules,
            known,
            dense_below,
            computed,
        }
    }

    /// Would `fmi2SetReal(vrs, vals)` in `state` certainly succeed: every value reference a
    /// Real settable in this state, every value finite and within its declared range? (The
    /// rules' state masks lie within [`allowed::SET`], so this includes the call-sequence check.)
    #[inline]
    pub(crate) fn set_ok(&self, state: State, vrs: &[u32], vals: &[f64]) -> bool {
        let s = state as u8;
        let mut ok = true;
        for (vr, x) in vrs.iter().zip(vals) {
            let r = self.rules.get(*vr as usize).unwrap_or(&UNKNOWN);
            // NaN fails both comparisons; ±∞ passes an open bound, hence is_finite.
            ok &= (r.settable_in & s != 0) & x.is_finite() & (*x >= r.min) & (*x <= r.max);
        }
        ok
    }

    /// Is every value reference that of a Real?
    #[inline]
    pub(crate) fn all_known(&self, vrs: &[u32]) -> bool {
        // Branch-free over the references (vectorizes); the table only for sparse numberings.
        let dense = vrs
            .iter()
            .fold(true, |ok, vr| ok & (*vr < self.dense_below));
        dense
            || vrs
                .iter()
                .all(|vr| self.known.get(*vr as usize).copied().unwrap_or(false))
    }

    /// Is every Real the model computes finite?
    #[inline(always)]
    pub(crate) fn computed_finite(&self, reals: &[f64]) -> bool {
        // x·0 is ±0 for a finite x and NaN for ±∞ or NaN, and a NaN stays in a sum: one
        // multiply-add per value and no branch (every step passes; a short-circuiting scan
        // pays a compare and a branch per value).
        let mut zero = 0.0;
        for &(a, b) in &self.computed {
            for x in &reals[a..b] {
                zero += x * 0.0;
            }
        }
        zero == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computed_finite_refuses_any_nan_or_infinity_in_a_computed_range_only() {
        let access = RealAccess {
            rules: Vec::new(),
            known: Vec::new(),
            dense_below: 0,
            computed: vec![(1, 3), (4, 5)],
        };
        let base = [0.0, -0.0, 5e-324, 7.0, -1e308];
        assert!(access.computed_finite(&base));
        for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in [1, 2, 4] {
                let mut v = base;
                v[i] = bad;
                assert!(!access.computed_finite(&v), "{bad} at {i}");
            }
            // Outside the computed ranges (an input, a parameter): not this check's business.
            for i in [0, 3] {
                let mut v = base;
                v[i] = bad;
                assert!(access.computed_finite(&v), "{bad} at {i}");
            }
        }
    }
}
