//! The DIPC plant as seen from outside: its variables, and what one communication step does.
//!
//! Physics: `D(q) q̈ + C(q, q̇) q̇ + G(q) = H (u + F_dist)`, Eq. (9) of the paper with the corrected
//! C matrix (ERRATA 4), from `dipc_model::plant`. Each communication step of length h is
//! integrated with n equal classical RK4 steps, n = max(substeps, ceil(h / max_step)), the force
//! held constant: `substeps` fixes the work per step, `max_step` keeps long steps accurate. A step
//! that would need more than [`MAX_RK4_STEPS_PER_STEP`] RK4 steps is refused (`fmi2Error`, the
//! instance unchanged).

use dipc_model::plant::{energy_from, integrate_from, Lumped, PlantParams, Trig};
use fmi2_export::{
    units, Capabilities, DefaultExperimentDef, Model, ModelDef, UnitDef, Values, Var,
};
use nalgebra::Vector6;

/// Value references (Reals; `SUBSTEPS` is the only Integer).
pub mod vr {
    pub const U: u32 = 0;
    pub const F_DIST: u32 = 1;
    pub const SHIFT_THETA0: u32 = 2;
    /// The six states θ0, θ1, θ2, θ̇0, θ̇1, θ̇2 are outputs `STATE..STATE + 6`.
    pub const STATE: u32 = 3;
    pub const ENERGY: u32 = 9;
    pub const M0: u32 = 10;
    pub const M1: u32 = 11;
    pub const M2: u32 = 12;
    pub const L1: u32 = 13;
    pub const L2: u32 = 14;
    pub const J1: u32 = 15;
    pub const J2: u32 = 16;
    pub const G: u32 = 17;
    /// Initial states `theta0_start … dtheta2_start` are `START..START + 6`.
    pub const START: u32 = 18;
    pub const MAX_STEP: u32 = 24;
    /// Integer.
    pub const SUBSTEPS: u32 = 0;
}

const STARTS: &[&str] = &[
    "theta0_start",
    "theta1_start",
    "theta2_start",
    "dtheta0_start",
    "dtheta1_start",
    "dtheta2_start",
];
const ALL_PARAMETERS: &[&str] = &[
    "m0",
    "m1",
    "m2",
    "L1",
    "L2",
    "J1",
    "J2",
    "g",
    "theta0_start",
    "theta1_start",
    "theta2_start",
    "dtheta0_start",
    "dtheta1_start",
    "dtheta2_start",
];

/// The most RK4 steps one communication step may take (bounds the work of one `fmi2DoStep`;
/// a longer step is refused and the instance stays usable).
pub const MAX_RK4_STEPS_PER_STEP: u32 = 1_000_000;

/// Default minimum number of RK4 sub-steps per communication step.
pub const DEFAULT_SUBSTEPS: i32 = 1;
/// Default longest internal RK4 step (s): two RK4 steps per 1 ms communication step. One step per
/// ms would be ~2x cheaper but leaves velocity errors near 1e-8 against a tight reference
/// integration on stiffer parameter sets (tests/test_control_math.py); two keep them near 1e-10.
pub const DEFAULT_MAX_STEP: f64 = 5e-4;

/// The parameters' start values: the library's defaults.
const P: PlantParams = PlantParams::PAPER;

