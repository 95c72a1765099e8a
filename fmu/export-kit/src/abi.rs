//! The generic bodies of the 34 FMI 2.0 functions. [`crate::export_fmu!`] generates the
//! `#[no_mangle] extern "C"` symbols that forward here with the model type filled in.
//!
//! Every body runs inside `catch_unwind`: a panic in the model or the kit becomes `fmi2Fatal`
//! (the instance moves to the fatal state, the message goes to the logger), never an unwind into
//! the importer. Pointers are checked before use; NULL instance → `fmi2Error` with a line on stderr.
//!
//! # Safety
//! All functions here are `unsafe`: the importer must pass pointers obeying the FMI 2.0 standard
//! (arrays of at least the stated length, instances it got from `fmi2Instantiate` and has not freed).
#![allow(
    clippy::missing_safety_doc,
    clippy::too_many_arguments,
    non_upper_case_globals
)]

use crate::instance::{
    allowed, Instance, Snapshot, Tag, CAT_FATAL, INSTANCE_MAGIC, SNAPSHOT_MAGIC,
};
use crate::model::Model;
use crate::types::fmi2Status::*;
use crate::types::*;
use std::ffi::{c_char, CStr, CString};
use std::io::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};

#[cold]
fn stderr_line(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".into()
    }
}

/// Run `f` on the instance behind `c`, with NULL/tag checks and panic containment. Inlined into
/// each function's body (each call site has its own closure, so this duplicates nothing): a call
/// less per `fmi2SetReal`, `fmi2DoStep` and `fmi2GetReal`, ~85 instructions per closed-loop step.
/// What happens after a failed check or a panic is out of line ([`refuse_instance`],
/// [`contain_panic`]): inlined, its formatting kept `func` in a stack slot written on entry to
/// every call.
#[inline(always)]
unsafe fn with<M: Model>(
    c: fmi2Component,
    func: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    // SAFETY (tag): the importer promises `c` came from an fmi2Instantiate; the tag catches
    // (best effort) freed instances and instances of another kit FMU in the same process.
    if c.is_null() || !unsafe { Tag::check::<M>(c, INSTANCE_MAGIC) } {
        return refuse_instance::<M>(c, func);
    }
    let inst = c as *mut Instance<M>;
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *inst }))) {
        Ok(s) => s,
        Err(p) => unsafe { contain_panic(inst, func, p) },
    }
}

/// [`with`] on a NULL or foreign `c`: a line on stderr (there is no logger to use), `fmi2Error`.
#[cold]
#[inline(never)]
fn refuse_instance<M: Model>(c: fmi2Component, func: &'static str) -> fmi2Status {
    if c.is_null() {
        stderr_line(&format!("{func}: NULL instance"));
    } else {
        stderr_line(&format!(
            "{func}: not a live {} instance",
            M::DEFINITION.model_identifier
        ));
    }
    fmi2Error
}

/// [`with`] after `func` panicked on `inst`: the instance moves to the fatal state and the
/// message goes to its logger (itself inside `catch_unwind`); `fmi2Fatal`.
///
/// # Safety
/// `inst` is the live instance `func` was called on.
#[cold]
#[inline(never)]
unsafe fn contain_panic<M: Model>(
    inst: *mut Instance<M>,
    func: &'static str,
    p: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    let msg = panic_text(&*p);
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = unsafe { &mut *inst };
        inst.state = crate::instance::State::Fatal;
        inst.log(
            fmi2Fatal,
            CAT_FATAL,
            &format!(
                "instance `{}`: {func}: internal panic: {msg}",
                inst.name().to_string_lossy()
            ),
        );
    }));
    fmi2Fatal
}

/// A slice from a C array; `None` if the pointer is NULL while `n > 0`.
unsafe fn arr<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn arr_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate_inner::<M>(instance_name, fmu_type, guid, functions, logging_on)
    }));
    match r {
        Ok(c) => c,
        Err(p) => {
            stderr_line(&format!(
                "fmi2Instantiate: internal panic: {}",
                panic_text(&*p)
            ));
            std::ptr::null_mut()
        }
    }
}

