//! The safe API over a loaded FMU: [`Fmu`] (the binary, shared through an `Arc`) and [`Instance`]
//! (one `fmi2Component`, which holds a clone of that `Arc`, so it cannot outlive its library).
//!
//! Logging: each instance owns a boxed [`LogSink`] whose address is the `componentEnvironment`; the
//! C shim formats the FMU's variadic message and calls [`forward_log`], which copies it into the
//! sink's preallocated ring of [`LOG_CAPACITY`] slots. Nothing is allocated or locked when an FMU
//! logs, on any call.

use std::cell::UnsafeCell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use fmi2_sys::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2False, fmi2String, fmi2True,
    fmi2sys_logger, LogSinkHeader, RawStatus,
};

use crate::archive::{unpack, ExtractLimits, UnpackedFmu};
use crate::error::ImportError;
use crate::ffi::{Capabilities, Functions, Status};

/// One message an FMU passed to the logger callback.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRecord {
    /// Simulation time of the call during which it was logged (the last `t` the master passed).
    pub time: f64,
    pub instance: String,
    pub status: Status,
    pub category: String,
    pub message: String,
}

impl std::fmt::Display for LogRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "[{} {} t={}] {}: {}",
            self.instance, self.status, self.time, self.category, self.message
        )
    }
}

/// A failed FMI call: which function, on which instance, at what time, with what the FMU said.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{function} of instance `{instance}` returned {status}{}{}", time_text(*.time), messages_text(.messages))]
pub struct FmiError {
    pub function: &'static str,
    pub instance: String,
    pub status: Status,
    pub time: Option<f64>,
    pub messages: Vec<LogRecord>,
}

fn time_text(t: Option<f64>) -> String {
    t.map(|t| format!(" at t = {t} s")).unwrap_or_default()
}

fn messages_text(m: &[LogRecord]) -> String {
    if m.is_empty() {
        return "; the FMU logged no message (`dipc run --fmu-logging` turns its debug logging on)"
            .into();
    }
    let mut s = String::from("; the FMU said:");
    for r in m {
        s.push_str(&format!("\n  [{}] {}: {}", r.status, r.category, r.message));
    }
    s
}

/// Messages an instance's log buffer keeps; when more are logged, the oldest are overwritten
/// and counted (the most recent messages are the ones that explain a failure).
pub const LOG_CAPACITY: usize = 1024;
/// Bytes of a message kept (longer ones are cut and marked `[…truncated]`).
pub const LOG_MESSAGE_BYTES: usize = 960;
/// Bytes of a category kept.
pub const LOG_CATEGORY_BYTES: usize = 48;

/// One preallocated message slot (raw bytes; decoded as lossy UTF-8 when read).
#[derive(Clone, Copy)]
struct Slot {
    time: f64,
    status: c_int,
    truncated: bool,
    cat_len: u8,
    msg_len: u16,
    cat: [u8; LOG_CATEGORY_BYTES],
    msg: [u8; LOG_MESSAGE_BYTES],
}

impl Slot {
    const EMPTY: Slot = Slot {
        time: 0.0,
        status: 0,
        truncated: false,
        cat_len: 0,
        msg_len: 0,
        cat: [0; LOG_CATEGORY_BYTES],
        msg: [0; LOG_MESSAGE_BYTES],
    };
}

/// A fixed ring of [`LOG_CAPACITY`] slots, allocated once at instantiate.
struct Ring {
    slots: Box<[Slot]>,
}

/// The `componentEnvironment` of one instance. `repr(C)` with `fmi2-sys`'s [`LogSinkHeader`]
/// first: the C shim reads the forward pointer from it (and, with `max_heap_bytes` 0, never
/// allocates: a longer message arrives cut and flagged).
///
/// Logging neither allocates nor blocks: a message is copied into the next slot of a
/// preallocated ring. The ring is guarded by a try-flag, not a lock: a message arriving while
/// the ring is busy (only possible if an FMU logs from a second thread while the importer reads)
/// is counted as dropped instead of waiting.
#[repr(C)]
pub struct LogSink {
    header: LogSinkHeader,
    instance: String,
    time_bits: AtomicU64,
    busy: AtomicBool,
    /// Messages accepted so far (slot of message i: i % LOG_CAPACITY).
    written: AtomicU64,
    /// Messages refused because the ring was busy.
    refused: AtomicU64,
    /// Messages already returned by [`LogSink::take`].
    taken: AtomicU64,
    ring: UnsafeCell<Ring>,
}

