//! Unit tests of the kit on a toy model that uses every value space, an enumeration, a tunable
//! parameter and a direct-feedthrough output, driven through the same generic bodies the
//! exported C symbols call.

use crate::abi;
use crate::describe::{guid, interface_hash, model_description, model_description_xml};
use crate::model::*;
use crate::types::fmi2Status::*;
use crate::types::*;
use std::ffi::{c_char, CStr};

#[derive(Debug, Clone, PartialEq)]
struct Toy {
    k: f64,
    x: f64,
}

mod vr {
    pub const K: u32 = 0;
    pub const U: u32 = 1;
    pub const X: u32 = 2;
    pub const X0: u32 = 3;
    pub const Y: u32 = 4;
    pub const N: u32 = 0;
    pub const MODE: u32 = 1;
    pub const FLAG: u32 = 0;
    pub const LABEL: u32 = 0;
}

static TOY_VARS: &[Var] = &[
    Var::real("k", vr::K)
        .parameter()
        .start(2.0)
        .range(0.0, 10.0)
        .unit("1/s")
        .describe("decay rate"),
    Var::real("u", vr::U).input().start(0.0),
    Var::real("x", vr::X)
        .output()
        .depends_on(&[])
        .initially_depends_on(&["x0"]),
    Var::real("x0", vr::X0).parameter().start(1.0),
    Var::real("y", vr::Y).output().depends_on(&["u"]),
    Var::integer("n", vr::N)
        .parameter()
        .start_int(3)
        .range_int(1, 5),
    Var::enumeration("mode", vr::MODE, "Mode")
        .parameter()
        .start_int(1),
    Var::boolean("flag", vr::FLAG).tunable().start_bool(false),
    Var::string("label", vr::LABEL).parameter().start_str("hi"),
];

static TOY: ModelDef = ModelDef {
    description: "x' = u - k x",
    units: &[UnitDef::si("1/s", 0, 0, -1, 0)],
    enumerations: &[EnumDef {
        name: "Mode",
        description: "speed",
        items: &[("slow", 1, "slowly"), ("fast", 2, "")],
    }],
    log_categories: &[LogCategoryDef {
        name: "logToy",
        description: "toy messages",
    }],
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
    },
    documentation_html: "<p>toy</p>",
    ..test_model("Toy", TOY_VARS)
};

/// A model of just `variables` (no units, enumerations or log categories of its own, no FMU
/// state): the toy's base, and the access tables' tests' models.
pub(crate) const fn test_model(name: &'static str, variables: &'static [Var]) -> ModelDef {
    ModelDef {
        model_name: name,
        model_identifier: name,
        description: "",
        author: "",
        version: "1",
        variables,
        units: &[],
        enumerations: &[],
        log_categories: &[],
        default_experiment: DefaultExperimentDef {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
            tolerance: None,
        },
        capabilities: Capabilities {
            can_handle_variable_communication_step_size: true,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
        },
        documentation_html: "",
    }
}

impl Model for Toy {
    const DEFINITION: &'static ModelDef = &TOY;
    fn initialize(v: &mut Values) -> Result<Self, String> {
        let t = Toy {
            k: v.real(vr::K),
            x: v.real(vr::X0),
        };
        if t.k == 7.5 {
            return Err("the toy refuses k = 7.5".into());
        }
        v.set_real(vr::X, t.x);
        v.set_real(vr::Y, v.real(vr::U) + t.x);
        Ok(t)
    }
    fn check_step(&self, h: f64) -> Result<(), String> {
        if h > 0.5 {
            return Err(format!("toy steps are at most 0.5, not {h}"));
        }
        Ok(())
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), String> {
        let u = v.real(vr::U);
        if u == 666.0 {
            panic!("boom at u = {u}");
        }
        if u == 13.0 {
            return Err("unlucky input".into());
        }
        self.x += h * (u - self.k * self.x);
        v.set_real(vr::X, self.x);
        // u = 42 makes the direct-feedthrough output non-finite (the kit must discard the step).
        v.set_real(vr::Y, if u == 42.0 { f64::INFINITY } else { u + self.x });
        // u = 43 leaves a NaN in the parameter `k`, which a step does not compute: the check
        // after the step covers every Real, not only outputs.
        if u == 43.0 {
            v.set_real(vr::K, f64::NAN);
        }
        Ok(())
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        out.push(self.x);
    }
    fn restore_state(&mut self, s: &[f64]) -> Result<(), String> {
        self.x = *s.first().ok_or("empty")?;
        Ok(())
    }
}

/// A second kit model in the same binary (like DipcPlant and FlqgController in the runner): the
/// same variables, another identity.
#[derive(Debug, Clone, PartialEq)]
struct Other(Toy);

static OTHER: ModelDef = ModelDef {
    model_name: "Other",
    model_identifier: "Other",
    ..TOY
};

impl Model for Other {
    const DEFINITION: &'static ModelDef = &OTHER;
    fn initialize(v: &mut Values) -> Result<Self, String> {
        Toy::initialize(v).map(Other)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), String> {
        self.0.do_step(v, t, h)
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        self.0.save_state(out)
    }
    fn restore_state(&mut self, s: &[f64]) -> Result<(), String> {
        self.0.restore_state(s)
    }
}

use fmi2_test_support::Log;

// The real C-variadic logger (`fmi2-sys`'s shim); with a NULL componentEnvironment it returns
// without formatting anything.
use fmi2_test_support::fmi2_test_logger;

/// Every message the kit sends uses the format "%s"; does any contain `needle`?
fn has(log: &Log, needle: &str) -> bool {
    let m = log.messages();
    assert!(m.iter().all(|m| m.format == "%s"), "{m:?}");
    m.iter().any(|m| m.text.contains(needle))
}

