"""A small Model Exchange master for the closed loop: Robot2R.fmu with one controller FMU
per joint (VSC.fmu or PID.fmu), all instantiated as Model Exchange, integrated together
by one variable-step solver (scipy's DOP853 stepped by hand), with the state events of
FMI 2.0 sec. 3.1: after each accepted step the event indicators of every FMU are
compared with the step's start; a zero crossing (fmpy's rule: from > 0 to <= 0 or
from < 0 to >= 0) is located by bisection on the step's
dense output, the loop is advanced to just past the root, every FMU enters event mode,
fmi2NewDiscreteStates is repeated until no FMU needs more, the states are read back and
the integration restarts. fmi2CompletedIntegratorStep is called after every accepted
step.

This is the continuous-time loop: the controllers' torques are evaluated inside the
integration, not held over a communication step. tests/test_loop_me.py compares it with
the harness's co-simulation as the communication step goes to 0.

The controllers here are the ones without an algebraic loop (FOM-VSC, PID): their `tau`
does not depend on the plant's acceleration (the SOM-VSC's would need the loop solved
at every evaluation of the right-hand side).
"""

from __future__ import annotations

import ctypes
import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853

from fmus_common import CALLBACKS, Model
from fmpy.fmi2 import FMU2Model, fmi2True

_ids = itertools.count()


class MeInstance:
    """One FMU instantiated as Model Exchange, initialized with `params`."""

    def __init__(self, name: str, params: dict):
        self.model = Model.get(name)
        md = self.model.md
        assert md.modelExchange is not None, f"{name}.fmu declares no ModelExchange"
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        self.fmu = FMU2Model(
            guid=md.guid,
            unzipDirectory=self.model.unzipdir,
            modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName=f"me_{name.lower()}_{next(_ids)}",
        )
        self.fmu.instantiate(callbacks=CALLBACKS)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**params)
        self.fmu.exitInitializationMode()
        self._x = (ctypes.c_double * max(self.nx, 1))()
        self._z = (ctypes.c_double * max(self.nz, 1))()

    def set(self, **values):
        for name, v in values.items():
            var = self.model.vars[name]
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(v)])
            elif var.type == "Integer":
                self.fmu.setInteger(vr, [int(v)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(v)])
            else:
                raise TypeError(name)

    def get(self, *names):
        return self.fmu.getReal([self.model.vr(n) for n in names])

    def get_int(self, name):
        return self.fmu.getInteger([self.model.vr(name)])[0]

    def states(self) -> np.ndarray:
        if self.nx == 0:
            return np.zeros(0)
        self.fmu.getContinuousStates(self._x, self.nx)
        return np.array(self._x[: self.nx])

    def set_states(self, x):
        if self.nx:
            buf = (ctypes.c_double * self.nx)(*x)
            self.fmu.setContinuousStates(buf, self.nx)

    def derivatives(self) -> np.ndarray:
        if self.nx == 0:
            return np.zeros(0)
        self.fmu.getDerivatives(self._x, self.nx)
        return np.array(self._x[: self.nx])

    def indicators(self) -> np.ndarray:
        if self.nz == 0:
            return np.zeros(0)
        self.fmu.getEventIndicators(self._z, self.nz)
        return np.array(self._z[: self.nz])

    def event_iteration(self) -> bool:
        """fmi2NewDiscreteStates until none is needed; whether the states changed."""
        changed = False
        while True:
            info = self.fmu.newDiscreteStates()
            # fmpy returns (newDiscreteStatesNeeded, terminateSimulation,
            # nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged,
            # nextEventTimeDefined, nextEventTime)
            needed, terminate, _, values_changed, _, _ = info
            assert not terminate, "an FMU asked to terminate"
            changed |= bool(values_changed)
            if not needed:
                return changed

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _crossed(before: float, after: float) -> bool:
    """A zero crossing as fmpy's solvers count one: from > 0 to <= 0 or from < 0 to >= 0
    (an indicator that starts at 0, e.g. a play distance right after an impact, has
    not crossed when it leaves 0)."""
    return (before > 0 and after <= 0) or (before < 0 and after >= 0)


@dataclass
class Joint:
    """The controller of one joint: "VSC" (FOM: order 1) or "PID", with its parameters
    and a constant reference."""

    controller: str
    params: dict
    q_ref: float = 0.0


@dataclass
class Trajectory:
    t: list = field(default_factory=list)
    q: list = field(default_factory=list)
    events: int = 0
    steps: int = 0