/// Holds the ring's try-flag; released on drop.
struct RingGuard<'a> {
    sink: &'a LogSink,
}

impl Drop for RingGuard<'_> {
    fn drop(&mut self) {
        self.sink.busy.store(false, Ordering::Release);
    }
}

impl RingGuard<'_> {
    fn ring(&mut self) -> &mut Ring {
        // SAFETY: the busy flag is held by this guard, so no other reference to the ring exists.
        unsafe { &mut *self.sink.ring.get() }
    }
}

fn copy_truncated(dst: &mut [u8], src: &[u8]) -> (usize, bool) {
    let n = src.len().min(dst.len());
    dst[..n].copy_from_slice(&src[..n]);
    (n, n < src.len())
}

impl LogSink {
    fn new(instance: &str) -> Box<LogSink> {
        Box::new(LogSink {
            header: LogSinkHeader {
                forward: forward_log,
                max_heap_bytes: 0,
            },
            instance: instance.to_string(),
            time_bits: AtomicU64::new(f64::NAN.to_bits()),
            busy: AtomicBool::new(false),
            written: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            taken: AtomicU64::new(0),
            ring: UnsafeCell::new(Ring {
                slots: vec![Slot::EMPTY; LOG_CAPACITY].into_boxed_slice(),
            }),
        })
    }
    fn set_time(&self, t: f64) {
        self.time_bits.store(t.to_bits(), Ordering::Relaxed);
    }
    fn time(&self) -> f64 {
        f64::from_bits(self.time_bits.load(Ordering::Relaxed))
    }
    fn try_guard(&self) -> Option<RingGuard<'_>> {
        self.busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .ok()
            .map(|_| RingGuard { sink: self })
    }
    /// For readers (never on the step path): wait for a concurrent writer to finish.
    fn guard(&self) -> RingGuard<'_> {
        loop {
            if let Some(g) = self.try_guard() {
                return g;
            }
            std::hint::spin_loop();
        }
    }
    /// Number of messages accepted so far.
    fn written(&self) -> u64 {
        self.written.load(Ordering::Acquire)
    }
    /// Copy one message into the next slot: no allocation, no waiting.
    fn push(&self, status: c_int, category: &[u8], message: &[u8], truncated: bool) {
        let Some(mut g) = self.try_guard() else {
            self.refused.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let time = self.time();
        let i = self.written.load(Ordering::Relaxed);
        let slot = &mut g.ring().slots[(i % LOG_CAPACITY as u64) as usize];
        slot.time = time;
        slot.status = status;
        let (c, _) = copy_truncated(&mut slot.cat, category);
        slot.cat_len = c as u8;
        let (m, cut) = copy_truncated(&mut slot.msg, message);
        slot.msg_len = m as u16;
        slot.truncated = truncated || cut;
        self.written.store(i + 1, Ordering::Release);
    }
    fn record(&self, slot: &Slot) -> LogRecord {
        let mut message = String::from_utf8_lossy(&slot.msg[..slot.msg_len as usize]).into_owned();
        if slot.truncated {
            message.push_str(" […truncated]");
        }
        LogRecord {
            time: slot.time,
            instance: self.instance.clone(),
            status: Status::from_raw(slot.status),
            category: String::from_utf8_lossy(&slot.cat[..slot.cat_len as usize]).into_owned(),
            message,
        }
    }
    /// The messages with index `>= from` that are still in the ring, oldest first.
    fn since(&self, from: u64) -> Vec<LogRecord> {
        let mut g = self.guard();
        let end = self.written.load(Ordering::Relaxed);
        let from = from.max(end.saturating_sub(LOG_CAPACITY as u64));
        let ring = g.ring();
        (from..end)
            .map(|i| self.record(&ring.slots[(i % LOG_CAPACITY as u64) as usize]))
            .collect()
    }
    /// The messages not taken yet, oldest first, then — if any message was overwritten or
    /// refused since the last take — one record saying how many were dropped.
    fn take(&self) -> Vec<LogRecord> {
        let end = self.written();
        let from = self.taken.swap(end, Ordering::Relaxed);
        let mut out = self.since(from);
        let overwritten = (end - from).saturating_sub(out.len() as u64);
        let dropped = overwritten + self.refused.swap(0, Ordering::Relaxed);
        if dropped > 0 {
            let time = out.last().map_or_else(|| self.time(), |r| r.time);
            out.push(LogRecord {
                time,
                instance: self.instance.clone(),
                status: Status::Warning,
                category: "dipc".into(),
                message: format!(
                    "{dropped} messages dropped (the importer keeps the last {LOG_CAPACITY} \
                     messages of an instance)"
                ),
            });
        }
        out
    }
}

fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings (FMI 2.0 §2.1.5); the shim's buffer is.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

fn c_bytes<'a>(p: *const c_char) -> &'a [u8] {
    if p.is_null() {
        &[]
    } else {
        // SAFETY: as in c_text; the bytes are copied before the call returns.
        unsafe { CStr::from_ptr(p) }.to_bytes()
    }
}

/// Called by the C shim with an already formatted message. Never unwinds into C; allocates
/// nothing.
extern "C" fn forward_log(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    _format: *const c_char,
    message: *const c_char,
    truncated: c_int,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: env is the address of a live boxed LogSink: the instance owns the box and frees
        // the component before dropping it.
        let sink = unsafe { &*(env as *const LogSink) };
        sink.push(status, c_bytes(category), c_bytes(message), truncated != 0);
    });
}

struct FmuInner {
    functions: Functions,
    // Dropped after `functions` (plain pointers) and before `unpacked` (its directory).
    library: libloading::Library,
    unpacked: UnpackedFmu,
    capabilities: Capabilities,
}

/// A loaded FMU binary; cheap to clone (an `Arc`). Send + Sync: instances of it may run on
/// different threads, each instance on one thread.
#[derive(Clone)]
pub struct Fmu {
    inner: Arc<FmuInner>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("archive", &self.inner.unpacked.archive_path)
            .field("model", &self.description().model_name)
            .finish()
    }
}

/// Options of `fmi2Instantiate`.
#[derive(Debug, Clone, Copy, Default)]
pub struct InstantiateOptions {
    pub visible: bool,
    pub logging_on: bool,
}

