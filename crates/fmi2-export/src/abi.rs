//! The C ABI: one generic function per FMI 2.0 Co-Simulation entry point. The
//! [`export_fmu!`](crate::export_fmu) macro gives each its `fmi2*` symbol for one model.
//!
//! This is the only module of the project with `unsafe` code. Every function
//! - checks its pointers (null component, null arrays with a non-zero length, a
//!   component or FMU state that is not one of ours) before touching them,
//! - runs the call inside `catch_unwind`: a panic becomes fmi2Error plus a log message
//!   and leaves the instance in the error state, it never unwinds into the importer,
//! - converts to and from C types, and leaves all logic to [`Instance`], which is safe.
#![allow(unsafe_code)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ctypes::*;

use crate::description::cached_guid;
use crate::instance::{FmiError, FmiResult, Instance, Snapshot, Status, Typed};
use crate::model::{Kind, Model, Value};
use crate::state;

const INSTANCE_MAGIC: u64 = 0x4a44_4649_4e53_5432; // "JDFINST2"
const STATE_MAGIC: u64 = 0x4a44_4653_5441_5432; // "JDFSTAT2"
const DEAD: u64 = 0xdead_dead_dead_dead;

/// What `fmi2Component` points to.
#[repr(C)]
pub struct Component<M: Model> {
    magic: u64,
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: CString,
    guid: String,
    strings: Vec<CString>,
    inst: Instance<M>,
}

/// Common prefix of every saved state, read before the model-specific part.
#[repr(C)]
struct StateHeader {
    magic: u64,
    model_identifier: &'static str,
}

/// What `fmi2FMUstate` points to.
#[repr(C)]
pub struct SavedState<M: Model> {
    header: StateHeader,
    snapshot: Snapshot<M>,
    /// The serialized form, computed by fmi2SerializedFMUstateSize and reused.
    bytes: Option<Vec<u8>>,
}

