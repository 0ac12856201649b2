//! The wrapper of every entry point: the component resolved and checked, the call run
//! inside `catch_unwind`, its result logged; the checks of the pointers of a call.

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::{Component, INSTANCE_MAGIC};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Status};
use crate::model::Model;

pub(super) fn status(s: Status) -> fmi2Status {
    match s {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
        Status::Fatal => fmi2Status_fmi2Fatal,
    }
}

pub(super) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Sends one message to the importer's logger, as `"%s"` with the text as its argument
/// (a message containing `%` is never read as a format).
pub(super) unsafe fn emit(
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: *const c_char,
    s: Status,
    category: &str,
    message: &str,
) {
    let Some(log) = logger else { return };
    let category = CString::new(category).unwrap_or_default();
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: `log` is the importer's logger; all strings are valid C strings that
    // outlive the call.
    unsafe {
        log(
            env,
            name,
            status(s),
            category.as_ptr(),
            c"%s".as_ptr(),
            message.as_ptr(),
        )
    };
}

impl<M: Model> Component<M> {
    pub(super) fn log(&self, s: Status, category: &str, message: &str) {
        if self.inst.logs(category) {
            // SAFETY: see `emit`; the name is owned by self.
            unsafe {
                emit(
                    self.logger,
                    self.environment,
                    self.name.as_ptr(),
                    s,
                    category,
                    message,
                )
            };
        }
    }

    #[inline]
    pub(super) fn flush(&mut self) {
        // Every call ends here: the usual case, nothing pending, costs one compare (not a
        // Vec taken, iterated and dropped, nor a call).
        if !self.inst.pending_logs.is_empty() {
            self.flush_pending();
        }
    }

    #[cold]
    #[inline(never)]
    fn flush_pending(&mut self) {
        for (s, category, message) in std::mem::take(&mut self.inst.pending_logs) {
            self.log(s, category, &message);
        }
    }
}

/// Resolves `c` to one of our live components, or `None`.
pub(super) unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Component<M>>()) {
        return None;
    }
    // SAFETY: a non-null, aligned pointer handed to us by the importer, which the
    // standard requires to be a component returned by fmi2Instantiate and not yet freed.
    // The magic number catches components of other models and freed ones where the
    // memory was not yet reused.
    let comp = unsafe { &mut *(c as *mut Component<M>) };
    (comp.magic == INSTANCE_MAGIC).then_some(comp)
}

/// Runs one FMI call on component `c`: resolves it, catches panics, logs the result.
pub(super) unsafe fn call<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Component<M>) -> FmiResult<Status>,
) -> fmi2Status {
    // SAFETY: see `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return fmi2Status_fmi2Error;
    };
    let comp_ptr: *mut Component<M> = comp;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: comp_ptr is the live component resolved above; no other reference
        // to it exists during the call.
        let comp = unsafe { &mut *comp_ptr };
        if comp.inst.logs_calls() {
            comp.log_call(function);
        }
        let r = f(comp);
        comp.flush();
        r
    }));
    // SAFETY: as above; the closure has returned.
    let comp = unsafe { &mut *comp_ptr };
    match result {
        Ok(Ok(s)) => status(s),
        Ok(Err(e)) => comp.refused(e),
        Err(payload) => comp.panicked(function, payload),
    }
}

impl<M: Model> Component<M> {
    #[cold]
    #[inline(never)]
    pub(super) fn log_call(&self, function: &str) {
        self.log(Status::Ok, "logCalls", function);
    }

    /// A refused call: its message to the logger, its status to the importer. Out of
    /// line, so that the calls that succeed (the hot path) carry none of it.
    #[cold]
    #[inline(never)]
    pub(super) fn refused(&mut self, e: FmiError) -> fmi2Status {
        self.log(e.status, e.status.category(), &e.message);
        status(e.status)
    }

    /// A panic caught at the C boundary: the instance goes to its error state.
    #[cold]
    #[inline(never)]
    pub(super) fn panicked(
        &mut self,
        function: &str,
        payload: Box<dyn std::any::Any + Send>,
    ) -> fmi2Status {
        self.inst.fail();
        let message = format!(
            "{function}: internal error (panic: {}); the instance is now in the error state \
             (fmi2Reset or fmi2SetFMUstate recover it)",
            panic_message(payload.as_ref())
        );
        self.log(Status::Error, "logStatusError", &message);
        fmi2Status_fmi2Error
    }
}

/// `slice::from_raw_parts` that accepts a null pointer with length 0 and refuses it
/// otherwise.
pub(super) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
    function: &str,
) -> FmiResult<&'a [T]> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(FmiError::error(format!(
            "{function}: {what} is NULL but its length is {n}"
        )))
    } else {
        // SAFETY: the importer passes an array of n elements (FMI 2.0 calling convention).
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

pub(super) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
    function: &str,
) -> FmiResult<&'a mut [T]> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(FmiError::error(format!(
            "{function}: {what} is NULL but its length is {n}"
        )))
    } else {
        // SAFETY: as in `slice`, and the array is ours to write for the call.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub(super) unsafe fn cstr<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-null fmi2String is a NUL-terminated C string.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

pub(super) fn unsupported(function: &str, why: &str) -> FmiError {
    FmiError::error(format!("{function} is not supported by this FMU: {why}"))
}
