//! The nonlinear DIPC: `D(q) q̈ + C(q, q̇) q̇ + G(q) = H (u + F_dist)`, Eq. (9) of the paper with the
//! sign of C₂₃ and C₃₂ corrected (ERRATA 4), so that the unforced plant conserves energy.
//!
//! State `x = [θ0, θ1, θ2, θ̇0, θ̇1, θ̇2]`: cart position (m), pendulum angles from the upright (rad),
//! and their rates. Angles are absolute (both measured from the vertical), as in the Lagrangian Eq. (2).

use nalgebra::{Matrix3, Vector3, Vector6};

/// Physical parameters; defaults from the paper's Section 2 (L2 = 0.2 m, ERRATA 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams {
    /// cart mass (kg)
    pub m0: f64,
    /// first pendulum mass (kg)
    pub m1: f64,
    /// second pendulum mass (kg)
    pub m2: f64,
    /// first pendulum length (m); its centre of mass is at L1/2
    pub l1_len: f64,
    /// second pendulum length (m); its centre of mass is at L2/2
    pub l2_len: f64,
    /// first pendulum moment of inertia about its centre of mass (kg·m²)
    pub j1: f64,
    /// second pendulum moment of inertia about its centre of mass (kg·m²)
    pub j2: f64,
    /// gravitational acceleration (m/s²)
    pub g: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            m0: 0.8,
            m1: 0.5,
            m2: 0.3,
            l1_len: 0.3,
            l2_len: 0.2,
            j1: 0.015,
            j2: 0.009,
            g: 9.8,
        }
    }
}

/// The lumped constants b1…b6 of the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lumped {
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
    pub b4: f64,
    pub b5: f64,
    pub b6: f64,
}

impl PlantParams {
    pub fn lumped(&self) -> Lumped {
        let l1 = self.l1_len / 2.0;
        let l2 = self.l2_len / 2.0;
        Lumped {
            b1: self.m0 + self.m1 + self.m2,
            b2: self.m1 * l1 + self.m2 * self.l1_len,
            b3: self.m2 * l2,
            b4: self.m1 * l1 * l1 + self.j1 + self.m2 * self.l1_len * self.l1_len,
            b5: self.m2 * self.l1_len * l2,
            b6: self.m2 * l2 * l2 + self.j2,
        }
    }

    /// Physically meaningful: positive masses, lengths, inertias; finite gravity.
    pub fn validate(&self) -> Result<(), String> {
        let named = [
            ("m0", self.m0),
            ("m1", self.m1),
            ("m2", self.m2),
            ("L1", self.l1_len),
            ("L2", self.l2_len),
            ("J1", self.j1),
            ("J2", self.j2),
        ];
        for (name, v) in named {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be finite and > 0, got {v}"));
            }
        }
        if !self.g.is_finite() {
            return Err(format!("g must be finite, got {}", self.g));
        }
        Ok(())
    }
}

/// The mass matrix D(q) (symmetric positive definite).
pub fn mass_matrix(b: &Lumped, x: &Vector6<f64>) -> Matrix3<f64> {
    mass_matrix_trig(b, &Trig::of(x))
}

/// sin/cos of θ1, θ2 and θ1 − θ2, computed once per evaluation (two `sin_cos` calls and the
/// angle-difference identities instead of six trigonometric calls: the hot path of the plant).
struct Trig {
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
    s12: f64,
    c12: f64,
}

impl Trig {
    fn of(x: &Vector6<f64>) -> Trig {
        let (s1, c1) = x[1].sin_cos();
        let (s2, c2) = x[2].sin_cos();
        Trig {
            s1,
            c1,
            s2,
            c2,
            s12: s1 * c2 - c1 * s2,
            c12: c1 * c2 + s1 * s2,
        }
    }
}

fn mass_matrix_trig(b: &Lumped, t: &Trig) -> Matrix3<f64> {
    Matrix3::new(
        b.b1,
        b.b2 * t.c1,
        b.b3 * t.c2,
        b.b2 * t.c1,
        b.b4,
        b.b5 * t.c12,
        b.b3 * t.c2,
        b.b5 * t.c12,
        b.b6,
    )
}