fn status(s: Status) -> fmi2Status {
    match s {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
        Status::Fatal => fmi2Status_fmi2Fatal,
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Sends one message to the importer's logger, as `"%s"` with the text as its argument
/// (a message containing `%` is never read as a format).
unsafe fn emit(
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
    fn log(&self, s: Status, category: &str, message: &str) {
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
    fn flush(&mut self) {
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
unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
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
unsafe fn call<M: Model>(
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
    fn log_call(&self, function: &str) {
        self.log(Status::Ok, "logCalls", function);
    }

    /// A refused call: its message to the logger, its status to the importer. Out of
    /// line, so that the calls that succeed (the hot path) carry none of it.
    #[cold]
    #[inline(never)]
    fn refused(&mut self, e: FmiError) -> fmi2Status {
        self.log(e.status, e.status.category(), &e.message);
        status(e.status)
    }

    /// A panic caught at the C boundary: the instance goes to its error state.
    #[cold]
    #[inline(never)]
    fn panicked(&mut self, function: &str, payload: Box<dyn std::any::Any + Send>) -> fmi2Status {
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
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str, function: &str) -> FmiResult<&'a [T]> {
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

unsafe fn slice_mut<'a, T>(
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

unsafe fn cstr<'a>(p: fmi2String) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-null fmi2String is a NUL-terminated C string.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

fn unsupported(function: &str, why: &str) -> FmiError {
    FmiError::error(format!("{function} is not supported by this FMU: {why}"))
}

// ---------------------------------------------------------------------------------------
// Inquire platform and version, logging

pub unsafe extern "C" fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub unsafe extern "C" fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe extern "C" fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    unsafe {
        call::<M>(c, F, |comp| {
            let cats = slice(categories, n, "categories", F)?;
            let names = cats
                .iter()
                .map(|&p| {
                    cstr(p).ok_or_else(|| {
                        FmiError::error(format!("{F}: a category is NULL or not UTF-8"))
                    })
                })
                .collect::<FmiResult<Vec<_>>>()?;
            comp.inst
                .set_debug_logging(logging_on != 0, &names)
                .map(|()| Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------
// Creation and destruction

pub unsafe extern "C" fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null pointer to the importer's callback struct.
        let cb = unsafe { &*functions };
        let (logger, env) = (cb.logger, cb.componentEnvironment);
        // SAFETY: instance_name is a C string or NULL.
        let name_str = unsafe { cstr(instance_name) };
        let name = CString::new(name_str.unwrap_or("?")).unwrap_or_default();
        let fail = |message: String| {
            // SAFETY: see `emit`.
            unsafe {
                emit(
                    logger,
                    env,
                    name.as_ptr(),
                    Status::Error,
                    "logStatusError",
                    &message,
                )
            };
            std::ptr::null_mut()
        };
        let id = M::info().model_identifier;
        if name_str.is_none_or(str::is_empty) {
            return fail(format!(
                "fmi2Instantiate ({id}): instanceName must be a non-empty string"
            ));
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return fail(format!(
                "fmi2Instantiate ({id}): fmuType {fmu_type} is not supported: this FMU is Co-Simulation only"
            ));
        }
        let guid = cached_guid::<M>();
        // SAFETY: fmu_guid is a C string or NULL.
        match unsafe { cstr(fmu_guid) } {
            Some(g) if g == guid => {}
            g => {
                return fail(format!(
                    "fmi2Instantiate ({id}): GUID {} does not match this binary's {guid}: \
                     the modelDescription.xml belongs to another build",
                    g.unwrap_or("(NULL)")
                ));
            }
        }
        let comp = Box::new(Component::<M> {
            magic: INSTANCE_MAGIC,
            logger,
            environment: env,
            inst: Instance::new(name_str.unwrap_or("?"), logging_on != 0),
            name: name.clone(),
            guid,
            strings: Vec::new(),
        });
        Box::into_raw(comp) as fmi2Component
    });
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe extern "C" fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: see `component`.
    if unsafe { component::<M>(c) }.is_none() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: a live component created by Box::into_raw in `instantiate`; marking it
        // dead before dropping makes a second free a no-op while the memory is unused.
        let mut comp = unsafe { Box::from_raw(c as *mut Component<M>) };
        comp.magic = DEAD;
        drop(comp);
    });
}

// ---------------------------------------------------------------------------------------
// Initialization, termination, reset

pub unsafe extern "C" fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SetupExperiment", |comp| {
            let stop = (stop_time_defined != 0).then_some(stop_time);
            comp.inst
                .setup_experiment(start_time, stop)
                .map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2EnterInitializationMode", |comp| {
            comp.inst.enter_initialization_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2ExitInitializationMode", |comp| {
            comp.inst.exit_initialization_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2Terminate", |comp| {
            comp.inst.terminate().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2Reset", |comp| {
            comp.inst.reset().map(|()| Status::Ok)
        })
    }
}

// ---------------------------------------------------------------------------------------
// Getting and setting variable values

/// The body of every fmi2Get{Real,Integer,Boolean,String}: the arrays of the call checked
/// (`nvr` references in, `nvr` values out), `get` fills the values.
#[inline(always)]
unsafe fn get_values<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    get: impl FnOnce(&mut Component<M>, &[fmi2ValueReference], &mut [T]) -> FmiResult<()>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |comp| {
            let vrs = slice(vr, nvr, "vr", function)?;
            let out = slice_mut(value, nvr, "value", function)?;
            get(comp, vrs, out)?;
            Ok(Status::Ok)
        })
    }
}

/// The body of every fmi2Set{Real,Integer,Boolean,String}: the arrays checked, `set`
/// assigns them.
#[inline(always)]
unsafe fn set_values<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    set: impl FnOnce(&mut Component<M>, &[fmi2ValueReference], &[T]) -> FmiResult<()>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |comp| {
            let vrs = slice(vr, nvr, "vr", function)?;
            let vals = slice(value, nvr, "value", function)?;
            set(comp, vrs, vals)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetReal";
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, out| {
            comp.inst.get_real(F, vrs, out)
        })
    }
}

pub unsafe extern "C" fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetInteger";
    let read = |v: &Value<M>, m: &M| match v {
        Value::Integer(a) => Some((a.get)(m)),
        _ => None,
    };
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, out| {
            comp.inst.get(F, Kind::Integer, vrs, read, out)
        })
    }
}

pub unsafe extern "C" fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBoolean";
    let read = |v: &Value<M>, m: &M| match v {
        Value::Boolean(a) => Some(fmi2Boolean::from((a.get)(m))),
        _ => None,
    };
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, out| {
            comp.inst.get(F, Kind::Boolean, vrs, read, out)
        })
    }
}