unsafe fn instantiate_inner<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let def = M::DEFINITION;
    let id = def.model_identifier;
    if functions.is_null() {
        stderr_line(&format!("{id}: fmi2Instantiate: NULL callback functions"));
        return std::ptr::null_mut();
    }
    // SAFETY: non-NULL, and the importer passes a valid fmi2CallbackFunctions.
    let cb = unsafe { *functions };
    let Some(logger) = cb.logger else {
        stderr_line(&format!("{id}: fmi2Instantiate: NULL logger callback"));
        return std::ptr::null_mut();
    };
    let name: CString = if instance_name.is_null() {
        stderr_line(&format!("{id}: fmi2Instantiate: NULL instanceName"));
        return std::ptr::null_mut();
    } else {
        unsafe { CStr::from_ptr(instance_name) }.to_owned()
    };
    // From here on the logger is usable: reasons go there.
    let refuse = |msg: String| {
        let text = CString::new(msg.replace('\0', "")).unwrap_or_default();
        unsafe {
            logger(
                cb.componentEnvironment,
                name.as_ptr(),
                fmi2Error,
                c"logStatusError".as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
        std::ptr::null_mut()
    };
    if let Err(problems) = def.check() {
        return refuse(format!(
            "fmi2Instantiate: the model definition is invalid: {}",
            problems.join("; ")
        ));
    }
    if fmu_type != fmi2CoSimulation {
        return refuse(format!(
            "fmi2Instantiate: {id} supports only Co-Simulation (fmi2CoSimulation = 1), got fmuType {fmu_type}"
        ));
    }
    let expected = crate::describe::guid(def);
    if guid.is_null() {
        return refuse("fmi2Instantiate: NULL GUID".into());
    }
    let given = unsafe { CStr::from_ptr(guid) }.to_string_lossy();
    if given != expected {
        return refuse(format!(
            "fmi2Instantiate: GUID {given} does not match this binary's {expected} \
             (modelDescription.xml and binary are from different builds)"
        ));
    }
    let inst = Box::new(Instance::<M>::new(
        name,
        logger,
        cb.componentEnvironment,
        logging_on != fmi2False,
    ));
    inst.log_call(
        "fmi2Instantiate",
        format_args!(
            "instanceName=\"{}\", fmuType=fmi2CoSimulation, fmuGUID=\"{given}\", loggingOn=true",
            inst.name().to_string_lossy()
        ),
    );
    Box::into_raw(inst) as fmi2Component
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = c as *mut Instance<M>;
        // SAFETY: see `with`; after the tag reset, a double free is refused instead of freeing twice.
        unsafe {
            if !Tag::check::<M>(c, INSTANCE_MAGIC) {
                stderr_line(&format!(
                    "fmi2FreeInstance: not a live {} instance (double free?)",
                    M::DEFINITION.model_identifier
                ));
                return;
            }
            (*inst).log_call("fmi2FreeInstance", format_args!(""));
            (*inst).tag.magic = 0;
            drop(Box::from_raw(inst));
        }
    }));
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetDebugLogging", |i| {
            let Some(cats) = arr(categories, n) else {
                return i.fail("fmi2SetDebugLogging", "NULL categories array");
            };
            let mut names = Vec::with_capacity(n);
            for &p in cats {
                if p.is_null() {
                    return i.fail("fmi2SetDebugLogging", "NULL category name");
                }
                names.push(CStr::from_ptr(p));
            }
            i.set_debug_logging(on != fmi2False, &names)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |i| {
            i.setup_experiment(
                (tolerance_defined != fmi2False).then_some(tolerance),
                start,
                (stop_defined != fmi2False).then_some(stop),
            )
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }
}
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2ExitInitializationMode", |i| {
            i.exit_initialization_mode()
        })
    }
}
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2Terminate", |i| i.terminate()) }
}
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2Reset", |i| i.reset()) }
}

macro_rules! getter {
    ($fn:ident, $method:ident, $name:literal, $t:ty) => {
        pub unsafe fn $fn<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $t,
        ) -> fmi2Status {
            unsafe {
                with::<M>(c, $name, |i| match (arr(vr, n), arr_mut(value, n)) {
                    (Some(vr), Some(value)) => i.$method(vr, value),
                    _ => i.fail($name, "NULL array with nvr > 0"),
                })
            }
        }
    };
}
getter!(get_real, get_real, "fmi2GetReal", fmi2Real);
getter!(get_integer, get_integer, "fmi2GetInteger", fmi2Integer);
getter!(get_boolean, get_boolean, "fmi2GetBoolean", fmi2Boolean);
getter!(get_string, get_string, "fmi2GetString", fmi2String);

