//! The arm itself ([`Robot`]): construction at the initial state, the check of a
//! restored arm, the accessors, and [`Robot::advance`], which integrates between events
//! and hands located events to the hybrid side.

use super::dynamics::{Smooth, Sys};
use super::model::Consts;
use super::modes::{Hybrid, JointEvent, JointMode};
use super::params::{JointModel, ParamError, RobotParams};
use crate::memo::LastCall;
use crate::ode::{Dopri5, Stats, StopReason};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Why [`Robot::advance`] could not reach its end time. In every case the robot is left
/// at a consistent, finite state at the time reached ([`Robot::time`]), from which it can
/// be advanced again.
#[derive(Clone, Debug, PartialEq)]
pub enum AdvanceError {
    /// The internal step budget (`max_steps`) ran out at `t_reached`.
    Budget {
        /// Time reached (s).
        t_reached: f64,
        /// The budget that was used up.
        steps: u32,
    },
    /// The step size fell below the floating-point floor at `t`: the tolerance cannot be
    /// met.
    StepTooSmall {
        /// Time reached (s).
        t: f64,
    },
    /// A torque or the end time is not finite, or the state would become non-finite
    /// after `t`.
    NonFinite {
        /// Time reached (s).
        t: f64,
    },
}

impl fmt::Display for AdvanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AdvanceError::Budget { t_reached, steps } => write!(
                f,
                "the internal step budget of {steps} steps ran out at t = {t_reached} s"
            ),
            AdvanceError::StepTooSmall { t } => write!(
                f,
                "the internal step size became too small to meet the tolerance at t = {t} s"
            ),
            AdvanceError::NonFinite { t } => write!(
                f,
                "a non-finite torque, end time or state was met at t = {t} s"
            ),
        }
    }
}

impl std::error::Error for AdvanceError {}

/// The Robot2R model: parameters, time, continuous and hybrid state, solver memory.
///
/// Deterministic: a clone (or a serde round trip) advanced with the same calls gives
/// bit-identical outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Robot {
    pub(super) params: RobotParams,
    pub(super) t: f64,
    pub(super) hy: Hybrid,
    pub(super) solver: Dopri5<8>,
    /// Torques of the last `advance` (the FSAL derivative belongs to them).
    pub(super) last_tau: Option<[f64; 2]>,
    /// The last `sin_cos(q2)` of the mass matrix, kept from one call to the next.
    #[serde(skip)]
    pub(super) sin_cos_q2: LastCall<(f64, f64)>,
    /// Model Exchange only (see `exchange.rs`): for each backlash joint rebounding in
    /// free play from the side `+1` or `-1` of its play, before the apex of its
    /// rebound, that side (that side's event indicator is then the separating relative
    /// velocity); 0 otherwise. Never set by [`advance`](Self::advance).
    #[serde(default)]
    pub(super) me_rebound: [f64; 2],
}

impl Robot {
    /// Validates `params` and builds the arm at `t = 0` with `q = q0`, `q' = dq0`, the
    /// motor side aligned (`qm = q`, `qm' = q'`; for backlash the motor sits at the centre
    /// of the play, for flexible joints the spring is relaxed). A friction joint starting
    /// at rest starts stuck; whether it breaks away is decided with the first torques.
    pub fn new(params: RobotParams) -> Result<Robot, ParamError> {
        Self::new_at(params, 0.0)
    }

