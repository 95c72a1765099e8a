//! The nonlinear DIPC: `D(q) q̈ + C(q, q̇) q̇ + G(q) = H (u + F_dist)`, Eq. (9) of the paper with the
//! sign of C₂₃ and C₃₂ corrected (ERRATA 4), so that the unforced plant conserves energy.
//!
//! State `x = [θ0, θ1, θ2, θ̇0, θ̇1, θ̇2]`: cart position (m), pendulum angles from the upright (rad),
//! and their rates. Angles are absolute (both measured from the vertical), as in the Lagrangian Eq. (2).

use nalgebra::{Matrix3, Vector6};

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

impl PlantParams {
    /// The paper's Section 2 values with L2 = 0.2 m (ERRATA 8): the default, and the start values
    /// of the plant FMU's parameters and the controller FMU's design model.
    pub const PAPER: PlantParams = PlantParams {
        m0: 0.8,
        m1: 0.5,
        m2: 0.3,
        l1_len: 0.3,
        l2_len: 0.2,
        j1: 0.015,
        j2: 0.009,
        g: 9.8,
    };
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams::PAPER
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
    let t = Trig::of(x[1], x[2]);
    let (d01, d02, d12) = (b.b2 * t.c1, b.b3 * t.c2, b.b5 * t.c12);
    Matrix3::new(b.b1, d01, d02, d01, b.b4, d12, d02, d12, b.b6)
}

/// sin/cos of θ1, θ2 and θ1 − θ2, computed once per evaluation (two `sin_cos` calls and the
/// angle-difference identities instead of six trigonometric calls: the hot path of the plant).
///
/// A caller that needs them for one state twice (the plant FMU: its energy output at the end of a
/// step, then the first RK4 stage of the next step from that same state) computes them once with
/// [`Trig::of_state`] and passes them to [`energy_from`] and [`integrate_from`]; the results are
/// those of [`energy`] and [`integrate`], bit for bit (the same calls on the same angles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
    s12: f64,
    c12: f64,
}

impl Trig {
    /// The sines and cosines of the state `x`'s two pendulum angles.
    pub fn of_state(x: &Vector6<f64>) -> Trig {
        Trig::of(x[1], x[2])
    }

    #[inline(always)]
    fn of(theta1: f64, theta2: f64) -> Trig {
        // `libm` (pure Rust), not `f64::sin_cos`: std calls the platform's C library, whose last
        // bits differ between glibc and mingw's msvcrt, so linux64 and win64 binaries would
        // drift apart. With `libm` both compute the same trajectory bit for bit.
        let (s1, c1) = libm::sincos(theta1);
        let (s2, c2) = libm::sincos(theta2);
        Trig {
            s1,
            c1,
            s2,
            c2,
            s12: s1 * c2 - c1 * s2,
            c12: c1 * c2 + s1 * s2,
        }
    }

    /// Bit for bit the same values (NaN angles included, which `==` would call different).
    fn same_bits(&self, other: &Trig) -> bool {
        let bits = |t: &Trig| [t.s1, t.c1, t.s2, t.c2, t.s12, t.c12].map(f64::to_bits);
        bits(self) == bits(other)
    }
}

/// q̈ = D(q)⁻¹ rhs for the state `x`, whose angles' sines and cosines are `t`: the hot kernel, on
/// plain arrays (no nalgebra temporaries).
///
/// D is SPD for any q (a kinetic-energy metric), and for valid parameters well conditioned, so the
/// 3×3 system is solved in closed form with the symmetric adjugate, `D⁻¹ = adj(D) / det(D)`: one
/// division and no square root (a Cholesky factorization needs three of each). A singular D (not
/// reachable with positive parameters) gives non-finite accelerations, as the Cholesky `None` did.
#[inline(always)]
fn accelerations_at(b: &Lumped, g: f64, x: &[f64; 6], t: &Trig, force: f64) -> [f64; 3] {
    let (w1, w2) = (x[4], x[5]);
    let (ww1, ww2) = (w1 * w1, w2 * w2);
    // rhs = H F − C(q, q̇) q̇ − G(q) with the corrected signs of C (ERRATA 4): row 2 of C q̇ has
    // +b5 s12 θ̇2², row 3 has −b5 s12 θ̇1².
    let r0 = force + b.b2 * t.s1 * ww1 + b.b3 * t.s2 * ww2;
    let r1 = b.b2 * g * t.s1 - b.b5 * t.s12 * ww2;
    let r2 = b.b3 * g * t.s2 + b.b5 * t.s12 * ww1;
    // D = [[d00, d01, d02], [d01, d11, d12], [d02, d12, d22]]
    let (d00, d11, d22) = (b.b1, b.b4, b.b6);
    let (d01, d02, d12) = (b.b2 * t.c1, b.b3 * t.c2, b.b5 * t.c12);
    // cofactors of the symmetric D (adj(D) is symmetric too)
    let a00 = d11 * d22 - d12 * d12;
    let a01 = d02 * d12 - d01 * d22;
    let a02 = d01 * d12 - d11 * d02;
    let a11 = d00 * d22 - d02 * d02;
    let a12 = d01 * d02 - d00 * d12;
    let a22 = d00 * d11 - d01 * d01;
    let inv_det = 1.0 / (d00 * a00 + d01 * a01 + d02 * a02);
    [
        (a00 * r0 + a01 * r1 + a02 * r2) * inv_det,
        (a01 * r0 + a11 * r1 + a12 * r2) * inv_det,
        (a02 * r0 + a12 * r1 + a22 * r2) * inv_det,
    ]
}

