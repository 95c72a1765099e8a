//! The DipcPlant binary through its C ABI, the way an FMI importer sees it: dlopen the `cdylib`
//! cargo built next to this test (or `$DIPC_PLANT_SO`, e.g. the one extracted from the `.fmu`),
//! read the modelDescription.xml out of it, and exercise every robustness rule of the kit.

use dipc_plant::model::MAX_RK4_STEPS_PER_STEP;
use fmi2_md::ModelDescription;
use fmi2_test_support::harness::{so_path, Api, Callbacks, Fmu, Inst, DISCARD, ERROR, OK};
use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::OnceLock;

unsafe fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        // `libdipc_plant.so` on Linux, `dipc_plant.dll` when the suite runs under wine.
        let file = format!("{DLL_PREFIX}dipc_plant{DLL_SUFFIX}");
        Fmu::load(&so_path("DIPC_PLANT_SO", &file))
    })
}

fn api() -> &'static Api {
    &fmu().api
}

fn md() -> &'static ModelDescription {
    &fmu().md
}

fn vr(name: &str) -> u32 {
    fmu().vr(name)
}

const STATES: [&str; 6] = [
    "theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2",
];

/// What the plant's tests add to the shared instance handle.
trait PlantInst {
    fn states(&self) -> [f64; 6];
    /// `n` steps of `h` from `t0`; returns the states after each step as raw bits.
    fn run(&self, t0: f64, h: f64, n: usize) -> Vec<[u64; 6]>;
}

impl PlantInst for Inst {
    fn states(&self) -> [f64; 6] {
        STATES.map(|n| self.get(n))
    }

    fn run(&self, t0: f64, h: f64, n: usize) -> Vec<[u64; 6]> {
        (0..n)
            .map(|k| {
                let t = t0 + k as f64 * h;
                assert_eq!(self.step(t, h), OK, "step at {t}: {:?}", self.log.take());
                self.states().map(f64::to_bits)
            })
            .collect()
    }
}

fn new_inst(name: &str) -> Inst {
    Inst::new(fmu(), name)
}

/// Instantiated → setup → init → stepComplete, with θ1 = θ2 = `angle`.
fn initialized(name: &str, angle: f64) -> Inst {
    let i = new_inst(name);
    unsafe {
        assert_eq!((api().fmi2SetupExperiment)(i.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(i.set("theta1_start", angle), OK);
        assert_eq!(i.set("theta2_start", angle), OK);
        assert_eq!((api().fmi2EnterInitializationMode)(i.c), OK);
        assert_eq!((api().fmi2ExitInitializationMode)(i.c), OK);
    }
    i
}

const H: f64 = 1e-3;
const DEG30: f64 = std::f64::consts::PI / 6.0;

#[test]
fn platform_and_version_strings() {
    unsafe {
        assert_eq!(cstr((api().fmi2GetVersion)()), "2.0");
        assert_eq!(cstr((api().fmi2GetTypesPlatform)()), "default");
    }
}

#[test]
fn embedded_description_is_the_contract() {
    let md = md();
    assert_eq!(md.cs_identifier(), Some("DipcPlant"));
    for (name, causality, unit) in [
        ("u", fmi2_md::Causality::Input, "N"),
        ("F_dist", fmi2_md::Causality::Input, "N"),
        ("shift_theta0", fmi2_md::Causality::Input, "m"),
        ("theta0", fmi2_md::Causality::Output, "m"),
        ("theta1", fmi2_md::Causality::Output, "rad"),
        ("dtheta0", fmi2_md::Causality::Output, "m/s"),
        ("dtheta2", fmi2_md::Causality::Output, "rad/s"),
        ("J1", fmi2_md::Causality::Parameter, "kg.m2"),
        ("g", fmi2_md::Causality::Parameter, "m/s2"),
    ] {
        let v = md.variable(name).unwrap();
        assert_eq!(v.causality(), causality, "{name}");
        assert_eq!(v.unit(md), Some(unit), "{name}");
    }
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(120.0), Some(0.001))
    );
}

