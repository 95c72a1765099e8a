//! Linearization of the plant about the upright equilibrium, Eq. (11): analytic A, B and a
//! central-difference Jacobian of [`crate::plant::derivatives`] to cross-check them.

use crate::plant::{derivatives, mass_matrix, PlantParams};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `ẋ = A x + B u` about x = 0.
pub fn linearize(p: &PlantParams) -> (Matrix6<f64>, Vector6<f64>) {
    let b = p.lumped();
    let d0 = mass_matrix(&b, &Vector6::zeros());
    let d0_inv = d0.try_inverse().expect("D(0) is SPD for valid parameters");
    // ∂G/∂q at 0 = diag(0, −b2 g, −b3 g); the acceleration block is −D⁻¹ ∂G/∂q.
    let dg = Matrix3::from_diagonal(&Vector3::new(0.0, -b.b2 * p.g, -b.b3 * p.g));
    let a21 = -(d0_inv * dg);
    let b2 = d0_inv * Vector3::new(1.0, 0.0, 0.0);
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
    a.fixed_view_mut::<3, 3>(3, 0).copy_from(&a21);
    let bvec = Vector6::new(0.0, 0.0, 0.0, b2[0], b2[1], b2[2]);
    (a, bvec)
}

/// Central-difference Jacobian of the nonlinear dynamics at (x, u).
pub fn numerical_jacobian(
    p: &PlantParams,
    x: &Vector6<f64>,
    u: f64,
    h: f64,
) -> (Matrix6<f64>, Vector6<f64>) {
    let b = p.lumped();
    let mut a = Matrix6::zeros();
    for j in 0..6 {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        let col = (derivatives(&b, p.g, &xp, u) - derivatives(&b, p.g, &xm, u)) / (2.0 * h);
        a.set_column(j, &col);
    }
    let bcol = (derivatives(&b, p.g, x, u + h) - derivatives(&b, p.g, x, u - h)) / (2.0 * h);
    (a, bcol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numerical_linearization_matches_analytic() {
        let p = PlantParams::default();
        let (a, b) = linearize(&p);
        let (an, bn) = numerical_jacobian(&p, &Vector6::zeros(), 0.0, 1e-6);
        assert!((a - an).abs().max() < 1e-6, "A differs:\n{a}\n{an}");
        assert!((b - bn).abs().max() < 1e-6, "B differs:\n{b}\n{bn}");
    }

    #[test]
    fn open_loop_poles_match_the_issue() {
        let p = PlantParams::default();
        let (a, _) = linearize(&p);
        let mut re: Vec<f64> = a
            .complex_eigenvalues()
            .iter()
            .map(|c| {
                assert!(c.im.abs() < 1e-9, "pole {c} should be real");
                c.re
            })
            .collect();
        re.sort_by(|x, y| x.partial_cmp(y).unwrap());
        let expected = [-7.300, -4.848, 0.0, 0.0, 4.848, 7.300];
        for (got, want) in re.iter().zip(expected) {
            assert!((got - want).abs() < 5e-4, "poles {re:?}");
        }
    }
}
