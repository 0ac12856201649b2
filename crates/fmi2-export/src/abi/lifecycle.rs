//! Platform and version, debug logging, instantiation and freeing, setup,
//! initialization, termination and reset.

use std::ffi::{CString, c_char};
use std::panic::catch_unwind;

use super::call::{call, component, cstr, emit, slice};
use super::{Component, DEAD, INSTANCE_MAGIC};
use crate::ctypes::*;
use crate::description::cached_guid;
use crate::instance::{FmiError, FmiResult, Instance, Interface, Status, check_model_exchange};
use crate::model::Model;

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
        let interface = match fmu_type {
            t if t == fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            t if t == fmi2Type_fmi2ModelExchange => match check_model_exchange::<M>() {
                Ok(_) => Interface::ModelExchange,
                Err(why) => {
                    return fail(format!(
                        "fmi2Instantiate ({id}): fmuType fmi2ModelExchange is not supported: {why}"
                    ));
                }
            },
            _ => {
                return fail(format!(
                    "fmi2Instantiate ({id}): fmuType {fmu_type} is neither fmi2ModelExchange (0) \
                     nor fmi2CoSimulation (1)"
                ));
            }
        };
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
            inst: Instance::new_for(name_str.unwrap_or("?"), logging_on != 0, interface),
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