struct Toyi {
    c: fmi2Component,
    log: Box<Log>,
    _cb: Box<fmi2CallbackFunctions>,
}

impl Toyi {
    fn new() -> Toyi {
        Toyi::instantiate(false)
    }
    /// `fmi2Instantiate` with `loggingOn` as given (`new`: off).
    fn instantiate(logging_on: bool) -> Toyi {
        let log = Box::<Log>::default();
        let cb = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi2_test_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: log.env(),
        });
        let g = std::ffi::CString::new(guid(&TOY)).unwrap();
        let c = unsafe {
            abi::instantiate::<Toy>(
                c"toy".as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                logging_on as fmi2Boolean,
            )
        };
        assert!(!c.is_null());
        Toyi { c, log, _cb: cb }
    }
    fn init(self) -> Self {
        unsafe {
            assert_eq!(abi::enter_initialization_mode::<Toy>(self.c), fmi2OK);
            assert_eq!(abi::exit_initialization_mode::<Toy>(self.c), fmi2OK);
        }
        self
    }
    fn set(&self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        unsafe { abi::set_real::<Toy>(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    fn get(&self, r: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(
            unsafe { abi::get_real::<Toy>(self.c, &r, 1, &mut x) },
            fmi2OK
        );
        x
    }
    fn seti(&self, r: u32, v: i32) -> fmi2Status {
        unsafe { abi::set_integer::<Toy>(self.c, &r, 1, &v) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { abi::do_step::<Toy>(self.c, t, h, 0) }
    }
}

impl Drop for Toyi {
    fn drop(&mut self) {
        unsafe { abi::free_instance::<Toy>(self.c) }
    }
}

#[test]
fn toy_definition_passes_the_checks() {
    assert_eq!(TOY.check(), Ok(()));
}

#[test]
fn guid_is_stable_formatted_and_follows_the_interface() {
    let g = guid(&TOY);
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    assert_eq!(g.matches('-').count(), 4);

    let leak = |vars: Vec<Var>| -> &'static [Var] { Box::leak(vars.into_boxed_slice()) };
    let mut vars = TOY_VARS.to_vec();
    vars[0] = vars[0].describe("reworded");
    let reworded = ModelDef {
        variables: leak(vars),
        ..TOY
    };
    assert_eq!(
        guid(&reworded),
        g,
        "descriptions are not part of the interface"
    );

    let mut vars = TOY_VARS.to_vec();
    vars[0] = vars[0].start(3.0);
    let restarted = ModelDef {
        variables: leak(vars),
        ..TOY
    };
    assert_ne!(
        guid(&restarted),
        g,
        "a start value is part of the interface"
    );
    let renamed = ModelDef {
        model_identifier: "Toy2",
        ..TOY
    };
    assert_ne!(interface_hash(&renamed), interface_hash(&TOY));
}

#[test]
fn model_description_has_units_types_structure_and_flags() {
    let xml = model_description_xml(&TOY).unwrap();
    let md = fmi2_md::ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(md, model_description(&TOY).unwrap(), "XML round trip");
    assert!(fmi2_md::rules::check(&md).is_empty());
    assert_eq!(md.guid, guid(&TOY));
    assert_eq!(md.variable_naming_convention.as_deref(), Some("flat"));
    let unit = &md.unit_definitions.as_ref().unwrap().units[0];
    assert_eq!(unit.name, "1/s");
    assert_eq!(unit.base_unit.as_ref().unwrap().s, Some(-1));
    assert_eq!(unit.base_unit.as_ref().unwrap().m, None);
    let mode = md
        .simple_type("Mode")
        .unwrap()
        .enumeration
        .as_ref()
        .unwrap();
    assert_eq!(mode.items[1].name, "fast");
    assert_eq!(mode.items[1].value, 2);
    assert_eq!(
        md.variable("mode")
            .unwrap()
            .enumeration
            .as_ref()
            .unwrap()
            .declared_type,
        "Mode"
    );
    // Outputs x (index 3, no feedthrough) and y (index 5, depends on u = index 2).
    let outs = &md.model_structure.outputs.as_ref().unwrap().unknowns;
    assert_eq!(
        outs.iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect::<Vec<_>>(),
        vec![(3, Some(String::new())), (5, Some("2".into()))]
    );
    // InitialUnknowns: every calculated output, in index order; y depends on all (omitted).
    let init = &md
        .model_structure
        .initial_unknowns
        .as_ref()
        .unwrap()
        .unknowns;
    assert_eq!(
        init.iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect::<Vec<_>>(),
        vec![(3, Some("4".into())), (5, None)]
    );
    assert_eq!(
        md.variable("u").unwrap().initial,
        None,
        "inputs carry no initial"
    );
    assert_eq!(md.variable("x").unwrap().real.as_ref().unwrap().start, None);
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "Toy");
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.provides_directional_derivative, Some(false));
    assert_eq!(cs.can_interpolate_inputs, Some(false));
    let cats: Vec<_> = md
        .log_categories
        .as_ref()
        .unwrap()
        .categories
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    assert!(cats.contains(&"logStatusError") && cats.contains(&"logToy"));
    let doc = crate::describe::documentation_html(&TOY);
    assert!(
        doc.contains("<p>toy</p>")
            && doc.contains("<code>label</code>")
            && doc.contains("decay rate")
    );
}

#[test]
fn definition_check_names_every_broken_rule() {
    let leak = |vars: Vec<Var>| -> &'static [Var] { Box::leak(vars.into_boxed_slice()) };
    let bad = ModelDef {
        variables: leak(vec![
            Var::real("a", 0).output().start(1.0), // calculated with start
            Var::real("b", 7).input(),             // no start; VR gap
            Var::real("c", 1).parameter().start(0.0).unit("furlong"),
            Var::real("d", 3).output().depends_on(&["a"]), // depends on an output
            Var::enumeration("e", 0, "Nope").parameter().start_int(1),
            Var::integer("f", 1)
                .parameter()
                .start_int(9)
                .range_int(0, 5),
            Var::integer("g", 2).input().start_int(0).discrete(),
            Var::real("a", 4).parameter().start(0.0), // duplicate name
        ]),
        ..TOY
    };
    let p = bad.check().unwrap_err().join("\n");
    for needle in [
        "`a` has initial=\"calculated\"",
        "`b` needs a start value",
        "Real value references",
        "furlong",
        "dependency `a` must be an input",
        "`Nope` is not defined",
        "start 9 is out of range",
        "`a` is used twice",
    ] {
        assert!(p.contains(needle), "missing {needle:?} in\n{p}");
    }
    assert!(
        !p.contains("`g`"),
        "a discrete Integer input is legal:\n{p}"
    );
}

#[test]
fn a_panic_in_the_model_becomes_fmi2_fatal() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[666.0]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2Fatal);
    assert!(has(&t.log, "boom at u = 666"));
    assert_eq!(t.step(0.0, 0.1), fmi2Error, "only FreeInstance after fatal");
    assert_eq!(unsafe { abi::reset::<Toy>(t.c) }, fmi2Error);
}

