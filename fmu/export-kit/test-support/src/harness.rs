//! The C-ABI test harness shared by the FMU crates' `tests/c_abi.rs` (feature `harness`): the
//! FMI 2.0 function table resolved from a dlopened binary, its embedded modelDescription, where
//! cargo put the freshly built `cdylib`, and [`Inst`], a live instance with its own log.

use crate::Log;
use fmi2_md::ModelDescription;
use std::ffi::{c_char, c_int, c_void, CString};

pub type Comp = *mut c_void;
pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

/// `fmi2CallbackFunctions` as an importer declares it.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Callbacks {
    pub logger: *const c_void,
    pub allocate: *const c_void,
    pub free: *const c_void,
    pub step_finished: *const c_void,
    pub env: *mut c_void,
}

impl Callbacks {
    /// The test logger ([`crate::fmi2_test_logger`]) writing into `log`; no memory callbacks.
    pub fn logging_to(log: &crate::Log) -> Callbacks {
        Callbacks {
            logger: crate::logger_ptr(),
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: log.env(),
        }
    }
}

macro_rules! api {
    ($($name:ident : $ty:ty),* $(,)?) => {
        #[allow(non_snake_case)]
        /// The FMI 2.0 functions of one FMU binary, and the modelDescription.xml it embeds.
        pub struct Api { $(pub $name: $ty,)* pub xml: String }
        impl Api {
        /// dlopen `path` (never closed) and resolve every function.
        pub fn load(path: &std::path::Path) -> Api {
            let lib = Box::leak(Box::new(
                unsafe { libloading::Library::new(path) }
                    .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display())),
            ));
            let text: libloading::Symbol<unsafe extern "C" fn(*mut c_char, usize) -> usize> =
                unsafe { lib.get(b"fmi2export_model_description_xml\0") }.unwrap();
            let n = unsafe { text(std::ptr::null_mut(), 0) };
            let mut buf = vec![0u8; n];
            unsafe { text(buf.as_mut_ptr() as *mut c_char, n) };
            buf.pop();
            Api {
                $($name: *unsafe { lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()) }
                    .unwrap_or_else(|e| panic!("missing symbol {}: {e}", stringify!($name))),)*
                xml: String::from_utf8(buf).unwrap(),
            }
        }
        }
    };
}