#[test]
fn energy_is_conserved_without_input_through_the_fmu() {
    let i = initialized("energy", DEG30);
    let e0 = i.get("energy");
    let mut worst: f64 = 0.0;
    for k in 0..10_000 {
        assert_eq!(i.step(k as f64 * H, H), OK);
        worst = worst.max((i.get("energy") - e0).abs());
    }
    assert!(worst < 1e-6, "energy drift {worst} J over 10 s");
    // The output `energy` is the energy of the output state (independent formula, here).
    let x = i.states();
    let p = dipc_model::plant::PlantParams::default();
    let (l1, l2) = (p.l1_len / 2.0, p.l2_len / 2.0);
    let (c1, c2, c12) = (x[1].cos(), x[2].cos(), (x[1] - x[2]).cos());
    let kin = 0.5 * (p.m0 + p.m1 + p.m2) * x[3] * x[3]
        + 0.5 * (p.m1 * l1 * l1 + p.j1 + p.m2 * p.l1_len * p.l1_len) * x[4] * x[4]
        + 0.5 * (p.m2 * l2 * l2 + p.j2) * x[5] * x[5]
        + (p.m1 * l1 + p.m2 * p.l1_len) * c1 * x[3] * x[4]
        + p.m2 * l2 * c2 * x[3] * x[5]
        + p.m2 * p.l1_len * l2 * c12 * x[4] * x[5];
    let pot = p.g * ((p.m1 * l1 + p.m2 * p.l1_len) * c1 + p.m2 * l2 * c2);
    assert!((kin + pot - i.get("energy")).abs() < 1e-12);
    assert!(
        x[1].abs() > 0.5 || x[2].abs() > 0.5,
        "the pendulum did swing"
    );
}