#[test]
fn a_model_error_moves_to_the_error_state_until_reset() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[13.0]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2Error);
    assert!(has(&t.log, "unlucky input") && has(&t.log, "fmi2DoStep"));
    assert_eq!(t.step(0.0, 0.1), fmi2Error);
    assert_eq!(t.get(vr::X), 1.0, "getters still work in the error state");
    assert_eq!(unsafe { abi::reset::<Toy>(t.c) }, fmi2OK);
    let t = t.init();
    assert_eq!(t.step(0.0, 0.1), fmi2OK);
}

#[test]
fn a_step_size_the_model_refuses_is_an_error_that_changes_nothing() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[1.0]), fmi2OK);
    let x0 = t.get(vr::X);
    assert_eq!(t.step(0.0, 0.75), fmi2Error);
    assert!(
        has(
            &t.log,
            "instance `toy`: fmi2DoStep: communicationStepSize 0.75 refused"
        ) && has(&t.log, "toy steps are at most 0.5"),
        "{:?}",
        t.log.messages()
    );
    let inst = unsafe { &*(t.c as *const crate::instance::Instance<Toy>) };
    assert_eq!(inst.state(), crate::instance::State::StepComplete);
    assert_eq!(
        t.get(vr::X).to_bits(),
        x0.to_bits(),
        "the model did not run"
    );
    let mut s = fmi2Error;
    let mut r = f64::NAN;
    unsafe {
        assert_eq!(
            abi::get_status::<Toy>(t.c, fmi2DoStepStatus, &mut s),
            fmi2OK
        );
        assert_eq!(
            abi::get_real_status::<Toy>(t.c, fmi2LastSuccessfulTime, &mut r),
            fmi2OK
        );
    }
    assert_eq!((s, r), (fmi2OK, 0.0), "no failed step was recorded");
    // Time did not advance: the next legal step starts at 0 again.
    assert_eq!(t.step(0.0, 0.5), fmi2OK);
    assert_ne!(t.get(vr::X), x0);
    assert_eq!(t.step(0.5, 0.25), fmi2OK);
}

#[test]
fn instances_and_states_of_another_kit_model_are_refused() {
    assert_ne!(
        crate::describe::model_fingerprint(&TOY),
        crate::describe::model_fingerprint(&OTHER)
    );
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[1.0]), fmi2OK);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut st), fmi2OK);
        // A Toy instance handed to Other's functions: refused, untouched.
        assert_eq!(abi::do_step::<Other>(t.c, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(abi::set_real::<Other>(t.c, &vr::U, 1, &5.0), fmi2Error);
        assert_eq!(abi::get_fmu_state::<Other>(t.c, &mut st), fmi2Error);
        abi::free_instance::<Other>(t.c); // refused: not an Other instance
        assert_eq!(t.get(vr::U), 1.0);
        assert_eq!(t.step(0.0, 0.1), fmi2OK, "still a live Toy instance");

        // A Toy state handed to an Other instance: refused.
        let og = std::ffi::CString::new(guid(&OTHER)).unwrap();
        let o = abi::instantiate::<Other>(
            c"other".as_ptr(),
            fmi2CoSimulation,
            og.as_ptr(),
            std::ptr::null(),
            &*t._cb,
            0,
            0,
        );
        assert!(!o.is_null());
        assert_eq!(abi::set_fmu_state::<Other>(o, st), fmi2Error);
        assert_eq!(abi::free_fmu_state::<Other>(o, &mut st), fmi2Error);
        assert!(!st.is_null(), "not freed by the wrong model");
        let mut other_st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(abi::get_fmu_state::<Other>(o, &mut other_st), fmi2OK);
        assert_eq!(abi::set_fmu_state::<Toy>(t.c, other_st), fmi2Error);
        assert!(has(&t.log, "not a state of this FMU"));
        // Each model accepts its own.
        assert_eq!(abi::set_fmu_state::<Other>(o, other_st), fmi2OK);
        assert_eq!(abi::set_fmu_state::<Toy>(t.c, st), fmi2OK);
        assert_eq!(abi::free_fmu_state::<Other>(o, &mut other_st), fmi2OK);
        assert_eq!(abi::free_fmu_state::<Toy>(t.c, &mut st), fmi2OK);
        abi::free_instance::<Other>(o);
    }
}

