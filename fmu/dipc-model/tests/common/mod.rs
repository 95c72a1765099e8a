//! Shared closed-loop harness: the nonlinear plant (RK4, 1 ms) under the discrete controller, with
//! the FMU timing (measurement at the end of a step, command held over the next one).
#![allow(dead_code)]

use dipc_model::control::{Controller, ControllerConfig, Measurement};
use dipc_model::plant::{rk4_step, PlantParams};
use nalgebra::Vector6;
use std::f64::consts::PI;

/// A tiny deterministic RNG (SplitMix64) with Box–Muller normals, so tests need no dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

pub struct Outcome {
    /// max |θ1|, |θ2| over the last second
    pub final_angle: f64,
    /// max |θ0| over the last second
    pub final_cart: f64,
    pub max_angle: f64,
    pub max_cart: f64,
    pub max_force: f64,
    pub diverged: bool,
}

/// Run `t_end` seconds from θ1 = θ2 = `angle0`, positions measured with noise of std
/// `noise_std` (rad / m; velocities get 10× that) when > 0.
pub fn simulate(
    cfg: &ControllerConfig,
    angle0: f64,
    t_end: f64,
    noise_std: f64,
    seed: u64,
) -> Outcome {
    let plant = PlantParams::default();
    simulate_on(&plant, cfg, angle0, t_end, noise_std, seed)
}

pub fn simulate_on(
    plant: &PlantParams,
    cfg: &ControllerConfig,
    angle0: f64,
    t_end: f64,
    noise_std: f64,
    seed: u64,
) -> Outcome {
    let b = plant.lumped();
    let h = 1e-3;
    let mut ctl = Controller::new(cfg).expect("design");
    let mut rng = Rng::new(seed);
    let mut x = Vector6::new(0.0, angle0, angle0, 0.0, 0.0, 0.0);
    let mut measure = |x: &Vector6<f64>| {
        let mut y = [x[0], x[1], x[2], x[3], x[4], x[5]];
        if noise_std > 0.0 {
            for (i, v) in y.iter_mut().enumerate() {
                *v += noise_std * if i < 3 { 1.0 } else { 10.0 } * rng.normal();
            }
        }
        Measurement { y, ref_theta0: 0.0 }
    };
    let mut u = ctl.initialize(&measure(&x)).u;
    let n = (t_end / h).round() as usize;
    let tail = (1.0 / h) as usize;
    let mut out = Outcome {
        final_angle: 0.0,
        final_cart: 0.0,
        max_angle: 0.0,
        max_cart: 0.0,
        max_force: u.abs(),
        diverged: false,
    };
    for i in 0..n {
        x = rk4_step(&b, plant.g, &x, u, h);
        if !x.iter().all(|v| v.is_finite()) || x[1].abs() > 3.0 || x[2].abs() > 3.0 {
            out.diverged = true;
            out.final_angle = f64::INFINITY;
            return out;
        }
        u = ctl.update(&measure(&x)).u;
        let ang = x[1].abs().max(x[2].abs());
        out.max_angle = out.max_angle.max(ang);
        out.max_cart = out.max_cart.max(x[0].abs());
        out.max_force = out.max_force.max(u.abs());
        if i >= n.saturating_sub(tail) {
            out.final_angle = out.final_angle.max(ang);
            out.final_cart = out.final_cart.max(x[0].abs());
        }
    }
    out
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "diverged={} final|θ|={:.2e} final|θ0|={:.2e} max|θ|={:.3} max|θ0|={:.3} max|u|={:.1}",
            self.diverged,
            self.final_angle,
            self.final_cart,
            self.max_angle,
            self.max_cart,
            self.max_force
        )
    }
}
