//! The model constants of the arm: the per-joint constants, the coefficients of the
//! link inertia `M(q)` and of the Coriolis and gravity terms derived from the parameters,
//! the mass matrix itself (with the memo of the last `sin_cos(q2)`), the gravity
//! potential, and the layout of the continuous state.

use super::params::{JointModel, RobotParams};
use crate::memo::LastCall;

/// Per-joint constants.
#[derive(Clone, Copy, Debug)]
pub(super) struct JointConsts {
    pub(super) model: JointModel,
    pub(super) kc: f64,
    pub(super) bv: f64,
    pub(super) fs: f64,
    pub(super) half_h: f64,
    pub(super) eps: f64,
    pub(super) km: f64,
    pub(super) bm: f64,
    /// Motor side inertia `J_im + J_ig`.
    pub(super) jm: f64,
}

/// Constants derived from the parameters (and the memo of the last `sin_cos(q2)`).
#[derive(Clone, Debug)]
pub(super) struct Consts {
    pub(super) sin_cos_q2: LastCall<(f64, f64)>,
    /// `(m1+m2) r1^2 + m2 r2^2`.
    pub(super) a1: f64,
    /// `m2 r1 r2` (0 when decoupled).
    pub(super) a2: f64,
    /// `m2 r2^2`.
    pub(super) a3: f64,
    /// `m2 r2^2` in `M12` (0 when decoupled).
    pub(super) a3_off: f64,
    /// Motor inertia locked to the link diagonal (rigid, friction), else 0.
    pub(super) lock: [f64; 2],
    /// `g (m1+m2) r1` (0 when decoupled).
    pub(super) gc1: f64,
    /// `g m2 r2` (0 when decoupled).
    pub(super) gc2: f64,
    pub(super) j: [JointConsts; 2],
}

impl Consts {
    pub(super) fn new(p: &RobotParams) -> Self {
        let jm = [p.j1m + p.j1g, p.j2m + p.j2g];
        let j = [0, 1].map(|i| {
            let jp = &p.joints[i];
            JointConsts {
                model: jp.model,
                kc: jp.kc,
                bv: jp.bv,
                fs: jp.fs,
                half_h: 0.5 * jp.h,
                eps: jp.eps,
                km: jp.km,
                bm: jp.bm,
                jm: jm[i],
            }
        });
        let lock = [0, 1].map(|i| {
            if j[i].model.has_separate_motor() {
                0.0
            } else {
                jm[i]
            }
        });
        let coupled = if p.decoupled { 0.0 } else { 1.0 };
        Consts {
            sin_cos_q2: LastCall::default(),
            a1: (p.m1 + p.m2) * p.r1 * p.r1 + p.m2 * p.r2 * p.r2,
            a2: coupled * p.m2 * p.r1 * p.r2,
            a3: p.m2 * p.r2 * p.r2,
            a3_off: coupled * p.m2 * p.r2 * p.r2,
            lock,
            gc1: coupled * p.g * (p.m1 + p.m2) * p.r1,
            gc2: coupled * p.g * p.m2 * p.r2,
            j,
        }
    }

    /// `M(q)` as `[M11, M12, M22]` and `c + g`.
    #[inline]
    pub(super) fn mass_bias(&self, q: [f64; 2], dq: [f64; 2]) -> ([f64; 3], [f64; 2]) {
        let (s2, c2) = if self.a2 != 0.0 {
            self.sin_cos_q2.get(q[1], f64::sin_cos)
        } else {
            (0.0, 0.0)
        };
        let m = [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3_off + self.a2 * c2,
            self.a3 + self.lock[1],
        ];
        let mut bias = [
            -self.a2 * s2 * (dq[1] * dq[1] + 2.0 * dq[0] * dq[1]),
            self.a2 * s2 * dq[0] * dq[0],
        ];
        if self.gc1 != 0.0 || self.gc2 != 0.0 {
            let c1 = q[0].cos();
            let c12 = (q[0] + q[1]).cos();
            bias[0] += self.gc1 * c1 + self.gc2 * c12;
            bias[1] += self.gc2 * c12;
        }
        (m, bias)
    }

    #[inline]
    pub(super) fn mass(&self, q2: f64) -> [f64; 3] {
        // the memo's cosine: the outputs after a step (energy) come where its last stage was
        let c2 = if self.a2 != 0.0 {
            self.sin_cos_q2.get(q2, f64::sin_cos).1
        } else {
            0.0
        };
        [
            self.a1 + 2.0 * self.a2 * c2 + self.lock[0],
            self.a3_off + self.a2 * c2,
            self.a3 + self.lock[1],
        ]
    }

    pub(super) fn potential(&self, q: [f64; 2]) -> f64 {
        if self.gc1 == 0.0 && self.gc2 == 0.0 {
            0.0
        } else {
            self.gc1 * q[0].sin() + self.gc2 * (q[0] + q[1]).sin()
        }
    }
}

// State layout: [q1, q2, dq1, dq2, d1, d2, w1, w2], d = qm - q, w = qm'.
pub(super) const IQ: usize = 0;
pub(super) const IDQ: usize = 2;
pub(super) const ID: usize = 4;
pub(super) const IW: usize = 6;

/// The symmetric 2x2 matrix `[a11, a12, a22]` (the layout of [`Consts::mass`]) as rows
/// `[[a11, a12], [a12, a22]]`, for [`jointdf_util::solve2`] and [`jointdf_util::det2`].
#[inline(always)]
pub(super) fn rows(m: &[f64; 3]) -> [[f64; 2]; 2] {
    [[m[0], m[1]], [m[1], m[2]]]
}