#[test]
fn a_nan_a_step_leaves_in_a_parameter_discards_the_step_and_names_it() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[43.0]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2Discard);
    assert!(
        has(&t.log, "`k` became non-finite"),
        "{:?}",
        t.log.messages()
    );
}

/// A `fmi2SetDebugLogging` call: loggingOn, the categories, the status it returns, and whether
/// the per-step calls are logged in `logCalls` afterwards.
type LoggingChange<'a> = (bool, &'a [&'a CStr], fmi2Status, bool);

#[test]
fn call_logging_follows_log_calls_and_log_all_in_the_per_step_functions() {
    let unknown = c"logNoSuchThing";
    calls_logged_after(
        Toyi::new().init(),
        false,
        &[
            (true, &[c"logAll"], fmi2OK, true),
            (false, &[c"logAll"], fmi2OK, false),
            (true, &[c"logCalls"], fmi2OK, true),
            // An unknown category refuses the whole call: logCalls stays on.
            (false, &[c"logCalls", unknown], fmi2Error, true),
            (false, &[], fmi2OK, false),
            (true, &[], fmi2OK, true),
        ],
    );
}

#[test]
fn call_logging_is_on_from_an_instantiation_with_logging_on() {
    // loggingOn = fmi2True turns every category on, logCalls and logAll each in its own right:
    // logCalls stays on while either is.
    calls_logged_after(
        Toyi::instantiate(true).init(),
        true,
        &[
            (false, &[c"logCalls"], fmi2OK, true),
            (false, &[c"logAll"], fmi2OK, false),
            (true, &[c"logCalls"], fmi2OK, true),
            (false, &[], fmi2OK, false),
        ],
    );
}

/// Whether one closed-loop step's three calls are logged in `logCalls`, first as instantiated
/// (`initially`), then after each change.
fn calls_logged_after(t: Toyi, initially: bool, changes: &[LoggingChange]) {
    let debug = |on: bool, cats: &[&CStr]| {
        let p: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
        unsafe { abi::set_debug_logging::<Toy>(t.c, on as fmi2Boolean, p.len(), p.as_ptr()) }
    };
    let time = std::cell::Cell::new(0.0);
    let logged_step = || {
        t.log.take();
        assert_eq!(t.set(&[vr::U], &[1.0]), fmi2OK);
        assert_eq!(t.step(time.get(), 0.1), fmi2OK);
        time.set(time.get() + 0.1);
        t.get(vr::X);
        let m = t.log.take();
        ["fmi2SetReal(u=1)", "fmi2DoStep(", "fmi2GetReal(x="].map(|f| {
            m.iter()
                .any(|m| m.category == "logCalls" && m.text.contains(f))
        })
    };
    assert_eq!(logged_step(), [initially; 3], "as instantiated");
    for &(on, cats, status, want) in changes {
        assert_eq!(debug(on, cats), status);
        assert_eq!(logged_step(), [want; 3], "after on={on} {cats:?}");
    }
}

#[test]
fn a_step_size_that_is_not_finite_and_positive_is_refused_with_its_value() {
    let t = Toyi::new().init();
    for h in [
        0.0,
        -0.0,
        -0.1,
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        t.log.take();
        assert_eq!(t.step(0.0, h), fmi2Error, "h = {h}");
        let want = format!("communicationStepSize must be finite and > 0, got {h}");
        assert!(has(&t.log, &want), "h = {h}: {:?}", t.log.messages());
    }
    // The largest and the smallest positive doubles pass this check (the toy refuses the one).
    t.log.take();
    assert_eq!(t.step(0.0, f64::MAX), fmi2Error);
    assert!(
        has(&t.log, "toy steps are at most 0.5"),
        "{:?}",
        t.log.messages()
    );
    assert_eq!(t.step(0.0, 5e-324), fmi2OK);
}

#[test]
fn a_step_whose_finite_reals_sum_past_the_largest_double_succeeds() {
    // u and y near f64::MAX: the finite check's quick sum overflows, its exact scan decides.
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[1e308]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2OK, "{:?}", t.log.messages());
}

#[test]
fn an_output_that_becomes_non_finite_in_a_step_discards_it_and_names_the_output() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[1.0]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2OK);
    assert_eq!(t.set(&[vr::U], &[42.0]), fmi2OK);
    assert_eq!(t.step(0.1, 0.1), fmi2Discard);
    assert!(
        has(&t.log, "`y` became non-finite"),
        "{:?}",
        t.log.messages()
    );
    // stepFailed: no further step, the time stays at the last successful point.
    assert_eq!(t.step(0.2, 0.1), fmi2Error);
    assert!(has(&t.log, "illegal call sequence"));
}

/// What fmi2SetReal of one value should answer, from the toy's variable table alone.
fn toy_set_expected(state: &str, r: u32, x: f64) -> fmi2Status {
    let before_end_of_init = matches!(state, "instantiated" | "initializationMode");
    let settable_now = matches!(
        state,
        "instantiated" | "initializationMode" | "stepComplete"
    );
    let ok = match r {
        // k: fixed parameter in [0, 10]
        vr::K => before_end_of_init && x.is_finite() && (0.0..=10.0).contains(&x),
        // u: input, open range
        vr::U => settable_now && x.is_finite(),
        // x0: fixed parameter, open range
        vr::X0 => before_end_of_init && x.is_finite(),
        // x, y: outputs; anything else: no such Real
        _ => false,
    };
    if ok {
        fmi2OK
    } else {
        fmi2Error
    }
}