    /// As [`new`](Self::new), starting at time `start_time` (FMI `startTime`).
    pub fn new_at(params: RobotParams, start_time: f64) -> Result<Robot, ParamError> {
        params.validate()?;
        if !start_time.is_finite() {
            return Err(ParamError {
                name: "startTime",
                message: format!("startTime = {start_time} is not finite"),
            });
        }
        let [q1, q2] = params.q0;
        let [v1, v2] = params.dq0;
        let modes = [0, 1].map(|i| match params.joints[i].model {
            JointModel::Rigid => JointMode::Rigid,
            JointModel::Friction => {
                let v = params.dq0[i];
                if v > 0.0 {
                    JointMode::SlidingPos
                } else if v < 0.0 {
                    JointMode::SlidingNeg
                } else {
                    JointMode::Stuck
                }
            }
            JointModel::Backlash => JointMode::Free,
            JointModel::Flexible => JointMode::Flexible,
        });
        let s = &params.solver;
        let mut solver = Dopri5::new(s.rtol, s.atol, s.h_max);
        solver.max_steps = s.max_steps;
        Ok(Robot {
            hy: Hybrid {
                x: [q1, q2, v1, v2, 0.0, 0.0, v1, v2],
                modes,
                impacts: [0; 2],
                last_event: None,
                cap: None,
            },
            params,
            t: start_time,
            solver,
            last_tau: None,
            sin_cos_q2: LastCall::default(),
            me_rebound: [0.0; 2],
        })
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Checks an arm that was not built by [`new_at`](Self::new_at) and advanced here
    /// (one restored from bytes) for what those never give: invalid parameters, a time
    /// or state component that is not finite, a mode impossible for its joint model, a
    /// pending step cap or last torque that is not finite, a solver whose settings are not
    /// the parameters' or whose memory no integration leaves.
    pub fn validate(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        if !self.t.is_finite() {
            return Err(format!("the arm's time is {}", self.t));
        }
        const NAMES: [&str; 8] = [
            "q1", "q2", "dq1", "dq2", "qm1 - q1", "qm2 - q2", "dqm1", "dqm2",
        ];
        if let Some(i) = self.hy.x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "the arm's state {} = {} is not finite",
                NAMES[i], self.hy.x[i]
            ));
        }
        for (j, (joint, &mode)) in self.params.joints.iter().zip(&self.hy.modes).enumerate() {
            use JointMode::*;
            let possible = match joint.model {
                JointModel::Rigid => mode == Rigid,
                JointModel::Friction => matches!(mode, SlidingPos | SlidingNeg | Stuck),
                JointModel::Backlash => matches!(mode, Free | ContactPos | ContactNeg),
                JointModel::Flexible => mode == Flexible,
            };
            if !possible {
                return Err(format!(
                    "joint {}: mode {mode:?} is impossible for a {:?} joint",
                    j + 1,
                    joint.model
                ));
            }
        }
        for (j, (&side, &mode)) in self.me_rebound.iter().zip(&self.hy.modes).enumerate() {
            if side != 0.0 && !(side.abs() == 1.0 && mode == JointMode::Free) {
                return Err(format!(
                    "joint {}: rebound side {side} in mode {mode:?} (only +1 or -1 in free play)",
                    j + 1
                ));
            }
        }
        if let Some(cap) = self.hy.cap
            && !(cap.is_finite() && cap > 0.0)
        {
            return Err(format!("the pending step cap {cap} is not finite and > 0"));
        }
        if let Some(tau) = self.last_tau
            && !tau.iter().all(|v| v.is_finite())
        {
            return Err(format!("the last torques {tau:?} are not finite"));
        }
        let s = &self.params.solver;
        self.solver.validate(s.rtol, s.atol, s.h_max, s.max_steps)
    }

    /// The parameters the robot was built with.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Current hybrid mode of each joint.
    pub fn modes(&self) -> [JointMode; 2] {
        self.hy.modes
    }

    /// The most recent joint event (impact, contact change, stop, breakaway), if any.
    pub fn last_event(&self) -> Option<JointEvent> {
        self.hy.last_event
    }

    /// The integrator's work counters since construction.
    pub fn solver_stats(&self) -> Stats {
        self.solver.stats()
    }

    /// Integrates from [`time`](Self::time) to `t_end` with the torques `tau` held
    /// constant (zero-order hold). `t_end <= time()` does nothing.
    ///
    /// At most `max_steps` internal steps (trial steps and located events) are taken. On
    /// error the robot is left at a consistent state at the time reached (for
    /// `fmi2Discard` / `lastSuccessfulTime`), never with NaN.
    pub fn advance(&mut self, t_end: f64, tau: [f64; 2]) -> Result<(), AdvanceError> {
        if !t_end.is_finite() || !tau.iter().all(|v| v.is_finite()) {
            return Err(AdvanceError::NonFinite { t: self.t });
        }
        if t_end <= self.t {
            return Ok(());
        }
        let c = self.consts();
        let result = self.advance_with(&c, t_end, tau);
        self.sin_cos_q2 = c.sin_cos_q2;
        result
    }

    /// [`Consts`] of the parameters, with the memo of the last evaluation.
    pub(super) fn consts(&self) -> Consts {
        Consts {
            sin_cos_q2: self.sin_cos_q2.clone(),
            ..Consts::new(&self.params)
        }
    }

    fn advance_with(&mut self, c: &Consts, t_end: f64, tau: [f64; 2]) -> Result<(), AdvanceError> {
        if self.last_tau != Some(tau) {
            self.solver.invalidate();
            self.last_tau = Some(tau);
        }
        let max_steps = self.params.solver.max_steps;
        let mut budget = max_steps;
        if self.hy.settle(c, tau, self.t) {
            self.solver.invalidate();
        }
        if let Some(cap) = self.hy.cap.take() {
            self.solver.limit_next_step(cap);
        }
        loop {
            let sys = Sys::new(c, self.hy.modes, tau);
            let (t, x, b) = (&mut self.t, &mut self.hy.x, &mut budget);
            let stop = match sys.smooth {
                Some([false, false]) => {
                    self.solver
                        .integrate(&Smooth::<false, false>(&sys), t, x, t_end, b)
                }
                Some([false, true]) => {
                    self.solver
                        .integrate(&Smooth::<false, true>(&sys), t, x, t_end, b)
                }
                Some([true, false]) => {
                    self.solver
                        .integrate(&Smooth::<true, false>(&sys), t, x, t_end, b)
                }
                Some([true, true]) => {
                    self.solver
                        .integrate(&Smooth::<true, true>(&sys), t, x, t_end, b)
                }
                None => self.solver.integrate(&sys, t, x, t_end, b),
            };
            match stop {
                StopReason::Reached => return Ok(()),
                StopReason::Event { index, .. } => {
                    let changed = self.hy.handle_event(c, index, tau, self.t);
                    let settled = self.hy.settle(c, tau, self.t);
                    if !changed && !settled {
                        // The exact state does not confirm the interpolant's event: a
                        // much shorter step makes the interpolant accurate near the root.
                        self.solver.limit_next_step(0.01 * self.solver.next_step());
                    }
                    self.solver.invalidate();
                    if let Some(cap) = self.hy.cap.take() {
                        self.solver.limit_next_step(cap);
                    }
                    if budget == 0 {
                        return Err(AdvanceError::Budget {
                            t_reached: self.t,
                            steps: max_steps,
                        });
                    }
                    budget -= 1;
                }
                StopReason::Budget => {
                    return Err(AdvanceError::Budget {
                        t_reached: self.t,
                        steps: max_steps,
                    });
                }
                StopReason::StepTooSmall { .. } => {
                    return Err(AdvanceError::StepTooSmall { t: self.t });
                }
                StopReason::NonFinite => return Err(AdvanceError::NonFinite { t: self.t }),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::testutil::{MODELS, uniform};

    /// `Robot::validate` accepts every state the arm reaches (every pair of joint models,
    /// torques that make friction joints stick and slip and backlash joints hit), and
    /// refuses each kind of corruption, naming it.
    #[test]
    fn validate_accepts_reached_states_and_refuses_corrupt_ones() {
        let mut next = uniform(0x1234_5678_9abc_def1);
        let mut reached = 0;
        for m0 in MODELS {
            for m1 in MODELS {
                let mut p = RobotParams::default();
                p.joints[0].model = m0;
                p.joints[1].model = m1;
                let mut r = Robot::new(p).unwrap();
                assert_eq!(r.validate(), Ok(()), "{m0:?}/{m1:?} at start");
                let mut tau = [0.0; 2];
                for k in 1..=400 {
                    if k % 40 == 0 {
                        tau = [3.0 * next(), 3.0 * next()];
                    }
                    r.advance(k as f64 * 1e-3, tau).unwrap();
                    assert_eq!(r.validate(), Ok(()), "{m0:?}/{m1:?} at step {k}");
                    reached += 1;
                }
                if m0 == JointModel::Backlash && m1 == JointModel::Friction {
                    let good = r.clone();
                    let refused = |r: &Robot, needle: &str| {
                        let e = r.validate().unwrap_err();
                        assert!(e.contains(needle), "{needle}: {e}");
                    };
                    let mut bad = good.clone();
                    bad.hy.x[3] = f64::NAN;
                    refused(&bad, "dq2");
                    let mut bad = good.clone();
                    bad.hy.x[4] = f64::INFINITY;
                    refused(&bad, "qm1 - q1");
                    let mut bad = good.clone();
                    bad.t = f64::NAN;
                    refused(&bad, "time");
                    let mut bad = good.clone();
                    bad.hy.modes[0] = JointMode::Stuck;
                    refused(
                        &bad,
                        "joint 1: mode Stuck is impossible for a Backlash joint",
                    );
                    let mut bad = good.clone();
                    bad.hy.modes[1] = JointMode::Flexible;
                    refused(&bad, "joint 2");
                    let mut bad = good.clone();
                    bad.me_rebound[1] = 1.0;
                    refused(&bad, "joint 2: rebound side 1");
                    let mut bad = good.clone();
                    bad.me_rebound[0] = 0.5;
                    refused(&bad, "joint 1: rebound side 0.5");
                    let mut bad = good.clone();
                    bad.hy.cap = Some(-1.0);
                    refused(&bad, "step cap");
                    let mut bad = good.clone();
                    bad.last_tau = Some([0.0, f64::NAN]);
                    refused(&bad, "last torques");
                    let mut bad = good.clone();
                    bad.params.m1 = -1.0;
                    refused(&bad, "m1");
                    let mut bad = good.clone();
                    bad.solver.event_samples = 1_000_000_000;
                    refused(&bad, "event_samples 1000000000");
                    let mut bad = good.clone();
                    bad.solver.max_steps += 1;
                    refused(&bad, "settings");
                    let mut bad = good.clone();
                    bad.params.solver.rtol *= 0.5;
                    refused(&bad, "settings");
                    // the unchanged state still is fine
                    assert_eq!(good.validate(), Ok(()));
                }
            }
        }
        assert_eq!(reached, 16 * 400);
    }
}
