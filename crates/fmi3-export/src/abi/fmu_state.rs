//! FMU states: get, set and free them, their serialization (fmu-model's byte format,
//! the instantiation token in place of the GUID).

use super::call::{call, slice, slice_mut, unsupported};
use super::{DEAD, STATE_MAGIC, SavedState, StateHeader};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Snapshot, Status};
use fmu_model::model::Model;

unsafe fn saved_state<'a, M: Model>(
    p: fmi3FMUState,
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
    // SAFETY: a non-null aligned pointer the standard requires to come from
    // fmi3GetFMUState or fmi3DeserializeFMUState of this FMU; the header is the repr(C)
    // prefix of every SavedState, and its model identifier tells which model's.
    let header = unsafe { &*(p as *const StateHeader) };
    if header.magic != STATE_MAGIC || header.model_identifier != M::info().model_identifier {
        return Err(bad());
    }
    // SAFETY: checked above that it is a SavedState<M>.
    Ok(unsafe { &mut *(p as *mut SavedState<M>) })
}

fn new_state<M: Model>(snapshot: Snapshot<M>) -> fmi3FMUState {
    let b = Box::new(SavedState {
        header: StateHeader {
            magic: STATE_MAGIC,
            model_identifier: M::info().model_identifier,
        },
        snapshot,
        bytes: None,
    });
    Box::into_raw(b) as fmi3FMUState
}

fn check_state_support<M: Model>(function: &str) -> FmiResult<()> {
    if M::info().can_get_and_set_fmu_state {
        Ok(())
    } else {
        Err(unsupported(function, "canGetAndSetFMUState is false"))
    }
}

/// Stores `snapshot` in `*state`: a new state when it is NULL, else the one it names.
unsafe fn store<M: Model>(
    state: *mut fmi3FMUState,
    snapshot: Snapshot<M>,
    function: &str,
) -> FmiResult<()> {
    unsafe {
        if (*state).is_null() {
            *state = new_state(snapshot);
        } else {
            let s = saved_state::<M>(*state, function)?;
            s.snapshot = snapshot;
            s.bytes = None;
        }
    }
    Ok(())
}

pub unsafe extern "C" fn get_fmu_state<M: Model>(
    c: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3GetFMUState";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUState is NULL")));
            }
            if !(*state).is_null() {
                saved_state::<M>(*state, F)?;
            }
            store(state, comp.inst.snapshot()?, F)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn set_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3SetFMUState";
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
    c: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3FreeFMUState";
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
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializedFMUStateSize";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if size.is_null() {
                return Err(FmiError::error(format!("{F}: size is NULL")));
            }
            let s = saved_state::<M>(state, F)?;
            let bytes = s
                .snapshot
                .encode(&comp.token)
                .map_err(|m| FmiError::error(format!("{F}: {m}")))?;
            *size = bytes.len();
            s.bytes = Some(bytes);
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    buffer: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializeFMUState";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            let s = saved_state::<M>(state, F)?;
            let bytes = match s.bytes.take() {
                Some(b) => b,
                None => s
                    .snapshot
                    .encode(&comp.token)
                    .map_err(|m| FmiError::error(format!("{F}: {m}")))?,
            };
            if size < bytes.len() {
                let n = bytes.len();
                s.bytes = Some(bytes);
                return Err(FmiError::error(format!(
                    "{F}: buffer of {size} bytes is too small, {n} needed"
                )));
            }
            let out = slice_mut(buffer, bytes.len(), "serializedState", F)?;
            out.copy_from_slice(&bytes);
            s.bytes = Some(bytes);
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    buffer: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3DeserializeFMUState";
    unsafe {
        call::<M>(c, F, |comp| {
            check_state_support::<M>(F)?;
            if state.is_null() {
                return Err(FmiError::error(format!("{F}: FMUState is NULL")));
            }
            if !(*state).is_null() {
                saved_state::<M>(*state, F)?;
            }
            let bytes = slice(buffer, size, "serializedState", F)?;
            let snapshot = Snapshot::<M>::decode(bytes, &comp.token)
                .map_err(|m| FmiError::error(format!("{F}: {m}")))?;
            comp.inst.check_interface_of(F, &snapshot)?;
            store(state, snapshot, F)?;
            Ok(Status::Ok)
        })
    }
}
