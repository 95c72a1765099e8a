//! The controller as seen from outside: its variables, and what one communication step does.
//!
//! Timing (Gauss–Seidel master, plant stepped first): before `doStep(t, h)` the master sets the
//! inputs to the measurements at the END of the step, t + h. `doStep(t, h)` then runs the
//! controller update for time t + h and writes `u`, the command to hold over [t + h, t + 2h).
//! At ExitInitializationMode the controller is designed. If the master set a measurement input
//! during initialization, the estimator starts from it and u(t0) follows from the law. If not, x̂
//! and u(t0) are 0 and the first `doStep` starts the estimator from the measurement it brings
//! (docs/controller.md, "Initialization"). h must be a positive integer multiple m of Ts, m ≤ 1e6 (otherwise
//! `fmi2DoStep` refuses the step and the instance stays usable): the estimators advance
//! m samples (HGO along the straight line between the previous and the new measurement, Kalman
//! m − 1 predictions and one correction) and the law runs once.

use dipc_model::control::{
    Controller, ControllerConfig, Estimator, FuzzyConfig, GainSource, HgoConfig, KalmanConfig, Law,
    Measurement, STATE_LEN,
};
use dipc_model::plant::PlantParams;
use fmi2_export::{
    units, Capabilities, Causality, DefaultExperimentDef, EnumDef, Initial, Model, ModelDef,
    UnitDef, Values, Var, Variability,
};

/// Value references. Reals are listed below; Integers: `LAW`, `ESTIMATOR`; Booleans:
/// `USE_EXPLICIT_GAIN`, `FUZZY_AUTO_SCALE`.
pub mod vr {
    /// y_theta0, y_theta1, y_theta2, y_dtheta0, y_dtheta1, y_dtheta2
    pub const Y: u32 = 0;
    pub const REF_THETA0: u32 = 6;
    pub const U: u32 = 7;
    /// xhat_theta0 … xhat_dtheta2
    pub const XHAT: u32 = 8;
    pub const FUZZY_E: u32 = 14;
    pub const FUZZY_EC: u32 = 15;
    pub const TS: u32 = 16;
    /// Q1 … Q6
    pub const Q: u32 = 17;
    pub const R: u32 = 23;
    /// K1 … K6
    pub const K: u32 = 24;
    pub const K_E: u32 = 30;
    pub const K_EC: u32 = 31;
    pub const K_U: u32 = 32;
    pub const FUZZY_UNIVERSE: u32 = 33;
    pub const FUZZY_WIDTH: u32 = 34;
    pub const ALPHA1: u32 = 35;
    pub const ALPHA2: u32 = 36;
    pub const EPS: u32 = 37;
    pub const KF_Q_FORCE: u32 = 38;
    /// kf_q_state1 … 6
    pub const KF_Q_STATE: u32 = 39;
    /// kf_r1 … 6
    pub const KF_R: u32 = 45;
    /// design_m0, design_m1, design_m2, design_L1, design_L2, design_J1, design_J2, design_g
    pub const DESIGN: u32 = 51;
    pub const FORCE_LIMIT: u32 = 59;
    /// K_used1 … 6 (calculated parameters)
    pub const K_USED: u32 = 60;
    pub const K_E_USED: u32 = 66;
    pub const K_EC_USED: u32 = 67;
    pub const K_U_USED: u32 = 68;
    /// Integers: the enumerations `law`, `estimator` and their Integer forms `law_code`,
    /// `estimator_code` (own value references: FMI 2.0 forbids two parameters in one alias set)
    pub const LAW: u32 = 0;
    pub const ESTIMATOR: u32 = 1;
    pub const LAW_CODE: u32 = 2;
    pub const ESTIMATOR_CODE: u32 = 3;
    /// Booleans
    pub const USE_EXPLICIT_GAIN: u32 = 0;
    pub const FUZZY_AUTO_SCALE: u32 = 1;
}

/// The parameters' start values: the library's defaults.
const D: ControllerConfig = ControllerConfig::DEFAULT;

const fn calculated(v: Var) -> Var {
    Var {
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Calculated),
        ..v
    }
}