macro_rules! setter {
    ($fn:ident, $method:ident, $name:literal, $t:ty) => {
        pub unsafe fn $fn<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $t,
        ) -> fmi2Status {
            unsafe {
                with::<M>(c, $name, |i| match (arr(vr, n), arr(value, n)) {
                    (Some(vr), Some(value)) => i.$method(vr, value),
                    _ => i.fail($name, "NULL array with nvr > 0"),
                })
            }
        }
    };
}
setter!(set_real, set_real, "fmi2SetReal", fmi2Real);
setter!(set_integer, set_integer, "fmi2SetInteger", fmi2Integer);
setter!(set_boolean, set_boolean, "fmi2SetBoolean", fmi2Boolean);

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetString", |i| match (arr(vr, n), arr(value, n)) {
            (Some(vr), Some(value)) => {
                let strs: Vec<Option<&CStr>> = value
                    .iter()
                    .map(|p| (!p.is_null()).then(|| CStr::from_ptr(*p)))
                    .collect();
                i.set_string(vr, &strs)
            }
            _ => i.fail("fmi2SetString", "NULL array with nvr > 0"),
        })
    }
}

fn snapshot_ptr_ok<M: Model>(p: fmi2FMUstate) -> bool {
    // SAFETY (caller): `p` is non-NULL and was produced by this FMU's Get/DeSerialize.
    !p.is_null() && unsafe { Tag::check::<M>(p, SNAPSHOT_MAGIC) }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(
                F,
                format_args!(
                    "FMUstate={}",
                    Ptr(if state.is_null() {
                        std::ptr::null_mut()
                    } else {
                        *state
                    })
                ),
            );
            if let Err(s) = i.sequence(F, allowed::ANY_BUT_FATAL) {
                return s;
            }
            if state.is_null() {
                return i.fail(F, "NULL FMUstate pointer");
            }
            if (*state).is_null() {
                let snap = i.snapshot();
                *state = i.track(snap) as fmi2FMUstate;
            } else if snapshot_ptr_ok::<M>(*state) {
                // Overwrite the importer's earlier state in place: the same heap object, the
                // value buffers reused (`Values::clone_from`); the model is cloned with its own
                // `clone_from` (a plain clone for a derived `Clone`).
                i.snapshot_into(&mut *(*state as *mut Snapshot<M>));
            } else {
                return i.fail(F, "*FMUstate is neither NULL nor a state of this FMU");
            }
            fmi2OK
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("FMUstate={}", Ptr(state)));
            if let Err(s) = i.sequence(F, allowed::ANY_BUT_FATAL) {
                return s;
            }
            if !snapshot_ptr_ok::<M>(state) {
                return i.fail(F, "FMUstate is NULL or not a state of this FMU");
            }
            i.restore(&*(state as *const Snapshot<M>));
            fmi2OK
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(
                F,
                format_args!(
                    "FMUstate={}",
                    Ptr(if state.is_null() {
                        std::ptr::null_mut()
                    } else {
                        *state
                    })
                ),
            );
            if state.is_null() || (*state).is_null() {
                return fmi2OK; // nothing to free
            }
            let snap = *state as *mut Snapshot<M>;
            // Only the instance that handed a state out frees it: its list must not keep a
            // dangling pointer that fmi2FreeInstance would free a second time.
            if !i.untrack(snap) {
                return if snapshot_ptr_ok::<M>(snap as fmi2FMUstate) {
                    i.fail(
                        F,
                        "FMUstate was created by another instance; free it through that one",
                    )
                } else {
                    i.fail(F, "FMUstate is not a live state of this instance")
                };
            }
            (*snap).tag.magic = 0;
            drop(Box::from_raw(snap));
            *state = std::ptr::null_mut();
            fmi2OK
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("FMUstate={}", Ptr(state)));
            if let Err(s) = i.sequence(F, allowed::ANY_BUT_FATAL) {
                return s;
            }
            if !snapshot_ptr_ok::<M>(state) || size.is_null() {
                return i.fail(F, "FMUstate or size pointer is NULL or invalid");
            }
            let bytes = crate::state::encode(&*(state as *const Snapshot<M>), &i.interface_hash);
            *size = bytes.len();
            fmi2OK
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("FMUstate={}, size={size}", Ptr(state)));
            if let Err(s) = i.sequence(F, allowed::ANY_BUT_FATAL) {
                return s;
            }
            if !snapshot_ptr_ok::<M>(state) || out.is_null() {
                return i.fail(F, "FMUstate or buffer is NULL or invalid");
            }
            let bytes = crate::state::encode(&*(state as *const Snapshot<M>), &i.interface_hash);
            if size < bytes.len() {
                return i.fail(
                    F,
                    format!(
                        "buffer of {size} bytes is smaller than the state ({} bytes)",
                        bytes.len()
                    ),
                );
            }
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), out as *mut u8, bytes.len());
            fmi2OK
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("size={size}"));
            if let Err(s) = i.sequence(F, allowed::ANY_BUT_FATAL) {
                return s;
            }
            if state.is_null() {
                return i.fail(F, "NULL FMUstate pointer");
            }
            let Some(b) = arr(bytes as *const u8, size) else {
                return i.fail(F, "NULL buffer");
            };
            match crate::state::decode::<M>(b, &i.interface_hash) {
                Err(e) => i.fail(F, e),
                Ok(snap) => {
                    if (*state).is_null() {
                        *state = i.track(snap) as fmi2FMUstate;
                    } else if snapshot_ptr_ok::<M>(*state) {
                        *(*state as *mut Snapshot<M>) = snap;
                    } else {
                        return i.fail(F, "*FMUstate is neither NULL nor a state of this FMU");
                    }
                    fmi2OK
                }
            }
        })
    }
}

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        with::<M>(c, F, |i| {
            i.not_supported(F, allowed::GET, "providesDirectionalDerivative")
        })
    }
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        with::<M>(c, F, |i| {
            i.not_supported(F, allowed::SET_INPUT_DERIVATIVES, "canInterpolateInputs")
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        with::<M>(c, F, |i| {
            i.not_supported(
                F,
                allowed::GET_OUTPUT_DERIVATIVES,
                "maxOutputDerivativeOrder > 0",
            )
        })
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2CancelStep";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!(""));
            match i.sequence(F, allowed::CANCEL_STEP) {
                Err(s) => s,
                Ok(()) => fmi2OK,
            }
        })
    }
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("s={kind}"));
            if let Err(s) = i.sequence(F, allowed::STATUS) {
                return s;
            }
            if value.is_null() {
                return i.fail(F, "NULL value pointer");
            }
            match kind {
                fmi2DoStepStatus => {
                    *value = i.last_step_status();
                    fmi2OK
                }
                _ => i.status_unavailable(F, kind),
            }
        })
    }
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("s={kind}"));
            if let Err(s) = i.sequence(F, allowed::STATUS) {
                return s;
            }
            if value.is_null() {
                return i.fail(F, "NULL value pointer");
            }
            match kind {
                fmi2LastSuccessfulTime => {
                    *value = i.last_successful_time();
                    fmi2OK
                }
                _ => i.status_unavailable(F, kind),
            }
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("s={kind}"));
            match i.sequence(F, allowed::STATUS) {
                Err(s) => s,
                Ok(()) => i.status_unavailable(F, kind),
            }
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("s={kind}"));
            if let Err(s) = i.sequence(F, allowed::STATUS) {
                return s;
            }
            if value.is_null() {
                return i.fail(F, "NULL value pointer");
            }
            match kind {
                // The models never ask the master to stop early.
                fmi2Terminated => {
                    *value = fmi2False;
                    fmi2OK
                }
                _ => i.status_unavailable(F, kind),
            }
        })
    }
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    unsafe {
        with::<M>(c, F, |i| {
            i.log_call(F, format_args!("s={kind}"));
            match i.sequence(F, allowed::STATUS) {
                Err(s) => s,
                Ok(()) => i.status_unavailable(F, kind),
            }
        })
    }
}