#[test]
fn set_real_accepts_exactly_the_settable_finite_in_range_values_in_every_state() {
    let values = [
        0.5,
        3.0,
        -1.0,
        11.0,
        // k's bounds themselves, and the largest finite values (the fast path's open bounds)
        0.0,
        -0.0,
        10.0,
        f64::MAX,
        -f64::MAX,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let refs = [vr::K, vr::U, vr::X, vr::X0, vr::Y, 5, 99, u32::MAX];
    for state in [
        "instantiated",
        "initializationMode",
        "stepComplete",
        "terminated",
    ] {
        for &r in &refs {
            for &x in &values {
                let t = Toyi::new();
                unsafe {
                    if state != "instantiated" {
                        assert_eq!(abi::enter_initialization_mode::<Toy>(t.c), fmi2OK);
                    }
                    if matches!(state, "stepComplete" | "terminated") {
                        assert_eq!(abi::exit_initialization_mode::<Toy>(t.c), fmi2OK);
                    }
                    if state == "terminated" {
                        assert_eq!(abi::terminate::<Toy>(t.c), fmi2OK);
                    }
                }
                let before = (state != "instantiated").then(|| t.get(r.min(vr::Y)));
                let expected = toy_set_expected(state, r, x);
                let got = t.set(&[vr::U, r], &[1.0, x]);
                assert_eq!(got, expected, "{state}: set vr {r} = {x}");
                if got == fmi2Error {
                    // Refused with a message, and the valid first pair is not applied either.
                    assert!(
                        !t.log.messages().is_empty(),
                        "{state}: vr {r} = {x}: no message"
                    );
                    if let Some(b) = before {
                        assert_eq!(t.get(r.min(vr::Y)).to_bits(), b.to_bits());
                    }
                    if state != "instantiated" && state != "terminated" {
                        assert_eq!(t.get(vr::U), 0.0, "{state}: vr {r} = {x}");
                    }
                } else if state != "instantiated" {
                    assert_eq!(t.get(r).to_bits(), x.to_bits());
                }
            }
        }
    }
}

#[test]
fn get_real_refuses_unknown_references_before_and_after_initialization() {
    let t = Toyi::new();
    let mut x = [0.0; 2];
    let get = |vrs: &[u32], out: &mut [f64]| unsafe {
        abi::get_real::<Toy>(t.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
    };
    assert_eq!(
        get(&[vr::X, 99], &mut x),
        fmi2Error,
        "instantiated: not allowed"
    );
    unsafe { assert_eq!(abi::enter_initialization_mode::<Toy>(t.c), fmi2OK) };
    assert_eq!(get(&[vr::X, vr::Y], &mut x), fmi2OK);
    assert_eq!(
        x,
        [1.0, 1.0],
        "initial outputs computed in initialization mode"
    );
    unsafe { assert_eq!(abi::exit_initialization_mode::<Toy>(t.c), fmi2OK) };
    assert_eq!(get(&[vr::X, 5], &mut x), fmi2Error);
    assert!(has(&t.log, "unknown value reference 5 for a Real variable"));
    assert_eq!(get(&[vr::K, vr::X0], &mut x), fmi2OK);
    assert_eq!(x, [2.0, 1.0]);
}

#[test]
fn a_refused_set_changes_nothing() {
    let t = Toyi::new();
    assert_eq!(t.set(&[vr::K, vr::U], &[3.0, f64::NAN]), fmi2Error);
    assert_eq!(t.set(&[vr::K], &[11.0]), fmi2Error, "above max");
    assert!(has(&t.log, "outside"));
    // An unknown value reference after a valid pair: refused, and the valid pair is not applied.
    assert_eq!(t.set(&[vr::K, 99], &[3.0, 1.0]), fmi2Error);
    assert!(has(
        &t.log,
        "unknown value reference 99 for a Real variable"
    ));
    let t = t.init();
    assert_eq!(t.get(vr::K), 2.0);
}

#[test]
fn integers_enumerations_booleans_and_strings_follow_their_rules() {
    let t = Toyi::new();
    assert_eq!(t.seti(vr::N, 6), fmi2Error);
    assert_eq!(t.seti(vr::MODE, 3), fmi2Error);
    assert!(has(&t.log, "not an item of enumeration `Mode`"));
    assert_eq!(t.seti(vr::MODE, 2), fmi2OK);
    let s = [c"hello".as_ptr()];
    unsafe {
        assert_eq!(
            abi::set_string::<Toy>(t.c, &vr::LABEL, 1, s.as_ptr()),
            fmi2OK
        );
        let null = [std::ptr::null::<c_char>()];
        assert_eq!(
            abi::set_string::<Toy>(t.c, &vr::LABEL, 1, null.as_ptr()),
            fmi2Error
        );
    }
    let t = t.init();
    unsafe {
        let mut out = [std::ptr::null::<c_char>()];
        assert_eq!(
            abi::get_string::<Toy>(t.c, &vr::LABEL, 1, out.as_mut_ptr()),
            fmi2OK
        );
        assert_eq!(CStr::from_ptr(out[0]).to_str().unwrap(), "hello");
        let mut m = 0;
        assert_eq!(abi::get_integer::<Toy>(t.c, &vr::MODE, 1, &mut m), fmi2OK);
        assert_eq!(m, 2);
        // The tunable Boolean may change between steps; the fixed enumeration may not.
        assert_eq!(abi::set_boolean::<Toy>(t.c, &vr::FLAG, 1, &1), fmi2OK);
        let mut b = 0;
        assert_eq!(abi::get_boolean::<Toy>(t.c, &vr::FLAG, 1, &mut b), fmi2OK);
        assert_eq!(b, 1);
        assert_eq!(t.seti(vr::MODE, 1), fmi2Error);
        assert_eq!(
            abi::set_string::<Toy>(t.c, &vr::LABEL, 1, [c"x".as_ptr()].as_ptr()),
            fmi2Error
        );
    }
}

#[test]
fn serialized_states_carry_magic_version_hash_and_checksum() {
    let t = Toyi::new();
    unsafe {
        abi::set_string::<Toy>(t.c, &vr::LABEL, 1, [c"naïve".as_ptr()].as_ptr());
    }
    let t = t.init();
    assert_eq!(t.set(&[vr::U], &[0.5]), fmi2OK);
    assert_eq!(t.step(0.0, 0.1), fmi2OK);
    let inst = unsafe { &*(t.c as *const crate::instance::Instance<Toy>) };
    let snap = inst.snapshot();
    let bytes = crate::state::encode(&snap, &inst.interface_hash);
    assert_eq!(&bytes[..8], crate::state::MAGIC);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
        crate::state::FORMAT_VERSION
    );
    assert_eq!(bytes[12..44], interface_hash(&TOY));

    let back = crate::state::decode::<Toy>(&bytes, &inst.interface_hash).unwrap();
    assert_eq!(back.values, snap.values);
    assert_eq!(back.model, snap.model);
    assert_eq!(back.time.to_bits(), snap.time.to_bits());
    assert_eq!(back.state, snap.state);
    assert_eq!(
        crate::state::encode(&back, &inst.interface_hash),
        bytes,
        "re-encoding is identical"
    );

    use crate::state::StateError as E;
    let mut other = inst.interface_hash;
    other[0] ^= 1;
    assert_eq!(decode_err(&bytes, &other), E::OtherModel);
    let mut flipped = bytes.clone();
    let last = flipped.len() - 20;
    flipped[last] ^= 0x01;
    assert_eq!(decode_err(&flipped, &inst.interface_hash), E::Checksum);
    assert!(matches!(
        crate::state::decode::<Toy>(&bytes[..bytes.len() - 1], &inst.interface_hash),
        Err(E::Length { .. })
    ));
    assert!(matches!(
        crate::state::decode::<Toy>(&bytes[..10], &inst.interface_hash),
        Err(E::TooShort(10))
    ));
}

/// Serialize `st` of instance `c` and read it back through the C ABI.
unsafe fn serialize_round_trip(c: fmi2Component, st: fmi2FMUstate) -> (fmi2Status, fmi2FMUstate) {
    unsafe {
        let mut size = 0usize;
        assert_eq!(
            abi::serialized_fmu_state_size::<Toy>(c, st, &mut size),
            fmi2OK
        );
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            abi::serialize_fmu_state::<Toy>(c, st, bytes.as_mut_ptr(), size),
            fmi2OK
        );
        let mut back: fmi2FMUstate = std::ptr::null_mut();
        let s = abi::deserialize_fmu_state::<Toy>(c, bytes.as_ptr(), size, &mut back);
        (s, back)
    }
}

