"""Misuse of the FMI API of the Robot2R FMU: the table of refused calls.

Each case performs ONE refused call: a parameter out of its declared range (at set
time, all or nothing), a non-finite torque, setting an output, unknown value references,
wrong types, bad doStep arguments (zero, negative, non-finite steps, a wrong time, the
wrong state, past the stop time), a status before stepping, an unknown log category,
garbage, truncated, corrupted and foreign FMU states, unsupported functions. Each gives
fmi2Error with one message carrying the instance name and naming what is wrong; nothing
set is kept; the same instance carries on and a fresh one works. Each case runs in a
forked child (fmus_common.run_isolated), so that a crash fails that case only.

The refused values of valid types and ranges (physics at fmi2ExitInitializationMode,
non-finite and fixed parameters): test_robot2r_parameters.py.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import pytest

import fmus_common as base
from robot2r_common import (
    INIT_TAU,
    LOG,
    MISUSE_PARAMS,
    Mark,
    RobotModel,
    _prepare_models,
    _reference_values,
    _values,
    carries_on,
    check_refused,
    fresh_instance_works,
    new_robot,
    run_isolated,
    set_torques,
)

from fmpy.fmi1 import FMICallException  # after the FMU check: the import above
from fmpy.fmi2 import fmi2DoStepStatus


# ==================================================================== 4. misuse table
def _case(init=True, carries=True, keeps=False, names=(), resume=None):
    """A misuse case: (inst, m) -> None performs ONE refused call on `inst`.

    init: the instance is initialized (MISUSE_PARAMS, INIT_TAU at t = 0) before the call,
      else only instantiated (MISUSE_PARAMS set); carries: the refused call changes
      nothing and the same instance goes on (after resuming its initialization);
    keeps: the call tried to set values: parameters, inputs (and outputs) unchanged;
    names: regular expressions the error message must match (what it names).
    """
    def deco(fn):
        fn.init, fn.carries, fn.keeps, fn.names = init, carries, keeps, names
        fn.resume = resume if resume is not None else (None if init else "init")
        return fn
    return deco


def _blob(inst_params=None, steps=3):
    inst = new_robot(params=inst_params or MISUSE_PARAMS, inputs=INIT_TAU)
    for _ in range(steps):
        inst.step(0.01)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    inst.free()
    return blob


def _unknown_vr(m):
    return max(v.valueReference for v in m.md.modelVariables) + 1000


@_case(init=False, keeps=True, names=(r'"eps2"', r"range"))
def set_eps2_above_one(inst, m):
    inst.fmu.setReal([m.vr("eps2")], [1.5])


@_case(init=False, keeps=True, names=(r'"eps1"', r"range"))
def set_eps1_negative(inst, m):
    inst.fmu.setReal([m.vr("eps1")], [-0.1])


@_case(init=False, keeps=True, names=(r'"h1"', r"range"))
def set_h1_negative(inst, m):
    inst.fmu.setReal([m.vr("h1")], [-0.1])


@_case(init=False, keeps=True, names=(r'"model1"', r"range"))
def set_model1_seven(inst, m):
    inst.fmu.setInteger([m.vr("model1")], [7])


@_case(init=False, keeps=True, names=(r'"model2"', r"range"))
def set_model2_negative(inst, m):
    inst.fmu.setInteger([m.vr("model2")], [-1])


@_case(init=False, keeps=True, names=(r'"Kc1"', r"range"))
def set_kc1_negative(inst, m):
    inst.fmu.setReal([m.vr("Kc1")], [-5.0])


@_case(init=False, keeps=True, names=(r'"Kc2"', r"range"))
def set_kc2_negative(inst, m):
    inst.fmu.setReal([m.vr("Kc2")], [-1e-9])


@_case(init=False, keeps=True, names=(r'"m2"', r"range"))
def set_m2_negative(inst, m):
    inst.fmu.setReal([m.vr("m2")], [-6.25])


@_case(init=False, keeps=True, names=(r'"rtol"', r"range"))
def set_rtol_above_max(inst, m):
    inst.fmu.setReal([m.vr("rtol")], [0.5])


@_case(init=False, keeps=True, names=(r'"max_steps"', r"range"))
def set_max_steps_zero(inst, m):
    inst.fmu.setInteger([m.vr("max_steps")], [0])


@_case(init=False, keeps=True, names=(r'"eps1"',))
def set_valid_and_out_of_range_together(inst, m):
    inst.fmu.setReal([m.vr("h1"), m.vr("eps1")], [0.05, 2.0])  # all or nothing: h1 kept


@_case(keeps=True, names=(r'"tau1"', r"finite"))
def set_tau1_nan(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("nan")])


@_case(keeps=True, names=(r'"tau2"', r"finite"))
def set_tau2_inf(inst, m):
    inst.fmu.setReal([m.vr("tau2")], [float("inf")])


@_case(keeps=True, names=(r'"tau1"', r"finite"))
def set_tau1_minus_inf(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("-inf")])


@_case(keeps=True, names=(r'"tau2"', r"finite"))
def set_torques_valid_then_nan(inst, m):
    inst.fmu.setReal([m.vr("tau1"), m.vr("tau2")], [3.0, float("nan")])


@_case(init=False, keeps=True, names=(r'"tau1"', r"finite"), resume="init")
def set_tau1_nan_before_init(inst, m):
    inst.fmu.setReal([m.vr("tau1")], [float("nan")])


@_case(keeps=True, names=(r'"q1"', r"output"))
def set_output_q1(inst, m):
    inst.fmu.setReal([m.vr("q1")], [1.0])


@_case(keeps=True, names=(r'"impacts1"', r"output"))
def set_output_impacts1(inst, m):
    inst.fmu.setInteger([m.vr("impacts1")], [3])


@_case(names=(r"unknown value reference",))
def get_real_unknown_vr(inst, m):
    inst.fmu.getReal([_unknown_vr(m)])


@_case(keeps=True, names=(r"unknown value reference",))
def set_real_unknown_vr(inst, m):
    inst.fmu.setReal([_unknown_vr(m)], [1.0])


@_case(names=(r"unknown value reference",))
def get_integer_unknown_vr(inst, m):
    inst.fmu.getInteger([_unknown_vr(m)])


@_case(names=(r"unknown value reference",))
def get_real_known_and_unknown_vr(inst, m):
    inst.fmu.getReal([m.vr("q1"), _unknown_vr(m)])


@_case(keeps=True, names=(r"unknown value reference",))
def set_torque_and_unknown_vr(inst, m):
    inst.fmu.setReal([m.vr("tau1"), _unknown_vr(m)], [2.0, 1.0])


@_case(names=(r'"q1"', r"Real", r"Integer"))
def get_integer_of_q1(inst, m):
    inst.fmu.getInteger([m.vr("q1")])


@_case(names=(r'"impacts1"', r"Integer", r"Real"))
def get_real_of_impacts1(inst, m):
    inst.fmu.getReal([m.vr("impacts1")])


@_case(names=(r'"q2"', r"Boolean"))
def get_boolean_of_q2(inst, m):
    inst.fmu.getBoolean([m.vr("q2")])


@_case(names=(r'"decoupled"', r"Boolean"))
def get_real_of_decoupled(inst, m):
    inst.fmu.getReal([m.vr("decoupled")])


@_case(init=False, keeps=True, names=(r'"model1"', r"Integer"))
def set_real_of_model1(inst, m):
    inst.fmu.setReal([m.vr("model1")], [2.0])


@_case(init=False, keeps=True, names=(r'"decoupled"', r"Boolean"))
def set_integer_of_decoupled(inst, m):
    inst.fmu.setInteger([m.vr("decoupled")], [0])


@_case(keeps=True, names=(r'"tau1"', r"Boolean"))
def set_boolean_of_tau1(inst, m):
    inst.fmu.setBoolean([m.vr("tau1")], [True])


@_case(names=(r"communicationStepSize",))
def dostep_zero_step(inst, m):
    inst.fmu.doStep(0.0, 0.0)


@_case(names=(r"communicationStepSize",))
def dostep_negative_step(inst, m):
    inst.fmu.doStep(0.0, -0.01)


@_case(names=(r"communicationStepSize",))
def dostep_nan_step(inst, m):
    inst.fmu.doStep(0.0, float("nan"))


@_case(names=(r"communicationStepSize",))
def dostep_inf_step(inst, m):
    inst.fmu.doStep(0.0, float("inf"))


@_case(names=(r"currentCommunicationPoint",))
def dostep_time_ahead(inst, m):
    inst.fmu.doStep(0.5, 0.01)


@_case(names=(r"currentCommunicationPoint",))
def dostep_time_behind(inst, m):
    inst.step(0.01)
    inst.step(0.01)
    Mark.at = len(LOG)
    inst.fmu.doStep(0.01, 0.01)


@_case(init=False, names=(r"fmi2DoStep", r"Instantiated"))
def dostep_in_instantiated_state(inst, m):
    inst.fmu.doStep(0.0, 0.01)


def _resume_exit(inst):
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    inst.fmu.exitInitializationMode()


@_case(init=False, names=(r"fmi2DoStep", r"Initialization"), resume=_resume_exit)
def dostep_in_initialization_mode(inst, m):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(carries=False, names=(r"fmi2DoStep", r"Terminated"))
def dostep_after_terminate(inst, m):
    inst.fmu.terminate()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.01)


@_case(init=False, names=(r"fmi2GetRealStatus", r"not allowed"))
def get_real_status_before_stepping(inst, m):
    inst.fmu.getRealStatus(fmi2DoStepStatus)


@_case(names=(r"logNoSuchCategory",))
def debug_logging_unknown_category(inst, m):
    inst.fmu.setDebugLogging(True, ["logNoSuchCategory"])


@_case(names=(r"magic|not a .*state",))
def deserialize_garbage(inst, m):
    inst.fmu.deSerializeFMUstate(b"this is not an FMU state \x00\xff\x13\x37" * 4)


@_case(names=(r"truncated|magic",))
def deserialize_empty(inst, m):
    inst.fmu.deSerializeFMUstate(b"")


@_case(names=(r"truncated|length|bytes",))
def deserialize_truncated(inst, m):
    blob = _blob()
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob[:-1])


@_case(names=(r"checksum|corrupt",))
def deserialize_flipped_byte(inst, m):
    blob = bytearray(_blob())
    blob[len(blob) - 40] ^= 0x5A  # in the payload
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(bytes(blob))


@_case(names=(r"VSC",))
def deserialize_vsc_blob(inst, m):
    blob = base._blob("VSC")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


@_case(names=(r"PID",))
def deserialize_pid_blob(inst, m):
    blob = base._blob("PID")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(blob)


def _fnv1a64(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def _reseal(blob: bytearray) -> bytes:
    """Recompute the trailing FNV-1a checksum (state.rs's documented layout), so that
    only the field changed on purpose is wrong."""
    body = bytes(blob[:-8])
    return body + _fnv1a64(body).to_bytes(8, "little")


def _guid_offset(blob: bytes) -> int:
    n = int.from_bytes(blob[12:14], "little")
    return 14 + n + 2


@_case(names=(r"GUID|another version",))
def deserialize_other_guid(inst, m):
    blob = bytearray(_blob())
    assert blob[:8] == b"JDFSTATE", "state layout changed: update this test"
    off = _guid_offset(blob)
    assert blob[off:off + 1] == b"{"
    blob[off + 1] = ord("0") if blob[off + 1] != ord("0") else ord("1")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(_reseal(blob))


@_case(names=(r"version",))
def deserialize_other_format_version(inst, m):
    blob = bytearray(_blob())
    blob[8:12] = (99).to_bytes(4, "little")
    Mark.at = len(LOG)
    inst.fmu.deSerializeFMUstate(_reseal(blob))


def _no_resume(inst):
    pass


@_case(init=False, names=(r"stopTime",), resume=_no_resume)
def dostep_past_stop_time(inst, m):
    inst.fmu.setupExperiment(startTime=0.0, stopTime=0.05)
    inst.fmu.enterInitializationMode()
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    inst.fmu.exitInitializationMode()
    Mark.at = len(LOG)
    inst.fmu.doStep(0.0, 0.1)


@_case(names=(r"not a state of this FMU",))
def set_state_of_a_vsc_instance(inst, m):
    vsc = base.new_instance("VSC", inputs=base.INIT_INPUTS["VSC"])
    state = vsc.fmu.getFMUstate()
    Mark.at = len(LOG)
    inst.fmu.setFMUstate(state)


@_case(names=(r"not a state of this FMU",))
def set_state_null(inst, m):
    inst.fmu.fmi2SetFMUstate(inst.fmu.component, None)


@_case(names=(r"fmi2SetRealInputDerivatives",))
def set_real_input_derivatives(inst, m):
    inst.fmu.setRealInputDerivatives([m.vr("tau1")], [1], [0.5])


@_case(names=(r"fmi2GetRealOutputDerivatives",))
def get_real_output_derivatives(inst, m):
    inst.fmu.getRealOutputDerivatives([m.vr("ddq1")], [1])


@_case(names=(r"fmi2GetDirectionalDerivative",))
def get_directional_derivative(inst, m):
    # d ddq1 / d tau1 is provided (tests/test_fmus_me.py, crates/jointdf-fmus/tests); with
    # respect to an unknown value reference it is an error
    inst.fmu.getDirectionalDerivative([m.vr("ddq1")], [9999], [1.0])


@_case(names=(r"fmi2CancelStep",))
def cancel_step(inst, m):
    inst.fmu.cancelStep()


MISUSE_CASES = [
    set_eps2_above_one, set_eps1_negative, set_h1_negative, set_model1_seven,
    set_model2_negative, set_kc1_negative, set_kc2_negative, set_m2_negative,
    set_rtol_above_max, set_max_steps_zero, set_valid_and_out_of_range_together,
    set_tau1_nan, set_tau2_inf, set_tau1_minus_inf, set_torques_valid_then_nan,
    set_tau1_nan_before_init, set_output_q1, set_output_impacts1,
    get_real_unknown_vr, set_real_unknown_vr, get_integer_unknown_vr,
    get_real_known_and_unknown_vr, set_torque_and_unknown_vr,
    get_integer_of_q1, get_real_of_impacts1, get_boolean_of_q2, get_real_of_decoupled,
    set_real_of_model1, set_integer_of_decoupled, set_boolean_of_tau1,
    dostep_zero_step, dostep_negative_step, dostep_nan_step, dostep_inf_step,
    dostep_time_ahead, dostep_time_behind, dostep_in_instantiated_state,
    dostep_in_initialization_mode, dostep_after_terminate,
    get_real_status_before_stepping, debug_logging_unknown_category,
    deserialize_garbage, deserialize_empty, deserialize_truncated, deserialize_flipped_byte,
    deserialize_vsc_blob, deserialize_pid_blob, deserialize_other_guid,
    deserialize_other_format_version, dostep_past_stop_time,
    set_state_of_a_vsc_instance, set_state_null,
    set_real_input_derivatives, get_real_output_derivatives, get_directional_derivative,
    cancel_step,
]


def _misuse_child(case):
    m = RobotModel.the()
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU if case.init else None, init=case.init)
    old = _values(inst) if case.init else _reference_values()
    Mark.at = len(LOG)
    status, exception = None, None
    try:
        case(inst, m)
    except FMICallException as exc:
        status, exception = exc.status, str(exc)
    except Exception as exc:
        exception = f"{type(exc).__name__}: {exc}"
    out = {"status": status, "exception": exception, "messages": LOG[Mark.at:],
           "instance": inst.name, "old": old, "after": _values(inst) if case.init else None}
    if case.carries:
        try:
            if case.resume == "init":
                inst.initialize(INIT_TAU)
            elif callable(case.resume):
                case.resume(inst)
            if not case.init:
                out["after"] = _values(inst)
            out["carry_on"] = carries_on(inst)
        except Exception as exc:
            out["carry_on"] = f"{type(exc).__name__}: {exc}"
    inst.free()
    out["fresh"] = fresh_instance_works()
    return out


@pytest.mark.parametrize("case", MISUSE_CASES, ids=[c.__name__ for c in MISUSE_CASES])
def test_misuse_returns_error_and_logs(case):
    _prepare_models()
    out = run_isolated(_misuse_child, case)
    check_refused(out, case.names)
    got, want = out["fresh"]
    base.assert_close(got, want, "q of a fresh instance after the error", rtol=1e-12, atol=1e-15)
    if case.keeps:
        assert out["after"] is not None, f"values could not be read back: {out.get('carry_on')}"
        unreadable = {k: v for k, v in {**out["old"], **out["after"]}.items() if isinstance(v, str)}
        assert not unreadable, f"values could not be read: {unreadable}"
        changed = {k: (out["old"][k], out["after"][k]) for k in out["old"]
                   if out["after"][k] != out["old"][k]}
        assert not changed, f"the refused call changed values (before, after): {changed}"
    if case.carries:
        carry = out["carry_on"]
        assert not isinstance(carry, str), f"the same instance cannot go on after the error: {carry}"
        base.assert_close(carry[0], carry[1], "q of the same instance after the error "
                          "(closed form tau t^2 / 2J)", rtol=1e-12, atol=1e-15)