/// Copy `text` plus a NUL into `buf` if it fits; returns the size needed (including the NUL).
/// Backs the extra symbols `fmi2export_model_description_xml` / `fmi2export_documentation_html`
/// through which the build tool reads the XML out of the compiled binary.
pub unsafe fn copy_text(text: &str, buf: *mut c_char, len: usize) -> usize {
    let need = text.len() + 1;
    if !buf.is_null() && len >= need {
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), buf as *mut u8, text.len());
            *buf.add(text.len()) = 0;
        }
    }
    need
}

pub unsafe fn model_description_xml<M: Model>(buf: *mut c_char, len: usize) -> usize {
    catch_unwind(
        || match crate::describe::model_description_xml(M::DEFINITION) {
            Ok(xml) => unsafe { copy_text(&xml, buf, len) },
            Err(e) => {
                stderr_line(&format!("modelDescription.xml: {e}"));
                0
            }
        },
    )
    .unwrap_or(0)
}

pub unsafe fn documentation_html<M: Model>(buf: *mut c_char, len: usize) -> usize {
    catch_unwind(|| unsafe {
        copy_text(
            &crate::describe::documentation_html(M::DEFINITION),
            buf,
            len,
        )
    })
    .unwrap_or(0)
}

/// A pointer in a logged call: `NULL` or its address.
struct Ptr(*mut std::ffi::c_void);

impl std::fmt::Display for Ptr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_null() {
            f.write_str("NULL")
        } else {
            write!(f, "{:p}", self.0)
        }
    }
}
