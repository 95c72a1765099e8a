//! The Mamdani fuzzy logic controller of Section 3.1 (Table 1) with an exact centroid.
//!
//! Seven triangular sets NB…PB, centred evenly on the universe `[−U, U]` (spacing `U/3`), each with
//! half-width `width·U/3` (`width = 1`: neighbours cross at 0.5, the usual partition of unity).
//! Inputs are clamped to the universe (saturation), so beyond ±U the outer set fires fully. Rules
//! combine with min (AND), each output set is clipped at the max of its rules' strengths, the
//! aggregate is the max of the clipped sets on the *output universe* `[−U, U]` (as a sampled
//! universe in MATLAB or scikit-fuzzy: the outer output triangles are cut at ±U), and the crisp
//! output is its centroid, integrated exactly: the aggregate is piecewise linear, so we collect
//! every breakpoint (set corners, clip points and crossings of two clipped sets), and integrate
//! `∫μ` and `∫yμ` in closed form on each linear piece. Nothing is sampled and nothing allocates.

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

    /// Clip level of each output set: max over rules of min(μ_E, μ_EC).
    pub fn firing(&self, e: f64, ec: f64) -> [f64; 7] {
        let me = self.fuzzify(e);
        let mec = self.fuzzify(ec);
        let mut s = [0.0f64; 7];
        for (r, row) in RULES.iter().enumerate() {
            for (c, &out) in row.iter().enumerate() {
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
    pub fn centroid(&self, strengths: &[f64; 7]) -> f64 {
        let (lo, hi) = (-self.universe, self.universe);
        let mut pts = [0.0f64; 2 + 7 * 5];
        let mut n = 0;
        pts[n] = lo;
        n += 1;
        pts[n] = hi;
        n += 1;
        for (k, &s) in strengths.iter().enumerate() {
            if s <= 0.0 {
                continue;
            }
            let (c, w) = (self.centers[k], self.half_width);
            for p in [c - w, c, c + w, c - w + s * w, c + w - s * w] {
                if p > lo && p < hi {
                    pts[n] = p;
                    n += 1;
                }
            }
        }
        let pts = &mut pts[..n];
        pts.sort_unstable_by(f64::total_cmp);

        let (mut area, mut moment) = (0.0, 0.0);
        for i in 0..n - 1 {
            let (p0, p1) = (pts[i], pts[i + 1]);
            if p1 <= p0 {
                continue;
            }
            // Between consecutive breakpoints each clipped set is linear; the max of linear
            // functions changes branch only where two of them cross.
            let mut sub = [0.0f64; 2 + 21];
            let mut m = 0;
            sub[m] = p0;
            m += 1;
            sub[m] = p1;
            m += 1;
            for k in 0..7 {
                if strengths[k] <= 0.0 {
                    continue;
                }
                for l in k + 1..7 {
                    if strengths[l] <= 0.0 {
                        continue;
                    }
                    let f = |j: usize, y: f64| strengths[j].min(self.tri(j, y));
                    let d0 = f(k, p0) - f(l, p0);
                    let d1 = f(k, p1) - f(l, p1);
                    if d0 * d1 < 0.0 {
                        sub[m] = p0 + (p1 - p0) * d0 / (d0 - d1);
                        m += 1;
                    }
                }
            }
            let sub = &mut sub[..m];
            sub.sort_unstable_by(f64::total_cmp);
            for j in 0..m - 1 {
                let (y0, y1) = (sub[j], sub[j + 1]);
                let dy = y1 - y0;
                if dy <= 0.0 {
                    continue;
                }
                let (m0, m1) = (self.aggregate(strengths, y0), self.aggregate(strengths, y1));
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

    /// The crisp FLC output for normalized inputs (already multiplied by K_E, K_EC).
    pub fn eval(&self, e: f64, ec: f64) -> f64 {
        self.centroid(&self.firing(e, ec))
    }

    /// Small-signal gain at the origin along an axis, ∂FLC/∂E at EC = 0 (equal to ∂FLC/∂EC at
    /// E = 0 by the table's symmetry), from a one-sided difference. Off the axes the surface is
    /// piecewise linear but not additive (about 1.5·max + 2.5·min for same-sign inputs).
    pub fn origin_slope(&self) -> f64 {
        let d = 1e-7 * self.universe;
        self.eval(d, 0.0) / d
    }

    /// The control surface (Fig. 3): `out[i][j] = FLC(e[j], ec[i])` for normalized inputs.
    pub fn surface(&self, e: &[f64], ec: &[f64]) -> Vec<Vec<f64>> {
        ec.iter()
            .map(|&c| e.iter().map(|&x| self.eval(x, c)).collect())
            .collect()
    }
}

/// The fusion function of Eq. (14): `e = (Kθ0 θ0 + Kθ1 θ1 + Kθ2 θ2)/Kθ2`,
/// `ec = (K'θ0 θ̇0 + K'θ1 θ̇1 + K'θ2 θ̇2)/K'θ2`.
pub fn fuse(k: &[f64; 6], x: &[f64; 6]) -> (f64, f64) {
    let e = (k[0] * x[0] + k[1] * x[1] + k[2] * x[2]) / k[2];
    let ec = (k[3] * x[3] + k[4] * x[4] + k[5] * x[5]) / k[5];
    (e, ec)
}
