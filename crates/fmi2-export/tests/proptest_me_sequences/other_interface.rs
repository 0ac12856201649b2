//! The other interface, seen from a Model Exchange instance of tests/
//! proptest_me_sequences.rs's harness: the Co-Simulation functions and the saved states
//! of a Co-Simulation instance of the same model.

use std::ffi::c_char;

use super::harness::{Harness, Obs, R};
use super::*;

impl<M: Spec> Harness<M> {
    /// The Co-Simulation instance, initialized (created on first use).
    pub(super) fn cs_instance(&mut self) -> sys::fmi2Component {
        if self.cs.is_none() {
            let (c, name, cb) = proptest_common::instantiate::<M>("cs");
            unsafe {
                assert_eq!(abi::enter_initialization_mode::<M>(c), OK);
                assert_eq!(abi::exit_initialization_mode::<M>(c), OK);
            }
            take_logs(&name);
            self.cs = Some((c, name, cb));
        }
        self.cs.as_ref().expect("created").0
    }

    /// A Co-Simulation instance's state: its serialized form must not deserialize into
    /// this instance, its pointer must not restore into it.
    pub(super) fn foreign(&mut self, deserialize: bool) -> R<Obs> {
        let cs = self.cs_instance();
        let c = self.c;
        if deserialize {
            let bytes = unsafe {
                let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
                let mut size = 0;
                assert_eq!(abi::get_fmu_state::<M>(cs, &mut st), OK);
                assert_eq!(abi::serialized_fmu_state_size::<M>(cs, st, &mut size), OK);
                let mut buf = vec![0 as c_char; size];
                assert_eq!(
                    abi::serialize_fmu_state::<M>(cs, st, buf.as_mut_ptr(), size),
                    OK
                );
                assert_eq!(abi::free_fmu_state::<M>(cs, &mut st), OK);
                buf
            };
            let mut ptr: sys::fmi2FMUstate = std::ptr::null_mut();
            let r = self.simple(
                "DeSerializeFMUstate of a Co-Simulation state",
                false,
                || unsafe {
                    abi::deserialize_fmu_state::<M>(c, bytes.as_ptr(), bytes.len(), &mut ptr)
                },
            )?;
            if !ptr.is_null() {
                return Err("a refused state was allocated".into());
            }
            return Ok(r);
        }
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { abi::get_fmu_state::<M>(cs, &mut st) }, OK);
        let r = self.simple("SetFMUstate of a Co-Simulation state", false, || unsafe {
            abi::set_fmu_state::<M>(c, st)
        });
        assert_eq!(unsafe { abi::free_fmu_state::<M>(cs, &mut st) }, OK);
        r
    }

    /// The Co-Simulation functions: fmi2Error on a Model Exchange instance, in every state.
    pub(super) fn cs_only(&mut self, which: u8) -> R<Obs> {
        let c = self.c;
        let (t, vr, order, dv) = (self.r.time, [0u32], [1i32], [0.5f64]);
        let mut out = [0.0f64];
        self.simple("a Co-Simulation function", false, || unsafe {
            match which % 9 {
                0..=1 => abi::do_step::<M>(c, t, 1e-3, 1),
                2 => {
                    let kind = sys::fmi2StatusKind_fmi2LastSuccessfulTime;
                    abi::get_real_status::<M>(c, kind, out.as_mut_ptr())
                }
                3 => {
                    let mut b = 0;
                    abi::get_boolean_status::<M>(c, sys::fmi2StatusKind_fmi2Terminated, &mut b)
                }
                4 => {
                    let mut st = 0;
                    abi::get_status::<M>(c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st)
                }
                5 => {
                    let mut i = 0;
                    abi::get_integer_status::<M>(c, sys::fmi2StatusKind_fmi2PendingStatus, &mut i)
                }
                6 => abi::set_real_input_derivatives::<M>(
                    c,
                    vr.as_ptr(),
                    1,
                    order.as_ptr(),
                    dv.as_ptr(),
                ),
                7 => abi::get_real_output_derivatives::<M>(
                    c,
                    vr.as_ptr(),
                    1,
                    order.as_ptr(),
                    out.as_mut_ptr(),
                ),
                _ => abi::cancel_step::<M>(c),
            }
        })
    }
}
