//! The Mamdani fuzzy logic controller of Section 3.1 (Table 1) with an exact centroid.
//!
//! Seven triangular sets NB…PB, centred evenly on the universe `[−U, U]` (spacing `U/3`), each with
//! half-width `width·U/3` (`width = 1`: neighbours cross at 0.5, the usual partition of unity).
//! Inputs are clamped to the universe (saturation), so beyond ±U the outer set fires fully. Rules
//! combine with min (AND), each output set is clipped at the max of its rules' strengths, the
//! aggregate is the max of the clipped sets on the *output universe* `[−U, U]` (as a sampled
//! universe in MATLAB or scikit-fuzzy: the outer output triangles are cut at ±U), and the crisp
//! output is its centroid, integrated exactly: the aggregate (a max of clipped triangles) is
//! written by inclusion–exclusion as a signed sum of clipped triangles, whose `∫μ` and `∫yμ` are
//! closed forms (see [`Flc::centroid`]). Only firing sets and rules whose inputs both fire are
//! visited. Nothing is sampled, sorted or allocated.

/// Table 1 of the paper: `RULES[ec][e]`, indices 0..7 = NB, NM, NS, ZE, PS, PM, PB.
pub const RULES: [[usize; 7]; 7] = [
    [0, 0, 0, 1, 1, 2, 3],
    [0, 0, 1, 1, 2, 3, 4],
    [0, 1, 1, 2, 3, 4, 5],
    [1, 1, 2, 3, 4, 5, 5],
    [1, 2, 3, 4, 5, 5, 6],
    [2, 3, 4, 5, 5, 6, 6],
    [3, 4, 5, 5, 6, 6, 6],
];

/// Names of the seven linguistic values, in index order.
pub const SET_NAMES: [&str; 7] = ["NB", "NM", "NS", "ZE", "PS", "PM", "PB"];

/// The fuzzy inference engine on normalized inputs (the scalings K_E, K_EC, K_U live outside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flc {
    universe: f64,
    half_width: f64,
    centers: [f64; 7],
}

impl Flc {
    /// `universe` = U > 0 (half-width of the universe), `width` > 0.5 = triangle half-width in
    /// units of the set spacing U/3 (at or below 0.5 there would be gaps where no set fires).
    pub fn new(universe: f64, width: f64) -> Result<Flc, String> {
        if !(universe.is_finite() && universe > 0.0) {
            return Err(format!(
                "fuzzy universe must be finite and > 0, got {universe}"
            ));
        }
        if !(width.is_finite() && width > 0.5) {
            return Err(format!(
                "fuzzy set width must be finite and > 0.5, got {width}"
            ));
        }
        let step = universe / 3.0;
        let mut centers = [0.0; 7];
        for (i, c) in centers.iter_mut().enumerate() {
            *c = (i as f64 - 3.0) * step;
        }
        Ok(Flc {
            universe,
            half_width: width * step,
            centers,
        })
    }

    pub fn universe(&self) -> f64 {
        self.universe
    }

    pub fn centers(&self) -> [f64; 7] {
        self.centers
    }

    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    fn tri(&self, k: usize, x: f64) -> f64 {
        (1.0 - (x - self.centers[k]).abs() / self.half_width).max(0.0)
    }

    /// Membership degrees of a (clamped) input in the seven sets.
    pub fn fuzzify(&self, x: f64) -> [f64; 7] {
        let x = x.clamp(-self.universe, self.universe);
        let mut mu = [0.0; 7];
        for (k, m) in mu.iter_mut().enumerate() {
            *m = self.tri(k, x);
        }
        mu
    }

    /// Clip level of each output set: max over rules of min(μ_E, μ_EC). Only rules whose two
    /// inputs both fire can raise a level (min with a zero degree is 0), so only those are visited:
    /// at most ⌈2·width⌉ sets per input fire, 2 for width ≤ 1.
    pub fn firing(&self, e: f64, ec: f64) -> [f64; 7] {
        let me = self.fuzzify(e);
        let mec = self.fuzzify(ec);
        let (ie, ne) = firing_sets(&me);
        let (iec, nec) = firing_sets(&mec);
        let mut s = [0.0f64; 7];
        for &r in &iec[..nec] {
            let row = &RULES[r];
            for &c in &ie[..ne] {
                let out = row[c];
                s[out] = s[out].max(mec[r].min(me[c]));
            }
        }
        s
    }

