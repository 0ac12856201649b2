//! A [`Flow`] over an ODE of the physics crate's [`OdeSystem`] form, integrated by its
//! Dormand-Prince 5(4) ([`Dopri5`]); the system's own events (discontinuities) stop the
//! integrator, which then continues from the event point.

use crate::shoot::{Flow, FlowError};
use jointdf_physics::ode::{Dopri5, OdeSystem, StopReason};

/// An ODE flow: the system, tolerances, and whether it is autonomous.
pub struct OdeFlow<S, const N: usize> {
    /// The right-hand side (and events).
    pub system: S,
    /// Relative tolerance of each integration.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step.
    pub h_max: f64,
    /// `false` for a forced (time-dependent) system.
    pub autonomous: bool,
}

impl<S: OdeSystem<N>, const N: usize> OdeFlow<S, N> {
    /// A flow with `rtol = 1e-12`, `atol = 1e-13`, `h_max = 0.1`.
    pub fn new(system: S, autonomous: bool) -> Self {
        OdeFlow {
            system,
            rtol: 1e-12,
            atol: 1e-13,
            h_max: 0.1,
            autonomous,
        }
    }
}

impl<S: OdeSystem<N>, const N: usize> Flow for OdeFlow<S, N> {
    fn dim(&self) -> usize {
        N
    }

    fn advance(&self, x: &[f64], t0: f64, duration: f64) -> Result<Vec<f64>, FlowError> {
        let mut s: [f64; N] = x
            .try_into()
            .map_err(|_| FlowError(format!("state of length {} for N = {N}", x.len())))?;
        let mut solver = Dopri5::<N>::new(self.rtol, self.atol, self.h_max);
        solver.max_steps = 10_000_000;
        let mut t = t0;
        let t_end = t0 + duration;
        for _ in 0..1_000_000 {
            match solver.integrate_to(&self.system, &mut t, &mut s, t_end) {
                StopReason::Reached => return Ok(s.to_vec()),
                StopReason::Event { .. } => solver.invalidate(),
                other => {
                    return Err(FlowError(format!(
                        "integration stopped at t = {t}: {other:?}"
                    )));
                }
            }
        }
        Err(FlowError(format!("too many events before t = {t_end}")))
    }

    fn autonomous(&self) -> bool {
        self.autonomous
    }
}
