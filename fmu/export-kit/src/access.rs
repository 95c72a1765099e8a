//! The per-step fast paths of [`crate::instance`]: what `fmi2SetReal` and `fmi2GetReal` need to
//! know about each Real, precomputed from the [`ModelDef`] once per instance into flat tables
//! indexed by value reference, and the finite check after `fmi2DoStep` ([`all_finite`]).
//!
//! Why: a master calls these three functions for every instance at every communication step.
//! The general checks walk the definition (`Var` → `Kind` → causality/variability match, a
//! message built lazily) per value and scan every Real of the store after a step; for the
//! plant and controller that was about as much work as the controller's LQR law itself. The
//! tables answer "is this call certainly fine?" in a few instructions per value. When the
//! answer is no, the instance falls back to the general path, which finds the same problem and
//! reports it with the same message — so the tables only ever decide *how fast* a call
//! succeeds, never *whether* it does.

use crate::lifecycle::{allowed, State};
use crate::model::{Kind, ModelDef};

/// The settable range of one Real in one state, within the finite doubles: ±`f64::MAX` when
/// open (or declared as ±∞), so that the range test also refuses ±∞ (and NaN fails every
/// comparison) and the fast path needs no separate finite test; for a finite value the clamped
/// bound decides as the declared one does. NaN bounds ([`NOT_SETTABLE`]) refuse every value.
type Range = [f64; 2];

/// The range of a Real that cannot be set in a state (or of no Real at all).
const NOT_SETTABLE: Range = [f64::NAN, f64::NAN];

/// The states in which `fmi2SetReal` may be called ([`allowed::SET`]), in the order of
/// [`RealAccess::settable`].
const SET_STATES: [State; 3] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
];

/// The precomputed tables of one model's Reals.
#[derive(Debug, Clone)]
pub(crate) struct RealAccess {
    /// Per state of [`SET_STATES`], per value reference: the range of values `fmi2SetReal` may
    /// set it to in that state. One table per state, so that the fast path tests a value with
    /// two comparisons and no state test (the state masks of `allowed::settable_in` are
    /// folded in as [`NOT_SETTABLE`]).
    settable: [Vec<Range>; 3],
    /// Per value reference: is there a Real with it?
    known: Vec<bool>,
    /// Every value reference below this one is a Real (the usual dense numbering): checking a
    /// reference is then one comparison.
    dense_below: u32,
}

impl RealAccess {
    pub(crate) fn of(def: &ModelDef) -> RealAccess {
        let n = def.space_sizes()[0];
        let mut settable: [Vec<Range>; 3] = std::array::from_fn(|_| vec![NOT_SETTABLE; n]);
        let mut known = vec![false; n];
        for v in def.variables {
            let Kind::Real { min, max, .. } = v.kind else {
                continue;
            };
            let i = v.vr as usize;
            known[i] = true;
            // `f64::max`/`min` also turn a NaN bound, which refuses no finite value in the
            // general check, into the open one.
            let range = [
                min.unwrap_or(f64::NEG_INFINITY).max(-f64::MAX),
                max.unwrap_or(f64::INFINITY).min(f64::MAX),
            ];
            let mask = allowed::settable_in(v.causality, v.variability);
            for (table, state) in settable.iter_mut().zip(SET_STATES) {
                if mask & state as u8 != 0 {
                    table[i] = range;
                }
            }
        }
        let dense_below = known.iter().position(|k| !k).unwrap_or(known.len()) as u32;
        RealAccess {
            settable,
            known,
            dense_below,
        }
    }

    /// Would `fmi2SetReal(vrs, vals)` in `state` certainly succeed: every value reference a
    /// Real settable in this state, every value finite and within its declared range? (A state
    /// outside [`allowed::SET`] has no table, so this includes the call-sequence check.)
    #[inline]
    pub(crate) fn set_ok(&self, state: State, vrs: &[u32], vals: &[f64]) -> bool {
        let table: &[Range] = match state {
            State::Instantiated => &self.settable[0],
            State::InitializationMode => &self.settable[1],
            State::StepComplete => &self.settable[2],
            _ => return false,
        };
        let mut ok = true;
        for (vr, x) in vrs.iter().zip(vals) {
            let Some([min, max]) = table.get(*vr as usize) else {
                return false;
            };
            // Finite bounds: the range test is the finite test too (see `Range`).
            ok &= (*x >= *min) & (*x <= *max);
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
}

/// Is every Real of the store finite? Every Real, not only those the model's step computes: a
/// model may write any value reference, and a NaN it leaves in an input or a parameter must
/// not get past the check either.
///
/// Every step passes, so the common answer comes from a plain sum in eight independent lanes
/// (the compiler keeps them in four SSE registers: one load and one add per two values, where
/// a test of the exponent bits took an and, an add and an or besides the load). A NaN or an
/// infinity anywhere makes the sum a NaN or an infinity, so a finite sum proves every value
/// finite; a non-finite sum may also come from finite values that overflow, so only then
/// [`all_finite_exact`] decides. The answer is exactly that of a scan, only its cost differs.
#[inline(always)]
pub(crate) fn all_finite(reals: &[f64]) -> bool {
    // -0.0, not 0.0: `-0.0 + x` is `x` for every x, so the compiler drops the first adds.
    let mut lanes = [-0.0f64; 8];
    let mut chunks = reals.chunks_exact(8);
    for c in &mut chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l += *x;
        }
    }
    for (l, x) in lanes.iter_mut().zip(chunks.remainder()) {
        *l += *x;
    }
    // Lane k with lane k + 4, then k + 2: three vector adds and one scalar, where a sum in
    // lane order took eight scalar adds and four shuffles.
    let q: [f64; 4] = std::array::from_fn(|k| lanes[k] + lanes[k + 4]);
    let p = [q[0] + q[2], q[1] + q[3]];
    (p[0] + p[1]).is_finite() || all_finite_exact(reals)
}

