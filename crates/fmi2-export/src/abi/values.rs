//! fmi2Get{Real,Integer,Boolean,String} and fmi2Set{Real,Integer,Boolean,String}.

use std::ffi::CString;

use super::Component;
use super::call::{call, cstr, slice, slice_mut};
use crate::ctypes::*;
use crate::instance::{FmiError, FmiResult, Status, Typed};
use crate::model::{Kind, Model, Value};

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
            comp.inst.set_discrete(F, vrs, vals, |&x| Typed::Integer(x))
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
            comp.inst
                .set_discrete(F, vrs, vals, |&x| Typed::Boolean(x != 0))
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
            comp.inst.set_discrete(F, vrs, &strings, Typed::clone)
        })
    }
}