#[test]
fn call_sequence_errors_name_the_instance_and_the_function() {
    let i = new_inst("seq-check");
    let a = api();
    unsafe {
        assert_eq!(i.step(0.0, H), ERROR);
        assert!(
            i.log.any("seq-check") && i.log.any("fmi2DoStep"),
            "{:?}",
            i.log.take()
        );
        let mut x = 0.0;
        assert_eq!((a.fmi2GetReal)(i.c, &vr("theta0"), 1, &mut x), ERROR);
        assert_eq!((a.fmi2ExitInitializationMode)(i.c), ERROR);
        assert_eq!((a.fmi2Terminate)(i.c), ERROR);
        assert_eq!((a.fmi2CancelStep)(i.c), ERROR);
        assert!(i.log.any("fmi2CancelStep"));
        assert_eq!((a.fmi2EnterInitializationMode)(i.c), OK);
        assert_eq!((a.fmi2SetupExperiment)(i.c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!((a.fmi2EnterInitializationMode)(i.c), ERROR);
        assert_eq!(i.step(0.0, H), ERROR);
        assert_eq!((a.fmi2ExitInitializationMode)(i.c), OK);
        assert_eq!(i.step(0.0, H), OK);
        assert_eq!((a.fmi2Terminate)(i.c), OK);
        assert_eq!(i.step(H, H), ERROR);
        assert_eq!(i.set("u", 1.0), ERROR);
        // Getters still work after termination, and reset brings back the instantiated state.
        assert_eq!((a.fmi2GetReal)(i.c, &vr("theta0"), 1, &mut x), OK);
        assert_eq!((a.fmi2Reset)(i.c), OK);
        assert_eq!((a.fmi2EnterInitializationMode)(i.c), OK);
    }
    let msgs = i.log.take();
    assert!(msgs
        .iter()
        .all(|m| m.format == "%s" && m.instance == "seq-check"));
    assert!(msgs
        .iter()
        .filter(|m| m.status == ERROR)
        .all(|m| m.category == "logStatusError"));
}

#[test]
fn null_instance_is_an_error_and_freeing_null_is_a_no_op() {
    let a = api();
    let n = std::ptr::null_mut();
    let mut x = 0.0;
    let mut st: *mut c_void = std::ptr::null_mut();
    unsafe {
        (a.fmi2FreeInstance)(n);
        assert_eq!((a.fmi2SetDebugLogging)(n, 1, 0, std::ptr::null()), ERROR);
        assert_eq!((a.fmi2SetupExperiment)(n, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!((a.fmi2EnterInitializationMode)(n), ERROR);
        assert_eq!((a.fmi2ExitInitializationMode)(n), ERROR);
        assert_eq!((a.fmi2Terminate)(n), ERROR);
        assert_eq!((a.fmi2Reset)(n), ERROR);
        assert_eq!((a.fmi2GetReal)(n, &0, 1, &mut x), ERROR);
        assert_eq!((a.fmi2SetReal)(n, &0, 1, &x), ERROR);
        assert_eq!((a.fmi2GetFMUstate)(n, &mut st), ERROR);
        assert_eq!((a.fmi2DoStep)(n, 0.0, H, 1), ERROR);
        assert_eq!((a.fmi2CancelStep)(n), ERROR);
        let mut s = 0;
        assert_eq!((a.fmi2GetStatus)(n, 0, &mut s), ERROR);
    }
}

#[test]
fn instantiate_refuses_wrong_guid_model_exchange_and_missing_callbacks() {
    let (c, log, _cb, _n) = Inst::instantiate(
        fmu(),
        "bad-guid",
        1,
        "{00000000-0000-0000-0000-000000000000}",
    );
    assert!(c.is_null());
    assert!(log.any("GUID"), "{:?}", log.take());
    let (c, log, _cb, _n) = Inst::instantiate(fmu(), "me", 0, &md().guid);
    assert!(c.is_null());
    assert!(log.any("Co-Simulation"), "{:?}", log.take());
    let guid = CString::new(md().guid.clone()).unwrap();
    unsafe {
        let c = (api().fmi2Instantiate)(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            c"".as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        let no_logger = Callbacks {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let c = (api().fmi2Instantiate)(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            c"".as_ptr(),
            &no_logger,
            0,
            0,
        );
        assert!(c.is_null());
    }
}

#[test]
fn unknown_value_reference_is_an_error_naming_it() {
    let i = initialized("vr", 0.0);
    let mut x = [0.0; 2];
    unsafe {
        assert_eq!(
            (api().fmi2GetReal)(i.c, [vr("theta0"), 4711].as_ptr(), 2, x.as_mut_ptr()),
            ERROR
        );
        assert!(i.log.any("4711"));
        let mut n = 0;
        assert_eq!((api().fmi2GetInteger)(i.c, &99, 1, &mut n), ERROR);
        assert!(i.log.any("99"));
        let mut b = 0;
        assert_eq!(
            (api().fmi2GetBoolean)(i.c, &0, 1, &mut b),
            ERROR,
            "the plant has no Booleans"
        );
        let mut s = std::ptr::null();
        assert_eq!(
            (api().fmi2GetString)(i.c, &0, 1, &mut s),
            ERROR,
            "the plant has no Strings"
        );
    }
}

#[test]
fn fixed_parameters_are_refused_after_initialization_and_outputs_always() {
    let i = new_inst("fixed");
    assert_eq!(
        i.set("m0", 1.0),
        OK,
        "parameters are settable before initialization"
    );
    assert_eq!(i.set("theta0", 1.0), ERROR, "outputs are never settable");
    assert!(i.log.any("theta0"));
    unsafe {
        (api().fmi2EnterInitializationMode)(i.c);
        assert_eq!(i.set("m1", 0.6), OK);
        (api().fmi2ExitInitializationMode)(i.c);
    }
    assert_eq!(i.set("m0", 2.0), ERROR);
    assert!(i.log.any("fixed parameter"), "{:?}", i.log.take());
    assert_eq!(i.get("m0"), 1.0, "a refused set changes nothing");
    assert_eq!(i.set("u", 2.0), OK, "inputs remain settable");
    let substeps = vr("substeps");
    unsafe {
        assert_eq!((api().fmi2SetInteger)(i.c, &substeps, 1, &4), ERROR);
    }
}

#[test]
fn non_finite_inputs_are_refused_and_never_reach_the_outputs() {
    let i = initialized("nan", DEG30);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(i.set("u", bad), ERROR);
        assert_eq!(i.set("F_dist", bad), ERROR);
    }
    assert!(i.log.any("non-finite"));
    assert_eq!(i.get("u"), 0.0);
    i.run(0.0, H, 10);
    assert!(i.states().iter().all(|x| x.is_finite()));
    // A parameter out of its declared range is refused too.
    let j = new_inst("range");
    assert_eq!(j.set("max_step", 0.0), ERROR);
    assert_eq!(j.set("g", f64::NAN), ERROR);
}

#[test]
fn a_step_that_blows_up_is_discarded_with_a_message() {
    let i = initialized("blowup", DEG30);
    assert_eq!(i.set("u", 1e300), OK);
    assert_eq!(i.step(0.0, 1.0), DISCARD);
    assert!(i.log.any("non-finite"), "{:?}", i.log.take());
    let mut t = f64::NAN;
    unsafe {
        assert_eq!((api().fmi2GetRealStatus)(i.c, 2, &mut t), OK);
        let mut s = OK;
        assert_eq!((api().fmi2GetStatus)(i.c, 0, &mut s), OK);
        assert_eq!(s, DISCARD);
    }
    assert_eq!(
        t, 0.0,
        "last successful time stays at the start of the failed step"
    );
    assert_eq!(i.step(0.0, 1.0), ERROR, "no doStep in stepFailed");
}

#[test]
fn bad_step_size_or_communication_point_is_an_error() {
    let i = initialized("time", 0.1);
    assert_eq!(i.step(0.0, 0.0), ERROR);
    assert_eq!(i.step(0.0, -H), ERROR);
    assert_eq!(i.step(0.0, f64::NAN), ERROR);
    assert_eq!(i.step(0.0, f64::INFINITY), ERROR);
    assert_eq!(i.step(0.0, -0.0), ERROR);
    assert!(i.log.any("must be finite and > 0"));
    assert_eq!(i.step(0.5, H), ERROR);
    assert!(i.log.any("does not match"));
    assert_eq!(i.step(0.0, H), OK);
    // Rounding-level differences in the communication point are accepted.
    assert_eq!(i.step(H * (1.0 + 1e-13), H), OK);
    // Variable communication steps.
    assert_eq!(i.step(2.0 * H, 10.0 * H), OK);
    assert_eq!(i.step(12.0 * H, 0.5 * H), OK);
}

#[test]
fn a_step_of_more_than_a_million_rk4_steps_is_refused_and_harmless() {
    let i = initialized("long", 0.1);
    let before = i.states().map(f64::to_bits);
    // The longest step accepted is MAX_RK4_STEPS_PER_STEP RK4 steps of max_step (at the default
    // max_step of 0.5 ms: 500 s); one RK4 step more is refused.
    let max_step = i.get("max_step");
    let longest = MAX_RK4_STEPS_PER_STEP as f64 * max_step;
    let too_long = longest + max_step;
    assert_eq!(i.step(0.0, too_long), ERROR);
    assert!(
        i.log.any(&format!(
            "instance `long`: fmi2DoStep: communicationStepSize {too_long} refused"
        )) && i
            .log
            .any(&format!("more than the {MAX_RK4_STEPS_PER_STEP}")),
        "{:?}",
        i.log.take()
    );
    assert_eq!(i.states().map(f64::to_bits), before, "nothing changed");
    // Exactly the limit is accepted, and the instance was not harmed by the refusal.
    assert_eq!(i.step(0.0, longest), OK, "{:?}", i.log.take());
    assert_ne!(
        i.states().map(f64::to_bits),
        before,
        "the long step was taken"
    );
    assert_eq!(i.step(longest, H), OK);
}

#[test]
fn junk_bytes_to_deserialize_are_an_error() {
    let i = initialized("junk", DEG30);
    let a = api();
    unsafe {
        let mut st: *mut c_void = std::ptr::null_mut();
        assert_eq!((a.fmi2GetFMUstate)(i.c, &mut st), OK);
        let mut n = 0usize;
        assert_eq!((a.fmi2SerializedFMUstateSize)(i.c, st, &mut n), OK);
        let mut good = vec![0u8; n];
        assert_eq!(
            (a.fmi2SerializeFMUstate)(i.c, st, good.as_mut_ptr() as *mut c_char, n),
            OK
        );
        assert_eq!(
            (a.fmi2SerializeFMUstate)(i.c, st, good.as_mut_ptr() as *mut c_char, n - 1),
            ERROR
        );
        (a.fmi2FreeFMUstate)(i.c, &mut st);
        assert!(st.is_null());

        let mut junk: Vec<Vec<u8>> = vec![
            vec![],
            b"hello".to_vec(),
            (0..n).map(|k| (k * 37 % 251) as u8).collect(),
            good[..n - 1].to_vec(),
        ];
        let mut flipped = good.clone();
        flipped[n / 2] ^= 0x40;
        junk.push(flipped);
        let mut version = good.clone();
        version[8] = 99;
        junk.push(version);
        for (k, bytes) in junk.iter().enumerate() {
            let mut out: *mut c_void = std::ptr::null_mut();
            let s = (a.fmi2DeSerializeFMUstate)(
                i.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut out,
            );
            assert_eq!(s, ERROR, "junk #{k} accepted");
            assert!(out.is_null());
        }
        assert!(
            i.log.any("checksum") && i.log.any("version") && i.log.any("magic"),
            "{:?}",
            i.log.take()
        );
        let mut out: *mut c_void = std::ptr::null_mut();
        assert_eq!(
            (a.fmi2DeSerializeFMUstate)(i.c, good.as_ptr() as *const c_char, n, &mut out),
            OK
        );
        (a.fmi2FreeFMUstate)(i.c, &mut out);
    }
}

/// The FMU's states and energy after each step equal, bit for bit, the model library's
/// `integrate` and `energy` chained from the same start: through forces, a cart shift, a step
/// size that changes, and an FMU state restored in between (the FMU keeps the sines and cosines
/// of its state and the last step size's RK4 count between steps; neither may show).
#[test]
fn states_and_energy_equal_the_model_library_bit_for_bit() {
    use dipc_model::plant::{energy, integrate, PlantParams};
    use nalgebra::Vector6;
    let p = PlantParams::default();
    let b = p.lumped();
    // RK4 steps per doStep with the default max_step (5e-4 s): 2 for 1 ms, 5 for 2.5 ms.
    let substeps = |h: f64| (h / dipc_plant::model::DEFAULT_MAX_STEP).round() as u32;
    let bits = |x: &Vector6<f64>| -> [u64; 6] { std::array::from_fn(|j| x[j].to_bits()) };
    let i = initialized("bits", DEG30);
    let a = api();
    let mut x = Vector6::new(0.0, DEG30, DEG30, 0.0, 0.0, 0.0);
    let mut t = 0.0;
    let mut saved: Option<(*mut c_void, Vector6<f64>, f64)> = None;
    for k in 0..400 {
        let h = if (150..160).contains(&k) { 2.5e-3 } else { H };
        let force = 3.0 * (k as f64 * 0.05).sin();
        assert_eq!(i.set("u", force), OK);
        if k == 100 {
            assert_eq!(i.set("shift_theta0", 0.5), OK);
            x[0] += 0.5;
        }
        if k == 200 {
            let mut st: *mut c_void = std::ptr::null_mut();
            assert_eq!(unsafe { (a.fmi2GetFMUstate)(i.c, &mut st) }, OK);
            saved = Some((st, x, t));
        }
        assert_eq!(i.step(t, h), OK, "step {k}: {:?}", i.log.take());
        x = integrate(&b, p.g, &x, force, h, substeps(h));
        t += h;
        assert_eq!(i.states().map(f64::to_bits), bits(&x), "step {k}");
        assert_eq!(
            i.get("energy").to_bits(),
            energy(&b, p.g, &x).to_bits(),
            "step {k}"
        );
        if k == 300 {
            // Back to step 200's state: the next steps start from it, not from the last one.
            let (mut st, xs, ts) = saved.take().expect("saved at step 200");
            assert_eq!(unsafe { (a.fmi2SetFMUstate)(i.c, st) }, OK);
            unsafe { (a.fmi2FreeFMUstate)(i.c, &mut st) };
            (x, t) = (xs, ts);
            assert_eq!(i.states().map(f64::to_bits), bits(&x));
        }
    }
}

#[test]
fn fmu_state_round_trip_reproduces_the_trajectory_bit_for_bit() {
    let i = initialized("state", DEG30);
    let a = api();
    i.run(0.0, H, 300);
    unsafe {
        let mut st: *mut c_void = std::ptr::null_mut();
        assert_eq!((a.fmi2GetFMUstate)(i.c, &mut st), OK);
        let first = i.run(0.3, H, 500);
        assert_eq!((a.fmi2SetFMUstate)(i.c, st), OK);
        let again = i.run(0.3, H, 500);
        assert_eq!(first, again);
        // Overwriting an existing state in place, then restoring it.
        assert_eq!((a.fmi2GetFMUstate)(i.c, &mut st), OK);
        let third = i.run(0.8, H, 10);
        assert_eq!((a.fmi2SetFMUstate)(i.c, st), OK);
        assert_eq!(i.run(0.8, H, 10), third);
        (a.fmi2FreeFMUstate)(i.c, &mut st);
    }
}

#[test]
fn serialized_state_restores_into_another_instance_bit_for_bit() {
    let a = api();
    let src = initialized("src", DEG30);
    assert_eq!(src.set("shift_theta0", 0.25), OK);
    src.run(0.0, H, 400);
    let bytes = unsafe {
        let mut st: *mut c_void = std::ptr::null_mut();
        assert_eq!((a.fmi2GetFMUstate)(src.c, &mut st), OK);
        let mut n = 0;
        assert_eq!((a.fmi2SerializedFMUstateSize)(src.c, st, &mut n), OK);
        let mut b = vec![0u8; n];
        assert_eq!(
            (a.fmi2SerializeFMUstate)(src.c, st, b.as_mut_ptr() as *mut c_char, n),
            OK
        );
        (a.fmi2FreeFMUstate)(src.c, &mut st);
        b
    };
    let expected = src.run(0.4, H, 600);
    // A fresh instance that was never initialized, with other parameters set.
    let dst = new_inst("dst");
    assert_eq!(dst.set("m0", 3.0), OK);
    unsafe {
        let mut st: *mut c_void = std::ptr::null_mut();
        assert_eq!(
            (a.fmi2DeSerializeFMUstate)(
                dst.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut st
            ),
            OK
        );
        assert_eq!((a.fmi2SetFMUstate)(dst.c, st), OK);
        (a.fmi2FreeFMUstate)(dst.c, &mut st);
    }
    assert_eq!(dst.get("m0"), 0.8, "parameters come from the state");
    assert_eq!(dst.get("shift_theta0"), 0.25);
    assert_eq!(dst.run(0.4, H, 600), expected);
}

#[test]
fn shift_theta0_moves_the_cart_by_the_change() {
    let plain = initialized("plain", DEG30);
    let shifted = initialized("shifted", DEG30);
    plain.run(0.0, H, 100);
    shifted.run(0.0, H, 100);
    assert_eq!(shifted.set("shift_theta0", 0.5), OK);
    for k in 100..400 {
        let t = k as f64 * H;
        assert_eq!(plain.step(t, H), OK);
        assert_eq!(shifted.step(t, H), OK);
        let (p, s) = (plain.states(), shifted.states());
        let expected = if k > 200 { 0.3 } else { 0.5 };
        let offset = s[0] - p[0];
        assert!(
            (offset - expected).abs() < 1e-12,
            "cart offset at step {k}: {offset}"
        );
        // The dynamics do not depend on the cart position: everything else is identical.
        assert_eq!(&p[1..], &s[1..]);
        if k == 200 {
            // Going back to 0.3 moves the cart back by 0.2.
            assert_eq!(shifted.set("shift_theta0", 0.3), OK);
        }
    }
}

#[test]
fn shift_at_initialization_is_the_baseline() {
    let i = new_inst("baseline");
    assert_eq!(i.set("shift_theta0", 2.0), OK);
    unsafe {
        (api().fmi2EnterInitializationMode)(i.c);
        (api().fmi2ExitInitializationMode)(i.c);
    }
    assert_eq!(i.get("theta0"), 0.0);
    i.run(0.0, H, 5);
    assert_eq!(i.get("theta0"), 0.0, "no jump from the initial value");
}

#[test]
fn outputs_during_initialization_follow_the_start_parameters() {
    let i = new_inst("init");
    unsafe {
        (api().fmi2EnterInitializationMode)(i.c);
    }
    assert_eq!(i.set("theta1_start", 0.2), OK);
    assert_eq!(i.get("theta1"), 0.2);
    assert_eq!(i.set("theta1_start", 0.3), OK);
    assert_eq!(i.get("theta1"), 0.3, "recomputed after a change");
    assert_eq!(i.set("m0", -1.0), OK);
    let mut x = 0.0;
    unsafe {
        assert_eq!((api().fmi2GetReal)(i.c, &vr("theta1"), 1, &mut x), ERROR);
        assert!(i.log.any("m0"), "the model's reason is logged");
        assert_eq!((api().fmi2ExitInitializationMode)(i.c), ERROR);
        assert_eq!(i.step(0.0, H), ERROR, "error state");
        assert_eq!((api().fmi2Reset)(i.c), OK);
    }
}

#[test]
fn two_threads_run_independent_instances() {
    let reference = |angle: f64| initialized("ref", angle).run(0.0, H, 2000);
    let (ra, rb) = (reference(0.1), reference(-0.4));
    let ta = std::thread::spawn(|| initialized("thread-a", 0.1).run(0.0, H, 2000));
    let tb = std::thread::spawn(|| initialized("thread-b", -0.4).run(0.0, H, 2000));
    assert_eq!(ta.join().unwrap(), ra);
    assert_eq!(tb.join().unwrap(), rb);
    assert_ne!(ra, rb);
}

fn rss_pages() -> usize {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap();
    s.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[test]
fn thousands_of_instantiate_free_cycles_do_not_leak() {
    let a = api();
    let cycle = || {
        let i = initialized("cycle", 0.2);
        i.run(0.0, H, 3);
        unsafe {
            let mut st: *mut c_void = std::ptr::null_mut();
            (a.fmi2GetFMUstate)(i.c, &mut st);
            (a.fmi2FreeFMUstate)(i.c, &mut st);
        }
        i.set("u", f64::NAN); // an error path that formats and logs a message
    };
    for _ in 0..500 {
        cycle();
    }
    let before = rss_pages();
    for _ in 0..5000 {
        cycle();
    }
    let grown_kib = rss_pages().saturating_sub(before) * 4;
    // One instance is a few KiB; a leak of it per cycle would be > 5 MiB here.
    assert!(
        grown_kib < 1024,
        "RSS grew by {grown_kib} KiB over 5000 cycles"
    );
}

#[test]
fn fmu_states_left_over_at_free_instance_are_freed_with_it() {
    let a = api();
    // Ten FMU states per instance (GetFMUstate and DeSerializeFMUstate), none freed by the
    // importer: fmi2FreeInstance must release them (a snapshot is ~1 KiB; 10 × 3000 leaked
    // ones would be > 20 MiB).
    let cycle = |bytes: &mut Vec<u8>| {
        let i = initialized("orphans", 0.2);
        i.run(0.0, H, 2);
        unsafe {
            for k in 0..10 {
                let mut st: *mut c_void = std::ptr::null_mut();
                if k % 2 == 0 || bytes.is_empty() {
                    assert_eq!((a.fmi2GetFMUstate)(i.c, &mut st), OK);
                    if bytes.is_empty() {
                        let mut n = 0;
                        assert_eq!((a.fmi2SerializedFMUstateSize)(i.c, st, &mut n), OK);
                        bytes.resize(n, 0);
                        let p = bytes.as_mut_ptr() as *mut c_char;
                        assert_eq!((a.fmi2SerializeFMUstate)(i.c, st, p, n), OK);
                    }
                } else {
                    let p = bytes.as_ptr() as *const c_char;
                    assert_eq!(
                        (a.fmi2DeSerializeFMUstate)(i.c, p, bytes.len(), &mut st),
                        OK
                    );
                }
                assert!(!st.is_null());
            }
        }
        // `i` dropped here: fmi2FreeInstance with ten live states.
    };
    let mut bytes = Vec::new();
    for _ in 0..300 {
        cycle(&mut bytes);
    }
    let before = rss_pages();
    for _ in 0..3000 {
        cycle(&mut bytes);
    }
    let grown_kib = rss_pages().saturating_sub(before) * 4;
    assert!(
        grown_kib < 2048,
        "RSS grew by {grown_kib} KiB over 3000 instances with 10 unfreed states each"
    );
}

#[test]
fn debug_logging_honours_categories_and_refuses_unknown_ones() {
    let i = new_inst("logging");
    let a = api();
    unsafe {
        let calls = [c"logCalls".as_ptr()];
        assert_eq!((a.fmi2SetDebugLogging)(i.c, 1, 1, calls.as_ptr()), OK);
        (a.fmi2EnterInitializationMode)(i.c);
        assert!(i
            .log
            .take()
            .iter()
            .any(|m| m.category == "logCalls" && m.text.contains("fmi2EnterInitializationMode")));
        assert_eq!((a.fmi2SetDebugLogging)(i.c, 0, 1, calls.as_ptr()), OK);
        (a.fmi2ExitInitializationMode)(i.c);
        assert!(i.log.take().is_empty());
        let unknown = [c"logNoSuchThing".as_ptr()];
        assert_eq!((a.fmi2SetDebugLogging)(i.c, 1, 1, unknown.as_ptr()), ERROR);
        assert!(i.log.any("logNoSuchThing"));
        // All categories off: even errors are silent, but still returned.
        assert_eq!((a.fmi2SetDebugLogging)(i.c, 0, 0, std::ptr::null()), OK);
        i.log.take();
        assert_eq!(i.set("u", f64::NAN), ERROR);
        assert!(i.log.take().is_empty());
    }
    // Every category the FMU logs in is declared in the modelDescription.
    let declared: Vec<String> = md()
        .log_categories
        .as_ref()
        .unwrap()
        .categories
        .iter()
        .map(|c| c.name.clone())
        .collect();
    for c in ["logStatusError", "logStatusDiscard", "logCalls", "logAll"] {
        assert!(declared.iter().any(|d| d == c), "{c}");
    }
}

#[test]
fn unsupported_functions_return_errors() {
    let i = initialized("unsupported", 0.0);
    let a = api();
    let (mut out, order) = (0.0, 1);
    unsafe {
        assert_eq!(
            (a.fmi2GetDirectionalDerivative)(i.c, &vr("theta0"), 1, &vr("u"), 1, &1.0, &mut out),
            ERROR
        );
        assert_eq!(
            (a.fmi2SetRealInputDerivatives)(i.c, &vr("u"), 1, &order, &1.0),
            ERROR
        );
        assert_eq!(
            (a.fmi2GetRealOutputDerivatives)(i.c, &vr("theta0"), 1, &order, &mut out),
            ERROR
        );
        assert!(i.log.any("not supported"));
        let mut n = 0;
        assert_eq!((a.fmi2GetIntegerStatus)(i.c, 0, &mut n), DISCARD);
        let mut s = std::ptr::null();
        assert_eq!((a.fmi2GetStringStatus)(i.c, 1, &mut s), DISCARD);
        let mut b = 1;
        assert_eq!((a.fmi2GetBooleanStatus)(i.c, 3, &mut b), OK);
        assert_eq!(b, 0);
        let names = [c"x".as_ptr()];
        let mut vals = [std::ptr::null::<c_char>()];
        assert_eq!((a.fmi2SetString)(i.c, &0, 1, names.as_ptr()), ERROR);
        assert_eq!((a.fmi2GetString)(i.c, &0, 1, vals.as_mut_ptr()), ERROR);
        assert_eq!((a.fmi2SetBoolean)(i.c, &0, 1, &1), ERROR);
    }
}

/// Run 2 s from 30°/30° with the given `max_step`; the final state.
fn final_state_with_max_step(max_step: f64) -> [f64; 6] {
    let i = new_inst("conv");
    assert_eq!(i.set("max_step", max_step), OK);
    assert_eq!(i.set("theta1_start", DEG30), OK);
    assert_eq!(i.set("theta2_start", DEG30), OK);
    unsafe {
        (api().fmi2EnterInitializationMode)(i.c);
        (api().fmi2ExitInitializationMode)(i.c);
    }
    i.run(0.0, H, 2000);
    i.states()
}

#[test]
fn default_integration_error_is_negligible_at_1_ms() {
    let default = final_state_with_max_step(5e-4);
    let fine = final_state_with_max_step(1e-5);
    let half = final_state_with_max_step(2.5e-4);
    let err = |a: [f64; 6]| (0..6).map(|k| (a[k] - fine[k]).abs()).fold(0.0, f64::max);
    eprintln!(
        "max state error vs 100 RK4/ms: default (2 RK4/ms) {:e}, 4 RK4/ms {:e}",
        err(default),
        err(half)
    );
    assert!(err(default) < 1e-8, "default error {}", err(default));
    // RK4 is fourth order: halving the step cuts the error by about 16, so the comparison
    // with the fine run really measures the integration error.
    assert!(err(default) > 8.0 * err(half));
}