/// [`all_finite`] value by value: after a sum that overflowed, or when a value is not finite.
#[cold]
#[inline(never)]
fn all_finite_exact(reals: &[f64]) -> bool {
    reals.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_refuses_a_nan_or_an_infinity_anywhere() {
        // Lengths on both sides of the lane count, every position.
        for n in [1, 7, 8, 9, 16, 25, 69] {
            let base: Vec<f64> = (0..n).map(|i| i as f64 - 3.5).collect();
            assert!(all_finite(&base), "{n}");
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for i in 0..n {
                    let mut v = base.clone();
                    v[i] = bad;
                    assert!(!all_finite(&v), "{bad} at {i} of {n}");
                }
            }
        }
        let base = [0.0, -0.0, 5e-324, 7.0, -1e308, 1e308];
        assert!(all_finite(&base));
        assert!(all_finite(&[]));
        for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..base.len() {
                let mut v = base;
                v[i] = bad;
                assert!(!all_finite(&v), "{bad} at {i}");
            }
        }
    }

    #[test]
    fn all_finite_accepts_finite_values_whose_sum_overflows() {
        // The lanes' sum is infinite (or NaN, ∞ - ∞) here: the exact scan must still say yes.
        let big = [f64::MAX; 20];
        assert!(all_finite(&big));
        let mixed: Vec<f64> = (0..20)
            .map(|i| if i % 3 == 0 { -f64::MAX } else { f64::MAX })
            .collect();
        assert!(all_finite(&mixed));
        let mut v = big.to_vec();
        v[13] = f64::NAN;
        assert!(!all_finite(&v));
    }

    #[test]
    fn set_ok_is_the_general_finite_and_range_rule_for_every_kind_of_bound() {
        use crate::model::Var;
        const INF: f64 = f64::INFINITY;
        // (min, max) as declared: open, finite, infinite, NaN.
        const BOUNDS: [(Option<f64>, Option<f64>); 6] = [
            (None, None),
            (Some(-1.0), Some(2.0)),
            (Some(-INF), Some(INF)),
            (Some(-INF), Some(0.5)),
            (Some(f64::NAN), Some(f64::NAN)),
            (Some(f64::MAX), None),
        ];
        const fn input(name: &'static str, vr: u32, (min, max): (Option<f64>, Option<f64>)) -> Var {
            let v = Var::real(name, vr).input();
            Var {
                kind: Kind::Real {
                    start: Some(0.0),
                    unit: None,
                    min,
                    max,
                },
                ..v
            }
        }
        static VARS: [Var; 6] = [
            input("a", 0, BOUNDS[0]),
            input("b", 1, BOUNDS[1]),
            input("c", 2, BOUNDS[2]),
            input("d", 3, BOUNDS[3]),
            input("e", 4, BOUNDS[4]),
            input("f", 5, BOUNDS[5]),
        ];
        static DEF: ModelDef = crate::tests::test_model("Bounds", &VARS);
        let access = RealAccess::of(&DEF);
        let xs = [
            0.0,
            -0.0,
            0.5,
            -1.0,
            2.0,
            3.0,
            -7.0,
            f64::MAX,
            -f64::MAX,
            5e-324,
            INF,
            -INF,
            f64::NAN,
        ];
        for (vr, (min, max)) in BOUNDS.iter().enumerate() {
            for x in xs {
                // What the instance's general check accepts (`Instance::set_real`).
                let general =
                    x.is_finite() && !min.is_some_and(|m| x < m) && !max.is_some_and(|m| x > m);
                let fast = access.set_ok(State::StepComplete, &[vr as u32], &[x]);
                assert_eq!(fast, general, "x = {x} in [{min:?}, {max:?}]");
            }
        }
    }

    #[test]
    fn set_ok_follows_the_settable_states_of_every_causality_and_variability() {
        use crate::model::Var;
        use fmi2_md::{Causality as C, Variability as V};
        static VARS: [Var; 5] = [
            Var::real("input", 0).input(),
            Var::real("fixed", 1).parameter(),
            Var::real("tunable", 2).parameter().tunable(),
            Var::real("output", 3).output(),
            Var {
                causality: C::Output,
                variability: V::Constant,
                ..Var::real("constant", 4).start(1.0)
            },
        ];
        static DEF: ModelDef = crate::tests::test_model("States", &VARS);
        let access = RealAccess::of(&DEF);
        for v in &VARS {
            let mask = allowed::settable_in(v.causality, v.variability);
            assert_eq!(
                mask != 0,
                matches!(
                    (v.causality, v.variability),
                    (C::Input, _) | (C::Parameter, V::Fixed | V::Tunable)
                ),
                "{}",
                v.name
            );
            for state in State::ALL {
                let want = mask & state as u8 != 0;
                assert_eq!(
                    access.set_ok(state, &[v.vr], &[0.5]),
                    want,
                    "{} in {state:?}",
                    v.name
                );
            }
        }
        // No such value reference, in any state.
        for state in State::ALL {
            assert!(!access.set_ok(state, &[5], &[0.5]));
            assert!(!access.set_ok(state, &[0, u32::MAX], &[0.5, 0.5]));
        }
    }
}
