//! The Mamdani FLC: symmetry and shape of the surface, and the exact centroid against quadrature.

use dipc_model::control::fuzzy::{fuse, Flc, RULES};

/// Centroid by a fine trapezoidal quadrature of the aggregate (independent of the breakpoint
/// bookkeeping of `Flc::centroid`).
fn centroid_by_quadrature(flc: &Flc, e: f64, ec: f64, n: usize) -> f64 {
    let s = flc.firing(e, ec);
    let u = flc.universe();
    let h = 2.0 * u / n as f64;
    let (mut area, mut moment) = (0.0, 0.0);
    for i in 0..=n {
        let y = -u + i as f64 * h;
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        let m = flc.aggregate(&s, y);
        area += w * m;
        moment += w * m * y;
    }
    moment / area
}

fn grid() -> Vec<f64> {
    (0..=16).map(|i| -1.2 + 2.4 * i as f64 / 16.0).collect()
}

#[test]
fn rule_table_is_odd_symmetric() {
    for r in 0..7 {
        for c in 0..7 {
            assert_eq!(RULES[6 - r][6 - c], 6 - RULES[r][c]);
        }
    }
}

#[test]
fn output_is_zero_at_the_origin() {
    let flc = Flc::new(1.0, 1.0).unwrap();
    assert_eq!(flc.eval(0.0, 0.0), 0.0);
}

#[test]
fn surface_is_odd() {
    for (u, w) in [(1.0, 1.0), (2.0, 1.5), (1.0, 0.75)] {
        let flc = Flc::new(u, w).unwrap();
        for &e in &grid() {
            for &ec in &grid() {
                let (a, b) = (flc.eval(e * u, ec * u), flc.eval(-e * u, -ec * u));
                assert!((a + b).abs() < 1e-12, "U({e},{ec}) = {a}, U(−e,−ec) = {b}");
            }
        }
    }
}

#[test]
fn surface_is_monotone_along_both_axes() {
    let flc = Flc::new(1.0, 1.0).unwrap();
    let xs: Vec<f64> = (0..=600).map(|i| -1.2 + 2.4 * i as f64 / 600.0).collect();
    for w in xs.windows(2) {
        assert!(
            flc.eval(w[1], 0.0) >= flc.eval(w[0], 0.0) - 1e-12,
            "e axis at {}",
            w[0]
        );
        assert!(
            flc.eval(0.0, w[1]) >= flc.eval(0.0, w[0]) - 1e-12,
            "ec axis at {}",
            w[0]
        );
    }
    assert!(flc.eval(1.0, 0.0) > 0.6 && flc.eval(0.3, 0.0) > 0.2);
}

#[test]
fn off_axis_ripples_of_min_max_inference_stay_small() {
    // Away from the axes min–max inference is not exactly monotone: in row EC = NB of Table 1 the
    // consequent NB repeats, and between two E sets both rules fire at 0.5, so NB is clipped lower
    // and its (half-cut) centroid moves inward. Verified against quadrature: a property of the
    // rule base, not a centroid error. Pin that the ripple stays below 0.025 (1.4 % of the output range ±0.889).
    let flc = Flc::new(1.0, 1.0).unwrap();
    let xs: Vec<f64> = (0..=600).map(|i| -1.2 + 2.4 * i as f64 / 600.0).collect();
    let mut worst = 0.0f64;
    for &fixed in &[-1.0, -0.9, -0.8, -0.5, -0.3, 0.2, 0.5, 0.9, 1.0] {
        let (mut run_e, mut run_ec) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for &x in &xs {
            let (ve, vec) = (flc.eval(x, fixed), flc.eval(fixed, x));
            run_e = run_e.max(ve);
            run_ec = run_ec.max(vec);
            worst = worst.max(run_e - ve).max(run_ec - vec);
        }
    }
    assert!(
        worst > 1e-3,
        "expected the known ripple to be visible, got {worst:e}"
    );
    assert!(worst < 0.025, "ripple {worst:e}");
}