/// `[A-Za-z_][A-Za-z0-9_]*`: FMI 2.0 requires the modelIdentifier to be a C identifier (it names
/// the binary and prefixes its functions), so it can never name a path outside `binaries/`.
fn is_c_identifier(s: &str) -> bool {
    let mut bytes = s.bytes();
    bytes
        .next()
        .is_some_and(|b| b.is_ascii_alphabetic() || b == b'_')
        && bytes.all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

impl Fmu {
    /// Whether `other` is this same loaded FMU (a clone of this handle), not merely the same file.
    pub fn same_binary(&self, other: &Fmu) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }

    /// Unpack, parse, require Co-Simulation, load `binaries/linux64/<id>.so`, resolve all functions.
    pub fn open(path: &Path) -> Result<Fmu, ImportError> {
        Self::open_with_limits(path, ExtractLimits::default())
    }

    pub fn open_with_limits(path: &Path, limits: ExtractLimits) -> Result<Fmu, ImportError> {
        let unpacked = unpack(path, limits)?;
        let md = &unpacked.description;
        let cs = md
            .co_simulation
            .as_ref()
            .ok_or_else(|| ImportError::NotCoSimulation {
                path: path.to_path_buf(),
            })?;
        if !is_c_identifier(&cs.model_identifier) {
            return Err(ImportError::BadModelIdentifier {
                path: path.to_path_buf(),
                identifier: cs.model_identifier.clone(),
            });
        }
        let binary = unpacked
            .dir()
            .join("binaries")
            .join(crate::archive::PLATFORM)
            .join(format!("{}.so", cs.model_identifier));
        if !binary.is_file() {
            return Err(ImportError::MissingBinary {
                path: path.to_path_buf(),
                binary: format!(
                    "binaries/{}/{}.so",
                    crate::archive::PLATFORM,
                    cs.model_identifier
                ),
            });
        }
        // SAFETY: loading runs the binary's initialisers; that is what importing an FMU means.
        let library = unsafe {
            libloading::os::unix::Library::open(
                Some(&binary),
                libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_LOCAL,
            )
        }
        .map_err(|e| {
            let mut message = crate::error::error_chain(&e);
            if message.contains("undefined symbol: Py") || message.contains("undefined symbol: _Py")
            {
                message.push_str(
                    "; this FMU embeds Python (e.g. built by pythonfmu) and needs libpython \
                     loaded first: run with LD_PRELOAD=<path of libpython3.X.so>",
                );
            }
            ImportError::Load {
                binary: binary.clone(),
                message,
            }
        })?;
        let library: libloading::Library = library.into();
        let capabilities = Capabilities::of(cs);
        // SAFETY: the symbols are FMI 2.0 functions with the standard's signatures.
        let functions =
            unsafe { Functions::resolve(&library, capabilities) }.map_err(|missing| {
                ImportError::MissingFunctions {
                    binary: binary.clone(),
                    list: missing.join(", "),
                }
            })?;
        Ok(Fmu {
            inner: Arc::new(FmuInner {
                functions,
                library,
                unpacked,
                capabilities,
            }),
        })
    }

    pub fn description(&self) -> &fmi2_md::ModelDescription {
        &self.inner.unpacked.description
    }
    pub fn unpacked(&self) -> &UnpackedFmu {
        &self.inner.unpacked
    }
    pub fn capabilities(&self) -> Capabilities {
        self.inner.capabilities
    }
    pub fn functions(&self) -> &Functions {
        &self.inner.functions
    }
    /// `fmi2GetVersion()` (should be "2.0").
    pub fn version(&self) -> String {
        // SAFETY: a resolved FMI function with no arguments returning a static string.
        c_text(unsafe { (self.inner.functions.get_version)() })
    }
    /// `fmi2GetTypesPlatform()` (should be "default").
    pub fn types_platform(&self) -> String {
        // SAFETY: as above.
        c_text(unsafe { (self.inner.functions.get_types_platform)() })
    }
    /// Whether an optional symbol was found (for `dipc info`/`validate`).
    pub fn has_symbol(&self, name: &str) -> bool {
        let mut sym = name.as_bytes().to_vec();
        sym.push(0);
        // SAFETY: only the address is looked up, nothing is called.
        unsafe { self.inner.library.get::<*const c_void>(sym.as_slice()) }.is_ok()
    }

    /// `fmi2Instantiate` as Co-Simulation with this crate's logger.
    pub fn instantiate(&self, name: &str, opts: InstantiateOptions) -> Result<Instance, FmiError> {
        let fail = |messages| FmiError {
            function: "fmi2Instantiate",
            instance: name.to_string(),
            status: Status::Error,
            time: None,
            messages,
        };
        let c_name = CString::new(name).map_err(|_| fail(vec![]))?;
        let guid = CString::new(self.description().guid.as_str()).map_err(|_| fail(vec![]))?;
        let uri = CString::new(self.inner.unpacked.resource_uri()).map_err(|_| fail(vec![]))?;
        let sink = LogSink::new(name);
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi2sys_logger),
            allocateMemory: Some(calloc_shim),
            freeMemory: Some(free_shim),
            stepFinished: None,
            componentEnvironment: &*sink as *const LogSink as *mut c_void,
        });
        // SAFETY: all pointers are valid NUL-terminated strings / a callbacks struct that lives
        // in the returned Instance (FMI 2.0 lets the FMU keep the pointer) until after free.
        let component = unsafe {
            (self.inner.functions.instantiate)(
                c_name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                if opts.visible { fmi2True } else { fmi2False },
                if opts.logging_on { fmi2True } else { fmi2False },
            )
        };
        if component.is_null() {
            return Err(fail(sink.take()));
        }
        let call_start = sink.written();
        Ok(Instance {
            fmu: self.clone(),
            component,
            name: name.to_string(),
            sink,
            call_start,
            _callbacks: callbacks,
            fatal: false,
            freed: false,
        })
    }
}

unsafe extern "C" fn calloc_shim(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain libc calloc.
    unsafe { libc_calloc(n, size) }
}
unsafe extern "C" fn free_shim(p: *mut c_void) {
    // SAFETY: p came from calloc_shim (or is null).
    unsafe { libc_free(p) }
}
unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

