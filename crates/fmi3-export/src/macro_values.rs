/// Part of [`export_fmu3!`]: fmi3Get/Set of every variable type (Float64, Int32 and
/// Boolean reach the table; the others, Binary and Clock have no variables).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu3_values {
    ($model:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Float32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetFloat32",
                    "Float32",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Float32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetFloat32",
                    "Float32",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Float64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_float64::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Float64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_float64::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt8(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Int8,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetInt8",
                    "Int8",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt8(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Int8,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetInt8",
                    "Int8",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt8(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3UInt8,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetUInt8",
                    "UInt8",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt8(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3UInt8,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetUInt8",
                    "UInt8",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt16(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Int16,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetInt16",
                    "Int16",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt16(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Int16,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetInt16",
                    "Int16",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt16(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3UInt16,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetUInt16",
                    "UInt16",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt16(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3UInt16,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetUInt16",
                    "UInt16",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Int32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_int32::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Int32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_int32::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3UInt32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetUInt32",
                    "UInt32",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt32(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3UInt32,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetUInt32",
                    "UInt32",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Int64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetInt64",
                    "Int64",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Int64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetInt64",
                    "Int64",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetUInt64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3UInt64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetUInt64",
                    "UInt64",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetUInt64(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3UInt64,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetUInt64",
                    "UInt64",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBoolean(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Boolean,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::get_boolean::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBoolean(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Boolean,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe { $crate::abi::set_boolean::<$model>(c, vr, nvr, values, nvalues) }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetString(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3String,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetString",
                    "String",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetString(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3String,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetString",
                    "String",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBinary(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            sizes: *mut usize,
            values: *mut $crate::ctypes::fmi3Binary,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3GetBinary",
                    "Binary",
                    true,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBinary(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            sizes: *const usize,
            values: *const $crate::ctypes::fmi3Binary,
            nvalues: usize,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetBinary",
                    "Binary",
                    false,
                    vr,
                    nvr,
                    Some(nvalues),
                )
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetClock(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *mut $crate::ctypes::fmi3Clock,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(c, "fmi3GetClock", "Clock", true, vr, nvr, None)
            }
        }

        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetClock(
            c: $crate::ctypes::fmi3Instance,
            vr: *const $crate::ctypes::fmi3ValueReference,
            nvr: usize,
            values: *const $crate::ctypes::fmi3Clock,
        ) -> $crate::ctypes::fmi3Status {
            unsafe {
                $crate::abi::no_such_type::<$model>(
                    c,
                    "fmi3SetClock",
                    "Clock",
                    false,
                    vr,
                    nvr,
                    None,
                )
            }
        }
    };
}
