"""Refused parameter values of the Robot2R FMU that pass the type and declared range.

- impossible parameters (zero masses, lengths and inertias, Fs < Kc, zero stiffness,
  solver settings): refused at fmi2ExitInitializationMode with one message naming the
  parameter; nothing set is lost; fixed, the same instance goes on;
- NaN, inf and -inf for every Real parameter: refused at set time, in the instantiated
  state and in initialization mode;
- every parameter is fixed: refused after initialization (valid value, one message),
  allowed in initialization mode and then used.

Each refused case runs in a forked child (fmus_common.run_isolated), as in
test_robot2r_misuse.py.

Helpers: robot2r_common.py and fmus_common.py (a missing FMU skips this module).
"""

from __future__ import annotations

import re

import pytest

import fmus_common as base
from robot2r_common import (
    DEFAULTS,
    INIT_TAU,
    LOG,
    MISUSE_PARAMS,
    PARAMETERS,
    REAL_PARAMETERS,
    Mark,
    _prepare_models,
    _values,
    carries_on,
    check_refused,
    fresh_instance_works,
    new_robot,
    run_isolated,
    set_torques,
)

from fmpy.fmi1 import FMICallException  # after the FMU check: the import above
from fmpy.fmi2 import fmi2Error


# Parameters whose value passes the declared range but not the physics: refused at
# fmi2ExitInitializationMode, with a message naming the parameter. (name, bad values,
# names the message may use)
EXIT_CASES = [
    ("m1", dict(m1=0.0), ("m1",)),
    ("m2", dict(m2=0.0), ("m2",)),
    ("r1", dict(r1=0.0), ("r1",)),
    ("r2", dict(r2=0.0), ("r2",)),
    ("J1m", dict(J1m=0.0), ("J1m",)),
    ("J2m-and-J2g", dict(J2m=0.0, J2g=0.0), ("J2m", "J2g")),
    ("J1g", dict(J1g=0.0), ("J1g",)),
    ("Fs1-below-Kc1", dict(Fs1=2.0), ("Fs1",)),
    ("Fs2-below-Kc2", dict(Kc2=6.0), ("Fs2", "Kc2")),
    ("Km1", dict(Km1=0.0), ("Km1",)),
    ("Km2", dict(Km2=0.0), ("Km2",)),
    ("rtol-zero", dict(rtol=0.0), ("rtol",)),
    ("rtol-0.1", dict(rtol=0.1), ("rtol",)),
    ("atol", dict(atol=0.0), ("atol",)),
    ("h_max", dict(h_max=0.0), ("h_max",)),
]