pub unsafe extern "C" fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetString";
    let read = |v: &Value<M>, m: &M| match v {
        Value::String(a) => Some((a.get)(m)),
        _ => None,
    };
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, out| {
            let mut strings = vec![String::new(); vrs.len()];
            comp.inst.get(F, Kind::String, vrs, read, &mut strings)?;
            // The returned pointers stay valid until the next call on this instance.
            comp.strings = strings
                .into_iter()
                .map(|s| CString::new(s.replace('\0', " ")).unwrap_or_default())
                .collect();
            for (slot, s) in out.iter_mut().zip(&comp.strings) {
                *slot = s.as_ptr();
            }
            Ok(())
        })
    }
}

pub unsafe extern "C" fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetReal";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, vals| {
            comp.inst.set_real(F, vrs, vals)
        })
    }
}

pub unsafe extern "C" fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2SetInteger";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, vals| {
            comp.inst.set(F, vrs, vals, |&x| Typed::Integer(x))
        })
    }
}

pub unsafe extern "C" fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2SetBoolean";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, vals| {
            comp.inst.set(F, vrs, vals, |&x| Typed::Boolean(x != 0))
        })
    }
}

pub unsafe extern "C" fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetString";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, |comp, vrs, vals| {
            let strings = vals
                .iter()
                .map(|&p| {
                    cstr(p).map(|s| Typed::String(s.to_owned())).ok_or_else(|| {
                        FmiError::error(format!("{F}: a value is NULL or not UTF-8"))
                    })
                })
                .collect::<FmiResult<Vec<_>>>()?;
            comp.inst.set(F, vrs, &strings, Typed::clone)
        })
    }
}

// ---------------------------------------------------------------------------------------
// FMU state

unsafe fn saved_state<'a, M: Model>(
    p: fmi2FMUstate,
    function: &str,
) -> FmiResult<&'a mut SavedState<M>> {
    let bad = || {
        FmiError::error(format!(
            "{function}: the FMU state pointer is not a state of this FMU"
        ))
    };
    if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<SavedState<M>>()) {
        return Err(bad());
    }
    // SAFETY: a non-null aligned pointer that the standard requires to come from
    // fmi2GetFMUstate or fmi2DeSerializeFMUstate of this FMU; the header is the common
    // repr(C) prefix of every SavedState, so reading it is sound for a state of any of
    // our models, and the model identifier tells which one.
    let header = unsafe { &*(p as *const StateHeader) };
    if header.magic != STATE_MAGIC || header.model_identifier != M::info().model_identifier {
        return Err(bad());
    }
    // SAFETY: checked above that it is a SavedState<M>.
    Ok(unsafe { &mut *(p as *mut SavedState<M>) })
}

fn new_state<M: Model>(snapshot: Snapshot<M>) -> fmi2FMUstate {
    let b = Box::new(SavedState {
        header: StateHeader {
            magic: STATE_MAGIC,
            model_identifier: M::info().model_identifier,
        },
        snapshot,
        bytes: None,
    });
    Box::into_raw(b) as fmi2FMUstate
}

fn check_state_support<M: Model>(function: &str) -> FmiResult<()> {
    if M::info().can_get_and_set_fmu_state {
        Ok(())
    } else {
        Err(unsupported(function, "canGetAndSetFMUstate is false"))
    }
}