    /// The aggregate membership μ(y) = max_k min(s_k, tri_k(y)) on the output universe.
    pub fn aggregate(&self, strengths: &[f64; 7], y: f64) -> f64 {
        if y < -self.universe || y > self.universe {
            return 0.0;
        }
        let mut m: f64 = 0.0;
        for (k, &s) in strengths.iter().enumerate() {
            if s > 0.0 {
                m = m.max(s.min(self.tri(k, y)));
            }
        }
        m
    }

    /// Exact centroid of the aggregate (0 when nothing fires).
    ///
    /// Only sets with a positive level take part, and no breakpoint is searched for. Pointwise,
    /// `max_k f_k = Σ_{S ≠ ∅} (−1)^{|S|+1} min_{k∈S} f_k` (inclusion–exclusion), and for these
    /// clipped triangles, whose edges all have slope ±1/w, the min over a set S of sets is again a
    /// clipped triangle: the rising edge of its rightmost set, the falling edge of its leftmost
    /// set, the lowest level in S. So `∫μ` and `∫yμ` are sums of closed-form trapezoid integrals
    /// (cut at the universe ends). Grouping the S with the same leftmost set i and rightmost set j:
    /// with `m = min(s_i, s_j)` and `t` the highest level strictly between them, the group adds
    /// `−T_ij(m)` when nothing fires between i and j, `−T_ij(m) + T_ij(t)` when `t < m`, and 0
    /// otherwise (the alternating sum over the inner subsets telescopes). Pairs further apart
    /// than 2w contribute nothing. For width ≤ 1 that is the firing sets and their firing
    /// neighbours: a handful of trapezoids, no sort, no loop over breakpoints.
    pub fn centroid(&self, strengths: &[f64; 7]) -> f64 {
        let (lo, hi) = (-self.universe, self.universe);
        let w = self.half_width;
        let inv_w = 1.0 / w;
        // Active sets in order of their centres; a level above 1 clips nothing (tri ≤ 1).
        let (mut cs, mut ss) = ([0.0f64; 7], [0.0f64; 7]);
        let mut na = 0;
        for (k, &s) in strengths.iter().enumerate() {
            if s > 0.0 {
                cs[na] = self.centers[k];
                ss[na] = s.min(1.0);
                na += 1;
            }
        }
        let (cs, ss) = (&cs[..na], &ss[..na]);
        let (mut area, mut moment) = (0.0, 0.0);
        let mut add = |sign: f64, (da, dm): (f64, f64)| {
            area += sign * da;
            moment += sign * dm;
        };
        for i in 0..na {
            add(
                1.0,
                trapezoid(cs[i] - w, cs[i] + w, ss[i], w, inv_w, lo, hi),
            );
            let mut inner_max = 0.0f64; // highest level strictly between i and j
            for j in i + 1..na {
                if cs[j] - cs[i] >= 2.0 * w {
                    break; // centres increase: no later set overlaps i either
                }
                let m = ss[i].min(ss[j]);
                let (left, right) = (cs[j] - w, cs[i] + w);
                if j == i + 1 {
                    add(-1.0, trapezoid(left, right, m, w, inv_w, lo, hi));
                } else if inner_max < m {
                    add(-1.0, trapezoid(left, right, m, w, inv_w, lo, hi));
                    add(1.0, trapezoid(left, right, inner_max, w, inv_w, lo, hi));
                }
                inner_max = inner_max.max(ss[j]);
            }
        }
        if area > 0.0 {
            moment / area
        } else {
            0.0
        }
    }

    /// The crisp FLC output for normalized inputs (already multiplied by K_E, K_EC).
    pub fn eval(&self, e: f64, ec: f64) -> f64 {
        self.centroid(&self.firing(e, ec))
    }

    /// Small-signal gain at the origin along an axis, ∂FLC/∂E at EC = 0 (equal to ∂FLC/∂EC at
    /// E = 0 by the table's symmetry). Off the axes the surface is piecewise linear but not
    /// additive (about 1.5·max + 2.5·min for same-sign inputs).
    ///
    /// Near the origin the centroid is a ratio of polynomials in the input (the clipped sets'
    /// areas grow with it), so the quotient `FLC(d)/d` is off by O(d), with a large coefficient
    /// (−6·d for the standard partition), and below d ≈ 1e-6 the centroid's cancelling moments
    /// cost more digits than the step saves: a plain quotient at d = 1e-7 left K_U 4e-7 relative
    /// off the closed form. Richardson extrapolation over d, 2d, 4d, 8d with d = 5e-5 cancels the
    /// O(d), O(d²) and O(d³) terms; measured error for the standard partition ≈ 5e-12.
    pub fn origin_slope(&self) -> f64 {
        let d = 5e-5 * self.universe;
        let quotient = |x: f64| self.eval(x, 0.0) / x;
        // After pass k, row[i] has the O(d^1..d^k) terms removed (steps d·2^i).
        let mut row = [
            quotient(d),
            quotient(2.0 * d),
            quotient(4.0 * d),
            quotient(8.0 * d),
        ];
        for level in 1..row.len() {
            let factor = f64::from(1u32 << level); // 2^level: the ratio of the removed term
            for i in 0..row.len() - level {
                row[i] = (factor * row[i] - row[i + 1]) / (factor - 1.0);
            }
        }
        row[0]
    }