/// State derivative ẋ = f(x, F) with F the total horizontal force on the cart (N).
pub fn derivatives(b: &Lumped, g: f64, x: &Vector6<f64>, force: f64) -> Vector6<f64> {
    let t = Trig::of(x);
    let (s1, s2, s12) = (t.s1, t.s2, t.s12);
    let (w1, w2) = (x[4], x[5]);
    let d = mass_matrix_trig(b, &t);
    // C(q, q̇) q̇ with the corrected signs: row 2 has +b5 s12 θ̇2², row 3 has −b5 s12 θ̇1².
    let c_qdot = Vector3::new(
        -b.b2 * s1 * w1 * w1 - b.b3 * s2 * w2 * w2,
        b.b5 * s12 * w2 * w2,
        -b.b5 * s12 * w1 * w1,
    );
    let gravity = Vector3::new(0.0, -b.b2 * g * s1, -b.b3 * g * s2);
    let rhs = Vector3::new(force, 0.0, 0.0) - c_qdot - gravity;
    // D is SPD for any q (it is a kinetic-energy metric), so Cholesky always succeeds for valid params.
    let qdd = match d.cholesky() {
        Some(ch) => ch.solve(&rhs),
        None => Vector3::repeat(f64::NAN),
    };
    Vector6::new(x[3], x[4], x[5], qdd[0], qdd[1], qdd[2])
}

/// One classical RK4 step of length `h` with the force held constant.
pub fn rk4_step(b: &Lumped, g: f64, x: &Vector6<f64>, force: f64, h: f64) -> Vector6<f64> {
    let k1 = derivatives(b, g, x, force);
    let k2 = derivatives(b, g, &(x + k1 * (h / 2.0)), force);
    let k3 = derivatives(b, g, &(x + k2 * (h / 2.0)), force);
    let k4 = derivatives(b, g, &(x + k3 * h), force);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Advance `x` by `h` using `substeps` equal RK4 steps.
pub fn integrate(
    b: &Lumped,
    g: f64,
    x: &Vector6<f64>,
    force: f64,
    h: f64,
    substeps: u32,
) -> Vector6<f64> {
    let n = substeps.max(1);
    let dt = h / n as f64;
    let mut state = *x;
    for _ in 0..n {
        state = rk4_step(b, g, &state, force, dt);
    }
    state
}

/// Total mechanical energy T + P (J), potential energy zero at the pivot height.
pub fn energy(b: &Lumped, g: f64, x: &Vector6<f64>) -> f64 {
    let d = mass_matrix(b, x);
    let qd = Vector3::new(x[3], x[4], x[5]);
    let kinetic = 0.5 * qd.dot(&(d * qd));
    let potential = g * (b.b2 * x[1].cos() + b.b3 * x[2].cos());
    kinetic + potential
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn energy_is_conserved_without_input() {
        let p = PlantParams::default();
        let b = p.lumped();
        let mut x = Vector6::new(0.0, PI / 6.0, PI / 6.0, 0.0, 0.0, 0.0);
        let e0 = energy(&b, p.g, &x);
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            x = integrate(&b, p.g, &x, 0.0, 1e-3, 1);
            worst = worst.max((energy(&b, p.g, &x) - e0).abs());
        }
        assert!(worst < 1e-6, "energy drift {worst} J");
        // The pendulum really moved: the test is not trivially satisfied by a frozen state.
        assert!(x.iter().any(|v| v.abs() > 0.1));
    }

    #[test]
    fn printed_c_matrix_would_not_conserve_energy() {
        // With the paper's signs on C23/C32 the plant gains energy (ERRATA 4): guard that our
        // test above could detect such an error.
        let p = PlantParams::default();
        let b = p.lumped();
        let wrong = |x: &Vector6<f64>| {
            let (s1, s2, s12) = (x[1].sin(), x[2].sin(), (x[1] - x[2]).sin());
            let (w1, w2) = (x[4], x[5]);
            let d = mass_matrix(&b, x);
            let c_qdot = Vector3::new(
                -b.b2 * s1 * w1 * w1 - b.b3 * s2 * w2 * w2,
                -b.b5 * s12 * w2 * w2,
                b.b5 * s12 * w1 * w1,
            );
            let gravity = Vector3::new(0.0, -b.b2 * p.g * s1, -b.b3 * p.g * s2);
            let qdd = d.cholesky().unwrap().solve(&(-c_qdot - gravity));
            Vector6::new(x[3], x[4], x[5], qdd[0], qdd[1], qdd[2])
        };
        let mut x = Vector6::new(0.0, PI / 6.0, PI / 6.0, 0.0, 0.0, 0.0);
        let e0 = energy(&b, p.g, &x);
        let h = 1e-3;
        for _ in 0..10_000 {
            let k1 = wrong(&x);
            let k2 = wrong(&(x + k1 * (h / 2.0)));
            let k3 = wrong(&(x + k2 * (h / 2.0)));
            let k4 = wrong(&(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        assert!((energy(&b, p.g, &x) - e0).abs() > 1e-3);
    }

    #[test]
    fn upright_is_an_equilibrium() {
        let p = PlantParams::default();
        let dx = derivatives(&p.lumped(), p.g, &Vector6::zeros(), 0.0);
        assert_eq!(dx, Vector6::zeros());
    }
}
