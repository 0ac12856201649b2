"""Guarantees docs/fmus.md states for the FMUs on top of FMI 2.0 (VSC and PID; Robot2R too
for the status getters).

fmi2Reset recovers from an error and restores the defaults; instances are independent
(no global mutable state); a status the slave cannot give is fmi2Discard with one
message (FMI 2.0 sec. 4.2.3); only fmi2* symbols are exported, all 34 of FMI 2.0
Co-Simulation; logCalls follows fmi2SetDebugLogging; the VSC's fixed parameter `order`
may be set in initialization mode.

Helpers: fmus_common.py (importing it skips this module when an FMU is missing).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from fmus_common import (
    DEFAULTS,
    FMI2_CS_FUNCTIONS,
    FMU_NAMES,
    GAIN,
    INIT_INPUTS,
    PID_PARAMS,
    Model,
    assert_close,
    expected_tau_now,
    new_instance,
    vsc_tau,
)

from fmpy.fmi1 import FMICallException  # after the FMU check: the import above
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2LastSuccessfulTime, fmi2Terminated


# ====================================================== docs/fmus.md guarantees, more
@pytest.mark.parametrize("name", FMU_NAMES)
def test_reset_after_error_recovers(name):
    """docs/fmus.md: after an error, fmi2Reset recovers; the instance is as newly instantiated
    (FMI 2.0: all variables have their default values)."""
    inst = new_instance(name, params={GAIN[name]: 3.0}, inputs=INIT_INPUTS[name])
    inst.step(0.01)
    with pytest.raises(FMICallException) as exc_info:
        inst.fmu.doStep(1.0, 0.01)
    assert exc_info.value.status == fmi2Error
    inst.fmu.reset()
    inst.t = 0.0
    inst.initialize(INIT_INPUTS[name])  # no parameter set: the defaults are back
    assert inst.get(GAIN[name]) == DEFAULTS[name][GAIN[name]], "the gain was not reset to its start"
    assert_close(inst.get("tau"), expected_tau_now(name, DEFAULTS[name], INIT_INPUTS[name]),
                 "tau after fmi2Reset and a new initialization")
    inst.step(0.01)
    inst.free()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_instances_are_independent(name):
    """docs/fmus.md: no global mutable state. Two instances with different parameters and
    inputs, stepped in turns, each follow their own formula."""
    params_a = {"VSC": dict(order=1, K=2.0, tau_max=50.0), "PID": dict(PID_PARAMS, Ki=3.0)}[name]
    params_b = {"VSC": dict(order=2, K=0.5, tau_max=50.0, omega_n=3.0),
                "PID": dict(PID_PARAMS, Ki=-1.0, Kp=0.5)}[name]
    a = new_instance(name, params=params_a, inputs=INIT_INPUTS[name])
    b = new_instance(name, params=params_b)
    u_b = {k: -v for k, v in INIT_INPUTS[name].items()}
    b.set(**u_b)
    e_a = INIT_INPUTS[name]["q_ref"] - INIT_INPUTS[name]["q"]
    h = 0.01
    for k in range(30):
        assert_close(a.get("tau"), expected_tau_now(name, params_a, INIT_INPUTS[name], e_a * k * h),
                     f"instance a, step {k}")
        assert_close(b.get("tau"), expected_tau_now(name, params_b, u_b, -e_a * b.t),
                     f"instance b, step {k} (t = {b.t})")
        a.step(h)
        if k % 2 == 0:  # b is two steps behind every other step, then catches up
            continue
        b.step(h)
        b.step(h)
    a.free()
    b.free()


# The status getters and the kinds each cannot give (all of them but
# fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated)).
UNAVAILABLE_STATUS = [("getStatus", (0, 1, 2, 3)), ("getRealStatus", (0, 1, 3)),
                      ("getIntegerStatus", (0, 1, 2, 3)), ("getBooleanStatus", (0, 1, 2)),
                      ("getStringStatus", (0, 1, 2, 3))]


@pytest.mark.parametrize("name", FMU_NAMES + ["Robot2R"])
def test_a_status_it_cannot_give_is_discarded(name):
    """FMI 2.0 sec. 4.2.3: "If a status is required which cannot be retrieved by the slave,
    it returns fmi2Discard": one message saying so, nothing changed, the instance steps on."""
    inst = new_instance(name, inputs=INIT_INPUTS.get(name))
    inst.step(0.01)
    outputs = inst.get("tau") if name != "Robot2R" else inst.get("q1")
    for function, kinds in UNAVAILABLE_STATUS:
        for kind in kinds:
            mark = len(inst.logs())
            with pytest.raises(FMICallException) as exc:
                getattr(inst.fmu, function)(kind)
            assert exc.value.status == fmi2Discard, f"{function}({kind}): {exc.value}"
            new = inst.logs()[mark:]
            assert len(new) == 1 and new[0][1] == fmi2Discard, f"{function}({kind}): {new}"
            assert "cannot be given" in new[0][3], new
    assert (inst.get("tau") if name != "Robot2R" else inst.get("q1")) == outputs
    assert inst.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.01, abs=1e-15)
    assert inst.fmu.getBooleanStatus(fmi2Terminated) is False
    inst.step(0.01)
    inst.free()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_only_fmi2_symbols_are_exported(name):
    """docs/fmus.md: only fmi2* symbols are exported; and all 34 of FMI 2.0 Co-Simulation are."""
    nm = shutil.which("nm")
    if not nm:
        pytest.skip("nm (binutils) is not installed")
    m = Model.get(name)
    lib = Path(m.unzipdir) / "binaries" / "linux64" / f"{name}.so"
    proc = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True,
                          text=True, check=True)
    symbols = [line.split()[-1] for line in proc.stdout.splitlines() if line.strip()]
    others = [s for s in symbols if not s.startswith("fmi2")]
    assert not others, f"{name}.so exports non-FMI symbols: {others[:20]}"
    missing = sorted(FMI2_CS_FUNCTIONS - set(symbols))
    assert not missing, f"{name}.so lacks FMI 2.0 Co-Simulation functions: {missing}"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_debug_logging_switches_log_calls(name):
    """docs/fmus.md: errors are always logged; logCalls is switched by fmi2SetDebugLogging."""
    inst = new_instance(name, inputs=INIT_INPUTS[name])
    mark = len(inst.logs())
    inst.get("tau")
    assert len(inst.logs()) == mark, f"logging is off, yet: {inst.logs()[mark:]}"
    inst.fmu.setDebugLogging(True, ["logCalls"])
    mark = len(inst.logs())
    inst.get("tau")
    inst.step(0.01)
    calls = [m for m in inst.logs()[mark:] if m[2] == "logCalls"]
    assert calls, f"no logCalls message after fmi2SetDebugLogging(on, [logCalls]): {inst.logs()[mark:]}"
    inst.fmu.setDebugLogging(False, [])
    mark = len(inst.logs())
    inst.get("tau")
    inst.step(0.01)
    assert len(inst.logs()) == mark, f"logging switched off, yet: {inst.logs()[mark:]}"
    inst.free()


def test_vsc_order_can_be_set_in_initialization_mode():
    """A fixed parameter may be set until fmi2ExitInitializationMode (FMI 2.0 sec. 2.2.7)."""
    inst = new_instance("VSC", init=False)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(order=2, K=0.5, tau_max=100.0, **INIT_INPUTS["VSC"])
    inst.fmu.exitInitializationMode()
    p = dict(order=2, K=0.5, tau_max=100.0)
    assert inst.get("order") == 2
    assert_close(inst.get("tau"), vsc_tau(p, INIT_INPUTS["VSC"]), "tau of the SOM")
    inst.free()