    /// The control surface (Fig. 3): `out[i][j] = FLC(e[j], ec[i])` for normalized inputs.
    pub fn surface(&self, e: &[f64], ec: &[f64]) -> Vec<Vec<f64>> {
        ec.iter()
            .map(|&c| e.iter().map(|&x| self.eval(x, c)).collect())
            .collect()
    }
}

/// Indices of the sets with a positive degree, in order, and how many there are.
fn firing_sets(mu: &[f64; 7]) -> ([usize; 7], usize) {
    let mut idx = [0usize; 7];
    let mut n = 0;
    for (k, &m) in mu.iter().enumerate() {
        if m > 0.0 {
            idx[n] = k;
            n += 1;
        }
    }
    (idx, n)
}

/// `(∫T, ∫y T)` over `[lo, hi]` of the clipped triangle `T(y) = max(0, min(h, (y − a)/w,
/// (b − y)/w))`: feet a and b, level h (capped at the peak (b − a)/2w), slopes ±1/w.
///
/// Out of line: [`Flc::centroid`] calls it from four places, and with four inlined copies the
/// centroid was 2.6 KiB of hot code (1.9 KiB with this one), in a closed loop whose hot code
/// shares a 32 KiB instruction cache with the master and the other FMUs (docs/performance.md).
#[inline(never)]
fn trapezoid(a: f64, b: f64, h: f64, w: f64, inv_w: f64, lo: f64, hi: f64) -> (f64, f64) {
    let h = h.min(0.5 * (b - a) * inv_w);
    if h <= 0.0 {
        return (0.0, 0.0);
    }
    let (p, q) = (a + h * w, b - h * w); // ends of the plateau
    let (mut area, mut moment) = (0.0, 0.0);
    // the three linear pieces, each cut to the universe: rising, plateau, falling
    let (y0, y1) = (a.max(lo), p.min(hi));
    if y1 > y0 {
        piece(
            y0,
            y1,
            (y0 - a) * inv_w,
            (y1 - a) * inv_w,
            &mut area,
            &mut moment,
        );
    }
    let (y0, y1) = (p.max(lo), q.min(hi));
    if y1 > y0 {
        piece(y0, y1, h, h, &mut area, &mut moment);
    }
    let (y0, y1) = (q.max(lo), b.min(hi));
    if y1 > y0 {
        piece(
            y0,
            y1,
            (b - y0) * inv_w,
            (b - y1) * inv_w,
            &mut area,
            &mut moment,
        );
    }
    (area, moment)
}

/// Adds `∫μ` and `∫yμ` of the linear μ from (y0, m0) to (y1, m1).
#[inline(always)]
fn piece(y0: f64, y1: f64, m0: f64, m1: f64, area: &mut f64, moment: &mut f64) {
    let dy = y1 - y0;
    *area += 0.5 * (m0 + m1) * dy;
    *moment += dy / 6.0 * (y0 * (2.0 * m0 + m1) + y1 * (m0 + 2.0 * m1));
}

