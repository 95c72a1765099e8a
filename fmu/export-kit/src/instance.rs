//! One FMU instance: the FMI 2.0 Co-Simulation state machine, the value store, logging, and
//! FMU-state snapshots. Safe Rust only; the C pointers are handled in [`crate::abi`].
//!
//! Errors caused by the *arguments* of a call (unknown value reference, NaN input, a fixed
//! parameter after initialization, a wrong communication point, an illegal call sequence) return
//! `fmi2Error` and leave the instance as it was, so that an importer can report and continue
//! tearing down; so does a step size the model refuses in [`Model::check_step`]. Errors of the *model* (initialization refused, a step failed) move the instance
//! to the `error` state, from which only getters, `fmi2Reset` and `fmi2FreeInstance` lead on.

use crate::access::RealAccess;
use crate::identity::{interface_hash, model_fingerprint};
use crate::model::{space_index, Kind, Model, Space, Values, Var};
use crate::types::*;
use fmi2_md::{Causality, Variability};
use std::ffi::{c_void, CStr, CString};
use std::fmt::Write as _;

/// Index of each kit category in [`ModelDef::log_categories_all`] (the kit's come first).
pub(crate) const CAT_WARNING: usize = 0;
pub(crate) const CAT_DISCARD: usize = 1;
pub(crate) const CAT_ERROR: usize = 2;
pub(crate) const CAT_FATAL: usize = 3;
pub(crate) const CAT_CALLS: usize = 4;
pub(crate) const CAT_ALL: usize = 5;

pub(crate) use crate::lifecycle::allowed;
pub use crate::lifecycle::State;

/// Tag in front of every instance, checked before use, to refuse a pointer that is not a live
/// instance of this kit (a freed one, or another library's).
pub(crate) const INSTANCE_MAGIC: u64 = 0x4649_3252_5349_4e53; // "FI2RSINS"
pub(crate) const SNAPSHOT_MAGIC: u64 = 0x4649_3252_5353_4e50; // "FI2RSSNP"

/// The first field of [`Instance`] and [`Snapshot`] (both `repr(C)`, so it sits at offset 0 for
/// every model type): the kind of object and which model it belongs to. Every kit FMU has the
/// same magic numbers, and one process may load several kit FMUs (the runner loads DipcPlant and
/// FlqgController), so the model fingerprint is what refuses a plant instance passed to the
/// controller's functions. Best effort only: reading through a dangling pointer is undefined
/// behaviour whatever the check finds.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tag {
    pub magic: u64,
    pub model: u64,
}

impl Tag {
    /// The tag of a live object of kind `magic` of model `M`.
    pub(crate) fn live<M: Model>(magic: u64) -> Tag {
        Tag {
            magic,
            model: const { model_fingerprint(M::DEFINITION) },
        }
    }

    /// Does the object behind `p` carry the live tag of kind `magic` of model `M`?
    ///
    /// # Safety
    /// `p` is non-NULL and points at at least 16 readable bytes (the importer promises it came
    /// from one of the kit's constructors).
    pub(crate) unsafe fn check<M: Model>(p: *const std::ffi::c_void, magic: u64) -> bool {
        // SAFETY: see above; `Tag` is the first field of both tagged types.
        unsafe { *(p as *const Tag) == Tag::live::<M>(magic) }
    }
}

type Logger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

/// An in-memory FMU state (`fmi2FMUstate` points at one of these).
#[repr(C)]
#[derive(Clone)]
pub(crate) struct Snapshot<M: Model> {
    pub tag: Tag,
    pub state: State,
    pub values: Values,
    pub model: Option<M>,
    pub dirty: bool,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub last_step_status: fmi2Status,
}