#[rustfmt::skip]
static VARIABLES: &[Var] = &[
    // inputs
    Var::real("u", vr::U).input().unit("N").start(0.0)
        .describe("Control force on the cart"),
    Var::real("F_dist", vr::F_DIST).input().unit("N").start(0.0)
        .describe("External disturbance force on the cart, added to u"),
    Var::real("shift_theta0", vr::SHIFT_THETA0).input().unit("m").start(0.0)
        .describe("Accumulated external displacement of the cart: when it changes between two steps, \
                   the cart position jumps by the change at the start of the next step (the value at \
                   initialization is the baseline)"),
    // outputs: the state
    Var::real("theta0", vr::STATE).output().unit("m").depends_on(&[]).initially_depends_on(&["theta0_start"])
        .describe("Cart position"),
    Var::real("theta1", vr::STATE + 1).output().unit("rad").depends_on(&[]).initially_depends_on(&["theta1_start"])
        .describe("Angle of the first (lower) pendulum from the upright vertical"),
    Var::real("theta2", vr::STATE + 2).output().unit("rad").depends_on(&[]).initially_depends_on(&["theta2_start"])
        .describe("Angle of the second (upper) pendulum from the upright vertical (absolute, not relative to the first)"),
    Var::real("dtheta0", vr::STATE + 3).output().unit("m/s").depends_on(&[]).initially_depends_on(&["dtheta0_start"])
        .describe("Cart velocity"),
    Var::real("dtheta1", vr::STATE + 4).output().unit("rad/s").depends_on(&[]).initially_depends_on(&["dtheta1_start"])
        .describe("Angular velocity of the first pendulum"),
    Var::real("dtheta2", vr::STATE + 5).output().unit("rad/s").depends_on(&[]).initially_depends_on(&["dtheta2_start"])
        .describe("Angular velocity of the second pendulum"),
    Var::real("energy", vr::ENERGY).output().unit("J").depends_on(&[]).initially_depends_on(ALL_PARAMETERS)
        .describe("Total mechanical energy T + V, potential zero at the pivot height (conserved when u = F_dist = 0)"),
    // physical parameters (paper, Section 2; L2 = 0.2 m)
    Var::real("m0", vr::M0).parameter().unit("kg").start(P.m0).describe("Cart mass"),
    Var::real("m1", vr::M1).parameter().unit("kg").start(P.m1).describe("Mass of the first pendulum"),
    Var::real("m2", vr::M2).parameter().unit("kg").start(P.m2).describe("Mass of the second pendulum"),
    Var::real("L1", vr::L1).parameter().unit("m").start(P.l1_len)
        .describe("Length of the first pendulum (centre of mass at L1/2)"),
    Var::real("L2", vr::L2).parameter().unit("m").start(P.l2_len)
        .describe("Length of the second pendulum (centre of mass at L2/2); 0.2 m as in Section 2 of the paper"),
    Var::real("J1", vr::J1).parameter().unit("kg.m2").start(P.j1)
        .describe("Moment of inertia of the first pendulum about its centre of mass"),
    Var::real("J2", vr::J2).parameter().unit("kg.m2").start(P.j2)
        .describe("Moment of inertia of the second pendulum about its centre of mass"),
    Var::real("g", vr::G).parameter().unit("m/s2").start(P.g).describe("Gravitational acceleration"),
    // initial state
    Var::real("theta0_start", vr::START).parameter().unit("m").start(0.0).describe("Initial cart position"),
    Var::real("theta1_start", vr::START + 1).parameter().unit("rad").start(0.0).describe("Initial angle of the first pendulum"),
    Var::real("theta2_start", vr::START + 2).parameter().unit("rad").start(0.0).describe("Initial angle of the second pendulum"),
    Var::real("dtheta0_start", vr::START + 3).parameter().unit("m/s").start(0.0).describe("Initial cart velocity"),
    Var::real("dtheta1_start", vr::START + 4).parameter().unit("rad/s").start(0.0).describe("Initial angular velocity of the first pendulum"),
    Var::real("dtheta2_start", vr::START + 5).parameter().unit("rad/s").start(0.0).describe("Initial angular velocity of the second pendulum"),
    // numerics
    Var::real("max_step", vr::MAX_STEP).parameter().unit("s").start(DEFAULT_MAX_STEP).range(1e-7, 1.0)
        .describe("Longest internal RK4 step: a communication step h is split into \
                   n = max(substeps, ceil(h / max_step)) equal RK4 steps, force held constant"),
    Var::integer("substeps", vr::SUBSTEPS).parameter().start_int(DEFAULT_SUBSTEPS).range_int(1, 100_000)
        .describe("Minimum number of classical RK4 steps per communication step \
                   (n = max(substeps, ceil(h / max_step)))"),
];

static UNITS: &[UnitDef] = &[
    units::N,
    units::J,
    units::KG,
    units::KG_M2,
    units::M,
    units::M_PER_S,
    units::M_PER_S2,
    units::RAD,
    units::RAD_PER_S,
    units::S,
];

static DEFINITION: ModelDef = ModelDef {
    model_name: "DipcPlant",
    model_identifier: "DipcPlant",
    description: "Nonlinear double inverted pendulum on a cart, Eq. (9) of 'Fuzzy LQG with high-gain \
                  observer for robust control of a double inverted pendulum on a cart' with the \
                  corrected C matrix; fixed-step RK4 inside each communication step (see substeps, max_step)",
    author: "dipc project",
    version: env!("CARGO_PKG_VERSION"),
    variables: VARIABLES,
    units: UNITS,
    enumerations: &[],
    log_categories: &[],
    default_experiment: DefaultExperimentDef {
        start_time: 0.0,
        stop_time: 120.0,
        step_size: 0.001,
        tolerance: None,
    },
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
    },
    documentation_html: include_str!("documentation.html"),
};

/// The physical parameters as set.
fn params_from(v: &Values) -> PlantParams {
    PlantParams {
        m0: v.real(vr::M0),
        m1: v.real(vr::M1),
        m2: v.real(vr::M2),
        l1_len: v.real(vr::L1),
        l2_len: v.real(vr::L2),
        j1: v.real(vr::J1),
        j2: v.real(vr::J2),
        g: v.real(vr::G),
    }
}