/// The fusion function of Eq. (14): `e = (Kθ0 θ0 + Kθ1 θ1 + Kθ2 θ2)/Kθ2`,
/// `ec = (K'θ0 θ̇0 + K'θ1 θ̇1 + K'θ2 θ̇2)/K'θ2`.
pub fn fuse(k: &[f64; 6], x: &[f64; 6]) -> (f64, f64) {
    let e = (k[0] * x[0] + k[1] * x[1] + k[2] * x[2]) / k[2];
    let ec = (k[3] * x[3] + k[4] * x[4] + k[5] * x[5]) / k[5];
    (e, ec)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    /// The previous, general implementation, kept as the reference of the active-set centroid:
    /// all 7 sets, all corners, and the crossings of every pair of sets searched on every
    /// interval between corners (sign change of their difference), then the aggregate evaluated
    /// over all sets at both ends of every piece.
    mod reference {
        use super::super::{Flc, RULES};

        fn tri(flc: &Flc, k: usize, x: f64) -> f64 {
            (1.0 - (x - flc.centers()[k]).abs() / flc.half_width()).max(0.0)
        }

        pub fn firing(flc: &Flc, e: f64, ec: f64) -> [f64; 7] {
            let u = flc.universe();
            let (e, ec) = (e.clamp(-u, u), ec.clamp(-u, u));
            let mut s = [0.0f64; 7];
            for (r, row) in RULES.iter().enumerate() {
                for (c, &out) in row.iter().enumerate() {
                    s[out] = s[out].max(tri(flc, r, ec).min(tri(flc, c, e)));
                }
            }
            s
        }

        fn aggregate(flc: &Flc, strengths: &[f64; 7], y: f64) -> f64 {
            let mut m: f64 = 0.0;
            for (k, &s) in strengths.iter().enumerate() {
                if s > 0.0 {
                    m = m.max(s.min(tri(flc, k, y)));
                }
            }
            m
        }

        pub fn centroid(flc: &Flc, strengths: &[f64; 7]) -> f64 {
            let (lo, hi) = (-flc.universe(), flc.universe());
            let mut pts = vec![lo, hi];
            for (k, &s) in strengths.iter().enumerate() {
                if s <= 0.0 {
                    continue;
                }
                let (c, w) = (flc.centers()[k], flc.half_width());
                for p in [c - w, c, c + w, c - w + s * w, c + w - s * w] {
                    if p > lo && p < hi {
                        pts.push(p);
                    }
                }
            }
            pts.sort_unstable_by(f64::total_cmp);
            let f = |j: usize, y: f64| strengths[j].min(tri(flc, j, y));
            let (mut area, mut moment) = (0.0, 0.0);
            for win in pts.windows(2) {
                let (p0, p1) = (win[0], win[1]);
                if p1 <= p0 {
                    continue;
                }
                let mut sub = vec![p0, p1];
                for k in 0..7 {
                    for l in k + 1..7 {
                        if strengths[k] <= 0.0 || strengths[l] <= 0.0 {
                            continue;
                        }
                        let d0 = f(k, p0) - f(l, p0);
                        let d1 = f(k, p1) - f(l, p1);
                        if d0 * d1 < 0.0 {
                            sub.push(p0 + (p1 - p0) * d0 / (d0 - d1));
                        }
                    }
                }
                sub.sort_unstable_by(f64::total_cmp);
                for piece in sub.windows(2) {
                    let (y0, y1) = (piece[0], piece[1]);
                    let dy = y1 - y0;
                    if dy <= 0.0 {
                        continue;
                    }
                    let (m0, m1) = (aggregate(flc, strengths, y0), aggregate(flc, strengths, y1));
                    area += 0.5 * (m0 + m1) * dy;
                    moment += dy / 6.0 * (y0 * (2.0 * m0 + m1) + y1 * (m0 + 2.0 * m1));
                }
            }
            if area > 0.0 {
                moment / area
            } else {
                0.0
            }
        }
    }

    const WIDTHS: [f64; 6] = [0.6, 1.0, 1.5, 2.5, 0.51, 6.0];
    const UNIVERSES: [f64; 4] = [0.3, 1.0, 2.5, 40.0];

    #[test]
    fn eval_matches_the_general_reference_on_a_dense_grid_over_and_beyond_the_universe() {
        // steps of U/30 over ±1.5 U: hits the centres, the 1/6 crossings of width 1 and the
        // corners of widths 0.6, 1.5, 2.5 (up to rounding), and saturated inputs
        let mut worst: f64 = 0.0;
        let mut checked = 0usize;
        for w in WIDTHS {
            for u in UNIVERSES {
                let flc = Flc::new(u, w).unwrap();
                for i in -45..=45 {
                    for j in -45..=45 {
                        let (e, ec) = (i as f64 * u / 30.0, j as f64 * u / 30.0);
                        let s = flc.firing(e, ec);
                        assert_eq!(s, reference::firing(&flc, e, ec), "w {w} U {u} ({e}, {ec})");
                        let (new, old) = (flc.eval(e, ec), reference::centroid(&flc, &s));
                        let d = (new - old).abs() / u;
                        assert!(d <= 1e-12, "w {w} U {u} ({e}, {ec}): {new} vs {old}");
                        worst = worst.max(d);
                        checked += 1;
                    }
                }
            }
        }
        eprintln!("grid: {checked} points, worst |new − reference| / U = {worst:e}");
    }

    #[test]
    fn eval_matches_the_general_reference_at_random_points_and_shapes() {
        let mut rng = Rng(17);
        let mut worst: f64 = 0.0;
        for _ in 0..100_000 {
            let w = 0.5 + 1e-12 + 4.0 * rng.unit();
            let u = 10f64.powf(6.0 * rng.unit() - 3.0);
            let flc = Flc::new(u, w).unwrap();
            let (e, ec) = ((4.0 * rng.unit() - 2.0) * u, (4.0 * rng.unit() - 2.0) * u);
            let s = flc.firing(e, ec);
            assert_eq!(s, reference::firing(&flc, e, ec));
            let (new, old) = (flc.eval(e, ec), reference::centroid(&flc, &s));
            let d = (new - old).abs() / u;
            assert!(d <= 1e-12, "w {w} U {u} ({e}, {ec}): {new} vs {old}");
            worst = worst.max(d);
        }
        eprintln!("random points: worst |new − reference| / U = {worst:e}");
    }

    #[test]
    fn centroid_matches_the_reference_for_arbitrary_levels() {
        // Patterns inference never produces (gaps, many sets, ties, levels of exactly 1 or > 1)
        // are still valid inputs of the public `centroid`.
        let mut rng = Rng(23);
        let mut worst: f64 = 0.0;
        let mut nonzero = 0usize;
        for _ in 0..50_000 {
            let w = [0.6, 1.0, 1.5, 2.5, 0.5 + 4.0 * rng.unit()][(rng.unit() * 5.0) as usize];
            let u = [0.3, 1.0, 40.0][(rng.unit() * 3.0) as usize];
            let flc = Flc::new(u, w).unwrap();
            let mut s = [0.0; 7];
            for v in s.iter_mut() {
                *v = match (rng.unit() * 6.0) as usize {
                    0 | 1 => 0.0,
                    2 => 1.0,
                    3 => 0.5,
                    4 => rng.unit(),
                    _ => 1.0 + rng.unit(),
                };
            }
            let (new, old) = (flc.centroid(&s), reference::centroid(&flc, &s));
            let d = (new - old).abs() / u;
            assert!(d <= 1e-12, "w {w} U {u} s {s:?}: {new} vs {old}");
            worst = worst.max(d);
            nonzero += usize::from(old != 0.0);
        }
        assert!(
            nonzero > 40_000,
            "the levels should mostly give off-centre outputs"
        );
        eprintln!("arbitrary levels: worst |new − reference| / U = {worst:e}");
    }

    #[test]
    fn near_the_gap_width_both_agree_to_the_conditioning_of_the_problem() {
        // As the width approaches 0.5 an input halfway between two centres fires both sets at
        // ~(width − 0.5): memberships carry absolute rounding errors ~1e-16, so the centroid itself
        // is only defined to ~1e-16/s relative, for any float algorithm. Checked once in exact
        // rational arithmetic (Python `fractions`, same float inputs) at width 0.5 + 1e-9,
        // U = 0.3, (e, ec) = (−0.45, −0.05): exact −0.2250000027506, reference −0.2250000038299,
        // both off by ~1e-9. So the bound here scales with 1/max(s); elsewhere it is 1e-12·U.
        let mut worst: f64 = 0.0;
        for width in [0.5 + 1e-12, 0.5 + 1e-9, 0.5 + 1e-6, 0.5001, 0.501] {
            for u in UNIVERSES {
                let flc = Flc::new(u, width).unwrap();
                for i in -45..=45 {
                    for j in -45..=45 {
                        let (e, ec) = (i as f64 * u / 30.0, j as f64 * u / 30.0);
                        let s = flc.firing(e, ec);
                        let s_max = s.iter().fold(0.0f64, |a, &b| a.max(b));
                        let (new, old) = (flc.eval(e, ec), reference::centroid(&flc, &s));
                        let d = (new - old).abs() / u;
                        assert!(
                            d <= 1e-12 + 1e-14 / s_max,
                            "width {width} U {u} ({e}, {ec}), s_max {s_max:e}: {new} vs {old}"
                        );
                        worst = worst.max(d * s_max);
                    }
                }
            }
        }
        eprintln!("widths near 0.5: worst |new − reference| · s_max / U = {worst:e}");
    }

    #[test]
    fn nothing_firing_gives_zero() {
        let flc = Flc::new(1.0, 1.0).unwrap();
        assert_eq!(flc.centroid(&[0.0; 7]), 0.0);
        assert_eq!(
            flc.centroid(&[f64::NAN, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            0.0
        );
    }
}