/// ẋ for the state `x` on plain arrays.
#[inline(always)]
fn derivatives_arr(b: &Lumped, g: f64, x: &[f64; 6], force: f64) -> [f64; 6] {
    derivatives_at(b, g, x, &Trig::of(x[1], x[2]), force)
}

/// [`derivatives_arr`] with the sines and cosines `t` of `x` given.
#[inline(always)]
fn derivatives_at(b: &Lumped, g: f64, x: &[f64; 6], t: &Trig, force: f64) -> [f64; 6] {
    let [a0, a1, a2] = accelerations_at(b, g, x, t, force);
    [x[3], x[4], x[5], a0, a1, a2]
}

/// `x + k·c`, one RK4 stage argument.
#[inline(always)]
fn stage(x: &[f64; 6], k: &[f64; 6], c: f64) -> [f64; 6] {
    std::array::from_fn(|i| x[i] + k[i] * c)
}

/// Classical RK4 on plain arrays; the same arithmetic, in the same order, as the textbook
/// `x + (k1 + 2 k2 + 2 k3 + k4) h/6`.
#[inline(always)]
fn rk4_arr(b: &Lumped, g: f64, x: &[f64; 6], force: f64, h: f64) -> [f64; 6] {
    rk4_at(b, g, x, &Trig::of(x[1], x[2]), force, h)
}