/// One FMU instance (`fmi2Component`). Not `Send`: FMI 2.0 makes no promise that a component may
/// move between threads, so an instance lives and dies on the thread that created it.
pub struct Instance {
    fmu: Fmu,
    component: fmi2Component,
    name: String,
    sink: Box<LogSink>,
    /// Index of the first message logged during the current call (messages before it belong to
    /// calls that succeeded).
    call_start: u64,
    _callbacks: Box<fmi2CallbackFunctions>,
    fatal: bool,
    freed: bool,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish()
    }
}

macro_rules! getset {
    ($get:ident, $set:ident, $ty:ty, $fget:ident, $fset:ident, $gname:literal, $sname:literal) => {
        // `#[inline]`: the master calls these for every instance at every step, from another
        // crate (no LTO), and the status mapping then folds into the caller.
        #[inline]
        pub fn $get(&mut self, vrs: &[u32], out: &mut [$ty]) -> Result<Status, FmiError> {
            assert_eq!(
                vrs.len(),
                out.len(),
                "value reference and value counts differ"
            );
            let f = self.fmu.inner.functions.$fget;
            // SAFETY: live component; the arrays have vrs.len() elements.
            let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
            self.check($gname, s)
        }
        #[inline]
        pub fn $set(&mut self, vrs: &[u32], values: &[$ty]) -> Result<Status, FmiError> {
            assert_eq!(
                vrs.len(),
                values.len(),
                "value reference and value counts differ"
            );
            let f = self.fmu.inner.functions.$fset;
            // SAFETY: as above.
            let s = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
            self.check($sname, s)
        }
    };
}

impl Instance {
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// Map a raw status to a result, collecting the messages the FMU logged during this call on
    /// failure. Inlined into every call (the master makes several per step); the error path is
    /// [`Self::failed`], out of line.
    #[inline]
    fn check(&mut self, function: &'static str, raw: RawStatus) -> Result<Status, FmiError> {
        let call_start = std::mem::replace(&mut self.call_start, self.sink.written());
        let status = Status::from_raw(raw);
        if status.is_success() {
            Ok(status)
        } else {
            Err(self.failed(function, status, call_start))
        }
    }

    #[cold]
    #[inline(never)]
    fn failed(&mut self, function: &'static str, status: Status, call_start: u64) -> FmiError {
        if status == Status::Fatal {
            self.fatal = true;
        }
        let t = self.sink.time();
        FmiError {
            function,
            instance: self.name.clone(),
            status,
            time: if t.is_nan() { None } else { Some(t) },
            messages: self.sink.since(call_start),
        }
    }

    /// Messages logged since the last take (successful calls included; at most [`LOG_CAPACITY`],
    /// the most recent), followed by a "N messages dropped" record when older ones were
    /// overwritten.
    pub fn take_messages(&mut self) -> Vec<LogRecord> {
        self.sink.take()
    }

    /// Tells the sink which simulation time subsequent messages belong to.
    pub fn set_log_time(&self, t: f64) {
        self.sink.set_time(t);
    }