/// The run-time state of one plant.
#[derive(Debug, Clone, PartialEq)]
pub struct DipcPlant {
    b: Lumped,
    g: f64,
    substeps: u32,
    max_step: f64,
    /// x = [θ0, θ1, θ2, θ̇0, θ̇1, θ̇2]
    x: Vector6<f64>,
    /// The sines and cosines of `x`'s angles, kept from the energy output of the last step for
    /// the first RK4 stage of the next (a cart shift moves θ0 only): one pair of `sincos` calls
    /// per step fewer, the same bits. Set wherever `x` is.
    trig: Trig,
    /// Last seen value of `shift_theta0`; a change moves the cart by the difference.
    last_shift: f64,
    /// The last step size `do_step` took and its RK4 step count ([`Self::rk4_steps_for`]): the
    /// kit's `check_step` and `do_step` ask for the same `h` at every step, so both find it
    /// here instead of dividing and rounding twice per step. It starts as the count for h = 0
    /// (`substeps`, what the formula gives there), a true entry rather than a NaN marker, so the
    /// derived equality stays reflexive.
    last_step: (f64, f64),
}

impl DipcPlant {
    /// Number of RK4 steps for a communication step of length `h`.
    pub fn substeps_for(&self, h: f64) -> u32 {
        Self::steps_of(self.rk4_steps_for(h), self.substeps)
    }

    fn steps_of(rk4_steps: f64, substeps: u32) -> u32 {
        (rk4_steps.min(1e9) as u32).max(substeps)
    }

    /// max(substeps, ceil(h / max_step)) as a float (may exceed every integer type).
    fn rk4_steps_for(&self, h: f64) -> f64 {
        if h == self.last_step.0 {
            return self.last_step.1;
        }
        // The small slack keeps h = k * max_step (up to rounding) at exactly k steps.
        (h / self.max_step * (1.0 - 1e-12))
            .ceil()
            .max(self.substeps as f64)
    }

    /// Set `x` (and its sines and cosines).
    fn set_state(&mut self, x: Vector6<f64>) {
        self.x = x;
        self.trig = Trig::of_state(&x);
    }

    fn write_outputs(&self, v: &mut Values) {
        v.set_real_block(vr::STATE, self.x.as_slice());
        v.set_real(
            vr::ENERGY,
            energy_from(&self.b, self.g, &self.x, &self.trig),
        );
    }
}

impl Model for DipcPlant {
    const DEFINITION: &'static ModelDef = &DEFINITION;

    fn initialize(v: &mut Values) -> Result<Self, String> {
        let p = params_from(v);
        p.validate()?;
        let x = Vector6::from_fn(|i, _| v.real(vr::START + i as u32));
        let substeps = v.integer(vr::SUBSTEPS).max(1) as u32;
        let plant = DipcPlant {
            b: p.lumped(),
            g: p.g,
            substeps,
            max_step: v.real(vr::MAX_STEP),
            x,
            trig: Trig::of_state(&x),
            last_shift: v.real(vr::SHIFT_THETA0),
            last_step: (0.0, substeps as f64),
        };
        plant.write_outputs(v);
        Ok(plant)
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        let n = self.rk4_steps_for(h);
        if n > MAX_RK4_STEPS_PER_STEP as f64 {
            return Err(format!(
                "it would take {n:e} RK4 steps of at most max_step = {} s, more than the {} \
                 one doStep may compute",
                self.max_step, MAX_RK4_STEPS_PER_STEP
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        // The kit calls `check_step` first; this only guards direct users of the rlib (and
        // computes the step count once for both).
        let n = self.rk4_steps_for(h);
        if n > MAX_RK4_STEPS_PER_STEP as f64 {
            return self.check_step(h);
        }
        self.last_step = (h, n);
        let shift = v.real(vr::SHIFT_THETA0);
        if shift != self.last_shift {
            self.x[0] += shift - self.last_shift;
            self.last_shift = shift;
        }
        let force = v.real(vr::U) + v.real(vr::F_DIST);
        let x = integrate_from(
            &self.b,
            self.g,
            &self.x,
            &self.trig,
            force,
            h,
            Self::steps_of(n, self.substeps),
        );
        self.set_state(x);
        self.write_outputs(v);
        Ok(())
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.extend(self.x.iter());
        out.push(self.last_shift);
    }

    fn restore_state(&mut self, saved: &[f64]) -> Result<(), String> {
        if saved.len() != 7 {
            return Err(format!("expected 7 state values, got {}", saved.len()));
        }
        self.set_state(Vector6::from_column_slice(&saved[..6]));
        self.last_shift = saved[6];
        Ok(())
    }
}

/// The plant's [`ModelDef`] (for tests and tools linking the rlib).
pub fn definition() -> &'static ModelDef {
    &DEFINITION
}

/// Names of the six state outputs, in state order.
pub const STATE_NAMES: [&str; 6] = [
    "theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2",
];
/// Names of the six initial-state parameters, in state order.
pub const START_NAMES: &[&str] = STARTS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_start_values_are_the_library_defaults() {
        let v = Values::from_start(definition());
        assert_eq!(params_from(&v), PlantParams::default());
    }
}