#[repr(C)]
pub struct Instance<M: Model> {
    pub(crate) tag: Tag,
    name: CString,
    logger: Logger,
    env: *mut c_void,
    categories: Vec<CString>,
    enabled: Vec<bool>,
    /// `category_on(CAT_CALLS)`, kept by the two places that change `enabled` (`new`,
    /// `set_debug_logging`): every FMI function asks it, the per-step ones at every step, and
    /// one field test is cheaper than two bounds-checked lookups.
    calls_on: bool,
    pub(crate) state: State,
    values: Values,
    model: Option<M>,
    /// A parameter or input changed since the model was last initialized.
    dirty: bool,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    last_step_status: fmi2Status,
    /// Variable (index into the definition) of each value reference, per space.
    by_vr: [Vec<usize>; 4],
    /// The Real tables of the per-step fast paths (set, get, finite check after a step).
    reals: RealAccess,
    pub(crate) interface_hash: [u8; 32],
    /// The FMU states this instance handed out (`fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`
    /// with `*FMUstate == NULL`) and the importer has not freed yet; `fmi2FreeInstance` frees
    /// them (FMI 2.0: FreeInstance releases everything the FMU allocated).
    snapshots: Vec<*mut Snapshot<M>>,
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        for p in self.snapshots.drain(..) {
            // SAFETY: every pointer in the list came from `Box::into_raw` in `track` and was
            // removed from it (in `untrack`) before any other free.
            unsafe {
                (*p).tag.magic = 0;
                drop(Box::from_raw(p));
            }
        }
    }
}

fn state_name(s: State) -> &'static str {
    match s {
        State::Instantiated => "instantiated",
        State::InitializationMode => "initializationMode",
        State::StepComplete => "stepComplete",
        State::StepFailed => "stepFailed",
        State::StepCanceled => "stepCanceled",
        State::Terminated => "terminated",
        State::Error => "error",
        State::Fatal => "fatal",
    }
}

/// Relative tolerance for "the communication point equals the FMU's time".
const TIME_RTOL: f64 = 1e-9;

impl<M: Model> Instance<M> {
    pub(crate) fn new(name: CString, logger: Logger, env: *mut c_void, logging_on: bool) -> Self {
        let def = M::DEFINITION;
        let categories: Vec<CString> = def
            .log_categories_all()
            .map(|(n, _)| CString::new(n).unwrap_or_default())
            .collect();
        let mut enabled = vec![logging_on; categories.len()];
        for c in [CAT_WARNING, CAT_DISCARD, CAT_ERROR, CAT_FATAL] {
            enabled[c] = true;
        }
        let mut by_vr: [Vec<usize>; 4] = Default::default();
        for (i, n) in def.space_sizes().iter().enumerate() {
            by_vr[i] = vec![usize::MAX; *n];
        }
        for (i, v) in def.variables.iter().enumerate() {
            by_vr[space_index(v.kind.space())][v.vr as usize] = i;
        }
        let mut inst = Instance {
            tag: Tag::live::<M>(INSTANCE_MAGIC),
            name,
            logger,
            env,
            categories,
            enabled,
            calls_on: false,
            state: State::Instantiated,
            values: Values::from_start(def),
            model: None,
            dirty: true,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            last_step_status: fmi2Status::fmi2OK,
            by_vr,
            reals: RealAccess::of(def),
            interface_hash: interface_hash(def),
            snapshots: Vec::new(),
        };
        inst.calls_on = inst.category_on(CAT_CALLS);
        inst
    }

    pub fn state(&self) -> State {
        self.state
    }

    #[inline]
    fn category_on(&self, cat: usize) -> bool {
        self.enabled.get(cat).copied().unwrap_or(false) || self.enabled[CAT_ALL]
    }

    /// Is `logCalls` on (itself or through `logAll`)?
    #[inline]
    fn calls_on(&self) -> bool {
        self.calls_on
    }

