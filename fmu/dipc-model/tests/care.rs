//! The CARE solvers against the equation itself and against each other.

use dipc_model::control::care::*;
use dipc_model::control::DesignError;
use dipc_model::linear::linearize;
use dipc_model::plant::PlantParams;
use nalgebra::{Matrix6, Vector6};

fn diag(v: [f64; 6]) -> Matrix6<f64> {
    Matrix6::from_diagonal(&Vector6::from(v))
}

fn cases() -> Vec<(Matrix6<f64>, f64)> {
    vec![
        (diag([2.0, 1.0, 1.0, 0.5, 0.1, 0.1]), 1.0),
        (diag([10.0, 100.0, 100.0, 1.0, 1.0, 1.0]), 0.01),
        (diag([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 1.0),
        (diag([1e3, 1e4, 1e4, 1.0, 1.0, 1.0]), 1e-4),
    ]
}

#[test]
fn sign_function_solution_satisfies_the_riccati_equation() {
    let (a, b) = linearize(&PlantParams::default());
    for (q, r) in cases() {
        let sol = solve_care(&a, &b, &q, r).unwrap();
        let res = care_residual(&a, &b, &q, r, &sol.p);
        assert!(
            res <= 1e-9 * q.norm(),
            "residual {res:e} for ‖Q‖ = {}",
            q.norm()
        );
        // P symmetric positive definite (Q weights the cart, so every mode is detectable).
        assert!((sol.p - sol.p.transpose()).abs().max() == 0.0);
        assert!(sol.p.symmetric_eigenvalues().min() > 0.0);
        // K = R⁻¹BᵀP.
        assert!((sol.k - sol.p * b / r).norm() <= 1e-12 * sol.k.norm());
    }
}

#[test]
fn lqr_closed_loop_poles_are_in_the_left_half_plane() {
    let (a, b) = linearize(&PlantParams::default());
    for (q, r) in cases() {
        let sol = solve_care(&a, &b, &q, r).unwrap();
        let acl = a - b * sol.k.transpose();
        for l in acl.complex_eigenvalues().iter() {
            assert!(l.re < 0.0, "pole {l}");
        }
    }
}

#[test]
fn sign_function_agrees_with_newton_kleinman_from_bass_start() {
    let (a, b) = linearize(&PlantParams::default());
    let k0 = bass_gain(&a, &b).unwrap();
    for (q, r) in cases() {
        let s = care_sign(&a, &b, &q, r).unwrap();
        let n = care_newton_kleinman(&a, &b, &q, r, &k0).unwrap();
        let rel = (s.p - n.p).norm() / n.p.norm();
        assert!(rel < 1e-8, "‖P_sign − P_NK‖/‖P‖ = {rel:e}");
        let relk = (s.k - n.k).norm() / n.k.norm();
        assert!(relk < 1e-8, "gains differ by {relk:e}");
    }
}

#[test]
fn bass_gain_stabilizes_the_open_loop_unstable_plant() {
    let (a, b) = linearize(&PlantParams::default());
    assert!(a.complex_eigenvalues().iter().any(|l| l.re > 1.0));
    let k0 = bass_gain(&a, &b).unwrap();
    for l in (a - b * k0.transpose()).complex_eigenvalues().iter() {
        assert!(l.re < 0.0, "pole {l}");
    }
}

#[test]
fn bass_gain_stabilizes_a_damped_unstable_model() {
    // Eigenvalues 4.3, 1.85, −3, −3, −7.85, −10.3: a shift of max Re λ + 1 = 5.3 would leave
    // A + βI with negative eigenvalues and an indefinite Gramian; the shift must cover max |Re λ|.
    let (a, b) = linearize(&PlantParams::default());
    let damped = a - nalgebra::Matrix6::identity() * 3.0;
    assert!(damped.complex_eigenvalues().iter().any(|l| l.re > 1.0));
    assert!(damped.complex_eigenvalues().iter().any(|l| l.re < -10.0));
    let k0 = bass_gain(&damped, &b).unwrap();
    for l in (damped - b * k0.transpose()).complex_eigenvalues().iter() {
        assert!(l.re < 0.0, "pole {l}");
    }
}

#[test]
fn scalar_care_matches_closed_form() {
    // ẋ = a x + b u decoupled in each coordinate: p = (a + √(a² + b² q / r)) r / b².
    let av = [1.0, -2.0, 0.5, 3.0, -0.1, 0.0];
    let a = diag(av);
    // One input cannot reach six decoupled modes; use a coupled B instead and only check the
    // 1-D embedding through the first coordinate by zeroing the rest of Q and making other modes
    // stable: modes 2..6 must then have P = 0.
    let a1 = diag([av[0], -1.0, -2.0, -3.0, -4.0, -5.0]);
    let b = Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let q = diag([3.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let r = 0.5;
    let sol = solve_care(&a1, &b, &q, r).unwrap();
    let p11 = (av[0] + (av[0] * av[0] + 4.0 * 3.0 / r).sqrt()) * r / 4.0;
    assert!(
        (sol.p[(0, 0)] - p11).abs() < 1e-12 * p11,
        "{} vs {p11}",
        sol.p[(0, 0)]
    );
    assert!(sol.p.fixed_view::<5, 5>(1, 1).abs().max() < 1e-12);
    let _ = a;
}

#[test]
fn unstabilizable_pair_is_rejected_with_the_mode() {
    let (a, _) = linearize(&PlantParams::default());
    let q = diag([1.0; 6]);
    let err = solve_care(&a, &Vector6::zeros(), &q, 1.0).unwrap_err();
    match err {
        DesignError::NotStabilizable { re, .. } => assert!(re >= -1e-9),
        e => panic!("unexpected {e}"),
    }
    // An unstable mode the input does not reach.
    let a2 = diag([1.0, -1.0, -1.0, -1.0, -1.0, -1.0]);
    let b2 = Vector6::new(0.0, 1.0, 1.0, 1.0, 1.0, 1.0);
    assert!(matches!(
        solve_care(&a2, &b2, &q, 1.0),
        Err(DesignError::NotStabilizable { re, .. }) if (re - 1.0).abs() < 1e-9
    ));
}

#[test]
fn invalid_weights_are_rejected() {
    let (a, b) = linearize(&PlantParams::default());
    let q = diag([1.0; 6]);
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                solve_care(&a, &b, &q, r),
                Err(DesignError::InvalidWeight(_))
            ),
            "R = {r}"
        );
    }
    let mut asym = q;
    asym[(0, 1)] = 0.5;
    assert!(matches!(
        solve_care(&a, &b, &asym, 1.0),
        Err(DesignError::InvalidWeight(_))
    ));
    let indefinite = diag([1.0, -1.0, 1.0, 1.0, 1.0, 1.0]);
    assert!(matches!(
        solve_care(&a, &b, &indefinite, 1.0),
        Err(DesignError::InvalidWeight(_))
    ));
}

#[test]
fn unweighted_cart_integrator_has_no_stabilizing_solution() {
    // Q = 0 on the cart position and velocity: the double integrator at s = 0 is invisible in the
    // cost, the Hamiltonian has eigenvalues at 0 and no stabilizing P exists.
    let (a, b) = linearize(&PlantParams::default());
    let q = diag([0.0, 1.0, 1.0, 0.0, 1.0, 1.0]);
    assert_eq!(
        solve_care(&a, &b, &q, 1.0),
        Err(DesignError::ImaginaryAxisEigenvalues)
    );
}