#[test]
fn exact_centroid_matches_fine_quadrature() {
    for (u, w) in [(1.0, 1.0), (1.0, 0.8), (3.0, 1.4)] {
        let flc = Flc::new(u, w).unwrap();
        // 13×13 points including off-grid values where many sets overlap.
        let pts: Vec<f64> = (0..=12)
            .map(|i| -1.1 + 2.2 * i as f64 / 12.0 + 0.013)
            .collect();
        for &e in &pts {
            for &ec in &pts {
                let exact = flc.eval(e * u, ec * u);
                let num = centroid_by_quadrature(&flc, e * u, ec * u, 100_000);
                assert!(
                    (exact - num).abs() < 1e-6 * u,
                    "({e},{ec}) exact {exact} quad {num}"
                );
            }
        }
    }
}

#[test]
fn inputs_saturate_outside_the_universe() {
    let flc = Flc::new(1.0, 1.0).unwrap();
    assert_eq!(flc.eval(5.0, -0.3), flc.eval(1.0, -0.3));
    assert_eq!(flc.eval(-7.0, -9.0), flc.eval(-1.0, -1.0));
    // PB/PB fires only PB, cut at the universe end: centroid of the half triangle [2/3, 1].
    assert!((flc.eval(1.0, 1.0) - (1.0 - 1.0 / 9.0)).abs() < 1e-12);
}

#[test]
fn scaling_the_universe_scales_the_surface() {
    let f1 = Flc::new(1.0, 1.0).unwrap();
    let f2 = Flc::new(2.5, 1.0).unwrap();
    for &e in &grid() {
        for &ec in &grid() {
            let a = f2.eval(2.5 * e, 2.5 * ec);
            let b = 2.5 * f1.eval(e, ec);
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }
}

#[test]
fn origin_slope_is_one_and_a_half_for_the_standard_partition() {
    // Near 0 only ZE and PS fire; PS clipped at 3x adds a flat strip of area ≈ x centred at 1/2
    // to the ZE triangle of area 1/3: centroid ≈ (x/2)/(1/3) = 1.5 x.
    let flc = Flc::new(1.0, 1.0).unwrap();
    assert!(
        (flc.origin_slope() - 1.5).abs() < 1e-10,
        "{}",
        flc.origin_slope()
    );
    assert!((flc.eval(0.0, 1e-4) / 1e-4 - 1.5).abs() < 1e-3);
}

#[test]
fn invalid_shapes_are_rejected() {
    assert!(Flc::new(0.0, 1.0).is_err());
    assert!(Flc::new(1.0, 0.5).is_err());
    assert!(Flc::new(f64::NAN, 1.0).is_err());
}

#[test]
fn fusion_normalizes_by_the_last_gains() {
    let k = [1.0, -2.0, 4.0, 3.0, 6.0, -2.0];
    let (e, ec) = fuse(&k, &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    assert_eq!((e, ec), (3.0 / 4.0, 7.0 / -2.0));
    // Kθ2·e + K'θ2·ec reproduces K·x
    let x = [0.3, -0.1, 0.2, 1.0, -2.0, 0.5];
    let (e, ec) = fuse(&k, &x);
    let kx: f64 = k.iter().zip(x).map(|(a, b)| a * b).sum();
    assert!((k[2] * e + k[5] * ec - kx).abs() < 1e-12);
}

#[test]
fn surface_grid_has_rows_per_ec() {
    let flc = Flc::new(1.0, 1.0).unwrap();
    let s = flc.surface(&[-1.0, 0.0, 0.5], &[0.25, 1.0]);
    assert_eq!((s.len(), s[0].len()), (2, 3));
    assert_eq!(s[1][2], flc.eval(0.5, 1.0));
}

#[test]
fn small_signal_surface_is_piecewise_linear_but_not_additive() {
    // Near 0: same signs fire ZE, PS (at 3·max) and PM (at 3·min): U ≈ 1.5·max + 2.5·min;
    // opposite signs fire NS and PS against ZE: U ≈ 1.5·(e + ec).
    let flc = Flc::new(1.0, 1.0).unwrap();
    let x = 1e-5;
    let cases = [
        (x, x, 4.0 * x),
        (x, 0.5 * x, 2.75 * x),
        (0.5 * x, x, 2.75 * x),
        (x, -x, 0.0),
        (x, -0.5 * x, 0.75 * x),
    ];
    for (e, ec, want) in cases {
        let got = flc.eval(e, ec);
        assert!(
            (got - want).abs() < 1e-3 * x,
            "U({e:e},{ec:e}) = {got:e}, expected {want:e}"
        );
    }
}
