//! The Kalman discretization and DARE, and the exactly discretized high-gain observer.

use dipc_model::control::hgo::{continuous, euler_transition, spectral_radius2, Hgo, HgoDiscrete};
use dipc_model::control::kalman::*;
use dipc_model::linear::linearize;
use dipc_model::plant::PlantParams;
use nalgebra::{Matrix6, Vector2, Vector6};

fn rk4_linear(a: &Matrix6<f64>, b: &Vector6<f64>, x: Vector6<f64>, u: f64, h: f64) -> Vector6<f64> {
    let f = |x: &Vector6<f64>| a * x + b * u;
    let k1 = f(&x);
    let k2 = f(&(x + k1 * (h / 2.0)));
    let k3 = f(&(x + k2 * (h / 2.0)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[test]
fn zoh_discretization_matches_integrating_the_linear_model() {
    let (a, b) = linearize(&PlantParams::default());
    let ts = 0.01;
    let d = discretize(&a, &b, &Matrix6::zeros(), ts);
    let x0 = Vector6::new(0.1, -0.2, 0.3, 0.5, -1.0, 2.0);
    let u = 1.7;
    let mut x = x0;
    for _ in 0..1000 {
        x = rk4_linear(&a, &b, x, u, ts / 1000.0);
    }
    let xd = d.ad * x0 + d.bd * u;
    assert!((xd - x).norm() < 1e-12 * x.norm().max(1.0), "{xd} vs {x}");
}

#[test]
fn van_loan_matches_quadrature_of_the_noise_integral() {
    // Qd = ∫₀^Ts e^{Aτ} Qc e^{Aᵀτ} dτ, by composite Simpson with exact e^{Aτ}.
    let (a, b) = linearize(&PlantParams::default());
    let qc = b * b.transpose() * 2.0
        + Matrix6::from_diagonal(&Vector6::new(1e-2, 1e-2, 1e-2, 1.0, 1.0, 1.0));
    let ts = 0.02;
    let d = discretize(&a, &b, &qc, ts);
    let n = 200;
    let h = ts / n as f64;
    let mut acc = Matrix6::zeros();
    for i in 0..=n {
        let e = (a * (i as f64 * h)).exp();
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        acc += e * qc * e.transpose() * w;
    }
    acc *= h / 3.0;
    assert!(
        (acc - d.qd).norm() < 1e-10 * acc.norm(),
        "{}",
        (acc - d.qd).norm()
    );
}

#[test]
fn doubling_dare_agrees_with_the_riccati_recursion() {
    let (a, b) = linearize(&PlantParams::default());
    let qc = b * b.transpose()
        + Matrix6::from_diagonal(&Vector6::new(1e-4, 1e-4, 1e-4, 1e-2, 1e-1, 1e-1));
    let d = discretize(&a, &b, &qc, 1e-3);
    let rd = Matrix6::from_diagonal(&Vector6::new(1e-6, 1e-6, 1e-6, 1e-2, 1e-1, 1e-1));
    let p = dare_filter_doubling(&d.ad, &d.qd, &rd).unwrap();
    let p_rec = dare_filter_recursion(&d.ad, &d.qd, &rd, 200_000).unwrap();
    assert!(
        (p - p_rec).norm() < 1e-9 * p.norm(),
        "rel {}",
        (p - p_rec).norm() / p.norm()
    );
    // and P is a fixed point of the DARE
    let s = (p + rd).try_inverse().unwrap();
    let res = d.ad * (p - p * s * p) * d.ad.transpose() + d.qd - p;
    assert!(res.norm() < 1e-12 * p.norm());
}

#[test]
fn kalman_reduces_the_measurement_noise_on_every_channel() {
    // (Stable error dynamics are checked by `KalmanFilter::design` itself, which refuses others.)
    let (a, b) = linearize(&PlantParams::default());
    let qc = b * b.transpose();
    let r = [1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2];
    let kf = KalmanFilter::design(&a, &b, &qc, &r, 1e-3).unwrap();
    // The posterior covariance (I−L)P is smaller than the measurement noise on every channel.
    let post = (Matrix6::identity() - kf.gain) * kf.p_prior;
    for i in 0..6 {
        assert!(
            post[(i, i)] < r[i],
            "channel {i}: {} ≥ {}",
            post[(i, i)],
            r[i]
        );
    }
}

#[test]
fn kalman_rejects_nonpositive_measurement_variance() {
    let (a, b) = linearize(&PlantParams::default());
    let r = [1e-4, 0.0, 1e-4, 1e-2, 1e-2, 1e-2];
    assert!(KalmanFilter::design(&a, &b, &(b * b.transpose()), &r, 1e-3).is_err());
}

#[test]
fn hgo_continuous_poles_are_a_double_pole_at_minus_300() {
    let (f, _) = continuous(9.0, 6.0, 0.01);
    // s² + 600 s + 90000 = (s + 300)²
    assert!((f.trace() + 600.0).abs() < 1e-9);
    assert!((f.determinant() - 90_000.0).abs() < 1e-6);
}

#[test]
fn forward_euler_hgo_is_unstable_at_10ms_but_the_exact_one_is_stable_at_any_ts() {
    let euler = euler_transition(9.0, 6.0, 0.01, 0.01);
    assert!(
        spectral_radius2(&euler) > 1.5,
        "Euler pole {}",
        spectral_radius2(&euler)
    );
    for ts in [1e-4, 1e-3, 1e-2, 0.1, 1.0] {
        let d = HgoDiscrete::design(9.0, 6.0, 0.01, ts).unwrap();
        let expect = (-300.0 * ts).exp();
        assert!(
            (d.spectral_radius() - expect).abs() < 1e-6 * expect.max(1e-300) + 1e-12,
            "Ts {ts}"
        );
        assert!(d.spectral_radius() < 1.0);
    }
}

#[test]
fn exact_hgo_step_matches_the_ode_with_linear_measurement() {
    let ts = 0.01;
    let d = HgoDiscrete::design(9.0, 6.0, 0.01, ts).unwrap();
    let (f, g) = continuous(9.0, 6.0, 0.01);
    let (y0, y1) = (0.3, -0.2);
    let z0 = Vector2::new(0.1, 2.0);
    let n = 20_000;
    let h = ts / n as f64;
    let y = |t: f64| y0 + (y1 - y0) * t / ts;
    let rhs = |t: f64, z: &Vector2<f64>| f * z + g * y(t);
    let mut z = z0;
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = rhs(t, &z);
        let k2 = rhs(t + h / 2.0, &(z + k1 * (h / 2.0)));
        let k3 = rhs(t + h / 2.0, &(z + k2 * (h / 2.0)));
        let k4 = rhs(t + h, &(z + k3 * h));
        z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let zd = d.step(&z0, y0, y1);
    assert!((zd - z).norm() < 1e-9 * z.norm().max(1.0), "{zd} vs {z}");
}

#[test]
fn hgo_tracks_velocity_of_a_smooth_trajectory_within_1e_3_after_50ms() {
    // The HGO lags by α2·ε·ÿ/α1 (see the next test), so within 1e-3 needs |ÿ| < 0.15: gentle
    // trajectories, with the estimate started from zero velocity (initial errors up to 0.3).
    for ts in [1e-3, 1e-2] {
        let mut obs = Hgo::new(HgoDiscrete::design(9.0, 6.0, 0.01, ts).unwrap());
        let pos = |t: f64| {
            [
                0.1 * t.sin(),
                0.05 * (1.3 * t + 0.4).sin(),
                0.3 * t + 0.02 * t * t,
            ]
        };
        let vel = |t: f64| [0.1 * t.cos(), 0.065 * (1.3 * t + 0.4).cos(), 0.3 + 0.04 * t];
        obs.reset(&pos(0.0));
        let n = (2.0 / ts).round() as usize;
        for k in 1..=n {
            let t = k as f64 * ts;
            obs.step(&pos(t));
            if t >= 0.05 - 1e-12 {
                let est = obs.estimate();
                let v = vel(t);
                for i in 0..3 {
                    assert!(
                        (est[3 + i] - v[i]).abs() < 1e-3,
                        "Ts {ts}, t {t:.3}, channel {i}: {} vs {}",
                        est[3 + i],
                        v[i]
                    );
                }
            }
        }
    }
}

#[test]
fn hgo_velocity_lag_under_constant_acceleration_is_alpha2_eps_over_alpha1() {
    // Error dynamics ẽ1' = ẽ2 − (α2/ε)ẽ1, ẽ2' = −(α1/ε²)ẽ1 + ÿ: steady ẽ2 = α2·ε·ÿ/α1.
    let (a1, a2, eps, acc) = (9.0, 6.0, 0.01, 2.0);
    let ts = 1e-3;
    let mut obs = Hgo::new(HgoDiscrete::design(a1, a2, eps, ts).unwrap());
    let p = |t: f64| 0.5 * acc * t * t;
    obs.reset(&[0.0; 3]);
    let mut t = 0.0;
    for _ in 0..300 {
        t += ts;
        obs.step(&[p(t), 0.0, 0.0]);
    }
    let lag = acc * t - obs.estimate()[3];
    let expect = a2 * eps * acc / a1;
    // FOH is exact for piecewise-linear input; the quadratic adds an O(Ts²·ÿ) deviation.
    assert!(
        (lag - expect).abs() < 1e-4 * expect,
        "lag {lag} vs {expect}"
    );
}
