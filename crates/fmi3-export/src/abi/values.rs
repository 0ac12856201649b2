//! fmi3Get/Set of Float64, Int32 and Boolean, the types the variable tables use (the
//! others are in `unsupported.rs`). Scalar variables only: `nValues` must equal
//! `nValueReferences`.

use super::Component;
use super::call::{call, slice, slice_mut};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Status};
use fmu_model::model::{Kind, Model, Value};
use fmu_model::values::Typed;

pub(super) fn check_counts(function: &str, nvr: usize, nvalues: usize) -> FmiResult<()> {
    if nvr == nvalues {
        Ok(())
    } else {
        Err(FmiError::error(format!(
            "{function}: nValues = {nvalues} differs from nValueReferences = {nvr} (every \
             variable of this FMU is a scalar)"
        )))
    }
}

/// The body of every get: the arrays checked, `get` fills the values.
#[inline(always)]
pub(super) unsafe fn get_values<M: Model, T>(
    c: fmi3Instance,
    function: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut T,
    nvalues: usize,
    get: impl FnOnce(&mut Component<M>, &[u32], &mut [T]) -> FmiResult<()>,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |comp| {
            check_counts(function, nvr, nvalues)?;
            let vrs = slice(vr, nvr, "valueReferences", function)?;
            let out = slice_mut(value, nvalues, "values", function)?;
            get(comp, vrs, out)?;
            Ok(Status::Ok)
        })
    }
}

/// The body of every set: the arrays checked, `set` assigns them.
#[inline(always)]
pub(super) unsafe fn set_values<M: Model, T>(
    c: fmi3Instance,
    function: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const T,
    nvalues: usize,
    set: impl FnOnce(&mut Component<M>, &[u32], &[T]) -> FmiResult<()>,
) -> fmi3Status {
    unsafe {
        call::<M>(c, function, |comp| {
            check_counts(function, nvr, nvalues)?;
            let vrs = slice(vr, nvr, "valueReferences", function)?;
            let vals = slice(value, nvalues, "values", function)?;
            set(comp, vrs, vals)?;
            Ok(Status::Ok)
        })
    }
}

pub unsafe extern "C" fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Float64,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetFloat64";
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, out| {
            comp.inst.get_float64(F, vrs, out)
        })
    }
}

pub unsafe extern "C" fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int32,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetInt32";
    let read = |v: &Value<M>, m: &M| match v {
        Value::Integer(a) => Some((a.get)(m)),
        _ => None,
    };
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, out| {
            comp.inst.get(F, Kind::Integer, vrs, read, out)
        })
    }
}

pub unsafe extern "C" fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Boolean,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetBoolean";
    let read = |v: &Value<M>, m: &M| match v {
        Value::Boolean(a) => Some((a.get)(m)),
        _ => None,
    };
    unsafe {
        get_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, out| {
            comp.inst.get(F, Kind::Boolean, vrs, read, out)
        })
    }
}

pub unsafe extern "C" fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Float64,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetFloat64";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, vals| {
            comp.inst.set(F, false, vrs, vals, |&x| Typed::Real(x))
        })
    }
}

pub unsafe extern "C" fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int32,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetInt32";
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, vals| {
            comp.inst.set(F, true, vrs, vals, |&x| Typed::Integer(x))
        })
    }
}

pub unsafe extern "C" fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Boolean,
    nvalues: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetBoolean";
    // Read as bytes: a C bool that is neither 0 nor 1 is no valid Rust bool.
    let value = value as *const u8;
    unsafe {
        set_values::<M, _>(c, F, vr, nvr, value, nvalues, |comp, vrs, vals| {
            comp.inst
                .set(F, true, vrs, vals, |&x| Typed::Boolean(x != 0))
        })
    }
}
