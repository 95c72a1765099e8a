//! Small dense helpers used only at design time (they may allocate).

use nalgebra::{DMatrix, DVector, Matrix6};

/// Solves the continuous Lyapunov equation `Aᵀ X + X A + C = 0` through its Kronecker form
/// `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = −vec C` (36 unknowns: small enough for a dense LU).
/// Returns `None` when the operator is singular (A has eigenvalues λi + λj = 0).
pub(crate) fn solve_continuous_lyapunov(
    a: &Matrix6<f64>,
    c: &Matrix6<f64>,
) -> Option<Matrix6<f64>> {
    let at = DMatrix::from_column_slice(6, 6, a.transpose().as_slice());
    let id = DMatrix::<f64>::identity(6, 6);
    let op = id.kronecker(&at) + at.kronecker(&id);
    let rhs = -DVector::from_column_slice(c.as_slice());
    let lu = op.lu();
    let x = lu.solve(&rhs)?;
    if x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let m = Matrix6::from_column_slice(x.as_slice());
    Some((m + m.transpose()) * 0.5)
}

/// Largest real part of the eigenvalues of a 6×6 matrix.
pub(crate) fn spectral_abscissa(a: &Matrix6<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_solution_satisfies_the_equation() {
        let a = Matrix6::from_fn(|i, j| {
            if i == j {
                -1.0 - i as f64
            } else {
                0.1 * (i + 2 * j) as f64 / 10.0
            }
        });
        let c = Matrix6::from_fn(|i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let x = solve_continuous_lyapunov(&a, &c).unwrap();
        let res = a.transpose() * x + x * a + c;
        assert!(res.abs().max() < 1e-12, "residual {res}");
    }
}