def _exit_child(bad):
    inst = new_robot(params={**MISUSE_PARAMS, **bad}, init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    set_torques(inst, INIT_TAU["tau1"], INIT_TAU["tau2"])
    Mark.at = len(LOG)
    status, exception = None, None
    try:
        inst.fmu.exitInitializationMode()
    except FMICallException as exc:
        status, exception = exc.status, str(exc)
    out = {"status": status, "exception": exception, "messages": LOG[Mark.at:],
           "instance": inst.name}
    # nothing lost: what was set is still there (getters are legal in initialization mode)
    out["kept"] = {k: inst.get(k) for k in [*bad, "decoupled", "tau1", "tau2"]}
    # fix the parameter(s) and go on
    try:
        inst.set(**{k: DEFAULTS[k] for k in bad})
        inst.fmu.exitInitializationMode()
        out["carry_on"] = carries_on(inst)
    except Exception as exc:
        out["carry_on"] = f"{type(exc).__name__}: {exc}"
    inst.free()
    out["fresh"] = fresh_instance_works()
    return out


@pytest.mark.parametrize("bad,names", [c[1:] for c in EXIT_CASES], ids=[c[0] for c in EXIT_CASES])
def test_impossible_parameter_refused_at_exit_initialization(bad, names):
    _prepare_models()
    out = run_isolated(_exit_child, bad)
    pattern = "|".join(rf"\b{re.escape(n)}\b" for n in names)
    check_refused(out, (r"fmi2ExitInitializationMode", pattern))
    want_kept = {**bad, "decoupled": True, **INIT_TAU}
    assert out["kept"] == want_kept, f"values lost by the refused exit: {out['kept']}"
    carry = out["carry_on"]
    assert not isinstance(carry, str), f"the instance cannot be fixed and go on: {carry}"
    base.assert_close(carry[0], carry[1], "q after fixing the parameter", rtol=1e-12, atol=1e-15)
    base.assert_close(*out["fresh"], "q of a fresh instance", rtol=1e-12, atol=1e-15)


def _nonfinite_child():
    inst = new_robot(params=MISUSE_PARAMS, init=False)
    m = inst.model
    problems = []

    def attempt(phase):
        for name in REAL_PARAMETERS:
            for bad in (float("nan"), float("inf"), float("-inf")):
                mark = len(LOG)
                try:
                    inst.fmu.setReal([m.vr(name)], [bad])
                    problems.append(f"{phase}: setReal({name} = {bad}) returned OK")
                    continue
                except FMICallException as exc:
                    if exc.status != fmi2Error:
                        problems.append(f"{phase}: {name} = {bad}: status {exc.status}")
                msgs = [x for x in LOG[mark:] if x[1] >= fmi2Error]
                if len(msgs) != 1 or f'"{name}"' not in msgs[0][3]:
                    problems.append(f"{phase}: {name} = {bad}: messages {msgs}")

    attempt("instantiated")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    attempt("initialization mode")
    inst.set(**INIT_TAU)
    inst.fmu.exitInitializationMode()
    values = {n: inst.get(n) for n in PARAMETERS}
    got, want = carries_on(inst)
    inst.free()
    return problems, values, got, want


def test_nonfinite_real_parameters_refused_at_set_time():
    """NaN, inf and -inf for every Real parameter, in the instantiated state and in
    initialization mode: fmi2Error with one message naming it; every parameter keeps its
    value (the defaults, decoupled = true) and the arm runs."""
    _prepare_models()
    problems, values, got, want = run_isolated(_nonfinite_child)
    assert not problems, "\n".join(problems)
    assert values == {**DEFAULTS, **MISUSE_PARAMS}, "a refused value was kept"
    base.assert_close(got, want, "q after the refused values", rtol=1e-12, atol=1e-15)


def _changed_valid_value(name):
    type_, _, start, vmin, vmax, _ = PARAMETERS[name]
    if type_ == "Boolean":
        return False  # decoupled: true in MISUSE_PARAMS
    if type_ == "Integer":
        return 2 if name.startswith("model") else 10
    if vmax is not None:
        return 0.5 * (start + (vmin or 0.0)) if start > 0 else 0.5 * vmax
    return start * 1.5 + 0.25


def _fixed_child():
    inst = new_robot(params=MISUSE_PARAMS, inputs=INIT_TAU)
    inst.step(0.01)
    before = _values(inst)
    problems = []
    for name in PARAMETERS:
        value = _changed_valid_value(name)
        mark = len(LOG)
        try:
            inst.set(**{name: value})
            problems.append(f"set {name} = {value!r} after initialization returned OK")
            continue
        except FMICallException as exc:
            if exc.status != fmi2Error:
                problems.append(f"{name}: status {exc.status}")
        msgs = [x for x in LOG[mark:] if x[1] >= fmi2Error]
        if len(msgs) != 1 or f'"{name}"' not in msgs[0][3] or "fixed" not in msgs[0][3]:
            problems.append(f"{name}: messages {msgs}")
    after = _values(inst)
    changed = {k: (before[k], after[k]) for k in before if before[k] != after[k]}
    got, want = carries_on(inst)
    inst.free()
    return problems, changed, got, want


def test_fixed_parameters_refused_after_initialization():
    """Every parameter of Robot2R is fixed: set after fmi2ExitInitializationMode (with a
    valid value) it is refused with one message naming it; nothing changes; the arm runs."""
    _prepare_models()
    problems, changed, got, want = run_isolated(_fixed_child)
    assert not problems, "\n".join(problems)
    assert not changed, f"refused sets changed values (before, after): {changed}"
    base.assert_close(got, want, "q after the refused sets", rtol=1e-12, atol=1e-15)


def test_fixed_parameters_may_be_set_in_initialization_mode():
    """FMI 2.0: fixed parameters may be set until fmi2ExitInitializationMode, and that
    value is used (joint 1 becomes a friction joint that sticks under 4.9 N m; joint 2's
    inertia changes with J2g)."""
    inst = new_robot(init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(decoupled=True, model1=1, J2g=1.0, tau1=4.9, tau2=0.6)
    inst.fmu.exitInitializationMode()
    for _ in range(10):
        inst.step(0.01)
    assert inst.get("q1") == 0.0 and inst.get("model1") == 1
    assert inst.get("q2") == pytest.approx(0.6 * 0.01 / (2 * (4.0 + 2.0)), rel=1e-12)
    inst.free()