    /// Send one message to the importer's logger: format `"%s"`, the text as the argument.
    pub(crate) fn log(&self, status: fmi2Status, cat: usize, msg: &str) {
        if !self.category_on(cat) {
            return;
        }
        let text = CString::new(msg.replace('\0', "\\0")).unwrap_or_default();
        // SAFETY: the logger was checked non-NULL at instantiation; all strings are NUL-terminated
        // and outlive the call; "%s" consumes exactly the one string argument we pass.
        unsafe {
            (self.logger)(
                self.env,
                self.name.as_ptr(),
                status,
                self.categories[cat].as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }

    /// Log an error naming the instance and the function; returns `fmi2Error`. Cold and out of
    /// line: the compiler then moves every error branch of the per-step functions away from
    /// their hot path, so that path takes fewer instruction-cache lines.
    #[cold]
    #[inline(never)]
    pub(crate) fn fail(&self, func: &str, msg: impl std::fmt::Display) -> fmi2Status {
        self.log(
            fmi2Status::fmi2Error,
            CAT_ERROR,
            &format!("instance `{}`: {func}: {msg}", self.name.to_string_lossy()),
        );
        fmi2Status::fmi2Error
    }

    /// Log one FMI call as `func(args)` in `logCalls`. With the category off this is one bool
    /// test: `args` is a `format_args!`, formatted (and a message allocated) only when logged.
    #[inline]
    pub(crate) fn log_call(&self, func: &str, args: std::fmt::Arguments) {
        if self.calls_on() {
            self.log_call_text(func, args);
        }
    }

    #[cold]
    #[inline(never)]
    fn log_call_text(&self, func: &str, args: std::fmt::Arguments) {
        self.log(fmi2Status::fmi2OK, CAT_CALLS, &format!("{func}({args})"));
    }

    /// Log a get or set call in `logCalls` as `func(name=value, …)` (variables by name; values
    /// `None` when a getter failed before reading them). Nothing is formatted when off.
    #[inline]
    fn log_access<T: std::fmt::Display>(
        &self,
        func: &str,
        space: Space,
        vrs: &[u32],
        vals: Option<&[T]>,
    ) {
        if self.calls_on() {
            self.log_access_text(func, space, vrs, vals);
        }
    }

    #[cold]
    #[inline(never)]
    fn log_access_text<T: std::fmt::Display>(
        &self,
        func: &str,
        space: Space,
        vrs: &[u32],
        vals: Option<&[T]>,
    ) {
        let mut text = String::with_capacity(16 + 24 * vrs.len());
        let _ = write!(text, "{func}(");
        for (k, vr) in vrs.iter().enumerate() {
            if k > 0 {
                text.push_str(", ");
            }
            match self.var(space, *vr) {
                Some(v) => text.push_str(v.name),
                None => {
                    let _ = write!(text, "<unknown vr {vr}>");
                }
            }
            if let Some(x) = vals.and_then(|v| v.get(k)) {
                let _ = write!(text, "={x}");
            }
        }
        text.push(')');
        self.log(fmi2Status::fmi2OK, CAT_CALLS, &text);
    }

    /// The call-sequence check: is `func` legal in the current state?
    pub(crate) fn sequence(&self, func: &str, mask: u8) -> Result<(), fmi2Status> {
        if self.state as u8 & mask != 0 {
            return Ok(());
        }
        Err(self.fail(
            func,
            format!(
                "illegal call sequence: not allowed in state {}",
                state_name(self.state)
            ),
        ))
    }

    // ---- life cycle -----------------------------------------------------------------------

    pub(crate) fn set_debug_logging(&mut self, on: bool, names: &[&CStr]) -> fmi2Status {
        const F: &str = "fmi2SetDebugLogging";
        if let Err(s) = self.sequence(F, allowed::ANY_BUT_FATAL) {
            return s;
        }
        let status = self.apply_debug_logging(on, names);
        self.calls_on = self.category_on(CAT_CALLS);
        // Logged after the change, so that turning logCalls on logs this call too.
        if self.calls_on() {
            let mut list = String::new();
            for (k, n) in names.iter().enumerate() {
                let sep = if k > 0 { ", " } else { "" };
                let _ = write!(list, "{sep}{}", n.to_string_lossy());
            }
            self.log_call(F, format_args!("loggingOn={on}, categories=[{list}]"));
        }
        status
    }

    fn apply_debug_logging(&mut self, on: bool, names: &[&CStr]) -> fmi2Status {
        const F: &str = "fmi2SetDebugLogging";
        if names.is_empty() {
            self.enabled.iter_mut().for_each(|e| *e = on);
            return fmi2Status::fmi2OK;
        }
        let mut idx = Vec::with_capacity(names.len());
        for n in names {
            match self.categories.iter().position(|c| c.as_c_str() == *n) {
                Some(i) => idx.push(i),
                None => {
                    return self.fail(F, format!("unknown log category `{}`", n.to_string_lossy()))
                }
            }
        }
        for i in idx {
            self.enabled[i] = on;
        }
        fmi2Status::fmi2OK
    }

    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> fmi2Status {
        const F: &str = "fmi2SetupExperiment";
        self.log_call(
            F,
            format_args!(
                "tolerance={}, startTime={start}, stopTime={}",
                Defined(tolerance),
                Defined(stop)
            ),
        );
        if let Err(s) = self.sequence(F, allowed::SETUP) {
            return s;
        }
        if !start.is_finite() {
            return self.fail(F, format!("startTime must be finite, got {start}"));
        }
        if let Some(t) = stop {
            if !(t.is_finite() && t >= start) {
                return self.fail(
                    F,
                    format!("stopTime {t} must be finite and >= startTime {start}"),
                );
            }
        }
        self.start_time = start;
        self.time = start;
        self.last_successful_time = start;
        self.stop_time = stop;
        fmi2Status::fmi2OK
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> fmi2Status {
        const F: &str = "fmi2EnterInitializationMode";
        self.log_call(F, format_args!(""));
        if let Err(s) = self.sequence(F, allowed::ENTER_INIT) {
            return s;
        }
        self.state = State::InitializationMode;
        fmi2Status::fmi2OK
    }

    /// (Re)build the model from the current values if anything changed since the last time.
    fn ensure_initialized(&mut self, func: &str) -> Result<(), fmi2Status> {
        if self.model.is_some() && !self.dirty {
            return Ok(());
        }
        match M::initialize(&mut self.values) {
            Ok(m) => {
                self.model = Some(m);
                self.dirty = false;
            }
            Err(e) => {
                self.model = None;
                return Err(self.fail(func, format!("the model refused its parameters: {e}")));
            }
        }
        if let Some(name) = self.first_non_finite() {
            self.model = None;
            return Err(self.fail(
                func,
                format!("initialization produced a non-finite value in `{name}`"),
            ));
        }
        Ok(())
    }

    fn first_non_finite(&self) -> Option<&'static str> {
        let vr = self.values.reals.iter().position(|x| !x.is_finite())?;
        Some(M::DEFINITION.variables[self.by_vr[0][vr]].name)
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> fmi2Status {
        const F: &str = "fmi2ExitInitializationMode";
        self.log_call(F, format_args!(""));
        if let Err(s) = self.sequence(F, allowed::EXIT_INIT) {
            return s;
        }
        if let Err(s) = self.ensure_initialized(F) {
            self.state = State::Error;
            return s;
        }
        self.state = State::StepComplete;
        self.last_successful_time = self.time;
        fmi2Status::fmi2OK
    }

    pub(crate) fn terminate(&mut self) -> fmi2Status {
        const F: &str = "fmi2Terminate";
        self.log_call(F, format_args!(""));
        if let Err(s) = self.sequence(F, allowed::TERMINATE) {
            return s;
        }
        self.state = State::Terminated;
        fmi2Status::fmi2OK
    }

    pub(crate) fn reset(&mut self) -> fmi2Status {
        const F: &str = "fmi2Reset";
        self.log_call(F, format_args!(""));
        if let Err(s) = self.sequence(F, allowed::ANY_BUT_FATAL) {
            return s;
        }
        self.values = Values::from_start(M::DEFINITION);
        self.model = None;
        self.dirty = true;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        self.last_step_status = fmi2Status::fmi2OK;
        self.state = State::Instantiated;
        fmi2Status::fmi2OK
    }

    // ---- get / set ------------------------------------------------------------------------

    fn var(&self, space: Space, vr: fmi2ValueReference) -> Option<&'static Var> {
        let i = *self.by_vr[space_index(space)].get(vr as usize)?;
        M::DEFINITION.variables.get(i)
    }

    fn lookup(
        &self,
        func: &str,
        space: Space,
        vrs: &[fmi2ValueReference],
    ) -> Result<(), fmi2Status> {
        for &vr in vrs {
            self.known_var(func, space, vr)?;
        }
        Ok(())
    }

    /// The variable `vr` refers to, or `fmi2Error` (logged) if there is none.
    fn known_var(
        &self,
        func: &str,
        space: Space,
        vr: fmi2ValueReference,
    ) -> Result<&'static Var, fmi2Status> {
        self.var(space, vr).ok_or_else(|| {
            self.fail(
                func,
                format!("unknown value reference {vr} for a {space:?} variable"),
            )
        })
    }

    /// Before a getter: check the state and bring calculated values up to date.
    fn prepare_get(
        &mut self,
        func: &str,
        space: Space,
        vrs: &[fmi2ValueReference],
    ) -> Result<(), fmi2Status> {
        self.sequence(func, allowed::GET)?;
        self.lookup(func, space, vrs)?;
        if self.state == State::InitializationMode {
            self.ensure_initialized(func)?;
        }
        Ok(())
    }

    #[inline]
    pub(crate) fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        // Fast path (every step): a legal state that needs no initialization, known references.
        let fast = self.state as u8 & allowed::GET != 0
            && self.state != State::InitializationMode
            && self.reals.all_known(vrs);
        if fast {
            for (o, vr) in out.iter_mut().zip(vrs) {
                *o = self.values.reals[*vr as usize];
            }
            self.log_access("fmi2GetReal", Space::Real, vrs, Some(&*out));
            return fmi2Status::fmi2OK;
        }
        if let Err(s) = self.prepare_get("fmi2GetReal", Space::Real, vrs) {
            self.log_access::<u8>("fmi2GetReal", Space::Real, vrs, None);
            return s;
        }
        for (o, vr) in out.iter_mut().zip(vrs) {
            *o = self.values.reals[*vr as usize];
        }
        self.log_access("fmi2GetReal", Space::Real, vrs, Some(&*out));
        fmi2Status::fmi2OK
    }

