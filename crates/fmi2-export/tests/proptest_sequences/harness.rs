//! The harness of tests/proptest_sequences.rs (a module of it, reading its reference
//! machine and operations through `super`): one instance driven through the C ABI
//! against its reference state, and [`run`], two instances interleaved.

use super::*;

/// One instance driven through the C ABI, its reference state, its FMU state handles
/// and serialized blobs.
struct Harness<M: Spec> {
    c: sys::fmi2Component,
    name: String,
    _cb: Box<sys::fmi2CallbackFunctions>,
    r: RefState,
    states: [(sys::fmi2FMUstate, Option<RefState>); 3],
    blobs: [Option<(Vec<u8>, RefState)>; 3],
    _m: std::marker::PhantomData<M>,
}

/// What one call produced: its status and the values it returned, as bits.
type Obs = (u32, Vec<u64>);

type R<T> = Result<T, String>;

impl<M: Spec> Harness<M> {
    fn new(tag: &str) -> Self {
        let (c, name, cb) = proptest_common::instantiate::<M>(tag);
        Harness {
            c,
            name,
            _cb: cb,
            r: RefState::fresh::<M>(),
            states: Default::default(),
            blobs: Default::default(),
            _m: std::marker::PhantomData,
        }
    }

    fn var(vr: u32) -> Option<&'static Variable<M>> {
        M::variables().get(vr as usize)
    }

    /// The whole instance state, serialized (legal in every state).
    fn snapshot_bytes(&mut self) -> R<Vec<u8>> {
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0usize;
        unsafe {
            let s = abi::get_fmu_state::<M>(self.c, &mut st);
            if s != OK {
                return Err(format!("GetFMUstate in {:?}: {s}", self.r.s));
            }
            let s = abi::serialized_fmu_state_size::<M>(self.c, st, &mut size);
            let mut bytes = vec![0i8; size];
            let s2 = abi::serialize_fmu_state::<M>(self.c, st, bytes.as_mut_ptr(), size);
            let s3 = abi::free_fmu_state::<M>(self.c, &mut st);
            if (s, s2, s3) != (OK, OK, OK) {
                return Err(format!("serializing the state: {s} {s2} {s3}"));
            }
            take_logs(&self.name);
            Ok(bytes.into_iter().map(|b| b as u8).collect())
        }
    }

    /// Runs `call`; if `accept` is false it must be refused: fmi2Error, an error logged,
    /// nothing changed. Returns the status.
    fn checked(
        &mut self,
        what: &str,
        accept: bool,
        call: impl FnOnce(&mut Self) -> u32,
    ) -> R<(u32, Vec<(log::Level, String)>)> {
        let before = if accept {
            None
        } else {
            Some(self.snapshot_bytes()?)
        };
        take_logs(&self.name);
        let status = call(self);
        let logs = take_logs(&self.name);
        if let Some((_, m)) = logs.iter().find(|(_, m)| m.contains("panic")) {
            return Err(format!("{what}: a panic reached the ABI: {m}"));
        }
        let errors = logs.iter().filter(|(l, _)| *l == log::Level::Error).count();
        if accept {
            if status == OK && errors > 0 {
                return Err(format!("{what}: fmi2OK but an error was logged: {logs:?}"));
            }
        } else {
            if status != ERROR {
                return Err(format!(
                    "{what} in state {:?}: expected fmi2Error (refused), got {status}; logs {logs:?}",
                    self.r.s
                ));
            }
            if errors == 0 {
                return Err(format!("{what}: refused without an error message"));
            }
            let after = self.snapshot_bytes()?;
            if before.as_ref() != Some(&after) {
                return Err(format!("{what}: refused but the instance state changed"));
            }
        }
        Ok((status, logs))
    }

    /// A status query the FMU cannot answer, in a state that allows the query: fmi2Discard
    /// (FMI 2.0 sec. 4.2.3), one message saying so, and nothing changed.
    fn discarded(&mut self, what: &str, call: impl FnOnce(&mut Self) -> u32) -> R<Obs> {
        let before = self.snapshot_bytes()?;
        take_logs(&self.name);
        let status = call(self);
        let logs = take_logs(&self.name);
        if status != DISCARD {
            return Err(format!(
                "{what} in state {:?}: expected fmi2Discard (a status it cannot give), got \
                 {status}; logs {logs:?}",
                self.r.s
            ));
        }
        if !logs.iter().any(|(_, m)| m.contains("cannot be given")) {
            return Err(format!("{what}: discarded without saying why: {logs:?}"));
        }
        if self.snapshot_bytes()? != before {
            return Err(format!("{what}: discarded but the instance state changed"));
        }
        Ok((status, vec![]))
    }

    /// `checked` for calls whose only success is fmi2OK.
    fn simple(&mut self, what: &str, accept: bool, call: impl FnOnce(&mut Self) -> u32) -> R<Obs> {
        let (s, _) = self.checked(what, accept, call)?;
        if accept && s != OK {
            return Err(format!(
                "{what} in state {:?}: expected fmi2OK, got {s}",
                self.r.s
            ));
        }
        Ok((s, vec![]))
    }

    fn apply(&mut self, op: &Op) -> R<Obs> {
        let c = self.c;
        let s = self.r.s;
        match op {
            Op::SetDebugLogging { on, cats } => {
                let ptrs: Vec<*const c_char> = cats
                    .iter()
                    .map(|&i| CATEGORIES[i as usize].as_ptr())
                    .collect();
                let ok = legal(Call::SetDebugLogging, s) && cats.iter().all(|&i| i < 5);
                self.simple("fmi2SetDebugLogging", ok, |_| unsafe {
                    abi::set_debug_logging::<M>(c, i32::from(*on), ptrs.len(), ptrs.as_ptr())
                })
            }
            Op::Setup { start, stop } => {
                let start = start_value(*start);
                let stop = stop.map(|p| stop_value(start, p));
                let ok = legal(Call::SetupExperiment, s)
                    && start.is_finite()
                    && stop.is_none_or(|t| t.is_finite() && t >= start);
                let r = self.simple("fmi2SetupExperiment", ok, |_| unsafe {
                    abi::setup_experiment::<M>(
                        c,
                        0,
                        0.0,
                        start,
                        i32::from(stop.is_some()),
                        stop.unwrap_or(0.0),
                    )
                })?;
                if ok {
                    self.r.start = start;
                    self.r.time = start;
                    self.r.stop = stop;
                }
                Ok(r)
            }
            Op::EnterInit => {
                let ok = legal(Call::EnterInitializationMode, s);
                let r = self.simple("fmi2EnterInitializationMode", ok, |_| unsafe {
                    abi::enter_initialization_mode::<M>(c)
                })?;
                if ok {
                    self.r.s = InitializationMode;
                }
                Ok(r)
            }
            Op::ExitInit => {
                let invalid = M::invalid_at_init(&self.r.vals);
                let ok = legal(Call::ExitInitializationMode, s) && invalid.is_empty();
                take_logs(&self.name);
                let r = self.simple("fmi2ExitInitializationMode", ok, |_| unsafe {
                    abi::exit_initialization_mode::<M>(c)
                });
                if legal(Call::ExitInitializationMode, s) && !invalid.is_empty() {
                    // the refusal must name one of the invalid parameters: checked by
                    // re-running the call (it changes nothing) and reading its message
                    unsafe { abi::exit_initialization_mode::<M>(c) };
                    let logs = take_logs(&self.name);
                    if !logs
                        .iter()
                        .any(|(_, m)| invalid.iter().any(|n| m.contains(n)))
                    {
                        return Err(format!(
                            "fmi2ExitInitializationMode refused without naming one of {invalid:?}: {logs:?}"
                        ));
                    }
                }
                if ok && r.is_ok() {
                    self.r.s = StepComplete;
                }
                r
            }
            Op::Terminate => {
                let ok = legal(Call::Terminate, s);
                let r = self.simple("fmi2Terminate", ok, |_| unsafe { abi::terminate::<M>(c) })?;
                if ok {
                    self.r.s = Terminated;
                }
                Ok(r)
            }
            Op::Reset => {
                let r = self.simple("fmi2Reset", legal(Call::Reset, s), |_| unsafe {
                    abi::reset::<M>(c)
                })?;
                self.r = RefState::fresh::<M>();
                Ok(r)
            }
            Op::GetReal(vrs) => self.get(vrs, "Real"),
            Op::GetInteger(vrs) => self.get(vrs, "Integer"),
            Op::GetBoolean(vrs) => self.get(vrs, "Boolean"),
            Op::GetString(vrs) => self.get(vrs, "String"),
            Op::SetReal(a) => self.set(a, "Real"),
            Op::SetInteger(a) => self.set(a, "Integer"),
            Op::SetBoolean(a) => self.set(a, "Boolean"),
            Op::SetString(vrs) => {
                // No model has a String variable: every reference is unknown or of
                // another type; an empty call is fine where setting is legal.
                let ok = legal(Call::Set, s) && vrs.is_empty();
                let vals: Vec<*const c_char> = vrs.iter().map(|_| c"text".as_ptr()).collect();
                self.simple("fmi2SetString", ok, |_| unsafe {
                    abi::set_string::<M>(c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
                })
            }
            Op::NullArray { which, null_vr } => {
                let vr = [0u32];
                let vrp = if *null_vr {
                    std::ptr::null()
                } else {
                    vr.as_ptr()
                };
                self.simple("a call with a NULL array", false, |_| unsafe {
                    match which % 4 {
                        0 => abi::get_real::<M>(c, vrp, 1, std::ptr::null_mut()),
                        1 => abi::set_real::<M>(c, vrp, 1, std::ptr::null()),
                        2 => abi::get_integer::<M>(c, vrp, 1, std::ptr::null_mut()),
                        _ => abi::set_integer::<M>(c, vrp, 1, std::ptr::null()),
                    }
                })
            }
            Op::DoStep { t, h } => self.do_step(time_value(self.r.time, *t), step_value(*h)),
            Op::GetState(k) => {
                let mut ptr = self.states[*k].0;
                let r = self.simple("fmi2GetFMUstate", legal(Call::FmuState, s), |_| unsafe {
                    abi::get_fmu_state::<M>(c, &mut ptr)
                })?;
                if ptr.is_null() || (!self.states[*k].0.is_null() && ptr != self.states[*k].0) {
                    return Err(
                        "fmi2GetFMUstate: no state, or a new one in place of the given".into(),
                    );
                }
                self.states[*k] = (ptr, Some(self.r.clone()));
                Ok(r)
            }
            Op::SetState(k) => {
                let (ptr, saved) = self.states[*k].clone();
                let r = self.simple(
                    "fmi2SetFMUstate",
                    legal(Call::FmuState, s) && saved.is_some(),
                    |_| unsafe { abi::set_fmu_state::<M>(c, ptr) },
                )?;
                if let Some(saved) = saved {
                    self.r = saved;
                }
                Ok(r)
            }
            Op::FreeState(k) => {
                let mut ptr = self.states[*k].0;
                let r = self.simple("fmi2FreeFMUstate", legal(Call::FmuState, s), |_| unsafe {
                    abi::free_fmu_state::<M>(c, &mut ptr)
                })?;
                if !ptr.is_null() {
                    return Err("fmi2FreeFMUstate did not clear the pointer".into());
                }
                self.states[*k] = (std::ptr::null_mut(), None);
                Ok(r)
            }
            Op::Serialize { slot, short_buffer } => {
                let (ptr, saved) = self.states[*slot].clone();
                let mut size = 0usize;
                self.simple("fmi2SerializedFMUstateSize", saved.is_some(), |_| unsafe {
                    abi::serialized_fmu_state_size::<M>(c, ptr, &mut size)
                })?;
                let Some(saved) = saved else {
                    return Ok((ERROR, vec![]));
                };
                let mut buf = vec![0i8; size];
                let n = if *short_buffer { size - 1 } else { size };
                let r = self.simple("fmi2SerializeFMUstate", !short_buffer, |_| unsafe {
                    abi::serialize_fmu_state::<M>(c, ptr, buf.as_mut_ptr(), n)
                })?;
                let bytes: Vec<u8> = buf.into_iter().map(|b| b as u8).collect();
                let digest = vec![fmi2_export::state::fnv1a64(&bytes), size as u64];
                if !short_buffer {
                    self.blobs[*slot] = Some((bytes, saved));
                }
                Ok((r.0, digest))
            }
            Op::Deserialize { blob, slot } => {
                let (bytes, saved) = match &self.blobs[*blob] {
                    Some((b, r)) => (b.clone(), Some(r.clone())),
                    None => (Vec::new(), None),
                };
                let mut ptr = self.states[*slot].0;
                let r = self.simple("fmi2DeSerializeFMUstate", saved.is_some(), |_| unsafe {
                    abi::deserialize_fmu_state::<M>(c, bytes.as_ptr().cast(), bytes.len(), &mut ptr)
                })?;
                if let Some(saved) = saved {
                    if ptr.is_null() {
                        return Err("fmi2DeSerializeFMUstate returned no state".into());
                    }
                    self.states[*slot] = (ptr, Some(saved));
                }
                Ok(r)
            }
            Op::ForeignState => {
                let mut junk = [0x5a5a_5a5a_5a5a_5a5au64; 16];
                self.simple("fmi2SetFMUstate (foreign pointer)", false, |_| unsafe {
                    abi::set_fmu_state::<M>(c, junk.as_mut_ptr().cast())
                })
            }
            Op::RealStatus(kind) => {
                if legal(Call::StatusQuery, s) && *kind <= 3 && *kind != LAST_SUCCESSFUL_TIME {
                    let mut v = f64::NAN;
                    return self.discarded("fmi2GetRealStatus", |_| unsafe {
                        abi::get_real_status::<M>(c, *kind, &mut v)
                    });
                }
                let ok = legal(Call::StatusQuery, s) && *kind == LAST_SUCCESSFUL_TIME;
                let mut v = f64::NAN;
                let r = self.simple("fmi2GetRealStatus", ok, |_| unsafe {
                    abi::get_real_status::<M>(c, *kind, &mut v)
                })?;
                if ok && v.to_bits() != self.r.time.to_bits() {
                    return Err(format!(
                        "fmi2LastSuccessfulTime = {v}, the reference says {}",
                        self.r.time
                    ));
                }
                Ok((r.0, if ok { vec![v.to_bits()] } else { vec![] }))
            }
            Op::BooleanStatus(kind) => {
                if legal(Call::StatusQuery, s) && *kind < TERMINATED {
                    let mut v = 7;
                    return self.discarded("fmi2GetBooleanStatus", |_| unsafe {
                        abi::get_boolean_status::<M>(c, *kind, &mut v)
                    });
                }
                let ok = legal(Call::StatusQuery, s) && *kind == TERMINATED;
                let mut v = 7;
                let r = self.simple("fmi2GetBooleanStatus", ok, |_| unsafe {
                    abi::get_boolean_status::<M>(c, *kind, &mut v)
                })?;
                if ok && v != 0 {
                    return Err(format!(
                        "fmi2Terminated = {v}: the slave never asks to stop"
                    ));
                }
                Ok(r)
            }
            Op::Unsupported(which) => {
                let (vr, order, dv) = ([0u32], [1i32], [0.5f64]);
                let mut out = [0.0f64];
                // the status getters (4..=6) discard in the states that allow them
                let which = which % 7;
                let call = |_: &mut Self| unsafe {
                    match which {
                        0 => abi::set_real_input_derivatives::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            dv.as_ptr(),
                        ),
                        1 => abi::get_real_output_derivatives::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        2 => abi::get_directional_derivative::<M>(
                            c,
                            vr.as_ptr(),
                            1,
                            vr.as_ptr(),
                            1,
                            dv.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        3 => abi::cancel_step::<M>(c),
                        4 => {
                            let mut st = 0;
                            abi::get_status::<M>(c, 0, &mut st)
                        }
                        5 => {
                            let mut i = 0;
                            abi::get_integer_status::<M>(c, 1, &mut i)
                        }
                        _ => {
                            let mut p: sys::fmi2String = std::ptr::null();
                            abi::get_string_status::<M>(c, 1, &mut p)
                        }
                    }
                };
                if which >= 4 && legal(Call::StatusQuery, s) {
                    self.discarded("a status getter", call)
                } else {
                    self.simple("an unsupported function", false, call)
                }
            }
        }
    }

    fn get(&mut self, vrs: &[u32], ty: &str) -> R<Obs> {
        let c = self.c;
        let types_ok = vrs
            .iter()
            .all(|&vr| Self::var(vr).is_some_and(|v| v.value.type_name() == ty));
        let ok = legal(Call::Get, self.r.s) && types_ok;
        let n = vrs.len();
        let what = format!("fmi2Get{ty}({vrs:?})");
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![-7i32; n];
        let mut strs: Vec<sys::fmi2String> = vec![std::ptr::null(); n];
        let before = if ty == "Real" && ok {
            Some(self.snapshot_bytes()?)
        } else {
            None
        };
        let (s, logs) = self.checked(&what, ok, |_| unsafe {
            match ty {
                "Real" => abi::get_real::<M>(c, vrs.as_ptr(), n, reals.as_mut_ptr()),
                "Integer" => abi::get_integer::<M>(c, vrs.as_ptr(), n, ints.as_mut_ptr()),
                "Boolean" => abi::get_boolean::<M>(c, vrs.as_ptr(), n, ints.as_mut_ptr()),
                _ => abi::get_string::<M>(c, vrs.as_ptr(), n, strs.as_mut_ptr()),
            }
        })?;
        if !ok {
            return Ok((s, vec![]));
        }
        // An output that overflows (extreme but finite inputs) is refused, not returned.
        if s == ERROR
            && logs.iter().any(|(_, m)| m.contains("is not finite"))
            && before.as_ref() == Some(&self.snapshot_bytes()?)
        {
            return Ok((s, vec![]));
        }
        if s != OK {
            return Err(format!(
                "{what} in state {:?}: expected fmi2OK, got {s}",
                self.r.s
            ));
        }
        let mut bits = Vec::new();
        for (i, &vr) in vrs.iter().enumerate() {
            let var = Self::var(vr).expect("checked");
            let shadow = self.r.vals.0[vr as usize];
            match ty {
                "Real" => {
                    let x = reals[i];
                    match shadow {
                        Some(Val::R(want)) if want.to_bits() != x.to_bits() => {
                            return Err(format!("{}: read {x}, was set to {want}", var.name));
                        }
                        None if !x.is_finite() => {
                            return Err(format!(
                                "{}: fmi2GetReal returned {x} with fmi2OK in state {:?}",
                                var.name, self.r.s
                            ));
                        }
                        _ => {}
                    }
                    bits.push(x.to_bits());
                }
                "Integer" => {
                    match shadow {
                        Some(Val::I(want)) if want != ints[i] => {
                            return Err(format!(
                                "{}: read {}, was set to {want}",
                                var.name, ints[i]
                            ));
                        }
                        None if ints[i] < 0 => {
                            return Err(format!("{}: a count of {}", var.name, ints[i]));
                        }
                        _ => {}
                    }
                    bits.push(ints[i] as u64);
                }
                "Boolean" => {
                    if let Some(Val::B(want)) = shadow
                        && ints[i] != i32::from(want)
                    {
                        return Err(format!("{}: read {}, was set to {want}", var.name, ints[i]));
                    }
                    bits.push(ints[i] as u64);
                }
                _ => unreachable!("no String variables"),
            }
        }
        Ok((s, bits))
    }

    fn set(&mut self, assignments: &[(u32, Pick)], ty: &str) -> R<Obs> {
        let c = self.c;
        let s = self.r.s;
        // resolve the values (deterministically: both instances get the same ones)
        let mut reals = Vec::new();
        let mut ints = Vec::new();
        let mut accepted = legal(Call::Set, s);
        let mut next = self.r.vals.clone();
        let mut retune = false;
        for &(vr, p) in assignments {
            let var = Self::var(vr);
            let start = var.and_then(|_| self.r.vals.0[vr as usize]);
            let val = match (ty, var, start) {
                ("Real", Some(v), Some(Val::R(x))) => Val::R(real_value(v, x, p)),
                ("Real", _, _) => Val::R(if p.sel % 2 == 0 { 1.0 } else { f64::NAN }),
                ("Integer", _, Some(Val::I(x))) => Val::I(int_value(x, p)),
                ("Integer", _, _) => Val::I(int_value(1, p)),
                (_, _, _) => Val::B(bool_value(p) != 0),
            };
            match val {
                Val::R(x) => reals.push(x),
                Val::I(x) => ints.push(x),
                Val::B(_) => ints.push(bool_value(p)),
            }
            let Some(v) = var else {
                accepted = false;
                continue;
            };
            if v.value.type_name() != ty || !settable_in(v, s) {
                accepted = false;
                continue;
            }
            if !in_declared_range(v, val) {
                accepted = false;
                continue;
            }
            if s == StepComplete && v.causality == Causality::Parameter {
                retune = true;
            }
            next.0[vr as usize] = Some(val);
        }
        let mut rejected_by_model = Vec::new();
        if accepted && retune {
            rejected_by_model = M::invalid_at_retune(&next);
            if !rejected_by_model.is_empty() {
                accepted = false;
            }
        }
        let vrs: Vec<u32> = assignments.iter().map(|a| a.0).collect();
        let n = vrs.len();
        let what = format!("fmi2Set{ty}({assignments:?})");
        take_logs(&self.name);
        let r = self.simple(&what, accepted, |_| unsafe {
            match ty {
                "Real" => abi::set_real::<M>(c, vrs.as_ptr(), n, reals.as_ptr()),
                "Integer" => abi::set_integer::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
                _ => abi::set_boolean::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
            }
        })?;
        if !rejected_by_model.is_empty() {
            // repeat the (refused, harmless) call to read its message
            unsafe {
                match ty {
                    "Real" => abi::set_real::<M>(c, vrs.as_ptr(), n, reals.as_ptr()),
                    _ => abi::set_integer::<M>(c, vrs.as_ptr(), n, ints.as_ptr()),
                };
            }
            let logs = take_logs(&self.name);
            if !logs
                .iter()
                .any(|(_, m)| rejected_by_model.iter().any(|p| m.contains(p)))
            {
                return Err(format!(
                    "retune refused without naming one of {rejected_by_model:?}: {logs:?}"
                ));
            }
        }
        if accepted {
            self.r.vals = next;
        }
        Ok(r)
    }

    fn do_step(&mut self, t: f64, h: f64) -> R<Obs> {
        let c = self.c;
        let now = self.r.time;
        let tol = 1e-9 * (1.0 + now.abs());
        let end = t + h;
        let args_ok = h.is_finite()
            && h > 0.0
            && t.is_finite()
            && (t - now).abs() <= tol
            && end > now
            && self
                .r
                .stop
                .is_none_or(|stop| end <= stop + 1e-9 * (1.0 + stop.abs()));
        let accept = legal(Call::DoStep, self.r.s) && args_ok;
        let what = format!("fmi2DoStep({t:e}, {h:e}) at time {now:e}");
        take_logs(&self.name);
        let (status, _) =
            self.checked(&what, accept, |_| unsafe { abi::do_step::<M>(c, t, h, 1) })?;
        if !accept {
            return Ok((status, vec![]));
        }
        match status {
            OK => {
                self.r.time = end;
                // the instance's time is exactly the end of the step
                let mut v = f64::NAN;
                let s = unsafe { abi::get_real_status::<M>(c, LAST_SUCCESSFUL_TIME, &mut v) };
                if s != OK || v.to_bits() != end.to_bits() {
                    return Err(format!(
                        "{what}: OK, but the time is then {v} ({s}), not {end}"
                    ));
                }
                Ok((OK, vec![]))
            }
            DISCARD if M::CAN_DISCARD => {
                let mut v = f64::NAN;
                let s = unsafe { abi::get_real_status::<M>(c, LAST_SUCCESSFUL_TIME, &mut v) };
                if s != OK || !(v >= now && v <= end) {
                    return Err(format!(
                        "{what}: discarded, lastSuccessfulTime {v} ({s}) outside [{now}, {end}]"
                    ));
                }
                self.r.s = StepFailed;
                self.r.time = v;
                Ok((DISCARD, vec![v.to_bits()]))
            }
            ERROR if M::CAN_FAIL => {
                self.r.s = Error;
                Ok((ERROR, vec![]))
            }
            other => Err(format!("{what}: unexpected status {other}")),
        }
    }
}

impl<M: Spec> Drop for Harness<M> {
    fn drop(&mut self) {
        unsafe {
            for (ptr, _) in &mut self.states {
                abi::free_fmu_state::<M>(self.c, ptr);
            }
            abi::free_instance::<M>(self.c);
        }
        take_logs(&self.name);
    }
}

/// Runs `ops` on two instances, interleaved, each against its reference; every
/// observation must agree bit for bit.
pub(super) fn run<M: Spec>(ops: &[Op]) -> Result<(), TestCaseError> {
    let mut a = Harness::<M>::new("a");
    let mut b = Harness::<M>::new("b");
    for (i, op) in ops.iter().enumerate() {
        let oa = a
            .apply(op)
            .map_err(|e| TestCaseError::fail(format!("op {i} {op:?}: {e}")))?;
        let ob = b
            .apply(op)
            .map_err(|e| TestCaseError::fail(format!("op {i} {op:?} (2nd instance): {e}")))?;
        prop_assert_eq!(&oa, &ob, "op {} {:?}: the two instances disagree", i, op);
    }
    Ok(())
}
