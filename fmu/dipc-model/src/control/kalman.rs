//! The discrete steady-state Kalman filter on the linear design model sampled at Ts.
//!
//! Model `x_{k+1} = Ad x_k + Bd u_k + w_k`, `y_k = x_k + v_k` (all six states are measured: either
//! the sensors directly, `estimator = kalman`, or the HGO's positions and velocities,
//! `hgo_kalman`, Fig. 5). Ad, Bd are the exact zero-order-hold discretization (matrix exponential of
//! `[[A, B], [0, 0]]·Ts`); the continuous process noise `Qc = q_force·BBᵀ + diag(q_state)` is
//! discretized exactly by Van Loan's method; the measurement noise is `diag(r)`. The a-priori
//! steady-state covariance solves the filtering DARE (structure-preserving doubling algorithm,
//! cross-checked against the plain Riccati recursion in tests), and the filter runs in the
//! "current estimate" form: predict with the held input, then correct with the new measurement.

use super::DesignError;
use nalgebra::{Matrix6, SMatrix, Vector6};

/// Exact ZOH discretization and Van Loan process-noise covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteModel {
    pub ad: Matrix6<f64>,
    pub bd: Vector6<f64>,
    pub qd: Matrix6<f64>,
}

pub fn discretize(a: &Matrix6<f64>, b: &Vector6<f64>, qc: &Matrix6<f64>, ts: f64) -> DiscreteModel {
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    m.fixed_view_mut::<6, 6>(0, 0).copy_from(&(a * ts));
    m.fixed_view_mut::<6, 1>(0, 6).copy_from(&(b * ts));
    let e = m.exp();
    let ad: Matrix6<f64> = e.fixed_view::<6, 6>(0, 0).into();
    let bd: Vector6<f64> = e.fixed_view::<6, 1>(0, 6).into();
    // Van Loan: exp([[−A, Qc], [0, Aᵀ]]·Ts) = [[·, F12], [0, F22]], Ad = F22ᵀ, Qd = F22ᵀ F12.
    let mut v = SMatrix::<f64, 12, 12>::zeros();
    v.fixed_view_mut::<6, 6>(0, 0).copy_from(&(-a * ts));
    v.fixed_view_mut::<6, 6>(0, 6).copy_from(&(qc * ts));
    v.fixed_view_mut::<6, 6>(6, 6)
        .copy_from(&(a.transpose() * ts));
    let ev = v.exp();
    let f12: Matrix6<f64> = ev.fixed_view::<6, 6>(0, 6).into();
    let f22: Matrix6<f64> = ev.fixed_view::<6, 6>(6, 6).into();
    let qd = f22.transpose() * f12;
    DiscreteModel {
        ad,
        bd,
        qd: (qd + qd.transpose()) * 0.5,
    }
}

/// Filtering DARE `P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q` with C = I, by the doubling
/// algorithm on the dual control DARE (A → Aᵀ, B → I): iterate
/// `W = I + G H`, `A' = A W⁻¹ A`, `G' = G + A W⁻¹ G Aᵀ`, `H' = H + Aᵀ H W⁻¹ A`, H → P.
pub fn dare_filter_doubling(
    ad: &Matrix6<f64>,
    qd: &Matrix6<f64>,
    rd: &Matrix6<f64>,
) -> Result<Matrix6<f64>, DesignError> {
    const MAX_ITER: usize = 60;
    let rinv = rd.try_inverse().ok_or_else(|| {
        DesignError::InvalidParameter("measurement covariance is singular".into())
    })?;
    let mut a = ad.transpose();
    let mut g = rinv; // B R⁻¹ Bᵀ with B = Cᵀ = I
    let mut h = *qd;
    let id = Matrix6::<f64>::identity();
    let mut prev_dh = f64::INFINITY;
    for it in 1..=MAX_ITER {
        let w = id + g * h;
        let winv = w
            .try_inverse()
            .ok_or_else(|| DesignError::Numerical("doubling step singular".into()))?;
        let a_new = a * winv * a;
        let g_new = g + a * winv * g * a.transpose();
        let h_new = h + a.transpose() * h * winv * a;
        let dh = (h_new - h).norm();
        a = a_new;
        g = (g_new + g_new.transpose()) * 0.5;
        h = (h_new + h_new.transpose()) * 0.5;
        if !dh.is_finite() {
            break;
        }
        let scale = h.norm();
        // Converged, or at the round-off floor of the quadratically converging iteration.
        if dh <= 1e-14 * scale || (dh <= 1e-10 * scale && dh >= prev_dh) {
            let _ = it;
            return Ok(h);
        }
        prev_dh = dh;
    }
    Err(DesignError::NoConvergence {
        method: "Kalman DARE doubling",
        iterations: MAX_ITER,
    })
}