#[rustfmt::skip]
static VARIABLES: &[Var] = &[
    // inputs
    Var::real("y_theta0", vr::Y).input().unit("m").start(0.0).describe("Measured cart position"),
    Var::real("y_theta1", vr::Y + 1).input().unit("rad").start(0.0).describe("Measured angle of the first pendulum"),
    Var::real("y_theta2", vr::Y + 2).input().unit("rad").start(0.0).describe("Measured angle of the second pendulum"),
    Var::real("y_dtheta0", vr::Y + 3).input().unit("m/s").start(0.0)
        .describe("Measured cart velocity; ignored by the estimators hgo and hgo_kalman"),
    Var::real("y_dtheta1", vr::Y + 4).input().unit("rad/s").start(0.0)
        .describe("Measured angular velocity of the first pendulum; ignored by hgo and hgo_kalman"),
    Var::real("y_dtheta2", vr::Y + 5).input().unit("rad/s").start(0.0)
        .describe("Measured angular velocity of the second pendulum; ignored by hgo and hgo_kalman"),
    Var::real("ref_theta0", vr::REF_THETA0).input().unit("m").start(0.0)
        .describe("Cart position set point: the law acts on xhat − [ref_theta0, 0, 0, 0, 0, 0]"),
    // outputs
    Var::real("u", vr::U).output().discrete().unit("N").depends_on(&[])
        .describe("Force command for time t+h, to hold until the next communication point (after force_limit)"),
    Var::real("xhat_theta0", vr::XHAT).output().discrete().unit("m").depends_on(&[]).describe("Estimated cart position used by the law"),
    Var::real("xhat_theta1", vr::XHAT + 1).output().discrete().unit("rad").depends_on(&[]).describe("Estimated angle of the first pendulum used by the law"),
    Var::real("xhat_theta2", vr::XHAT + 2).output().discrete().unit("rad").depends_on(&[]).describe("Estimated angle of the second pendulum used by the law"),
    Var::real("xhat_dtheta0", vr::XHAT + 3).output().discrete().unit("m/s").depends_on(&[]).describe("Estimated cart velocity used by the law"),
    Var::real("xhat_dtheta1", vr::XHAT + 4).output().discrete().unit("rad/s").depends_on(&[]).describe("Estimated angular velocity of the first pendulum used by the law"),
    Var::real("xhat_dtheta2", vr::XHAT + 5).output().discrete().unit("rad/s").depends_on(&[]).describe("Estimated angular velocity of the second pendulum used by the law"),
    Var::real("fuzzy_e", vr::FUZZY_E).output().discrete().depends_on(&[])
        .describe("Fused error e = (K1 e0 + K2 e1 + K3 e2)/K3 of Eq. (14), on the set-point error (input of the FLC before K_E; computed for both laws, used by FLQR)"),
    Var::real("fuzzy_ec", vr::FUZZY_EC).output().discrete().depends_on(&[])
        .describe("Fused error change ec = (K4 e3 + K5 e4 + K6 e5)/K6 of Eq. (14) (before K_EC; used by FLQR)"),
    // sampling
    Var::real("Ts", vr::TS).parameter().unit("s").start(D.ts).range(1e-6, 10.0)
        .describe("Sample period; every communication step must be a positive integer multiple of it"),
    // LQR design
    Var::real("Q1", vr::Q).parameter().start(D.q[0]).describe("LQR state weight on theta0 (diagonal of Q)"),
    Var::real("Q2", vr::Q + 1).parameter().start(D.q[1]).describe("LQR state weight on theta1"),
    Var::real("Q3", vr::Q + 2).parameter().start(D.q[2]).describe("LQR state weight on theta2"),
    Var::real("Q4", vr::Q + 3).parameter().start(D.q[3]).describe("LQR state weight on dtheta0"),
    Var::real("Q5", vr::Q + 4).parameter().start(D.q[4]).describe("LQR state weight on dtheta1"),
    Var::real("Q6", vr::Q + 5).parameter().start(D.q[5]).describe("LQR state weight on dtheta2"),
    Var::real("R", vr::R).parameter().start(D.r).describe("LQR input weight (> 0)"),
    Var::real("K1", vr::K).parameter().start(D.k_explicit[0]).describe("Explicit gain on theta0 (used when use_explicit_gain); default: the paper's printed K"),
    Var::real("K2", vr::K + 1).parameter().start(D.k_explicit[1]).describe("Explicit gain on theta1"),
    Var::real("K3", vr::K + 2).parameter().start(D.k_explicit[2]).describe("Explicit gain on theta2"),
    Var::real("K4", vr::K + 3).parameter().start(D.k_explicit[3]).describe("Explicit gain on dtheta0"),
    Var::real("K5", vr::K + 4).parameter().start(D.k_explicit[4]).describe("Explicit gain on dtheta1"),
    Var::real("K6", vr::K + 5).parameter().start(D.k_explicit[5]).describe("Explicit gain on dtheta2"),
    // fuzzy
    Var::real("K_E", vr::K_E).parameter().start(D.fuzzy.k_e)
        .describe("FLC input scaling of e (paper: 3; default 0.2 recovers from pi/6)"),
    Var::real("K_EC", vr::K_EC).parameter().start(D.fuzzy.k_ec)
        .describe("FLC input scaling of ec (paper: 0.3); ignored when fuzzy_auto_scale"),
    Var::real("K_U", vr::K_U).parameter().start(D.fuzzy.k_u)
        .describe("FLC output scaling (paper: 32); ignored when fuzzy_auto_scale. u = -K_U * FLC(K_E e, K_EC ec)"),
    Var::real("fuzzy_universe", vr::FUZZY_UNIVERSE).parameter().start(D.fuzzy.universe)
        .describe("Half-width U of the FLC universe [-U, U] (inputs clamped to it; output sets on it)"),
    Var::real("fuzzy_width", vr::FUZZY_WIDTH).parameter().start(D.fuzzy.width)
        .describe("Half-width of the seven triangular sets in units of their spacing U/3 (> 0.5; 1 = neighbours cross at 0.5)"),
    // HGO
    Var::real("alpha1", vr::ALPHA1).parameter().start(D.hgo.alpha1).describe("HGO gain alpha1 (Section 3.3)"),
    Var::real("alpha2", vr::ALPHA2).parameter().start(D.hgo.alpha2).describe("HGO gain alpha2 (Section 3.3)"),
    Var::real("eps", vr::EPS).parameter().start(D.hgo.eps).describe("HGO epsilon; poles of s^2 + (alpha2/eps) s + alpha1/eps^2"),
    // Kalman
    Var::real("kf_q_force", vr::KF_Q_FORCE).parameter().start(D.kalman.q_force)
        .describe("Kalman: PSD of white process noise entering with the force (N^2 s)"),
    Var::real("kf_q_state1", vr::KF_Q_STATE).parameter().start(D.kalman.q_state[0]).describe("Kalman: PSD of process noise added to d(theta0)/dt"),
    Var::real("kf_q_state2", vr::KF_Q_STATE + 1).parameter().start(D.kalman.q_state[1]).describe("Kalman: PSD of process noise added to d(theta1)/dt"),
    Var::real("kf_q_state3", vr::KF_Q_STATE + 2).parameter().start(D.kalman.q_state[2]).describe("Kalman: PSD of process noise added to d(theta2)/dt"),
    Var::real("kf_q_state4", vr::KF_Q_STATE + 3).parameter().start(D.kalman.q_state[3]).describe("Kalman: PSD of process noise added to d(dtheta0)/dt"),
    Var::real("kf_q_state5", vr::KF_Q_STATE + 4).parameter().start(D.kalman.q_state[4]).describe("Kalman: PSD of process noise added to d(dtheta1)/dt"),
    Var::real("kf_q_state6", vr::KF_Q_STATE + 5).parameter().start(D.kalman.q_state[5]).describe("Kalman: PSD of process noise added to d(dtheta2)/dt"),
    Var::real("kf_r1", vr::KF_R).parameter().start(D.kalman.r[0]).describe("Kalman: variance of the theta0 measurement (the HGO's with hgo_kalman)"),
    Var::real("kf_r2", vr::KF_R + 1).parameter().start(D.kalman.r[1]).describe("Kalman: variance of the theta1 measurement"),
    Var::real("kf_r3", vr::KF_R + 2).parameter().start(D.kalman.r[2]).describe("Kalman: variance of the theta2 measurement"),
    Var::real("kf_r4", vr::KF_R + 3).parameter().start(D.kalman.r[3]).describe("Kalman: variance of the dtheta0 measurement (HGO estimate with hgo_kalman)"),
    Var::real("kf_r5", vr::KF_R + 4).parameter().start(D.kalman.r[4]).describe("Kalman: variance of the dtheta1 measurement"),
    Var::real("kf_r6", vr::KF_R + 5).parameter().start(D.kalman.r[5]).describe("Kalman: variance of the dtheta2 measurement"),
    // design model
    Var::real("design_m0", vr::DESIGN).parameter().unit("kg").start(D.design.m0).describe("Design model: cart mass"),
    Var::real("design_m1", vr::DESIGN + 1).parameter().unit("kg").start(D.design.m1).describe("Design model: first pendulum mass"),
    Var::real("design_m2", vr::DESIGN + 2).parameter().unit("kg").start(D.design.m2).describe("Design model: second pendulum mass"),
    Var::real("design_L1", vr::DESIGN + 3).parameter().unit("m").start(D.design.l1_len).describe("Design model: first pendulum length"),
    Var::real("design_L2", vr::DESIGN + 4).parameter().unit("m").start(D.design.l2_len).describe("Design model: second pendulum length"),
    Var::real("design_J1", vr::DESIGN + 5).parameter().unit("kg.m2").start(D.design.j1).describe("Design model: first pendulum inertia"),
    Var::real("design_J2", vr::DESIGN + 6).parameter().unit("kg.m2").start(D.design.j2).describe("Design model: second pendulum inertia"),
    Var::real("design_g", vr::DESIGN + 7).parameter().unit("m/s2").start(D.design.g).describe("Design model: gravitational acceleration"),
    Var::real("force_limit", vr::FORCE_LIMIT).parameter().unit("N").start(D.force_limit)
        .describe("|u| is limited to this value when > 0 (0 = no limit)"),
    // calculated parameters
    calculated(Var::real("K_used1", vr::K_USED).describe("Gain in use on theta0 (u = -K x for LQR)")),
    calculated(Var::real("K_used2", vr::K_USED + 1).describe("Gain in use on theta1")),
    calculated(Var::real("K_used3", vr::K_USED + 2).describe("Gain in use on theta2")),
    calculated(Var::real("K_used4", vr::K_USED + 3).describe("Gain in use on dtheta0")),
    calculated(Var::real("K_used5", vr::K_USED + 4).describe("Gain in use on dtheta1")),
    calculated(Var::real("K_used6", vr::K_USED + 5).describe("Gain in use on dtheta2")),
    calculated(Var::real("K_E_used", vr::K_E_USED).describe("FLC input scaling of e in use")),
    calculated(Var::real("K_EC_used", vr::K_EC_USED).describe("FLC input scaling of ec in use (derived when fuzzy_auto_scale)")),
    calculated(Var::real("K_U_used", vr::K_U_USED).describe("FLC output scaling in use (derived when fuzzy_auto_scale)")),
    // structure
    Var::enumeration("law", vr::LAW, "ControlLaw").parameter().start_int(D.law as i32)
        .describe("Control law: LQR (u = -K (xhat - xref)) or FLQR (u = -K_U FLC(K_E e, K_EC ec))"),
    Var::enumeration("estimator", vr::ESTIMATOR, "Estimator").parameter().start_int(D.estimator as i32)
        .describe("State estimator: none (measurements used directly), kalman (all six measured), hgo (positions only), hgo_kalman (HGO then Kalman, Fig. 5)"),
    Var::integer("law_code", vr::LAW_CODE).parameter().start_int(D.law as i32).range_int(1, 2)
        .describe("Integer form of law for importers without Enumerations (OSP libcosim): 1 = LQR, 2 = FLQR; when set, it decides the law (setting law and law_code to different codes is an error)"),
    Var::integer("estimator_code", vr::ESTIMATOR_CODE).parameter().start_int(D.estimator as i32).range_int(1, 4)
        .describe("Integer form of estimator: 1 = none, 2 = kalman, 3 = hgo, 4 = hgo_kalman; when set, it decides the estimator (setting estimator and estimator_code to different codes is an error)"),
    Var::boolean("use_explicit_gain", vr::USE_EXPLICIT_GAIN).parameter().start_bool(matches!(D.gain_source, GainSource::Explicit))
        .describe("Use K1..K6 instead of the LQR design from Q1..Q6, R"),
    Var::boolean("fuzzy_auto_scale", vr::FUZZY_AUTO_SCALE).parameter().start_bool(D.fuzzy.auto_scale)
        .describe("Derive K_EC = K_E K6/K3 and K_U = K3/(g0 K_E), g0 the FLC slope at 0 along an axis, so the FLQR has the LQR's slope along each input axis at the origin (min-max inference is not additive off the axes); false uses K_EC and K_U as set"),
];

