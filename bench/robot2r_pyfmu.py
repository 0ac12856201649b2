"""Variant (d) of bench/run.py: the benchmark's plant exported with PythonFMU.

Built by bench/run.py with
    pythonfmu build -f bench/robot2r_pyfmu.py bench/plant.py -d DIR
into DIR/Robot2RPy.fmu: a Co-Simulation FMU whose binary is PythonFMU's generic wrapper
and whose model is this class, run by fmpy (bench/fmpy_master.py bench/race.toml --robot DIR/Robot2RPy.fmu)
with the Rust VSC FMUs.

It has the Robot2R variables the master uses, with the same names: inputs tau1, tau2;
outputs q, dq, ddq, qm, dqm (1, 2), energy, impacts1, impacts2; parameters model1,
model2 (only 3, flexible, is implemented), q1_0, q2_0. doStep integrates the plant of
bench/plant.py over the step with the torques held, by scipy.integrate.solve_ivp (RK45
at rtol 1e-8, atol 1e-10: the settings of Robot2R's own integrator).
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from scipy.integrate import solve_ivp

import plant

PARAMETER = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
OUTPUT = dict(causality=Fmi2Causality.output)


class Robot2RPy(Fmi2Slave):
    author = "jointdf"
    description = "The benchmark's flexible 2R arm in Python (PythonFMU), for bench/run.py"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau1 = 0.0
        self.tau2 = 0.0
        self.model1 = 3
        self.model2 = 3
        self.q1_0 = 0.0
        self.q2_0 = 0.0
        self.x = plant.initial_state((0.0, 0.0))
        self.out = self._outputs()
        self.register_variable(Real("tau1", causality=Fmi2Causality.input))
        self.register_variable(Real("tau2", causality=Fmi2Causality.input))
        for i, name in enumerate(("q1", "q2", "dq1", "dq2", "ddq1", "ddq2",
                                  "qm1", "qm2", "dqm1", "dqm2", "energy")):
            self.register_variable(Real(name, **OUTPUT, getter=lambda i=i: self.out[i]))
        for name in ("impacts1", "impacts2"):
            self.register_variable(Integer(name, **OUTPUT, variability=Fmi2Variability.discrete,
                                                  getter=lambda: 0))
        self.register_variable(Integer("model1", **PARAMETER))
        self.register_variable(Integer("model2", **PARAMETER))
        self.register_variable(Real("q1_0", **PARAMETER))
        self.register_variable(Real("q2_0", **PARAMETER))

    def _outputs(self):
        x = self.x
        ddq1, ddq2 = plant.link_accelerations(x[1], x[2], x[3], x[4], x[5])
        return (float(x[0]), float(x[1]), float(x[2]), float(x[3]), ddq1, ddq2,
                float(x[0] + x[4]), float(x[1] + x[5]), float(x[6]), float(x[7]),
                plant.energy(x))

    def exit_initialization_mode(self):
        if (self.model1, self.model2) != (3, 3):
            raise ValueError("Robot2RPy implements flexible joints only (model1 = model2 = 3)")
        self.x = plant.initial_state((self.q1_0, self.q2_0))
        self.out = self._outputs()

    def do_step(self, current_time, step_size):
        sol = solve_ivp(plant.rhs, (current_time, current_time + step_size), self.x,
                        method="RK45", rtol=plant.RTOL, atol=plant.ATOL,
                        args=(self.tau1, self.tau2))
        if not sol.success or not all(math.isfinite(v) for v in sol.y[:, -1]):
            return False
        self.x = sol.y[:, -1]
        self.out = self._outputs()
        return True