pub unsafe extern "C" fn get_fmu_state<M: Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUstate is NULL")));
            }
            let snapshot = comp.inst.snapshot()?;
            if (*state).is_null() {
                *state = new_state(snapshot);
            } else {
                let s = saved_state::<M>(*state, F)?;
                s.snapshot = snapshot;
                s.bytes = None;
            }
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            let s = saved_state::<M>(state, F)?;
            comp.inst.restore(&s.snapshot)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn free_fmu_state<M: Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe {
        call::<M>(c, F, |_| {
            if state.is_null() || (*state).is_null() {
                return Ok(Status::Ok);
            }
            let s = saved_state::<M>(*state, F)?;
            s.header.magic = DEAD;
            drop(Box::from_raw(s as *mut SavedState<M>));
            *state = std::ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if size.is_null() {
                return Err(FmiError::error(format!("{F}: size is NULL")));
            }
            let s = saved_state::<M>(state, F)?;
            let bytes = state::encode(&s.snapshot, &comp.guid)
                .map_err(|m| FmiError::error(format!("{F}: {m}")))?;
            *size = bytes.len();
            s.bytes = Some(bytes);
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            let s = saved_state::<M>(state, F)?;
            let bytes = match s.bytes.take() {
                Some(b) => b,
                None => state::encode(&s.snapshot, &comp.guid)
                    .map_err(|m| FmiError::error(format!("{F}: {m}")))?,
            };
            if size < bytes.len() {
                let n = bytes.len();
                s.bytes = Some(bytes);
                return Err(FmiError::error(format!(
                    "{F}: buffer of {size} bytes is too small, {n} needed"
                )));
            }
            let out = slice_mut(buffer as *mut u8, bytes.len(), "serializedState", F)?;
            out.copy_from_slice(&bytes);
            s.bytes = Some(bytes);
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUstate is NULL")));
            }
            let bytes = slice(buffer as *const u8, size, "serializedState", F)?;
            let snapshot = state::decode::<M>(bytes, &comp.guid)
                .map_err(|m| FmiError::error(format!("{F}: {m}")))?;
            if (*state).is_null() {
                *state = new_state(snapshot);
            } else {
                let s = saved_state::<M>(*state, F)?;
                s.snapshot = snapshot;
                s.bytes = None;
            }
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _vr_unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _vr_known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        call::<M>(c, F, |_| {
            Err(unsupported(F, "providesDirectionalDerivative is false"))
        })
    }
}

// ---------------------------------------------------------------------------------------
// Co-Simulation

pub unsafe extern "C" fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        call::<M>(c, F, |comp| {
            comp.inst
                .require(F, crate::instance::allowed::INPUT_DERIVATIVES)?;
            Err(unsupported(
                F,
                "canInterpolateInputs is false: inputs are held constant over a step",
            ))
        })
    }
}

pub unsafe extern "C" fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        call::<M>(c, F, |comp| {
            comp.inst
                .require(F, crate::instance::allowed::OUTPUT_DERIVATIVES)?;
            Err(unsupported(F, "maxOutputDerivativeOrder is 0"))
        })
    }
}

pub unsafe extern "C" fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2DoStep", |comp| {
            comp.inst
                .do_step(current_communication_point, communication_step_size)
        })
    }
}

pub unsafe extern "C" fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2CancelStep";
    unsafe {
        call::<M>(c, F, |_| {
            Err(unsupported(
                F,
                "doStep is synchronous (canRunAsynchronuously is false)",
            ))
        })
    }
}

pub unsafe extern "C" fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp.inst.unavailable_status(
                F,
                kind,
                "fmi2GetStatus answers only for asynchronous steps (canRunAsynchronuously is false)",
            ))
        })
    }
}

/// The body of fmi2GetRealStatus and fmi2GetBooleanStatus: the one status kind each can
/// give (`kind == given`, read by `read` into `value`); fmi2Discard for the others.
#[inline(always)]
unsafe fn status_value<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    given: fmi2StatusKind,
    why: &'static str,
    value: *mut T,
    read: impl FnOnce(&Instance<M>) -> FmiResult<T>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, |comp| {
            if kind != given {
                return Err(comp.inst.unavailable_status(function, kind, why));
            }
            if value.is_null() {
                return Err(FmiError::error(format!("{function}: value is NULL")));
            }
            *value = read(&comp.inst)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            "fmi2GetRealStatus",
            kind,
            fmi2StatusKind_fmi2LastSuccessfulTime,
            "the only Real status is fmi2LastSuccessfulTime",
            value,
            Instance::last_successful_time,
        )
    }
}

pub unsafe extern "C" fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp
                .inst
                .unavailable_status(F, kind, "FMI 2.0 defines no Integer status"))
        })
    }
}

pub unsafe extern "C" fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        status_value::<M, _>(
            c,
            "fmi2GetBooleanStatus",
            kind,
            fmi2StatusKind_fmi2Terminated,
            "the only Boolean status is fmi2Terminated",
            value,
            |inst| inst.terminated_status().map(fmi2Boolean::from),
        )
    }
}

pub unsafe extern "C" fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    unsafe {
        call::<M>(c, F, |comp| {
            Err(comp.inst.unavailable_status(
                F,
                kind,
                "the only String status, fmi2PendingStatus, exists only for asynchronous steps",
            ))
        })
    }
}