    pub(crate) fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        if let Err(s) = self.prepare_get("fmi2GetInteger", Space::Integer, vrs) {
            self.log_access::<u8>("fmi2GetInteger", Space::Integer, vrs, None);
            return s;
        }
        for (o, vr) in out.iter_mut().zip(vrs) {
            *o = self.values.ints[*vr as usize];
        }
        self.log_access("fmi2GetInteger", Space::Integer, vrs, Some(&*out));
        fmi2Status::fmi2OK
    }

    pub(crate) fn get_boolean(&mut self, vrs: &[u32], out: &mut [fmi2Boolean]) -> fmi2Status {
        if let Err(s) = self.prepare_get("fmi2GetBoolean", Space::Boolean, vrs) {
            self.log_access::<u8>("fmi2GetBoolean", Space::Boolean, vrs, None);
            return s;
        }
        for (o, vr) in out.iter_mut().zip(vrs) {
            *o = self.values.bools[*vr as usize] as fmi2Boolean;
        }
        if self.calls_on() {
            let shown: Vec<bool> = out.iter().map(|b| *b != fmi2False).collect();
            self.log_access("fmi2GetBoolean", Space::Boolean, vrs, Some(&shown));
        }
        fmi2Status::fmi2OK
    }

    /// The pointers stay valid until the next call that changes a String or frees the instance.
    pub(crate) fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> fmi2Status {
        if let Err(s) = self.prepare_get("fmi2GetString", Space::String, vrs) {
            self.log_access::<u8>("fmi2GetString", Space::String, vrs, None);
            return s;
        }
        for (o, vr) in out.iter_mut().zip(vrs) {
            *o = self.values.strings[*vr as usize].as_ptr();
        }
        if self.calls_on() {
            let shown: Vec<Quoted> = vrs
                .iter()
                .map(|vr| {
                    Quoted(
                        self.values.strings[*vr as usize]
                            .to_string_lossy()
                            .into_owned(),
                    )
                })
                .collect();
            self.log_access("fmi2GetString", Space::String, vrs, Some(&shown));
        }
        fmi2Status::fmi2OK
    }

    /// May this variable be set now? (causality, variability and state rules of FMI 2.0.)
    fn settable(&self, v: &Var) -> Result<(), String> {
        if allowed::settable_in(v.causality, v.variability) & self.state as u8 != 0 {
            return Ok(());
        }
        // Why not (the call sequence is checked before: the state allows fmi2Set*).
        match (v.causality, v.variability) {
            (_, Variability::Constant) => Err(format!("`{}` is a constant", v.name)),
            (Causality::Parameter, _) => Err(format!(
                "`{}` is a fixed parameter and cannot change after initialization",
                v.name
            )),
            (c, _) => Err(format!(
                "`{}` has causality=\"{c}\" and cannot be set",
                v.name
            )),
        }
    }

    /// Validate every (variable, value) pair before changing anything, so a refused call has no effect.
    fn prepare_set<T: Copy>(
        &mut self,
        func: &str,
        space: Space,
        vrs: &[u32],
        vals: &[T],
        check: impl Fn(&Var, T) -> Result<(), String>,
    ) -> Result<(), fmi2Status> {
        self.sequence(func, allowed::SET)?;
        for (vr, x) in vrs.iter().zip(vals) {
            let v = self.known_var(func, space, *vr)?;
            if let Err(e) = self.settable(v).and_then(|_| check(v, *x)) {
                return Err(self.fail(func, e));
            }
        }
        if matches!(self.state, State::Instantiated | State::InitializationMode) {
            self.dirty = true;
        }
        Ok(())
    }

    #[inline]
    pub(crate) fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> fmi2Status {
        self.log_access("fmi2SetReal", Space::Real, vrs, Some(vals));
        // Fast path (every step): the tables say every value is acceptable; otherwise the
        // general checks below find the problem and report it.
        if self.reals.set_ok(self.state, vrs, vals) {
            self.store_reals(vrs, vals);
            return fmi2Status::fmi2OK;
        }
        let check = |v: &Var, x: f64| {
            if !x.is_finite() {
                return Err(format!("refusing non-finite value {x} for `{}`", v.name));
            }
            if let Kind::Real { min, max, .. } = v.kind {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return Err(format!(
                        "value {x} for `{}` is outside [{}, {}]",
                        v.name,
                        min.unwrap_or(f64::NEG_INFINITY),
                        max.unwrap_or(f64::INFINITY)
                    ));
                }
            }
            Ok(())
        };
        if let Err(s) = self.prepare_set("fmi2SetReal", Space::Real, vrs, vals, check) {
            return s;
        }
        self.store_reals(vrs, vals);
        fmi2Status::fmi2OK
    }

    /// Store accepted Real values (what `prepare_set` does after its checks, then the copy).
    fn store_reals(&mut self, vrs: &[u32], vals: &[f64]) {
        if matches!(self.state, State::Instantiated | State::InitializationMode) {
            self.dirty = true;
        }
        // Both stores cut to one length (they have the same): one bounds check per value.
        let n = self.values.reals.len().min(self.values.reals_set.len());
        let reals = &mut self.values.reals[..n];
        let set = &mut self.values.reals_set[..n];
        for (vr, x) in vrs.iter().zip(vals) {
            reals[*vr as usize] = *x;
            set[*vr as usize] = true;
        }
    }

    pub(crate) fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> fmi2Status {
        self.log_access("fmi2SetInteger", Space::Integer, vrs, Some(vals));
        let check = |v: &Var, x: i32| match v.kind {
            Kind::Integer { min, max, .. } => {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    Err(format!(
                        "value {x} for `{}` is outside [{}, {}]",
                        v.name,
                        min.unwrap_or(i32::MIN),
                        max.unwrap_or(i32::MAX)
                    ))
                } else {
                    Ok(())
                }
            }
            Kind::Enumeration { declared_type, .. } => {
                let ok = M::DEFINITION
                    .enumerations
                    .iter()
                    .find(|e| e.name == declared_type)
                    .is_some_and(|e| e.items.iter().any(|i| i.1 == x));
                if ok {
                    Ok(())
                } else {
                    Err(format!(
                        "value {x} for `{}` is not an item of enumeration `{declared_type}`",
                        v.name
                    ))
                }
            }
            _ => Ok(()),
        };
        if let Err(s) = self.prepare_set("fmi2SetInteger", Space::Integer, vrs, vals, check) {
            return s;
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.values.ints[*vr as usize] = *x;
            self.values.ints_set[*vr as usize] = true;
        }
        fmi2Status::fmi2OK
    }

    pub(crate) fn set_boolean(&mut self, vrs: &[u32], vals: &[fmi2Boolean]) -> fmi2Status {
        if self.calls_on() {
            let shown: Vec<bool> = vals.iter().map(|b| *b != fmi2False).collect();
            self.log_access("fmi2SetBoolean", Space::Boolean, vrs, Some(&shown));
        }
        if let Err(s) = self.prepare_set("fmi2SetBoolean", Space::Boolean, vrs, vals, |_, _| Ok(()))
        {
            return s;
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.values.bools[*vr as usize] = *x != fmi2False;
        }
        fmi2Status::fmi2OK
    }

    pub(crate) fn set_string(&mut self, vrs: &[u32], vals: &[Option<&CStr>]) -> fmi2Status {
        if self.calls_on() {
            let shown: Vec<Quoted> = vals
                .iter()
                .map(|x| Quoted(x.map_or("NULL".into(), |c| c.to_string_lossy().into_owned())))
                .collect();
            self.log_access("fmi2SetString", Space::String, vrs, Some(&shown));
        }
        let check = |v: &Var, x: Option<&CStr>| match x {
            None => Err(format!("NULL string for `{}`", v.name)),
            Some(s) if s.to_str().is_err() => Err(format!("value for `{}` is not UTF-8", v.name)),
            Some(_) => Ok(()),
        };
        if let Err(s) = self.prepare_set("fmi2SetString", Space::String, vrs, vals, check) {
            return s;
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.values.strings[*vr as usize] = x.expect("checked").to_owned();
        }
        fmi2Status::fmi2OK
    }

    // ---- stepping -------------------------------------------------------------------------

    #[inline]
    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        const F: &str = "fmi2DoStep";
        // `log_call` by hand: through the call, the `format_args!` is built at every step even
        // with the category off (+9 instructions per plant step, callgrind); here only when on.
        if self.calls_on() {
            self.log_call_text(
                F,
                format_args!("currentCommunicationPoint={t}, communicationStepSize={h}"),
            );
        }
        if let Err(s) = self.sequence(F, allowed::DO_STEP) {
            return s;
        }
        // 0 < h < ∞ as h > 0 (NaN fails) and h · 0 == 0 (NaN for ±∞): two float compares.
        // Written as `h > 0.0 && h < f64::INFINITY` (or with `is_finite`) the compiler turns
        // it into a class test on the bits, a dozen integer operations.
        if !((h > 0.0) & (h * 0.0 == 0.0)) {
            return self.fail(
                F,
                format!("communicationStepSize must be finite and > 0, got {h}"),
            );
        }
        let tol = TIME_RTOL * (1.0 + self.time.abs());
        if !t.is_finite() || (t - self.time).abs() > tol {
            return self.fail(
                F,
                format!(
                    "currentCommunicationPoint {t} does not match the FMU's time {}",
                    self.time
                ),
            );
        }
        let Some(model) = self.model.as_ref() else {
            self.state = State::Error;
            return self.fail(F, "no model state (internal error)");
        };
        // An unacceptable step size is an argument error: refused, the instance unchanged.
        if let Err(e) = model.check_step(h) {
            return self.fail(F, format!("communicationStepSize {h} refused: {e}"));
        }
        let model = self.model.as_mut().expect("checked above");
        if let Err(e) = model.do_step(&mut self.values, t, h) {
            self.state = State::Error;
            self.last_step_status = fmi2Status::fmi2Error;
            return self.fail(F, format!("the step from t={t} failed: {e}"));
        }
        // The message names the first non-finite Real. The store has the definition's number of
        // Reals (every constructor and decoder sizes it so); as a slice of that constant length
        // the check compiles to straight-line code without a loop. Any other length, never seen,
        // would still be checked whole.
        let n = const { M::DEFINITION.space_sizes()[0] };
        let reals = &self.values.reals;
        let finite = if reals.len() == n {
            crate::access::all_finite(&reals[..n])
        } else {
            crate::access::all_finite(reals)
        };
        if !finite {
            let name = self.first_non_finite().unwrap_or("(unknown)");
            self.state = State::StepFailed;
            self.last_step_status = fmi2Status::fmi2Discard;
            self.log(
                fmi2Status::fmi2Discard,
                CAT_DISCARD,
                &format!(
                    "instance `{}`: {F}: `{name}` became non-finite in the step from t={t} to t={}; \
                     restore an earlier FMU state or reset",
                    self.name.to_string_lossy(),
                    t + h
                ),
            );
            return fmi2Status::fmi2Discard;
        }
        self.time = t + h;
        self.last_successful_time = self.time;
        self.last_step_status = fmi2Status::fmi2OK;
        fmi2Status::fmi2OK
    }

    pub(crate) fn not_supported(&self, func: &str, mask: u8, what: &str) -> fmi2Status {
        self.log_call(func, format_args!("…"));
        if let Err(s) = self.sequence(func, mask) {
            return s;
        }
        self.fail(func, format!("{what} is not supported by this FMU"))
    }

    pub(crate) fn status_unavailable(&self, func: &str, kind: fmi2StatusKind) -> fmi2Status {
        self.log(
            fmi2Status::fmi2Discard,
            CAT_DISCARD,
            &format!(
                "instance `{}`: {func}: status kind {kind} is not available (no asynchronous steps)",
                self.name.to_string_lossy()
            ),
        );
        fmi2Status::fmi2Discard
    }

    pub(crate) fn last_step_status(&self) -> fmi2Status {
        self.last_step_status
    }
    pub(crate) fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    // ---- FMU state ------------------------------------------------------------------------

    pub(crate) fn snapshot_into(&self, snap: &mut Snapshot<M>) {
        snap.tag = Tag::live::<M>(SNAPSHOT_MAGIC);
        snap.state = self.state;
        snap.values.clone_from(&self.values);
        snap.model.clone_from(&self.model);
        snap.dirty = self.dirty;
        snap.time = self.time;
        snap.start_time = self.start_time;
        snap.stop_time = self.stop_time;
        snap.last_successful_time = self.last_successful_time;
        snap.last_step_status = self.last_step_status;
    }

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            tag: Tag::live::<M>(SNAPSHOT_MAGIC),
            state: self.state,
            values: self.values.clone(),
            model: self.model.clone(),
            dirty: self.dirty,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            last_step_status: self.last_step_status,
        }
    }

    /// Hand out a new heap FMU state owned by this instance (freed by `fmi2FreeFMUstate` through
    /// this instance, or at the latest by `fmi2FreeInstance`).
    pub(crate) fn track(&mut self, snap: Snapshot<M>) -> *mut Snapshot<M> {
        let p = Box::into_raw(Box::new(snap));
        self.snapshots.push(p);
        p
    }

    /// Stop owning `p` (compared by address only, nothing is read); false if this instance
    /// did not hand it out or it was freed already. The caller frees it.
    pub(crate) fn untrack(&mut self, p: *mut Snapshot<M>) -> bool {
        match self.snapshots.iter().position(|q| *q == p) {
            Some(k) => {
                self.snapshots.swap_remove(k);
                true
            }
            None => false,
        }
    }

    /// How many FMU states this instance handed out that are not freed yet.
    #[cfg(test)]
    pub(crate) fn live_snapshots(&self) -> usize {
        self.snapshots.len()
    }

    pub(crate) fn restore(&mut self, snap: &Snapshot<M>) {
        self.state = snap.state;
        self.values.clone_from(&snap.values);
        self.model.clone_from(&snap.model);
        self.dirty = snap.dirty;
        self.time = snap.time;
        self.start_time = snap.start_time;
        self.stop_time = snap.stop_time;
        self.last_successful_time = snap.last_successful_time;
        self.last_step_status = snap.last_step_status;
    }

    pub(crate) fn name(&self) -> &CStr {
        &self.name
    }
}

/// An optional argument as FMI shows it: the value, or `undefined` (`xxxDefined = fmi2False`).
struct Defined(Option<f64>);

impl std::fmt::Display for Defined {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(x) => write!(f, "{x}"),
            None => f.write_str("undefined"),
        }
    }
}

/// A String value in a logged call, quoted.
struct Quoted(String);

impl std::fmt::Display for Quoted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "\"{}\"", self.0)
    }
}
