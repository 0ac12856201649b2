"""Misuse of the FMI API of the VSC and PID FMUs: the table of refused calls.

Every case (a wrong state, an unknown value reference, a wrong type, a bad doStep
argument, a non-finite or out-of-range value, a fixed parameter after initialization,
garbage or foreign FMU states, unsupported functions) returns fmi2Error and logs a
message through the logger callback, without killing the process: each case runs in a
forked child (fmus_common.run_isolated), so that a crash is reported as that case's
failure; a fresh instance works afterwards. For docs/fmus.md's "changes nothing (the
instance carries on)" cases also: exactly one message, the values unchanged, and the
same instance goes on.

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import pytest

from fmus_common import (
    FMU_NAMES,
    GAIN,
    INIT_INPUTS,
    LOG,
    PID_PARAMS,
    STATUS_NAMES,
    Instance,
    Model,
    _blob,
    assert_close,
    expected_tau_now,
    new_instance,
    run_isolated,
)

from fmpy.fmi1 import FMICallException  # after the FMU check: the import above
from fmpy.fmi2 import fmi2DoStepStatus, fmi2Error


# ==================================================================== 4. misuse table
MISUSE_PARAMS_OF = {"VSC": {}, "PID": PID_PARAMS}  # parameters of the misused instances


def fresh_instance_works(name):
    """A new instance, created after the error in the same process, computes tau."""
    params = dict(K=4.0) if name == "VSC" else PID_PARAMS
    inst = new_instance(name, params=params, inputs=INIT_INPUTS[name])
    got = [inst.get("tau")]
    inst.step(0.01)
    got.append(inst.get("tau"))
    e = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    want = [expected_tau_now(name, params, INIT_INPUTS[name]),
            expected_tau_now(name, params, INIT_INPUTS[name], integral=e * 0.01)]
    inst.free()
    return got, want


def same_instance_carries_on(inst: Instance, name, resume):
    """After the refused call, the same instance goes on: it completes its initialization
    if it had not, then computes tau at its time and after one more step."""
    if resume == "init":
        inst.initialize(INIT_INPUTS[name])
    elif resume == "exit":
        inst.set(**INIT_INPUTS[name])
        inst.fmu.exitInitializationMode()
    params = MISUSE_PARAMS_OF[name]
    e = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    values = _values(inst, name, True)
    got = [inst.get("tau")]
    inst.step(0.01)
    got.append(inst.get("tau"))
    want = [expected_tau_now(name, params, INIT_INPUTS[name], integral=e * (inst.t - 0.01)),
            expected_tau_now(name, params, INIT_INPUTS[name], integral=e * inst.t)]
    return got, want, values


def reference_values(name):
    """What _values() reads from an untouched instance initialized like the misused ones."""
    inst = new_instance(name, params=MISUSE_PARAMS_OF[name], inputs=INIT_INPUTS[name])
    values = _values(inst, name, True)
    inst.free()
    return values


def _unknown_vr(m: Model) -> int:
    return max(v.valueReference for v in m.md.modelVariables) + 1000


def _vr_only_of(m: Model, name: str, not_type: str):
    """The value reference of `name`, provided no variable of type `not_type` shares it
    (FMI 2.0 lets value references of different types coincide)."""
    vr = m.vr(name)
    return None if vr in m.vrs_of_type(not_type) else vr


def _case(fmus, init=True, carries_on=False, keeps_values=False, resume=None):
    """Metadata of a misuse case.

    init: the instance is initialized (at t = 0, INIT_INPUTS) before the call, else only
      instantiated; carries_on: docs/fmus.md promises the refused call "changes nothing (the
      instance carries on)" and logs one message: checked on the same instance, resuming
      its initialization as `resume` says ("init": all of it, "exit": exit only);
    keeps_values: the call tried to set a value: inputs and parameters are unchanged.
    """
    def deco(fn):
        fn.fmus, fn.init, fn.carries_on, fn.keeps_values = fmus, init, carries_on, keeps_values
        fn.resume = resume if resume is not None else (None if init else "init")
        return fn
    return deco


class SkipCase(Exception):
    pass


LOG_MARK = [0]  # index in LOG from which the misuse call's messages are counted
BOTH = ("VSC", "PID")

# Each case: (inst, m) -> None; performs ONE misuse call on `inst` (auxiliary calls
# before it move LOG_MARK past their own messages).


@_case(BOTH, init=False, carries_on=True)
def dostep_in_instantiated_state(inst, m):
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True)
def dostep_after_setup_experiment(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True, resume="exit")
def dostep_in_initialization_mode(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, init=False, carries_on=True)
def exit_initialization_without_enter(inst, m):
    inst.fmu.exitInitializationMode()


@_case(BOTH)
def dostep_after_terminate(inst, m):
    inst.fmu.terminate()
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, carries_on=True)
def get_real_unknown_vr(inst, m):
    inst.fmu.getReal([_unknown_vr(m)])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_real_unknown_vr(inst, m):
    inst.fmu.setReal([_unknown_vr(m)], [1.0])


@_case(BOTH, carries_on=True)
def get_real_known_and_unknown_vr(inst, m):
    inst.fmu.getReal([m.vr("tau"), _unknown_vr(m)])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_real_valid_and_unknown_vr(inst, m):
    inst.fmu.setReal([m.vr("q_ref"), _unknown_vr(m)], [0.7, 1.0])


@_case(("VSC",), carries_on=True, keeps_values=True)
def set_fixed_order_after_init(inst, m):
    inst.fmu.setInteger([m.vr("order")], [2])


@_case(("VSC",), init=False, carries_on=True, keeps_values=True)
def set_order_outside_declared_range(inst, m):
    inst.fmu.setInteger([m.vr("order")], [3])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_tau_max_below_declared_min(inst, m):
    inst.fmu.setReal([m.vr("tau_max")], [-1.0])


@_case(BOTH, carries_on=True)
def dostep_zero_step(inst, m):
    inst.fmu.doStep(0.0, 0.0)


@_case(BOTH, carries_on=True)
def dostep_negative_step(inst, m):
    inst.fmu.doStep(0.0, -0.01)


@_case(BOTH, carries_on=True)
def dostep_nan_step(inst, m):
    inst.fmu.doStep(0.0, float("nan"))


@_case(BOTH, carries_on=True)
def dostep_time_ahead(inst, m):
    inst.fmu.doStep(0.5, 0.01)


@_case(BOTH, carries_on=True)
def dostep_time_behind(inst, m):
    inst.step(0.01)
    inst.step(0.01)
    LOG_MARK[0] = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_nan(inst, m):
    inst.fmu.setReal([m.vr("q_ref")], [float("nan")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_inf(inst, m):
    inst.fmu.setReal([m.vr("q_ref")], [float("inf")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_input_minus_inf(inst, m):
    inst.fmu.setReal([m.vr("q")], [float("-inf")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_inputs_valid_then_nan(inst, m):
    inst.fmu.setReal([m.vr("q_ref"), m.vr("dq_ref")], [0.7, float("nan")])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_parameter_nan(inst, m):
    inst.fmu.setReal([m.vr(GAIN[m.name])], [float("nan")])


@_case(BOTH, init=False, carries_on=True, keeps_values=True)
def set_parameter_inf_before_init(inst, m):
    inst.fmu.setReal([m.vr(GAIN[m.name])], [float("inf")])


@_case(BOTH)
def deserialize_garbage(inst, m):
    inst.fmu.deSerializeFMUstate(b"this is not an FMU state \x00\xff\x13\x37" * 4)


@_case(BOTH)
def deserialize_empty(inst, m):
    inst.fmu.deSerializeFMUstate(b"")


@_case(BOTH)
def deserialize_truncated_half(inst, m):
    blob = _blob(m.name)
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[: len(blob) // 2])


@_case(BOTH)
def deserialize_truncated_last_byte(inst, m):
    blob = _blob(m.name)
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[:-1])


@_case(BOTH)
def deserialize_flipped_byte(inst, m):
    blob = bytearray(_blob(m.name))
    blob[len(blob) // 2] ^= 0x5A
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(bytes(blob))


@_case(BOTH)
def deserialize_other_models_blob(inst, m):
    blob = _blob("PID" if m.name == "VSC" else "VSC")
    LOG_MARK[0] = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


@_case(BOTH, carries_on=True)
def get_integer_of_real(inst, m):
    vr = _vr_only_of(m, "tau", "Integer")
    if vr is None:
        raise SkipCase("tau's value reference is also an Integer's")
    inst.fmu.getInteger([vr])


@_case(BOTH, carries_on=True, keeps_values=True)
def set_integer_of_real(inst, m):
    vr = _vr_only_of(m, "tau_max", "Integer")
    if vr is None:
        raise SkipCase("tau_max's value reference is also an Integer's")
    inst.fmu.setInteger([vr], [3])


@_case(BOTH, carries_on=True)
def get_boolean_of_real(inst, m):
    vr = _vr_only_of(m, "tau", "Boolean")
    if vr is None:
        raise SkipCase("tau's value reference is also a Boolean's")
    inst.fmu.getBoolean([vr])


@_case(("VSC",), carries_on=True)
def get_real_of_integer(inst, m):
    vr = _vr_only_of(m, "order", "Real")
    if vr is None:
        raise SkipCase("order's value reference is also a Real's")
    inst.fmu.getReal([vr])


@_case(("VSC",), init=False, carries_on=True, keeps_values=True)
def set_real_of_integer(inst, m):
    vr = _vr_only_of(m, "order", "Real")
    if vr is None:
        raise SkipCase("order's value reference is also a Real's")
    inst.fmu.setReal([vr], [2.0])


@_case(BOTH)
def set_real_input_derivatives(inst, m):
    inst.fmu.setRealInputDerivatives([m.vr("q_ref")], [1], [0.5])


@_case(BOTH)
def get_real_output_derivatives(inst, m):
    inst.fmu.getRealOutputDerivatives([m.vr("tau")], [1])


@_case(BOTH)
def cancel_step(inst, m):
    inst.fmu.cancelStep()


@_case(BOTH, init=False)
def get_status_before_stepping(inst, m):
    inst.fmu.getStatus(fmi2DoStepStatus)


MISUSE_CASES = [
    dostep_in_instantiated_state, dostep_after_setup_experiment, dostep_in_initialization_mode,
    exit_initialization_without_enter, dostep_after_terminate,
    get_real_unknown_vr, set_real_unknown_vr, get_real_known_and_unknown_vr,
    set_real_valid_and_unknown_vr,
    set_fixed_order_after_init, set_order_outside_declared_range, set_tau_max_below_declared_min,
    dostep_zero_step, dostep_negative_step, dostep_nan_step,
    dostep_time_ahead, dostep_time_behind,
    set_input_nan, set_input_inf, set_input_minus_inf, set_inputs_valid_then_nan,
    set_parameter_nan, set_parameter_inf_before_init,
    deserialize_garbage, deserialize_empty, deserialize_truncated_half,
    deserialize_truncated_last_byte, deserialize_flipped_byte, deserialize_other_models_blob,
    get_integer_of_real, set_integer_of_real, get_boolean_of_real,
    get_real_of_integer, set_real_of_integer,
    set_real_input_derivatives, get_real_output_derivatives, cancel_step,
    get_status_before_stepping,
]
MISUSE_PARAMS = [pytest.param(name, case, id=f"{name}-{case.__name__}")
                 for case in MISUSE_CASES for name in FMU_NAMES if name in case.fmus]


def _values(inst: Instance, name, with_outputs):
    """Inputs, parameters (and tau once initialized) as read back; errors as text."""
    keys = ["q_ref", "dq_ref", "q", GAIN[name], "tau_max"] + (["order"] if name == "VSC" else [])
    keys += ["tau"] if with_outputs else []
    out = {}
    for key in keys:
        try:
            out[key] = inst.get(key)
        except Exception as exc:
            out[key] = f"{type(exc).__name__}: {exc}"
    return out


def _misuse_child(name, case):
    m = Model.get(name)
    inst = new_instance(name, params=MISUSE_PARAMS_OF[name],
                        inputs=INIT_INPUTS[name] if case.init else None, init=case.init)
    # Values are compared before and after the call when the instance is initialized
    # (fmi2GetXXX is allowed in the error state, for debugging: FMI 2.0 table 2.1); an
    # instance that is only instantiated is compared once its initialization is resumed
    # (these FMUs refuse fmi2GetReal in the Instantiated state).
    old = _values(inst, name, True) if case.init else reference_values(name)
    LOG_MARK[0] = len(LOG)
    outcome = {"status": None, "exception": None, "skip": None}
    try:
        case(inst, m)
    except FMICallException as exc:
        outcome["status"] = exc.status
        outcome["exception"] = str(exc)
    except SkipCase as exc:
        outcome["skip"] = str(exc)
        return outcome
    except Exception as exc:  # not an FMI status: e.g. fmpy could not even make the call
        outcome["exception"] = f"{type(exc).__name__}: {exc}"
    outcome["messages"] = LOG[LOG_MARK[0]:]
    outcome["instance"] = inst.name
    outcome["old"], outcome["after"] = old, _values(inst, name, True) if case.init else None
    if case.carries_on:
        try:
            outcome["carry_on"] = same_instance_carries_on(inst, name, case.resume)
            if not case.init:
                outcome["after"] = outcome["carry_on"][2]
        except Exception as exc:
            outcome["carry_on"] = f"{type(exc).__name__}: {exc}"
    try:
        inst.free()
    except Exception as exc:
        outcome["free"] = f"{type(exc).__name__}: {exc}"
    outcome["fresh"] = fresh_instance_works(name)
    return outcome


@pytest.mark.parametrize("name,case", MISUSE_PARAMS)
def test_misuse_returns_error_and_logs(name, case):
    """The contract: fmi2Error, a message through the logger callback (debug logging is
    off), the process survives, a fresh instance works. For docs/fmus.md's "changes
    nothing" cases also: exactly one message, values unchanged, the same instance goes on."""
    for model_name in FMU_NAMES:  # extracted in the parent, which cleans them up at exit
        Model.get(model_name)
    out = run_isolated(_misuse_child, name, case)
    if out["skip"]:
        pytest.skip(out["skip"])
    msgs = out["messages"]
    shown = "\n".join(f"  [{STATUS_NAMES[s] if 0 <= s < 6 else s}] {inst!r} {cat!r}: {msg}"
                      for inst, s, cat, msg in msgs) or "  (none)"
    status = out["status"]
    assert status == fmi2Error, (
        f"expected fmi2Error (3), got "
        f"{'OK (no exception)' if status is None and not out['exception'] else status} "
        f"[{out['exception']}]; log messages:\n{shown}")
    errors = [m for m in msgs if m[1] >= fmi2Error and m[3].strip()]
    assert errors, f"fmi2Error returned but no error message was logged; log messages:\n{shown}"
    assert any(m[0] == out["instance"] for m in errors), (
        f"the error message does not carry the instance name {out['instance']!r}:\n{shown}")
    got, want = out["fresh"]
    assert_close(got, want, "tau of a fresh instance after the error")
    if case.keeps_values:
        assert out["after"] is not None, f"values could not be read back: {out['carry_on']}"
        unreadable = {k: v for k, v in out["old"].items() if isinstance(v, str)}
        assert not unreadable, f"values could not be read: {unreadable}"
        changed = {k: (out["old"][k], out["after"][k]) for k in out["old"]
                   if out["after"][k] != out["old"][k]}
        assert not changed, f"the refused call changed values (before, after): {changed}"
    if case.carries_on:
        assert len(errors) == 1, f"docs/fmus.md: one message per refused call; got\n{shown}"
        carry = out["carry_on"]
        assert not isinstance(carry, str), f"the same instance cannot go on after the error: {carry}"
        assert_close(carry[0], carry[1], "tau of the same instance after the error (docs/fmus.md: "
                     "the instance carries on)")