/// The plain Riccati recursion iterated to a fixed point (slow; an independent check).
pub fn dare_filter_recursion(
    ad: &Matrix6<f64>,
    qd: &Matrix6<f64>,
    rd: &Matrix6<f64>,
    max_iter: usize,
) -> Option<Matrix6<f64>> {
    let mut p = *qd;
    for _ in 0..max_iter {
        let s = p + rd;
        let sinv = s.try_inverse()?;
        let pn = ad * (p - p * sinv * p) * ad.transpose() + qd;
        let pn = (pn + pn.transpose()) * 0.5;
        let d = (pn - p).norm();
        p = pn;
        if d <= 1e-15 * p.norm() {
            return Some(p);
        }
    }
    Some(p)
}

/// Steady-state filter: gain L = P(P + R)⁻¹ (C = I) on the a-priori covariance P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFilter {
    pub model: DiscreteModel,
    pub rd: Matrix6<f64>,
    pub p_prior: Matrix6<f64>,
    pub gain: Matrix6<f64>,
    /// Current (a-posteriori) estimate.
    pub xhat: Vector6<f64>,
}

impl KalmanFilter {
    pub fn design(
        a: &Matrix6<f64>,
        b: &Vector6<f64>,
        qc: &Matrix6<f64>,
        r: &[f64; 6],
        ts: f64,
    ) -> Result<KalmanFilter, DesignError> {
        if r.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(DesignError::InvalidParameter(format!(
                "Kalman measurement variances must be finite and > 0, got {r:?}"
            )));
        }
        if qc.iter().any(|v| !v.is_finite())
            || qc.symmetric_eigenvalues().min() < -1e-12 * qc.abs().max()
        {
            return Err(DesignError::InvalidParameter(
                "Kalman process noise must be finite and positive semidefinite".into(),
            ));
        }
        let model = discretize(a, b, qc, ts);
        let rd = Matrix6::from_diagonal(&Vector6::from_column_slice(r));
        let p_prior = dare_filter_doubling(&model.ad, &model.qd, &rd)?;
        let gain = p_prior
            * (p_prior + rd)
                .try_inverse()
                .ok_or_else(|| DesignError::Numerical("innovation covariance singular".into()))?;
        let acl = (Matrix6::identity() - gain) * model.ad;
        let rho = acl
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max);
        if rho.is_nan() || rho >= 1.0 {
            return Err(DesignError::Numerical(format!(
                "Kalman error dynamics not stable (spectral radius {rho})"
            )));
        }
        Ok(KalmanFilter {
            model,
            rd,
            p_prior,
            gain,
            xhat: Vector6::zeros(),
        })
    }

    /// Time update only: x̂ ← Ad x̂ + Bd u.
    pub fn predict(&mut self, u: f64) {
        self.xhat = self.model.ad * self.xhat + self.model.bd * u;
    }

    /// Measurement update of the predicted estimate: x̂ ← x̂ + L (y − x̂).
    pub fn correct(&mut self, y: &Vector6<f64>) {
        self.xhat += self.gain * (y - self.xhat);
    }
}