static ENUMS: &[EnumDef] = &[
    EnumDef {
        name: "ControlLaw",
        description: "State-feedback law",
        items: &[
            ("LQR", 1, "linear quadratic regulator"),
            ("FLQR", 2, "fuzzy LQR (Section 3.1)"),
        ],
    },
    EnumDef {
        name: "Estimator",
        description: "Where the state used by the law comes from",
        items: &[
            ("none", 1, "measurements used directly"),
            (
                "kalman",
                2,
                "steady-state Kalman filter on all six measurements",
            ),
            ("hgo", 3, "high-gain observer on the three positions"),
            (
                "hgo_kalman",
                4,
                "HGO outputs filtered by the Kalman filter (Fig. 5)",
            ),
        ],
    },
];

static UNITS: &[UnitDef] = &[
    units::N,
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
    model_name: "FlqgController",
    model_identifier: "FlqgController",
    description: "Discrete-time LQR / fuzzy LQR with Kalman filter and high-gain observer for the \
                  double inverted pendulum on a cart, sampled at Ts. Timing: set the inputs to the \
                  measurements at t+h, then doStep(t, h) computes u for t+h (hold it until the next \
                  point); ExitInitializationMode designs the controller. The estimator starts from \
                  the first measurement it receives: with y_* set during initialization u(t0) \
                  acts on it, otherwise u(t0) = 0 and the first doStep starts the estimator. h \
                  must be an integer multiple of Ts.",
    author: "dipc project",
    version: env!("CARGO_PKG_VERSION"),
    variables: VARIABLES,
    units: UNITS,
    enumerations: ENUMS,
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

/// The code of a structural choice given by an Enumeration parameter and its Integer form: the
/// Integer form when the importer set it, else the Enumeration. Both set to different codes is
/// refused: an experiment cannot ask for two laws.
fn structure(
    v: &Values,
    (e_name, e_vr): (&str, u32),
    (i_name, i_vr): (&str, u32),
) -> Result<i32, String> {
    let (e, i) = (v.integer(e_vr), v.integer(i_vr));
    match (v.integer_was_set(e_vr), v.integer_was_set(i_vr)) {
        (true, true) if e != i => Err(format!(
            "{e_name} = {e} and {i_name} = {i} disagree ({i_name} is the Integer form of \
             {e_name}; set one of them, or both to the same code)"
        )),
        (_, true) => Ok(i),
        _ => Ok(e),
    }
}

/// Read the whole configuration from the parameters.
pub fn config_from(v: &Values) -> Result<ControllerConfig, String> {
    let r6 = |base: u32| -> [f64; 6] { std::array::from_fn(|i| v.real(base + i as u32)) };
    let law = match structure(v, ("law", vr::LAW), ("law_code", vr::LAW_CODE))? {
        1 => Law::Lqr,
        2 => Law::Flqr,
        x => return Err(format!("law = {x} is not a ControlLaw")),
    };
    let estimator = match structure(
        v,
        ("estimator", vr::ESTIMATOR),
        ("estimator_code", vr::ESTIMATOR_CODE),
    )? {
        1 => Estimator::None,
        2 => Estimator::Kalman,
        3 => Estimator::Hgo,
        4 => Estimator::HgoKalman,
        x => return Err(format!("estimator = {x} is not an Estimator")),
    };
    Ok(ControllerConfig {
        law,
        estimator,
        ts: v.real(vr::TS),
        design: PlantParams {
            m0: v.real(vr::DESIGN),
            m1: v.real(vr::DESIGN + 1),
            m2: v.real(vr::DESIGN + 2),
            l1_len: v.real(vr::DESIGN + 3),
            l2_len: v.real(vr::DESIGN + 4),
            j1: v.real(vr::DESIGN + 5),
            j2: v.real(vr::DESIGN + 6),
            g: v.real(vr::DESIGN + 7),
        },
        q: r6(vr::Q),
        r: v.real(vr::R),
        gain_source: if v.boolean(vr::USE_EXPLICIT_GAIN) {
            GainSource::Explicit
        } else {
            GainSource::Design
        },
        k_explicit: r6(vr::K),
        fuzzy: FuzzyConfig {
            k_e: v.real(vr::K_E),
            k_ec: v.real(vr::K_EC),
            k_u: v.real(vr::K_U),
            auto_scale: v.boolean(vr::FUZZY_AUTO_SCALE),
            universe: v.real(vr::FUZZY_UNIVERSE),
            width: v.real(vr::FUZZY_WIDTH),
        },
        hgo: HgoConfig {
            alpha1: v.real(vr::ALPHA1),
            alpha2: v.real(vr::ALPHA2),
            eps: v.real(vr::EPS),
        },
        kalman: KalmanConfig {
            q_force: v.real(vr::KF_Q_FORCE),
            q_state: r6(vr::KF_Q_STATE),
            r: r6(vr::KF_R),
        },
        force_limit: v.real(vr::FORCE_LIMIT),
    })
}

/// The most samples one communication step may span (bounds the work of one `fmi2DoStep`).
pub const MAX_SAMPLES_PER_STEP: u32 = 1_000_000;

/// The run-time state of one controller instance.
#[derive(Debug, Clone)]
pub struct FlqgController {
    ctl: Controller,
    ts: f64,
    /// Has the estimator started from a measurement? False after an initialization in which the
    /// master set none of the measurement inputs: the first `doStep` then starts it from the
    /// measurement it brings (see docs/controller.md, "Initialization").
    seeded: bool,
    /// The last step size `samples_for` accepted and its sample count: the kit's `check_step`
    /// and `do_step` ask for the same `h` at every step, so both find it here instead of
    /// dividing and rounding twice per step (`h` = NaN: none yet).
    last_step: (f64, u32),
}

fn measurement(v: &Values) -> Measurement {
    Measurement {
        y: v.real_block(vr::Y),
        ref_theta0: v.real(vr::REF_THETA0),
    }
}

/// Did the master set any measurement input (`y_*`) since instantiation?
fn measured(v: &Values) -> bool {
    (0..6).any(|i| v.real_was_set(vr::Y + i))
}

impl FlqgController {
    fn write_outputs(&self, v: &mut Values) {
        let o = self.ctl.last_output();
        v.set_real(vr::U, o.u);
        v.set_real_block(vr::XHAT, &o.xhat);
        v.set_real(vr::FUZZY_E, o.fuzzy_e);
        v.set_real(vr::FUZZY_EC, o.fuzzy_ec);
    }

    /// The designed controller (for tools linking the rlib).
    pub fn controller(&self) -> &Controller {
        &self.ctl
    }

    /// Whether the estimator has started from a measurement yet.
    pub fn seeded(&self) -> bool {
        self.seeded
    }

    /// The number of samples m in a communication step of length `h`: `h` must be m·Ts with
    /// 1 ≤ m ≤ [`MAX_SAMPLES_PER_STEP`] (relative tolerance 1e-9).
    pub fn samples_for(&self, h: f64) -> Result<u32, String> {
        if h == self.last_step.0 {
            return Ok(self.last_step.1);
        }
        let ratio = h / self.ts;
        let m = ratio.round();
        if !(m >= 1.0 && (ratio - m).abs() <= 1e-9 * m) {
            return Err(format!(
                "it is not a positive integer multiple of Ts = {}",
                self.ts
            ));
        }
        if m > MAX_SAMPLES_PER_STEP as f64 {
            return Err(format!(
                "it spans {m:e} samples of Ts = {}, more than the {MAX_SAMPLES_PER_STEP} one \
                 doStep may compute",
                self.ts
            ));
        }
        Ok(m as u32)
    }
}

/// Layout of [`Model::save_state`]: the controller's run-time state, the `seeded` flag, then
/// the designed quantities ([`Controller::save_design`]).
const SEEDED_AT: usize = STATE_LEN;
const DESIGN_AT: usize = STATE_LEN + 1;

impl Model for FlqgController {
    const DEFINITION: &'static ModelDef = &DEFINITION;

    fn initialize(v: &mut Values) -> Result<Self, String> {
        let cfg = config_from(v)?;
        let mut ctl =
            Controller::new(&cfg).map_err(|e| format!("controller design failed: {e}"))?;
        for (i, k) in ctl.gain().iter().enumerate() {
            v.set_real(vr::K_USED + i as u32, *k);
        }
        let (ke, kec, ku) = ctl.fuzzy_scalings();
        // NaN scalings (no fuzzy design possible with this gain) would trip the kit's finite
        // check; they only matter for FLQR, which then fails above.
        v.set_real(vr::K_E_USED, ke);
        v.set_real(vr::K_EC_USED, if kec.is_finite() { kec } else { 0.0 });
        v.set_real(vr::K_U_USED, if ku.is_finite() { ku } else { 0.0 });
        // With a measurement at t0 the estimator starts from it and u(t0) is the law's answer;
        // without one there is nothing to estimate from: x̂ = 0 and u(t0) = 0 until the first
        // doStep brings a measurement.
        let seeded = measured(v);
        if seeded {
            ctl.initialize(&measurement(v));
        }
        let m = FlqgController {
            ctl,
            ts: cfg.ts,
            seeded,
            last_step: (f64::NAN, 0),
        };
        m.write_outputs(v);
        Ok(m)
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        self.samples_for(h).map(|_| ())
    }

    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        // The kit calls `check_step` first; this only guards direct users of the rlib.
        let m = self
            .samples_for(h)
            .map_err(|e| format!("communicationStepSize {h}: {e}"))?;
        self.last_step = (h, m);
        if self.seeded {
            self.ctl.update_steps(&measurement(v), m);
        } else {
            // The first measurement this controller receives: start the estimator from it,
            // exactly as an initialization with the inputs set would have at t0.
            self.ctl.initialize(&measurement(v));
            self.seeded = true;
        }
        self.write_outputs(v);
        Ok(())
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.ctl.state());
        out.push(if self.seeded { 1.0 } else { 0.0 });
        self.ctl.save_design(out);
    }

    fn restore_state(&mut self, saved: &[f64]) -> Result<(), String> {
        let n = DESIGN_AT + Controller::design_len(self.ctl.config().estimator);
        if saved.len() != n {
            return Err(format!("expected {n} state values, got {}", saved.len()));
        }
        let s: &[f64; STATE_LEN] = saved[..STATE_LEN].try_into().expect("length checked");
        self.ctl.restore(s);
        self.seeded = saved[SEEDED_AT] != 0.0;
        Ok(())
    }

    /// No design on restore: the configuration comes from the saved parameters, every designed
    /// number from the saved state, so the restored controller is the captured one bit for bit.
    fn from_saved(values: &Values, saved: &[f64]) -> Result<Self, String> {
        let cfg = config_from(values)?;
        if saved.len() < DESIGN_AT {
            return Err(format!(
                "expected at least {DESIGN_AT} state values, got {}",
                saved.len()
            ));
        }
        let ctl = Controller::from_design(&cfg, &saved[DESIGN_AT..])
            .map_err(|e| format!("the saved design does not fit: {e}"))?;
        let mut m = FlqgController {
            ctl,
            ts: cfg.ts,
            seeded: false,
            last_step: (f64::NAN, 0),
        };
        m.restore_state(saved)?;
        Ok(m)
    }
}

/// The controller's [`ModelDef`] (for tests and tools linking the rlib).
pub fn definition() -> &'static ModelDef {
    &DEFINITION
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definition_passes_the_kits_checks() {
        definition().check().unwrap();
    }

    #[test]
    fn fmu_defaults_equal_the_library_defaults() {
        let v = Values::from_start(definition());
        assert_eq!(config_from(&v).unwrap(), ControllerConfig::default());
    }
}