#[test]
fn a_state_saved_with_changed_parameters_reads_back_and_applies_them_when_used() {
    // In initialization mode a getter builds the model; a parameter set after that makes the
    // instance dirty. The serialized state must read back even when the new value is one the
    // model will refuse, and refuse it where the live instance would: at the next use.
    for (k, accepted) in [(3.0, true), (7.5, false)] {
        let t = Toyi::new();
        unsafe {
            assert_eq!(abi::enter_initialization_mode::<Toy>(t.c), fmi2OK);
            let _ = t.get(vr::Y);
            assert_eq!(t.set(&[vr::K], &[k]), fmi2OK);
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut st), fmi2OK);
            let (status, back) = serialize_round_trip(t.c, st);
            assert_eq!(status, fmi2OK, "k = {k}: the dirty state deserializes");
            assert_eq!(abi::set_fmu_state::<Toy>(t.c, back), fmi2OK);
            let exit = abi::exit_initialization_mode::<Toy>(t.c);
            if accepted {
                assert_eq!(exit, fmi2OK);
                assert_eq!(t.step(0.0, 0.1), fmi2OK);
                // The rebuilt model uses the new k: x' = u - k x from x0.
                let inst = &*(t.c as *const crate::instance::Instance<Toy>);
                assert_eq!(inst.snapshot().model.unwrap().k, k);
            } else {
                assert_eq!(exit, fmi2Error, "k = 7.5 is refused when applied");
                assert!(t.log.text().contains("refuses k = 7.5"), "{}", t.log.text());
            }
        }
    }
}

fn decode_err(bytes: &[u8], hash: &[u8; 32]) -> crate::state::StateError {
    match crate::state::decode::<Toy>(bytes, hash) {
        Err(e) => e,
        Ok(_) => panic!("decoded"),
    }
}

#[test]
fn fmu_state_restores_time_state_and_values() {
    let t = Toyi::new().init();
    assert_eq!(t.set(&[vr::U], &[1.0]), fmi2OK);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut st), fmi2OK);
        assert_eq!(t.step(0.0, 0.1), fmi2OK);
        assert_eq!(abi::terminate::<Toy>(t.c), fmi2OK);
        let after = t.get(vr::X);
        assert_eq!(abi::set_fmu_state::<Toy>(t.c, st), fmi2OK);
        assert_eq!(t.step(0.0, 0.1), fmi2OK, "back in stepComplete at t = 0");
        assert_eq!(t.get(vr::X).to_bits(), after.to_bits());
        assert_eq!(abi::free_fmu_state::<Toy>(t.c, &mut st), fmi2OK);
        assert!(st.is_null());
        assert_eq!(abi::set_fmu_state::<Toy>(t.c, st), fmi2Error, "NULL state");
    }
}

