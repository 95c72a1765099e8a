//! Test-only helpers for FMUs built with `fmi2-export` (a dev-dependency; never in an FMU).
//!
//! [`fmi2_test_logger`] is a real C-variadic `fmi2CallbackLogger` (compiled from
//! `csrc/logger.c`: stable Rust cannot define a variadic function, and a fixed-argument Rust
//! function called through the variadic pointer type is undefined behaviour). Pass
//! [`Log::env`] as `componentEnvironment` to collect the formatted messages, or NULL to drop
//! them without formatting. With the feature `harness`, [`harness`] holds the C-ABI test
//! harness (function table, loader, binary path) of the FMU crates' `tests/c_abi.rs`.
//! [`alloc`] holds the counting global allocator of the FMU crates' `tests/no_alloc.rs`.

pub mod alloc;
#[cfg(feature = "harness")]
pub mod harness;

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::Mutex;

extern "C" {
    /// `void fmi2_test_logger(void *env, const char *instance, int status, const char *category,
    /// const char *format, ...)`: formats `format` with the variadic arguments and forwards the
    /// text to the [`Log`] behind `env` (nothing when `env` is NULL).
    pub fn fmi2_test_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
}

/// [`fmi2_test_logger`] as an untyped pointer, for callback structs declared with `*const c_void`.
pub fn logger_ptr() -> *const c_void {
    fmi2_test_logger as *const c_void
}

/// One message as the logger received it (`text` is the formatted message).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Msg {
    pub instance: String,
    pub status: c_int,
    pub category: String,
    pub format: String,
    pub text: String,
}

/// Where the logger writes: pass [`Log::env`] as `componentEnvironment`. `repr(C)` with the
/// forwarding function first, as `csrc/logger.c` expects.
#[repr(C)]
pub struct Log {
    forward: unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    ),
    msgs: Mutex<Vec<Msg>>,
}

impl Default for Log {
    fn default() -> Self {
        Log {
            forward,
            msgs: Mutex::new(Vec::new()),
        }
    }
}

unsafe fn string(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn forward(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the `Log` whose header the C logger read the pointer to this function from;
    // the strings are NUL-terminated for the duration of the call.
    let log = unsafe { &*(env as *const Log) };
    let msg = unsafe {
        Msg {
            instance: string(instance),
            status,
            category: string(category),
            format: string(format),
            text: string(message),
        }
    };
    // No panic may unwind into C: a poisoned lock just loses the message.
    if let Ok(mut m) = log.msgs.lock() {
        m.push(msg);
    }
}

impl Log {
    /// The `componentEnvironment` to pass with [`fmi2_test_logger`]. The `Log` must stay at
    /// this address (box it) while the FMU may log.
    pub fn env(&self) -> *mut c_void {
        self as *const Log as *mut c_void
    }
    /// All messages so far, oldest first; the log is emptied.
    pub fn take(&self) -> Vec<Msg> {
        std::mem::take(&mut *self.msgs.lock().unwrap())
    }
    /// A copy of all messages so far.
    pub fn messages(&self) -> Vec<Msg> {
        self.msgs.lock().unwrap().clone()
    }
    /// Does any message so far contain `needle`?
    pub fn any(&self, needle: &str) -> bool {
        self.msgs
            .lock()
            .unwrap()
            .iter()
            .any(|m| m.text.contains(needle))
    }
    /// All message texts so far, one per line.
    pub fn text(&self) -> String {
        let m = self.msgs.lock().unwrap();
        m.iter()
            .map(|m| m.text.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_logger_formats_variadic_arguments_of_any_length() {
        let log = Box::<Log>::default();
        let long = "x".repeat(5000);
        let long_c = std::ffi::CString::new(long.clone()).unwrap();
        unsafe {
            fmi2_test_logger(
                log.env(),
                c"inst".as_ptr(),
                3,
                c"logStatusError".as_ptr(),
                c"%s = %d".as_ptr(),
                c"answer".as_ptr(),
                42 as c_int,
            );
            fmi2_test_logger(
                log.env(),
                c"inst".as_ptr(),
                0,
                c"logAll".as_ptr(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
            // NULL environment: dropped, no crash.
            fmi2_test_logger(
                std::ptr::null_mut(),
                c"inst".as_ptr(),
                0,
                c"logAll".as_ptr(),
                c"%s".as_ptr(),
                c"lost".as_ptr(),
            );
        }
        let m = log.take();
        assert_eq!(m.len(), 2);
        assert_eq!(
            m[0],
            Msg {
                instance: "inst".into(),
                status: 3,
                category: "logStatusError".into(),
                format: "%s = %d".into(),
                text: "answer = 42".into(),
            }
        );
        assert_eq!(m[1].text, long);
        assert!(log.take().is_empty());
    }
}