api! {
    fmi2GetTypesPlatform: unsafe extern "C" fn() -> *const c_char,
    fmi2GetVersion: unsafe extern "C" fn() -> *const c_char,
    fmi2SetDebugLogging: unsafe extern "C" fn(Comp, c_int, usize, *const *const c_char) -> Status,
    fmi2Instantiate: unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Comp,
    fmi2FreeInstance: unsafe extern "C" fn(Comp),
    fmi2SetupExperiment: unsafe extern "C" fn(Comp, c_int, f64, f64, c_int, f64) -> Status,
    fmi2EnterInitializationMode: unsafe extern "C" fn(Comp) -> Status,
    fmi2ExitInitializationMode: unsafe extern "C" fn(Comp) -> Status,
    fmi2Terminate: unsafe extern "C" fn(Comp) -> Status,
    fmi2Reset: unsafe extern "C" fn(Comp) -> Status,
    fmi2GetReal: unsafe extern "C" fn(Comp, *const u32, usize, *mut f64) -> Status,
    fmi2GetInteger: unsafe extern "C" fn(Comp, *const u32, usize, *mut c_int) -> Status,
    fmi2GetBoolean: unsafe extern "C" fn(Comp, *const u32, usize, *mut c_int) -> Status,
    fmi2GetString: unsafe extern "C" fn(Comp, *const u32, usize, *mut *const c_char) -> Status,
    fmi2SetReal: unsafe extern "C" fn(Comp, *const u32, usize, *const f64) -> Status,
    fmi2SetInteger: unsafe extern "C" fn(Comp, *const u32, usize, *const c_int) -> Status,
    fmi2SetBoolean: unsafe extern "C" fn(Comp, *const u32, usize, *const c_int) -> Status,
    fmi2SetString: unsafe extern "C" fn(Comp, *const u32, usize, *const *const c_char) -> Status,
    fmi2GetFMUstate: unsafe extern "C" fn(Comp, *mut *mut c_void) -> Status,
    fmi2SetFMUstate: unsafe extern "C" fn(Comp, *mut c_void) -> Status,
    fmi2FreeFMUstate: unsafe extern "C" fn(Comp, *mut *mut c_void) -> Status,
    fmi2SerializedFMUstateSize: unsafe extern "C" fn(Comp, *mut c_void, *mut usize) -> Status,
    fmi2SerializeFMUstate: unsafe extern "C" fn(Comp, *mut c_void, *mut c_char, usize) -> Status,
    fmi2DeSerializeFMUstate: unsafe extern "C" fn(Comp, *const c_char, usize, *mut *mut c_void) -> Status,
    fmi2GetDirectionalDerivative: unsafe extern "C" fn(Comp, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> Status,
    fmi2SetRealInputDerivatives: unsafe extern "C" fn(Comp, *const u32, usize, *const c_int, *const f64) -> Status,
    fmi2GetRealOutputDerivatives: unsafe extern "C" fn(Comp, *const u32, usize, *const c_int, *mut f64) -> Status,
    fmi2DoStep: unsafe extern "C" fn(Comp, f64, f64, c_int) -> Status,
    fmi2CancelStep: unsafe extern "C" fn(Comp) -> Status,
    fmi2GetStatus: unsafe extern "C" fn(Comp, c_int, *mut Status) -> Status,
    fmi2GetRealStatus: unsafe extern "C" fn(Comp, c_int, *mut f64) -> Status,
    fmi2GetIntegerStatus: unsafe extern "C" fn(Comp, c_int, *mut c_int) -> Status,
    fmi2GetBooleanStatus: unsafe extern "C" fn(Comp, c_int, *mut c_int) -> Status,
    fmi2GetStringStatus: unsafe extern "C" fn(Comp, c_int, *mut *const c_char) -> Status,
}

/// The binary to test: `$<env_var>` if set (e.g. one extracted from the `.fmu`), else the
/// `cdylib` cargo built next to the running test executable (`target/<profile>/deps/<file>`;
/// only `cargo build` copies it up to `target/<profile>/`).
pub fn so_path(env_var: &str, file: &str) -> std::path::PathBuf {
    if let Ok(p) = std::env::var(env_var) {
        return p.into();
    }
    let exe = std::env::current_exe().unwrap();
    let fresh = exe.parent().unwrap().join(file);
    assert!(fresh.exists(), "{} not built", fresh.display());
    fresh
}

/// A loaded FMU binary: its functions and its parsed modelDescription.
pub struct Fmu {
    pub api: Api,
    pub md: ModelDescription,
}

impl Fmu {
    pub fn load(path: &std::path::Path) -> Fmu {
        let api = Api::load(path);
        let md = ModelDescription::from_xml(&api.xml).unwrap();
        Fmu { api, md }
    }

    /// The value reference of variable `name` (panics if there is none).
    pub fn vr(&self, name: &str) -> u32 {
        self.md
            .variable(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .value_reference
    }
}

/// What one `fmi2Instantiate` call returned (possibly NULL), with the log it writes to and the
/// callback table and name it was given (kept alive with it).
pub type Instantiated = (Comp, Box<Log>, Box<Callbacks>, CString);

/// A live Co-Simulation instance of a loaded FMU with its own log; freed on drop.
pub struct Inst {
    pub fmu: &'static Fmu,
    pub c: Comp,
    pub log: Box<Log>,
    _cb: Box<Callbacks>,
    _name: CString,
}

impl Inst {
    /// Call `fmi2Instantiate(name, kind, guid)` (kind 0 = ModelExchange, 1 = CoSimulation), with
    /// the test logger writing into a fresh log; no resource location, not visible, no logging.
    pub fn instantiate(fmu: &Fmu, name: &str, kind: c_int, guid: &str) -> Instantiated {
        let log = Box::<Log>::default();
        let cb = Box::new(Callbacks::logging_to(&log));
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let c = unsafe {
            (fmu.api.fmi2Instantiate)(name.as_ptr(), kind, guid.as_ptr(), c"".as_ptr(), &*cb, 0, 0)
        };
        (c, log, cb, name)
    }

    /// A Co-Simulation instance with the FMU's own GUID (panics if instantiation fails).
    pub fn new(fmu: &'static Fmu, name: &str) -> Inst {
        let (c, log, cb, name) = Inst::instantiate(fmu, name, 1, &fmu.md.guid);
        assert!(!c.is_null(), "instantiate failed: {}", log.text());
        Inst {
            fmu,
            c,
            log,
            _cb: cb,
            _name: name,
        }
    }

    fn api(&self) -> &'static Api {
        &self.fmu.api
    }

    pub fn set(&self, name: &str, v: f64) -> Status {
        unsafe { (self.api().fmi2SetReal)(self.c, &self.fmu.vr(name), 1, &v) }
    }

    pub fn set_int(&self, name: &str, v: c_int) -> Status {
        unsafe { (self.api().fmi2SetInteger)(self.c, &self.fmu.vr(name), 1, &v) }
    }

    pub fn set_bool(&self, name: &str, v: bool) -> Status {
        let b = v as c_int;
        unsafe { (self.api().fmi2SetBoolean)(self.c, &self.fmu.vr(name), 1, &b) }
    }

    /// The Real `name` (panics, with the log, unless `fmi2GetReal` returns OK).
    pub fn get(&self, name: &str) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { (self.api().fmi2GetReal)(self.c, &self.fmu.vr(name), 1, &mut v) };
        assert_eq!(s, OK, "get {name}: {}", self.log.text());
        v
    }

    /// `fmi2SetupExperiment` (start 0, no tolerance, no stop time), then
    /// `fmi2EnterInitializationMode`; both must return OK.
    pub fn enter(&self) {
        unsafe {
            assert_eq!(
                (self.api().fmi2SetupExperiment)(self.c, 0, 0.0, 0.0, 0, 0.0),
                OK
            );
            assert_eq!((self.api().fmi2EnterInitializationMode)(self.c), OK);
        }
    }

    pub fn exit(&self) -> Status {
        unsafe { (self.api().fmi2ExitInitializationMode)(self.c) }
    }

    /// `fmi2DoStep(t, h)` with noSetFMUStatePriorToCurrentPoint = true.
    pub fn step(&self, t: f64, h: f64) -> Status {
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, 1) }
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { (self.api().fmi2FreeInstance)(self.c) };
    }
}