#[test]
fn fmu_states_are_owned_by_their_instance_and_freed_with_it() {
    let t = Toyi::new().init();
    let u = Toyi::new().init();
    let live = |c: fmi2Component| unsafe {
        (*(c as *const crate::instance::Instance<Toy>)).live_snapshots()
    };
    let (mut a, mut b, mut d): (fmi2FMUstate, fmi2FMUstate, fmi2FMUstate) = (
        std::ptr::null_mut(),
        std::ptr::null_mut(),
        std::ptr::null_mut(),
    );
    unsafe {
        assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut a), fmi2OK);
        assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut b), fmi2OK);
        let before = b;
        let buf = |p: fmi2FMUstate| {
            (*(p as *const crate::instance::Snapshot<Toy>))
                .values
                .reals
                .as_ptr()
        };
        let reals = buf(b);
        assert_eq!(t.step(0.0, 0.1), fmi2OK);
        assert_eq!(abi::get_fmu_state::<Toy>(t.c, &mut b), fmi2OK);
        assert_eq!(b, before, "overwritten in place, not a new state");
        assert_eq!(buf(b), reals, "the value buffers are reused");
        let mut n = 0;
        assert_eq!(
            abi::serialized_fmu_state_size::<Toy>(t.c, a, &mut n),
            fmi2OK
        );
        let mut bytes = vec![0 as c_char; n];
        assert_eq!(
            abi::serialize_fmu_state::<Toy>(t.c, a, bytes.as_mut_ptr(), n),
            fmi2OK
        );
        assert_eq!(
            abi::deserialize_fmu_state::<Toy>(t.c, bytes.as_ptr(), n, &mut d),
            fmi2OK
        );
        assert_eq!(live(t.c), 3);
        // Another instance of the same model may read the state but not free it.
        assert_eq!(abi::set_fmu_state::<Toy>(u.c, a), fmi2OK);
        assert_eq!(abi::free_fmu_state::<Toy>(u.c, &mut a), fmi2Error);
        assert!(has(&u.log, "created by another instance"));
        assert!(!a.is_null());
        assert_eq!(live(t.c), 3);
        assert_eq!(abi::free_fmu_state::<Toy>(t.c, &mut a), fmi2OK);
        assert!(a.is_null());
        assert_eq!(live(t.c), 2);
        // A stale copy of the freed pointer is refused, not freed twice.
        let mut stale = b;
        assert_eq!(abi::free_fmu_state::<Toy>(t.c, &mut b), fmi2OK);
        assert_eq!(abi::free_fmu_state::<Toy>(t.c, &mut stale), fmi2Error);
        assert!(has(&t.log, "not a live state of this instance"));
        assert_eq!(live(t.c), 1);
    }
    // `d` is still live: dropping `t` (fmi2FreeInstance) frees it.
}

#[test]
fn every_status_getter_checks_the_state() {
    let t = Toyi::new();
    let mut s = fmi2OK;
    let mut r = 0.0;
    let mut n: fmi2Integer = 0;
    let mut b: fmi2Boolean = fmi2True;
    let mut text: fmi2String = std::ptr::null();
    unsafe {
        // Before initialization every one of the five getters is refused.
        assert_eq!(
            abi::get_status::<Toy>(t.c, fmi2DoStepStatus, &mut s),
            fmi2Error
        );
        assert_eq!(
            abi::get_real_status::<Toy>(t.c, fmi2LastSuccessfulTime, &mut r),
            fmi2Error
        );
        assert_eq!(
            abi::get_integer_status::<Toy>(t.c, fmi2DoStepStatus, &mut n),
            fmi2Error
        );
        assert_eq!(
            abi::get_boolean_status::<Toy>(t.c, fmi2Terminated, &mut b),
            fmi2Error
        );
        assert_eq!(
            abi::get_string_status::<Toy>(t.c, fmi2PendingStatus, &mut text),
            fmi2Error
        );
        let t = t.init();
        assert_eq!(
            abi::get_status::<Toy>(t.c, fmi2DoStepStatus, &mut s),
            fmi2OK
        );
        assert_eq!(
            abi::get_status::<Toy>(t.c, fmi2PendingStatus, &mut s),
            fmi2Discard
        );
        assert_eq!(t.step(0.0, 0.25), fmi2OK);
        assert_eq!(
            abi::get_real_status::<Toy>(t.c, fmi2LastSuccessfulTime, &mut r),
            fmi2OK
        );
        assert_eq!(r, 0.25);
        assert_eq!(
            abi::get_boolean_status::<Toy>(t.c, fmi2Terminated, &mut b),
            fmi2OK
        );
        assert_eq!(b, fmi2False);
        // No kind has an Integer or String status in FMI 2.0 CS without asynchronous steps.
        assert_eq!(
            abi::get_integer_status::<Toy>(t.c, fmi2DoStepStatus, &mut n),
            fmi2Discard
        );
        assert_eq!(
            abi::get_string_status::<Toy>(t.c, fmi2PendingStatus, &mut text),
            fmi2Discard
        );
        assert!(text.is_null(), "the string status is left untouched");
    }
}