/// [`rk4_arr`] with the sines and cosines `t` of `x` (its first stage's) given.
#[inline(always)]
fn rk4_at(b: &Lumped, g: f64, x: &[f64; 6], t: &Trig, force: f64, h: f64) -> [f64; 6] {
    let half = h / 2.0;
    let k1 = derivatives_at(b, g, x, t, force);
    let k2 = derivatives_arr(b, g, &stage(x, &k1, half), force);
    let k3 = derivatives_arr(b, g, &stage(x, &k2, half), force);
    let k4 = derivatives_arr(b, g, &stage(x, &k3, h), force);
    let sixth = h / 6.0;
    std::array::from_fn(|i| x[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * sixth)
}

/// State derivative ẋ = f(x, F) with F the total horizontal force on the cart (N).
pub fn derivatives(b: &Lumped, g: f64, x: &Vector6<f64>, force: f64) -> Vector6<f64> {
    Vector6::from(derivatives_arr(b, g, &(*x).into(), force))
}

/// One classical RK4 step of length `h` with the force held constant.
pub fn rk4_step(b: &Lumped, g: f64, x: &Vector6<f64>, force: f64, h: f64) -> Vector6<f64> {
    Vector6::from(rk4_arr(b, g, &(*x).into(), force, h))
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
    integrate_from(b, g, x, &Trig::of_state(x), force, h, substeps)
}

/// [`integrate`] with `trig`, the sines and cosines of `x` ([`Trig::of_state`]), given: the same
/// result, bit for bit, without computing them again.
pub fn integrate_from(
    b: &Lumped,
    g: f64,
    x: &Vector6<f64>,
    trig: &Trig,
    force: f64,
    h: f64,
    substeps: u32,
) -> Vector6<f64> {
    debug_assert!(
        trig.same_bits(&Trig::of_state(x)),
        "integrate_from: `trig` is not Trig::of_state(x)"
    );
    let n = substeps.max(1);
    let dt = h / n as f64;
    let mut state: [f64; 6] = (*x).into();
    // One RK4 body for every substep, the first with the given sines and cosines, later ones
    // with those of their own start. (A separate first step, as before, held a second inlined
    // copy of the RK4 body: 6.2 KiB of hot code instead of 3.5, in a closed loop whose hot code
    // shares a 32 KiB instruction cache with the master and the other FMUs; docs/performance.md.)
    let mut t = *trig;
    for i in 0..n {
        if i > 0 {
            t = Trig::of(state[1], state[2]);
        }
        state = rk4_at(b, g, &state, &t, force, dt);
    }
    Vector6::from(state)
}

/// Total mechanical energy T + P (J), potential energy zero at the pivot height.
pub fn energy(b: &Lumped, g: f64, x: &Vector6<f64>) -> f64 {
    energy_from(b, g, x, &Trig::of_state(x))
}

/// [`energy`] with `t`, the sines and cosines of `x` ([`Trig::of_state`]), given.
pub fn energy_from(b: &Lumped, g: f64, x: &Vector6<f64>, t: &Trig) -> f64 {
    debug_assert!(
        t.same_bits(&Trig::of_state(x)),
        "energy_from: `t` is not Trig::of_state(x)"
    );
    let (v0, v1, v2) = (x[3], x[4], x[5]);
    let (d01, d02, d12) = (b.b2 * t.c1, b.b3 * t.c2, b.b5 * t.c12);
    // q̇ᵀ D q̇ written out for the symmetric D
    let quad = b.b1 * v0 * v0
        + b.b4 * v1 * v1
        + b.b6 * v2 * v2
        + 2.0 * (d01 * v0 * v1 + d02 * v0 * v2 + d12 * v1 * v2);
    let potential = g * (b.b2 * t.c1 + b.b3 * t.c2);
    0.5 * quad + potential
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use nalgebra::Vector3;
    use std::f64::consts::PI;

    /// The previous implementation, kept as the reference of the closed-form kernel: D(q) built
    /// as a nalgebra matrix, six separate trigonometric calls, a Cholesky solve, nalgebra RK4.
    mod reference {
        use super::super::Lumped;
        use nalgebra::{Matrix3, Vector3, Vector6};

        pub fn derivatives(b: &Lumped, g: f64, x: &Vector6<f64>, force: f64) -> Vector6<f64> {
            let (s1, s2, s12) = (x[1].sin(), x[2].sin(), (x[1] - x[2]).sin());
            let (c1, c2, c12) = (x[1].cos(), x[2].cos(), (x[1] - x[2]).cos());
            let (w1, w2) = (x[4], x[5]);
            let d = Matrix3::new(
                b.b1,
                b.b2 * c1,
                b.b3 * c2,
                b.b2 * c1,
                b.b4,
                b.b5 * c12,
                b.b3 * c2,
                b.b5 * c12,
                b.b6,
            );
            let c_qdot = Vector3::new(
                -b.b2 * s1 * w1 * w1 - b.b3 * s2 * w2 * w2,
                b.b5 * s12 * w2 * w2,
                -b.b5 * s12 * w1 * w1,
            );
            let gravity = Vector3::new(0.0, -b.b2 * g * s1, -b.b3 * g * s2);
            let rhs = Vector3::new(force, 0.0, 0.0) - c_qdot - gravity;
            let qdd = d.cholesky().expect("D is SPD").solve(&rhs);
            Vector6::new(x[3], x[4], x[5], qdd[0], qdd[1], qdd[2])
        }

        pub fn integrate(
            b: &Lumped,
            g: f64,
            x: &Vector6<f64>,
            force: f64,
            h: f64,
            n: u32,
        ) -> Vector6<f64> {
            let dt = h / n as f64;
            let mut x = *x;
            for _ in 0..n {
                let k1 = derivatives(b, g, &x, force);
                let k2 = derivatives(b, g, &(x + k1 * (dt / 2.0)), force);
                let k3 = derivatives(b, g, &(x + k2 * (dt / 2.0)), force);
                let k4 = derivatives(b, g, &(x + k3 * dt), force);
                x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            }
            x
        }

        pub fn energy(b: &Lumped, g: f64, x: &Vector6<f64>) -> f64 {
            let (c1, c2, c12) = (x[1].cos(), x[2].cos(), (x[1] - x[2]).cos());
            let d = Matrix3::new(
                b.b1,
                b.b2 * c1,
                b.b3 * c2,
                b.b2 * c1,
                b.b4,
                b.b5 * c12,
                b.b3 * c2,
                b.b5 * c12,
                b.b6,
            );
            let qd = Vector3::new(x[3], x[4], x[5]);
            0.5 * qd.dot(&(d * qd)) + g * (b.b2 * c1 + b.b3 * c2)
        }
    }

    /// A random state: cart ±2 m, angles ±π (and a few beyond a turn), rates ±20 (cart ±5 m/s).
    fn random_state(rng: &mut Rng) -> Vector6<f64> {
        let wide = if rng.uniform(0.0, 1.0) < 0.1 {
            3.0
        } else {
            1.0
        };
        Vector6::new(
            rng.uniform(-2.0, 2.0),
            wide * rng.uniform(-PI, PI),
            wide * rng.uniform(-PI, PI),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(-20.0, 20.0),
        )
    }

    /// The default plant, the paper's L2 = 0.3 m variant, and two lopsided mass distributions
    /// (worse conditioned D).
    fn plants() -> Vec<PlantParams> {
        let p = PlantParams::default();
        vec![
            p,
            PlantParams { l2_len: 0.3, ..p },
            PlantParams {
                m0: 20.0,
                j2: 1e-4,
                ..p
            },
            PlantParams {
                m0: 0.05,
                m1: 2.0,
                l1_len: 1.0,
                ..p
            },
        ]
    }

    fn rel_diff(a: &Vector6<f64>, b: &Vector6<f64>) -> f64 {
        (a - b).amax() / b.amax().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn closed_form_derivatives_match_the_cholesky_reference_on_random_states() {
        let mut rng = Rng(7);
        let mut worst: f64 = 0.0;
        for p in plants() {
            let b = p.lumped();
            for _ in 0..50_000 {
                let x = random_state(&mut rng);
                let f = rng.uniform(-200.0, 200.0);
                let (new, old) = (
                    derivatives(&b, p.g, &x, f),
                    reference::derivatives(&b, p.g, &x, f),
                );
                worst = worst.max(rel_diff(&new, &old));
                // the acceleration part on its own, relative to its own size
                let acc = (new - old).rows(3, 3).amax() / old.rows(3, 3).amax();
                worst = worst.max(acc);
            }
        }
        eprintln!("derivatives: worst relative deviation {worst:e}");
        assert!(worst <= 1e-12, "worst relative deviation {worst:e}");
    }

    /// max over a run of ‖x − x_ref‖∞, relative to the largest ‖x_ref‖∞ of the run.
    fn run_deviation(
        p: &PlantParams,
        x0: Vector6<f64>,
        seconds: f64,
        law: impl Fn(&Vector6<f64>, f64) -> f64,
    ) -> f64 {
        let b = p.lumped();
        let (h, n) = (1e-3, (seconds / 1e-3).round() as usize);
        let (mut x, mut xr) = (x0, x0);
        let (mut dev, mut scale): (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            let t = i as f64 * h;
            // each trajectory gets its own command, as in a real closed loop
            let (u, ur) = (law(&x, t), law(&xr, t));
            x = integrate(&b, p.g, &x, u, h, 2);
            xr = reference::integrate(&b, p.g, &xr, ur, h, 2);
            dev = dev.max((x - xr).amax());
            scale = scale.max(xr.amax());
        }
        assert!(x.iter().all(|v| v.is_finite()));
        dev / scale
    }

    #[test]
    fn closed_loop_integration_over_10_s_matches_the_cholesky_reference() {
        // u = −K x (held over each 1 ms) with the designed LQR gain, from random starts up to
        // 0.15 rad and 1 rad/s: the loop is contracting, so rounding differences cannot grow.
        let ctl = crate::control::Controller::new(&Default::default()).expect("LQR design");
        let k = Vector6::from(ctl.gain());
        let p = PlantParams::default();
        let mut rng = Rng(3);
        let mut worst: f64 = 0.0;
        for _ in 0..10 {
            let x0 = Vector6::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.15, 0.15),
                rng.uniform(-0.15, 0.15),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            );
            worst = worst.max(run_deviation(&p, x0, 10.0, |x, _| -k.dot(x)));
        }
        eprintln!("closed loop, 10 s: worst relative deviation {worst:e}");
        assert!(worst <= 1e-12, "worst relative deviation {worst:e}");
    }

    #[test]
    fn open_loop_integration_over_10_s_matches_the_cholesky_reference() {
        // Swinging about the hanging equilibrium (θ = π), forced by a cart push: regular motion,
        // so differences grow at most slowly. (Chaotic large-angle motion amplifies any rounding
        // difference exponentially, even between two orderings of the same formula; see below.)
        let mut rng = Rng(5);
        let mut worst: f64 = 0.0;
        for p in plants() {
            for _ in 0..3 {
                let x0 = Vector6::new(
                    0.0,
                    PI + rng.uniform(-0.3, 0.3),
                    PI + rng.uniform(-0.3, 0.3),
                    0.0,
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                );
                worst = worst.max(run_deviation(&p, x0, 10.0, |_, t| (3.0 * t).sin()));
            }
        }
        eprintln!("open loop about hanging, 10 s: worst relative deviation {worst:e}");
        assert!(worst <= 1e-12, "worst relative deviation {worst:e}");
    }

    #[test]
    fn single_rk4_steps_from_random_large_states_match_the_cholesky_reference() {
        let mut rng = Rng(13);
        let mut worst: f64 = 0.0;
        for p in plants() {
            let b = p.lumped();
            for _ in 0..20_000 {
                let x = random_state(&mut rng);
                let f = rng.uniform(-200.0, 200.0);
                let new = integrate(&b, p.g, &x, f, 1e-3, 2);
                let old = reference::integrate(&b, p.g, &x, f, 1e-3, 2);
                worst = worst.max(rel_diff(&new, &old));
                let one = rk4_step(&b, p.g, &x, f, 1e-3);
                let one_ref = reference::integrate(&b, p.g, &x, f, 1e-3, 1);
                worst = worst.max(rel_diff(&one, &one_ref));
            }
        }
        eprintln!(
            "one 1 ms step (2 RK4, and 1 RK4), large states: worst relative deviation {worst:e}"
        );
        assert!(worst <= 1e-12, "worst relative deviation {worst:e}");
    }

    #[test]
    #[ignore = "measurement for the report, not a property: chaotic motion amplifies rounding"]
    fn chaotic_divergence_between_two_roundings() {
        let p = PlantParams::default();
        for x0 in [
            Vector6::new(0.0, 2.0, -1.0, 0.0, 5.0, -10.0),
            Vector6::new(0.0, PI / 2.0, PI / 2.0, 0.0, 0.0, 0.0),
        ] {
            for secs in [1.0, 2.0, 5.0, 10.0] {
                let d = run_deviation(&p, x0, secs, |_, _| 0.0);
                eprintln!("{x0:?}: {secs} s open loop, relative deviation {d:e}");
            }
        }
    }

    #[test]
    fn energy_matches_the_reference_on_random_states() {
        let mut rng = Rng(11);
        let mut worst: f64 = 0.0;
        for p in plants() {
            let b = p.lumped();
            for _ in 0..20_000 {
                let x = random_state(&mut rng);
                let (new, old) = (energy(&b, p.g, &x), reference::energy(&b, p.g, &x));
                // relative to the kinetic + potential scale (the sum may cancel)
                let scale = 0.5 * (b.b1 * x[3] * x[3] + b.b4 * x[4] * x[4] + b.b6 * x[5] * x[5])
                    + p.g.abs() * (b.b2 + b.b3);
                worst = worst.max((new - old).abs() / scale);
            }
        }
        eprintln!("energy: worst relative deviation {worst:e}");
        assert!(worst <= 1e-12, "worst relative deviation {worst:e}");
    }

    #[test]
    fn integrate_and_energy_from_given_trig_are_bit_identical_to_computing_it() {
        let mut rng = Rng(12);
        for p in plants() {
            let b = p.lumped();
            for i in 0..2_000 {
                let x = random_state(&mut rng);
                let n = 1 + i % 3;
                let t = Trig::of_state(&x);
                // n single RK4 steps, each computing its own sines and cosines
                let mut chained = x;
                for _ in 0..n {
                    chained = rk4_step(&b, p.g, &chained, 1.5, 1e-3 / n as f64);
                }
                let from = integrate_from(&b, p.g, &x, &t, 1.5, 1e-3, n);
                assert_eq!(
                    from.map(f64::to_bits),
                    chained.map(f64::to_bits),
                    "{x:?}, n = {n}"
                );
                assert_eq!(
                    energy_from(&b, p.g, &x, &t).to_bits(),
                    energy(&b, p.g, &x).to_bits()
                );
            }
        }
        // Another state's values: a debug build refuses them (debug_assert), a release build
        // uses them, so the result changes.
        let p = PlantParams::default();
        let b = p.lumped();
        let x = random_state(&mut rng);
        let other = Trig::of_state(&random_state(&mut rng));
        let wrong = std::panic::catch_unwind(|| integrate_from(&b, p.g, &x, &other, 1.5, 1e-3, 2));
        if cfg!(debug_assertions) {
            assert!(wrong.is_err(), "the debug_assert catches a wrong `trig`");
        } else {
            assert_ne!(wrong.unwrap(), integrate(&b, p.g, &x, 1.5, 1e-3, 2));
        }
    }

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
