"""The numerical sparsity of a Model Exchange FMU, to check its declared ModelStructure.

At the current point of a `me_master.MeInstance` in continuous-time mode (the modes
held), each known of FMI 2.0 sec. 3.3.1 (each continuous state, each Real input) is
perturbed by a central difference; an unknown (a state derivative, from
fmi2GetDerivatives, or an output, from fmi2GetReal/fmi2GetInteger) depends on the known
when the two evaluations differ by more than `TOL` relative. `declared(md)` reads what the
modelDescription says (an Unknown without a `dependencies` attribute depends on every
known); `missing(...)` is what the FMU does that the description does not declare.

What a finite difference shows is only a lower bound of the true dependencies (a
dependency can vanish at a point), so it checks declared >= numerical, never equality.
"""

from __future__ import annotations

#: relative step of the central differences (times max(1, |known|))
STEP = 1e-6
#: two evaluations that differ by more than this (times max(1, |value|)) differ
TOL = 1e-12


def knowns(md) -> tuple[list[str], list[str]]:
    """The continuous states (in the order of the state vector) and the Real inputs."""
    states = [u.variable.derivative.name for u in md.derivatives]
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    return states, inputs


def declared(md) -> dict[str, set[str]]:
    """Unknown (derivative or output) name -> the knowns it is declared to depend on."""
    states, inputs = knowns(md)
    every = set(states) | set(inputs)
    out: dict[str, set[str]] = {}
    for u in [*md.derivatives, *md.outputs]:
        deps = every if u.dependencies is None else {d.name for d in u.dependencies}
        out.setdefault(u.variable.name, set()).update(deps)
    return out


def _unknowns(inst, md) -> dict[str, float]:
    values: dict[str, float] = {}
    for u, d in zip(md.derivatives, inst.derivatives()):
        values[f"der:{u.variable.name}"] = float(d)
    for u in md.outputs:
        v = u.variable
        if v.type == "Real":
            values[v.name] = float(inst.fmu.getReal([v.valueReference])[0])
        elif v.type == "Integer":
            values[v.name] = float(inst.fmu.getInteger([v.valueReference])[0])
    return values


def numerical(inst, md) -> dict[str, set[str]]:
    """Unknown name -> the knowns whose perturbation changes it, at `inst`'s current
    state and inputs (restored afterwards)."""
    states, inputs = knowns(md)
    x0 = inst.states()
    u0 = dict(zip(inputs, inst.get(*inputs)))
    base = _unknowns(inst, md)
    found: dict[str, set[str]] = {name.removeprefix("der:"): set() for name in base}

    def perturbed(known: str, sign: float) -> dict[str, float]:
        if known in u0:
            inst.set(**{known: u0[known] + sign * STEP * max(1.0, abs(u0[known]))})
        else:
            k = states.index(known)
            x = x0.copy()
            x[k] += sign * STEP * max(1.0, abs(x0[k]))
            inst.set_states(x)
        values = _unknowns(inst, md)
        inst.set_states(x0)
        inst.set(**u0)
        return values

    for known in [*states, *inputs]:
        plus, minus = perturbed(known, 1.0), perturbed(known, -1.0)
        for name, v0 in base.items():
            if abs(plus[name] - minus[name]) > TOL * max(1.0, abs(v0)):
                found[name.removeprefix("der:")].add(known)
    assert _unknowns(inst, md) == base, "the point did not come back after the differences"
    return found


def missing(found: dict[str, set[str]], md) -> dict[str, set[str]]:
    """What `found` (from `numerical`) shows that the description does not declare."""
    decl = declared(md)
    return {n: deps - decl.get(n, set()) for n, deps in found.items() if deps - decl.get(n, set())}


def to_continuous_time(inst):
    """From event mode (after initialization or enterEventMode): the event iteration,
    then continuous-time mode."""
    inst.event_iteration()
    inst.fmu.enterContinuousTimeMode()


def event(inst):
    """An event at the current point (the indicators <= 0 are taken as crossed), back to
    continuous-time mode."""
    inst.fmu.enterEventMode()
    to_continuous_time(inst)