    /// Whether the FMU returned fmi2Fatal (no further call is allowed).
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Result<Status, FmiError> {
        // SAFETY: live component, zero categories.
        let s = unsafe {
            (self.fmu.inner.functions.set_debug_logging)(
                self.component,
                if on { fmi2True } else { fmi2False },
                0,
                std::ptr::null(),
            )
        };
        self.check("fmi2SetDebugLogging", s)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<Status, FmiError> {
        self.sink.set_time(start);
        // SAFETY: live component.
        let s = unsafe {
            (self.fmu.inner.functions.setup_experiment)(
                self.component,
                tolerance.is_some() as i32,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<Status, FmiError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.inner.functions.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<Status, FmiError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.inner.functions.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", s)
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Status, FmiError> {
        self.sink.set_time(t);
        // SAFETY: live component.
        let s = unsafe { (self.fmu.inner.functions.do_step)(self.component, t, h, fmi2True) };
        self.check("fmi2DoStep", s)
    }

    pub fn terminate(&mut self) -> Result<Status, FmiError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.inner.functions.terminate)(self.component) };
        self.check("fmi2Terminate", s)
    }

    pub fn reset(&mut self) -> Result<Status, FmiError> {
        // SAFETY: live component.
        let s = unsafe { (self.fmu.inner.functions.reset)(self.component) };
        self.check("fmi2Reset", s)
    }

    getset!(
        get_real,
        set_real,
        f64,
        get_real,
        set_real,
        "fmi2GetReal",
        "fmi2SetReal"
    );
    getset!(
        get_integer,
        set_integer,
        i32,
        get_integer,
        set_integer,
        "fmi2GetInteger",
        "fmi2SetInteger"
    );
    getset!(
        get_boolean,
        set_boolean,
        i32,
        get_boolean,
        set_boolean,
        "fmi2GetBoolean",
        "fmi2SetBoolean"
    );

    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<Status, FmiError> {
        let c = CString::new(value).map_err(|_| FmiError {
            function: "fmi2SetString",
            instance: self.name.clone(),
            status: Status::Error,
            time: None,
            messages: vec![],
        })?;
        let ptr = c.as_ptr();
        // SAFETY: one value reference, one valid string pointer.
        let s = unsafe { (self.fmu.inner.functions.set_string)(self.component, &vr, 1, &ptr) };
        self.check("fmi2SetString", s)
    }

    pub fn get_string(&mut self, vr: u32) -> Result<String, FmiError> {
        let mut ptr: fmi2String = std::ptr::null();
        // SAFETY: one value reference, one output slot.
        let s = unsafe { (self.fmu.inner.functions.get_string)(self.component, &vr, 1, &mut ptr) };
        self.check("fmi2GetString", s)?;
        Ok(c_text(ptr))
    }

    /// `fmi2GetString` of one variable without allocating: `with` sees the FMU's bytes (no NUL)
    /// before the next FMI call can invalidate them (FMI 2.0 §2.1.7). For the step loop.
    pub fn with_string<R>(
        &mut self,
        vr: u32,
        with: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, FmiError> {
        let mut ptr: fmi2String = std::ptr::null();
        // SAFETY: one value reference, one output slot.
        let s = unsafe { (self.fmu.inner.functions.get_string)(self.component, &vr, 1, &mut ptr) };
        self.check("fmi2GetString", s)?;
        Ok(with(c_bytes(ptr)))
    }

    /// `fmi2SetString` of one variable from a NUL-terminated value, without allocating.
    pub fn set_string_c(&mut self, vr: u32, value: &CStr) -> Result<Status, FmiError> {
        let ptr = value.as_ptr();
        // SAFETY: one value reference, one valid string pointer.
        let s = unsafe { (self.fmu.inner.functions.set_string)(self.component, &vr, 1, &ptr) };
        self.check("fmi2SetString", s)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: after fmi2DoStep returned fmi2Discard, whether the
    /// FMU asks to end the simulation (FMI 2.0 §4.2.3).
    pub fn terminated_status(&mut self) -> Result<bool, FmiError> {
        let mut value: fmi2_sys::fmi2Boolean = fmi2False;
        // SAFETY: live component, one output slot.
        let s = unsafe {
            (self.fmu.inner.functions.get_boolean_status)(
                self.component,
                fmi2_sys::fmi2Terminated,
                &mut value,
            )
        };
        self.check("fmi2GetBooleanStatus(fmi2Terminated)", s)?;
        Ok(value != fmi2False)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: after fmi2Discard, the time up to which the
    /// FMU integrated.
    pub fn last_successful_time(&mut self) -> Result<f64, FmiError> {
        let mut value = f64::NAN;
        // SAFETY: live component, one output slot.
        let s = unsafe {
            (self.fmu.inner.functions.get_real_status)(
                self.component,
                fmi2_sys::fmi2LastSuccessfulTime,
                &mut value,
            )
        };
        self.check("fmi2GetRealStatus(fmi2LastSuccessfulTime)", s)?;
        Ok(value)
    }

    /// `fmi2FreeInstance` (skipped after fmi2Fatal, as the standard requires). Also done on drop.
    pub fn free(mut self) {
        self.free_inner();
    }

    fn free_inner(&mut self) {
        if self.freed {
            return;
        }
        self.freed = true;
        if self.fatal {
            return;
        }
        // SAFETY: live component, freed exactly once; the sink and callbacks outlive this call.
        unsafe { (self.fmu.inner.functions.free_instance)(self.component) };
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.free_inner();
    }
}
