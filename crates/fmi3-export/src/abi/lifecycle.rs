//! Version, debug logging, instantiation (Model Exchange, Co-Simulation; Scheduled
//! Execution refused) and freeing, initialization, event mode, termination and reset.

use std::panic::catch_unwind;

use super::call::{call, component, cstr, emit, slice};
use super::{Component, DEAD, INSTANCE_MAGIC};
use crate::ctypes::*;
use crate::description::cached_token;
use crate::instance::{FmiError, FmiResult, Instance, Interface, Status, check_model_exchange};
use fmu_model::model::Model;

pub unsafe extern "C" fn get_version() -> *const fmi3Char {
    c"3.0".as_ptr()
}

pub unsafe extern "C" fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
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
                .set_debug_logging(logging_on, &names)
                .map(|()| Status::Ok)
        })
    }
}

/// What both instantiations check: a name, the interface offered, the token; then the
/// instance. `refuse` names a Co-Simulation option this FMU does not offer.
unsafe fn instantiate<M: Model>(
    function: &str,
    interface: Interface,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    refuse: Option<&str>,
) -> fmi3Instance {
    let result = catch_unwind(|| {
        let fail = |message: String| {
            // SAFETY: see `emit`.
            unsafe { emit(logger, env, Status::Error, "logStatusError", &message) };
            std::ptr::null_mut()
        };
        let id = M::info().model_identifier;
        // SAFETY: C strings or NULL.
        let name = unsafe { cstr(instance_name) };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return fail(format!(
                "{function} ({id}): instanceName must be a non-empty string"
            ));
        };
        if let Some(why) = refuse {
            return fail(format!("{function} ({id}): {why}"));
        }
        if interface == Interface::ModelExchange
            && let Err(why) = check_model_exchange::<M>()
        {
            return fail(format!("{function} ({id}): {why}"));
        }
        let expected = cached_token::<M>();
        match unsafe { cstr(token) } {
            Some(t) if t == expected => {}
            t => {
                return fail(format!(
                    "{function} ({id}): instantiationToken {} does not match this binary's \
                     {expected}: the modelDescription.xml belongs to another build",
                    t.unwrap_or("(NULL)")
                ));
            }
        }
        let comp = Box::new(Component::<M> {
            magic: INSTANCE_MAGIC,
            logger,
            environment: env,
            token: expected,
            inst: Instance::new(name, logging_on, interface),
        });
        Box::into_raw(comp) as fmi3Instance
    });
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe extern "C" fn instantiate_model_exchange<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
) -> fmi3Instance {
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateModelExchange",
            Interface::ModelExchange,
            instance_name,
            token,
            logging_on,
            env,
            logger,
            None,
        )
    }
}

pub unsafe extern "C" fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    _n_required_intermediate: usize,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // Early return is never taken (mightReturnEarlyFromDoStep is false), so allowing it
    // changes nothing; event mode is not offered (hasEventMode is false).
    let refuse = event_mode_used.then_some(
        "eventModeUsed is true, but this FMU has no event mode in Co-Simulation \
         (hasEventMode=\"false\")",
    );
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateCoSimulation",
            Interface::CoSimulation,
            instance_name,
            token,
            logging_on,
            env,
            logger,
            refuse,
        )
    }
}

pub unsafe extern "C" fn instantiate_scheduled_execution<M: Model>(
    _instance_name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3LockPreemptionCallback,
    _unlock: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let id = M::info().model_identifier;
    let message = format!(
        "fmi3InstantiateScheduledExecution ({id}): this FMU provides Model Exchange and \
         Co-Simulation only"
    );
    // SAFETY: see `emit`.
    let _ =
        catch_unwind(|| unsafe { emit(logger, env, Status::Error, "logStatusError", &message) });
    std::ptr::null_mut()
}

pub unsafe extern "C" fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: see `component`.
    if unsafe { component::<M>(c) }.is_none() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: a live instance made by Box::into_raw in `instantiate`; marked dead
        // before it is dropped, so that a second free is a no-op while the memory is unused.
        let mut comp = unsafe { Box::from_raw(c as *mut Component<M>) };
        comp.magic = DEAD;
        drop(comp);
    });
}

pub unsafe extern "C" fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3EnterInitializationMode", |comp| {
            let stop = stop_time_defined.then_some(stop_time);
            comp.inst
                .enter_initialization_mode(start_time, stop)
                .map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3ExitInitializationMode", |comp| {
            comp.inst.exit_initialization_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn enter_event_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3EnterEventMode", |comp| {
            comp.inst.enter_event_mode().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3Terminate", |comp| {
            comp.inst.terminate().map(|()| Status::Ok)
        })
    }
}

pub unsafe extern "C" fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        call::<M>(c, "fmi3Reset", |comp| {
            comp.inst.reset().map(|()| Status::Ok)
        })
    }
}
