//! The high-gain observer of Section 3.3, discretized exactly.
//!
//! Per measured coordinate y (θ0, θ1, θ2) it is a chain of two integrators (ERRATA 9):
//! `ẑ1' = ẑ2 + (α2/ε)(y − ẑ1)`, `ẑ2' = (α1/ε²)(y − ẑ1)`, i.e. `ż = F z + G y` with
//! `F = [[−α2/ε, 1], [−α1/ε², 0]]`, `G = [α2/ε, α1/ε²]ᵀ`; characteristic polynomial
//! `s² + (α2/ε)s + α1/ε²` (α1 = 9, α2 = 6, ε = 0.01: a double pole at −300 rad/s).
//!
//! Discretization: over one sample the measurement is taken as the straight line between the
//! previous and the current sample (first-order hold; it needs no look-ahead because both samples
//! are known when the update runs). The observer ODE is then integrated *exactly* by the matrix
//! exponential of the augmented system `[z; y; ẏ]`, so the discrete observer is stable at any Ts
//! (its poles are `exp(−300·Ts)`), and exact for measurements that are piecewise linear in time.
//! Forward Euler, by contrast, has the pole `1 − 300·Ts`, outside the unit circle for Ts > 6.7 ms.

use super::DesignError;
use nalgebra::{Matrix2, SMatrix, Vector2};

/// The discrete transition of one observer channel:
/// `z⁺ = Φ z + γ0 y_prev + γ1 (y − y_prev)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HgoDiscrete {
    pub phi: Matrix2<f64>,
    pub gamma0: Vector2<f64>,
    pub gamma1: Vector2<f64>,
    pub ts: f64,
}

/// Continuous error-dynamics matrix F and input vector G.
pub fn continuous(alpha1: f64, alpha2: f64, eps: f64) -> (Matrix2<f64>, Vector2<f64>) {
    let a2 = alpha2 / eps;
    let a1 = alpha1 / (eps * eps);
    (Matrix2::new(-a2, 1.0, -a1, 0.0), Vector2::new(a2, a1))
}

impl HgoDiscrete {
    pub fn design(alpha1: f64, alpha2: f64, eps: f64, ts: f64) -> Result<HgoDiscrete, DesignError> {
        for (n, v) in [
            ("alpha1", alpha1),
            ("alpha2", alpha2),
            ("eps", eps),
            ("Ts", ts),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::InvalidParameter(format!(
                    "{n} must be finite and > 0, got {v}"
                )));
            }
        }
        let (f, g) = continuous(alpha1, alpha2, eps);
        let mut m = SMatrix::<f64, 4, 4>::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(f * ts));
        m.fixed_view_mut::<2, 1>(0, 2).copy_from(&(g * ts));
        m[(2, 3)] = ts;
        let e = m.exp();
        let phi: Matrix2<f64> = e.fixed_view::<2, 2>(0, 0).into();
        let gamma0: Vector2<f64> = e.fixed_view::<2, 1>(0, 2).into();
        // The block multiplies the slope (y − y_prev)/Ts; fold the 1/Ts in.
        let gamma1: Vector2<f64> = Vector2::from(e.fixed_view::<2, 1>(0, 3)) / ts;
        if phi
            .iter()
            .chain(gamma0.iter())
            .chain(gamma1.iter())
            .any(|v| !v.is_finite())
        {
            return Err(DesignError::Numerical(
                "HGO discretization overflowed".into(),
            ));
        }
        Ok(HgoDiscrete {
            phi,
            gamma0,
            gamma1,
            ts,
        })
    }

    /// One exact step of a channel from `y_prev` (at the start) to `y` (at the end of the sample).
    #[inline]
    pub fn step(&self, z: &Vector2<f64>, y_prev: f64, y: f64) -> Vector2<f64> {
        self.phi * z + self.gamma0 * y_prev + self.gamma1 * (y - y_prev)
    }

    /// Spectral radius of Φ (< 1: stable).
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius2(&self.phi)
    }
}

/// Forward-Euler transition `I + F·Ts` (only to show why we do not use it).
pub fn euler_transition(alpha1: f64, alpha2: f64, eps: f64, ts: f64) -> Matrix2<f64> {
    let (f, _) = continuous(alpha1, alpha2, eps);
    Matrix2::identity() + f * ts
}

pub fn spectral_radius2(m: &Matrix2<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|c| c.norm())
        .fold(0.0, f64::max)
}

/// The three-channel observer state: `z[i] = (position estimate, velocity estimate)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hgo {
    pub disc: HgoDiscrete,
    pub z: [Vector2<f64>; 3],
    pub y_prev: [f64; 3],
}

impl Hgo {
    pub fn new(disc: HgoDiscrete) -> Hgo {
        Hgo {
            disc,
            z: [Vector2::zeros(); 3],
            y_prev: [0.0; 3],
        }
    }

    /// Start at the measured positions with zero velocity estimates (no peaking from a wrong
    /// initial position estimate).
    pub fn reset(&mut self, y: &[f64; 3]) {
        for (z, &yi) in self.z.iter_mut().zip(y) {
            *z = Vector2::new(yi, 0.0);
        }
        self.y_prev = *y;
    }

    /// One sample with the new measured positions.
    pub fn step(&mut self, y: &[f64; 3]) {
        for (i, &yi) in y.iter().enumerate() {
            self.z[i] = self.disc.step(&self.z[i], self.y_prev[i], yi);
        }
        self.y_prev = *y;
    }

    /// The 6-vector `[pos0, pos1, pos2, vel0, vel1, vel2]`.
    pub fn estimate(&self) -> [f64; 6] {
        [
            self.z[0][0],
            self.z[1][0],
            self.z[2][0],
            self.z[0][1],
            self.z[1][1],
            self.z[2][1],
        ]
    }
}
