//! FMU states: get, set and free them, their serialization.

use super::call::{call, slice, slice_mut, unsupported};
use super::{DEAD, STATE_MAGIC, SavedState, StateHeader};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Snapshot, Status};
use crate::model::Model;
use crate::state;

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
            comp.inst.check_interface_of(F, &snapshot)?;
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
