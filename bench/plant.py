"""The benchmark's closed loop in plain Python: the coupled 2R arm with flexible joints
and the first-order VSC, written from docs/model.md / crates/jointdf-physics (robot.rs,
controllers.rs) for the pure-Python variants of bench/run.py.

Used by bench/scipy_loop.py (the closed loop with scipy.integrate.solve_ivp) and by
bench/robot2r_pyfmu.py (the same plant exported as an FMU with PythonFMU).

State (as in jointdf_physics::robot): x = [q1, q2, dq1, dq2, d1, d2, w1, w2] with
d = qm - q (spring deflection) and w = qm' (motor velocity). Flexible joint i:

    M(q) q'' + c(q, q') = Km d                 (links, coupled inertia M)
    J_i w_i' + Bm w_i + Km d_i = tau_i         (motors, J_i = J_im + J_ig)
    d_i' = w_i - q_i'

M11 = a1 + 2 a2 cos q2, M12 = a3 + a2 cos q2, M22 = a3, a1 = (m1+m2) r1^2 + m2 r2^2,
a2 = m2 r1 r2, a3 = m2 r2^2; c = (-a2 sin q2 (dq2^2 + 2 dq1 dq2), a2 sin q2 dq1^2);
no gravity (g = 0, the FMU's default). Parameters: the FMU defaults (docs/model.md Table I
and IV).
"""

import math

import numpy as np

# Table I / IV defaults of Robot2R (jointdf_physics::RobotParams::default()).
M1, M2, R1, R2 = 0.5, 6.25, 1.0, 0.8
JM = (1.0 + 4.0, 1.0 + 4.0)  # J_im + J_ig
KM = (2e4, 2e4)
BM = (1e2, 1e2)
A1 = (M1 + M2) * R1 * R1 + M2 * R2 * R2
A2 = M2 * R1 * R2
A3 = M2 * R2 * R2

# The Fig. 5 gains of the first-order VSC.
VSC_K, VSC_TAU_MAX, VSC_C = 10.0, 10.0, 2.5

# Robot2R's internal solver settings (the FMU defaults): the scipy variants use the same.
RTOL, ATOL = 1e-8, 1e-10


def initial_state(q0, dq0=(0.0, 0.0)):
    """As Robot::new: motors aligned with the links, springs relaxed."""
    return np.array([q0[0], q0[1], dq0[0], dq0[1], 0.0, 0.0, dq0[0], dq0[1]])


def link_accelerations(x1, x3, x4, d1, d2):
    """q'' from q2 = x1, q' = (x3, x4) and the spring deflections."""
    s2 = math.sin(x1)
    c2 = math.cos(x1)
    m11 = A1 + 2.0 * A2 * c2
    m12 = A3 + A2 * c2
    m22 = A3
    b0 = A2 * s2 * (x4 * x4 + 2.0 * x3 * x4) + KM[0] * d1
    b1 = -A2 * s2 * x3 * x3 + KM[1] * d2
    det = m11 * m22 - m12 * m12
    return (m22 * b0 - m12 * b1) / det, (m11 * b1 - m12 * b0) / det


def rhs(t, x, tau1, tau2):
    """x' for torques held at (tau1, tau2): the function solve_ivp integrates."""
    _, q2, dq1, dq2, d1, d2, w1, w2 = x
    ddq1, ddq2 = link_accelerations(q2, dq1, dq2, d1, d2)
    return [
        dq1,
        dq2,
        ddq1,
        ddq2,
        w1 - dq1,
        w2 - dq2,
        (tau1 - BM[0] * w1 - KM[0] * d1) / JM[0],
        (tau2 - BM[1] * w2 - KM[1] * d2) / JM[1],
    ]


def energy(x):
    q2, dq1, dq2, d1, d2, w1, w2 = x[1], x[2], x[3], x[4], x[5], x[6], x[7]
    c2 = math.cos(q2)
    m11 = A1 + 2.0 * A2 * c2
    m12 = A3 + A2 * c2
    e = 0.5 * (m11 * dq1 * dq1 + 2.0 * m12 * dq1 * dq2 + A3 * dq2 * dq2)
    e += 0.5 * JM[0] * w1 * w1 + 0.5 * JM[1] * w2 * w2
    e += 0.5 * KM[0] * d1 * d1 + 0.5 * KM[1] * d2 * d2
    return e


def vsc_first_order(q_ref, dq_ref, q, dq):
    """(tau, sigma): sigma = e' + c e, tau = clamp(K sigma, +-tau_max), e = q_ref - q."""
    sigma = (dq_ref - dq) + VSC_C * (q_ref - q)
    tau = VSC_K * sigma
    if tau > VSC_TAU_MAX:
        tau = VSC_TAU_MAX
    elif tau < -VSC_TAU_MAX:
        tau = -VSC_TAU_MAX
    return tau, sigma