#[cfg(feature = "package")]
#[test]
fn package_writes_the_three_archive_members() {
    let dir = tempfile::tempdir().unwrap();
    let so = dir.path().join("libtoy.so");
    std::fs::write(&so, b"\x7fELF fake").unwrap();
    let out = dir.path().join("sub").join("Toy.fmu");
    let xml = model_description_xml(&TOY).unwrap();
    crate::package::write_fmu(
        &out,
        &crate::package::FmuContents {
            model_description_xml: &xml,
            documentation_html: "<html></html>",
            binary: &so,
            win64_binary: None,
        },
    )
    .unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().unwrap().to_string())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/linux64/Toy.so",
            "documentation/index.html",
            "modelDescription.xml"
        ]
    );
    // The binary an importer on Linux unpacks at every load is stored; the text is deflated.
    for (name, method) in [
        ("binaries/linux64/Toy.so", zip::CompressionMethod::Stored),
        ("modelDescription.xml", zip::CompressionMethod::Deflated),
        ("documentation/index.html", zip::CompressionMethod::Deflated),
    ] {
        assert_eq!(zip.by_name(name).unwrap().compression(), method, "{name}");
    }
    let mut s = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut s)
        .unwrap();
    assert_eq!(s, xml);
    assert!(crate::package::write_fmu(
        &out,
        &crate::package::FmuContents {
            model_description_xml: "<nope/>",
            documentation_html: "",
            binary: &so,
            win64_binary: None,
        }
    )
    .is_err());
}

#[cfg(feature = "package")]
#[test]
fn package_adds_the_win64_dll_and_refuses_a_binary_of_the_wrong_platform() {
    let dir = tempfile::tempdir().unwrap();
    let so = dir.path().join("libtoy.so");
    std::fs::write(&so, b"\x7fELF fake").unwrap();
    let dll = dir.path().join("toy.dll");
    std::fs::write(&dll, b"MZ fake").unwrap();
    let out = dir.path().join("Toy.fmu");
    let xml = model_description_xml(&TOY).unwrap();
    let contents = |binary, win64_binary| crate::package::FmuContents {
        model_description_xml: &xml,
        documentation_html: "",
        binary,
        win64_binary,
    };
    crate::package::write_fmu(&out, &contents(&so, Some(&dll))).unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut zip.by_name("binaries/win64/Toy.dll").unwrap(),
        &mut bytes,
    )
    .unwrap();
    assert_eq!(bytes, b"MZ fake");
    assert_eq!(zip.len(), 4);
    // Only the linux64 binary is stored; the DLL stays deflated.
    assert_eq!(
        zip.by_name("binaries/win64/Toy.dll").unwrap().compression(),
        zip::CompressionMethod::Deflated
    );
    // Swapped binaries: each is refused for the platform it would be stored under.
    for (linux, win) in [(&dll, &dll), (&so, &so)] {
        let r = crate::package::write_fmu(&out, &contents(linux, Some(win)));
        assert!(
            matches!(&r, Err(crate::package::PackageError::Binary { err, .. })
                if err.kind() == std::io::ErrorKind::InvalidData),
            "{r:?}"
        );
    }
}

#[cfg(feature = "package")]
#[test]
fn a_failed_package_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let so = dir.path().join("libtoy.so");
    std::fs::write(&so, b"\x7fELF fake").unwrap();
    // The final name is a non-empty directory, so the last step (the rename) fails after the
    // temporary archive has been written completely.
    let out = dir.path().join("Toy.fmu");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep"), b"").unwrap();
    let xml = model_description_xml(&TOY).unwrap();
    let r = crate::package::write_fmu(
        &out,
        &crate::package::FmuContents {
            model_description_xml: &xml,
            documentation_html: "",
            binary: &so,
            win64_binary: None,
        },
    );
    assert!(
        matches!(r, Err(crate::package::PackageError::Io { .. })),
        "{r:?}"
    );
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["Toy.fmu", "libtoy.so"]);
    assert!(out.join("keep").exists());
}

#[test]
fn settable_in_states_the_fmi_2_0_rule_for_every_causality_and_variability() {
    use crate::instance::State::{self, *};
    use fmi2_md::{Causality as C, Variability as V};
    // FMI 2.0 CS, the fmi2Set* column of the state table (section 4.2.4), stated per variable
    // kind: (kind, the states in which it may be set).
    let any_set = [Instantiated, InitializationMode, StepComplete];
    let until_init = [Instantiated, InitializationMode];
    let causalities = [
        C::Parameter,
        C::CalculatedParameter,
        C::Input,
        C::Output,
        C::Local,
        C::Independent,
    ];
    let variabilities = [
        V::Constant,
        V::Fixed,
        V::Tunable,
        V::Discrete,
        V::Continuous,
    ];
    // The settable kinds, row by row; every other pair (constants, outputs, locals,
    // calculated parameters, the independent variable) is never settable. FMI 2.0 allows only
    // fixed and tunable parameters; the kit treats a parameter of another variability as fixed.
    let settable: [((C, V), &[State]); 8] = [
        ((C::Input, V::Fixed), &any_set),
        ((C::Input, V::Tunable), &any_set),
        ((C::Input, V::Discrete), &any_set),
        ((C::Input, V::Continuous), &any_set),
        ((C::Parameter, V::Tunable), &any_set),
        ((C::Parameter, V::Fixed), &until_init),
        ((C::Parameter, V::Discrete), &until_init),
        ((C::Parameter, V::Continuous), &until_init),
    ];
    for c in causalities {
        for v in variabilities {
            let expected: &[State] = settable
                .iter()
                .find(|(pair, _)| *pair == (c, v))
                .map_or(&[], |(_, states)| states);
            let mask = crate::instance::allowed::settable_in(c, v);
            for s in State::ALL {
                assert_eq!(
                    mask & s as u8 != 0,
                    expected.contains(&s),
                    "{c:?} {v:?} in {s:?}"
                );
            }
        }
    }
}
