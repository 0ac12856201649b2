//! The wrapper of every entry point: the instance resolved and checked, the call run
//! inside `catch_unwind`, its result logged through the importer's
//! fmi3LogMessageCallback; the checks of the pointers of a call.

use std::ffi::{CStr, CString};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::{Component, INSTANCE_MAGIC};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Status};
use fmu_model::model::Model;

pub(super) fn status(s: Status) -> fmi3Status {
    match s {
        Status::Ok => fmi3OK,
        Status::Warning => fmi3Warning,
        Status::Discard => fmi3Discard,
        Status::Error => fmi3Error,
        Status::Fatal => fmi3Fatal,
    }
}

pub(super) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Sends one message to the importer's callback (FMI 3.0: the message is plain text,
/// no format string).
pub(super) unsafe fn emit(
    logger: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    s: Status,
    category: &str,
    message: &str,
) {
    let Some(log) = logger else { return };
    let category = CString::new(category).unwrap_or_default();
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: `log` is the importer's callback; both strings outlive the call.
    unsafe { log(env, status(s), category.as_ptr(), message.as_ptr()) };
}

impl<M: Model> Component<M> {
    pub(super) fn log(&self, s: Status, category: &str, message: &str) {
        if self.inst.logs(category) {
            // SAFETY: see `emit`.
            unsafe { emit(self.logger, self.environment, s, category, message) };
        }
    }

    #[inline]
    fn flush(&mut self) {
        if !self.inst.pending_logs.is_empty() {
            for (s, category, message) in std::mem::take(&mut self.inst.pending_logs) {
                self.log(s, category, &message);
            }
        }
    }

    #[cold]
    #[inline(never)]
    fn refused(&mut self, e: FmiError) -> fmi3Status {
        self.log(e.status, e.status.category(), &e.message);
        status(e.status)
    }

    #[cold]
    #[inline(never)]
    fn panicked(&mut self, function: &str, payload: Box<dyn std::any::Any + Send>) -> fmi3Status {
        self.inst.fail();
        let message = format!(
            "{function}: internal error (panic: {}); the instance is now in the error state \
             (fmi3Reset or fmi3SetFMUState recover it)",
            panic_message(payload.as_ref())
        );
        self.log(Status::Error, "logStatusError", &message);
        fmi3Error
    }
}

/// Resolves `c` to one of our live instances, or `None`.
pub(super) unsafe fn component<'a, M: Model>(c: fmi3Instance) -> Option<&'a mut Component<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Component<M>>()) {
        return None;
    }
    // SAFETY: a non-null, aligned pointer the importer got from fmi3Instantiate* and did
    // not free (the standard requires it); the magic number catches instances of other
    // models and freed ones whose memory was not reused.
    let comp = unsafe { &mut *(c as *mut Component<M>) };
    (comp.magic == INSTANCE_MAGIC).then_some(comp)
}

/// Runs one FMI call on instance `c`: resolves it, catches panics, logs the result.
pub(super) unsafe fn call<M: Model>(
    c: fmi3Instance,
    function: &str,
    f: impl FnOnce(&mut Component<M>) -> FmiResult<Status>,
) -> fmi3Status {
    // SAFETY: see `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return fmi3Error;
    };
    let comp_ptr: *mut Component<M> = comp;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the live instance resolved above; no other reference during the call.
        let comp = unsafe { &mut *comp_ptr };
        if comp.inst.logs_calls() {
            comp.log(Status::Ok, "logCalls", function);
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

/// `slice::from_raw_parts` that accepts a null pointer with length 0 only.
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
        // SAFETY: the importer passes an array of n elements (FMI 3.0 calling convention).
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

/// Writes `value` through `p` when it is not NULL (an error otherwise).
pub(super) unsafe fn out<T>(p: *mut T, value: T, what: &str, function: &str) -> FmiResult<()> {
    if p.is_null() {
        return Err(FmiError::error(format!("{function}: {what} is NULL")));
    }
    // SAFETY: a non-null pointer to a T the importer owns for the call.
    unsafe { *p = value };
    Ok(())
}

/// Checks that every output pointer of a call is not NULL, before anything changes.
pub(super) fn non_null(function: &str, pointers: &[(*const (), &str)]) -> FmiResult<()> {
    match pointers.iter().find(|(p, _)| p.is_null()) {
        None => Ok(()),
        Some((_, what)) => Err(FmiError::error(format!("{function}: {what} is NULL"))),
    }
}

pub(super) unsafe fn cstr<'a>(p: fmi3String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-null fmi3String is a NUL-terminated C string.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

pub(super) fn unsupported(function: &str, why: &str) -> FmiError {
    FmiError::error(format!("{function} is not supported by this FMU: {why}"))
}