class MeLoop:
    """Robot2R + two controllers as one ODE with state events."""

    def __init__(self, robot_params: dict, joints: tuple[Joint, Joint]):
        self.robot = MeInstance("Robot2R", robot_params)
        self.ctrl = [MeInstance(j.controller, j.params) for j in joints]
        self.joints = joints
        self.parts = [self.robot, *self.ctrl]
        # The FMUs are in event mode after initialization: the torques of the initial
        # state first, so that the robot settles its modes (stick, contact) under them.
        self.set_inputs()
        self.enter_event_mode_all(initial=True)

    # -- the loop's algebra -----------------------------------------------------------
    def split(self, x):
        out, k = [], 0
        for p in self.parts:
            out.append(x[k : k + p.nx])
            k += p.nx
        return out

    def set_point(self, t, x):
        """Time and states of every FMU, then the controllers' inputs and the torques."""
        for p, xs in zip(self.parts, self.split(x)):
            p.fmu.setTime(t)
            p.set_states(xs)
        self.set_inputs()

    def set_inputs(self):
        """The controllers' inputs from the robot's outputs, the robot's torques from the
        controllers' (allowed in event mode too: no states are set)."""
        q1, q2, dq1, dq2 = self.robot.get("q1", "q2", "dq1", "dq2")
        taus = []
        for i, (c, j) in enumerate(zip(self.ctrl, self.joints)):
            q, dq = (q1, dq1) if i == 0 else (q2, dq2)
            inputs = {"q_ref": j.q_ref, "dq_ref": 0.0, "q": q, "dq": dq}
            if j.controller == "VSC":
                inputs.update(ddq_ref=0.0, ddq=0.0)  # FOM: tau does not use ddq
            c.set(**inputs)
            taus.append(c.get("tau")[0])
        self.robot.set(tau1=taus[0], tau2=taus[1])

    def states(self):
        return np.concatenate([p.states() for p in self.parts])

    def rhs(self, t, x):
        self.set_point(t, x)
        return np.concatenate([p.derivatives() for p in self.parts])

    def indicators(self, t, x):
        self.set_point(t, x)
        return np.concatenate([p.indicators() for p in self.parts])

    def enter_event_mode_all(self, initial=False):
        """Event iteration of every FMU (after initialization the FMUs are in event
        mode already); then continuous-time mode."""
        for p in self.parts:
            if not initial:
                p.fmu.enterEventMode()
        # The event iteration of the whole loop: an FMU's discrete change changes the
        # others' inputs; repeat until nothing changes (bounded).
        for _ in range(20):
            any_change = False
            for p in self.parts:
                any_change |= p.event_iteration()
                self.set_inputs()
            if not any_change:
                break
        for p in self.parts:
            p.fmu.enterContinuousTimeMode()

    # -- the integration ----------------------------------------------------------------
    def run(self, t_end, rtol=1e-10, atol=1e-12, t_out=None) -> Trajectory:
        traj = Trajectory()
        t, x = 0.0, self.states()
        self.set_point(t, x)
        z = self.indicators(t, x)
        out = list(t_out) if t_out is not None else []
        oi = 0
        while t < t_end:
            solver = DOP853(self.rhs, t, x, t_end, rtol=rtol, atol=atol)
            event = False
            while solver.status == "running" and not event:
                t0 = solver.t
                solver.step()
                assert solver.status != "failed", solver
                traj.steps += 1
                t1, x1 = solver.t, solver.y.copy()
                z1 = self.indicators(t1, x1)
                crossed = [i for i in range(len(z)) if _crossed(z[i], z1[i])]
                dense = solver.dense_output()
                if crossed:
                    # The earliest root of the crossed indicators: bisection to 1e-13 s
                    # on the dense output; the loop goes to the right end of the bracket.
                    te = t1
                    for i in crossed:
                        a, b = t0, t1
                        while b - a > 1e-13 * max(1.0, abs(b)):
                            m = 0.5 * (a + b)
                            if not _crossed(z[i], self.indicators(m, dense(m))[i]):
                                a = m
                            else:
                                b = m
                        te = min(te, b)
                    t1, x1 = te, dense(te)
                    event = True
                while oi < len(out) and out[oi] <= t1:
                    s = out[oi]
                    xs = dense(s) if s > t0 else x
                    self.set_point(s, xs)
                    traj.t.append(s)
                    traj.q.append(self.robot.get("q1", "q2"))
                    oi += 1
                t, x = t1, x1
                self.set_point(t, x)
                if event:
                    self.enter_event_mode_all()
                    traj.events += 1
                    x = self.states()
                    self.set_point(t, x)
                    z = self.indicators(t, x)
                else:
                    for p in self.parts:
                        p.fmu.completedIntegratorStep(fmi2True)
                    z = z1
        return traj

    def free(self):
        for p in self.parts:
            p.free()


__all__ = ["Joint", "MeLoop", "Trajectory"]
