//! Embedded Dormand–Prince 5(4) with dense output and event location.
//!
//! The solver is data plus one stepper (diffsol style): [`Dopri5`] holds the tolerances,
//! the step limits, the step budget and the memory that makes consecutive calls continue
//! smoothly (the last proposed step size, the PI controller's previous error and the FSAL
//! derivative). [`Dopri5::integrate`] advances a state in place until `t_end`, the first
//! located event, or a failure, and says which in a [`StopReason`].
//!
//! * Method: the Dormand–Prince 5(4) pair (5th-order solution, local extrapolation,
//!   first same as last), Hairer's PI step-size controller (`beta = 0.04`, safety 0.9,
//!   step ratio within `[0.2, 10]`) and his error norm
//!   `sqrt(1/n sum (e_i / (atol + rtol max(|x_i|, |x1_i|)))^2)`.
//! * Dense output: the standard 4th-order continuous extension of DOPRI5 (Hairer's
//!   `CONTD5`), used to locate events.
//! * Events: the system gives functions `g_k(t, x)` with a [`Direction`]. Over each
//!   accepted step they are sampled at both ends and at [`Dopri5::event_samples`] interior
//!   points of the interpolant; the first bracket is refined by the Illinois method to
//!   about `1e-13` relative in time, and the state at the event is obtained by re-stepping
//!   from the start of the step to the event time exactly (a 5th-order step, not the
//!   interpolant).
//! * Re-detection guard: a falling event needs `g >= 0` before and `g < 0` after, and the
//!   located time is the first point of the *after* side. A reset that leaves `g = 0`
//!   exactly (a projected state) and moves into `g > 0` is therefore not detected again at
//!   its own root.
//!
//! Everything is fixed size (`(f64; N)`): no heap allocation per step.
//!
//! The submodules: `dopri5` the stepper and its step-size control, `tableau` the
//! coefficients of the method, `dense` the continuous extension, `events` the event
//! location on it; the system interface and the results are here.

// The Runge-Kutta stage loops index several arrays with one component index.
#![allow(clippy::needless_range_loop)]

mod dense;
mod dopri5;
mod events;
mod tableau;

pub use dopri5::Dopri5;
pub use events::Direction;

use serde::{Deserialize, Serialize};

/// Maximum number of event functions a system may declare.
pub const MAX_EVENTS: usize = 8;

/// An ODE `x' = f(t, x)` with optional event functions.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, x)` into `dx`.
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]);

    /// Number of event functions (at most [`MAX_EVENTS`]; extra ones are ignored).
    fn n_events(&self) -> usize {
        0
    }

    /// Writes `g_k(t, x)` for `k < n_events()` into `g`.
    fn events(&self, _t: f64, _x: &[f64; N], _g: &mut [f64; MAX_EVENTS]) {}

    /// Direction of event `k`.
    fn direction(&self, _k: usize) -> Direction {
        Direction::Falling
    }

    /// Number of components the error norm averages over (default `N`). A system whose
    /// state holds inactive components (always zero error) can return fewer so that the
    /// tolerance keeps its meaning.
    fn norm_dim(&self) -> usize {
        N
    }

    /// The leading components the integrator works on (default `N`). The components
    /// from `ACTIVE` on must have a derivative that is identically `+0.0` and must not
    /// enter `rhs`: they keep their value, and the stage sums and the error norm skip
    /// them. Exact, not an approximation: the skipped terms are sums of zeros (a state
    /// with two rigid joints carries four such components).
    const ACTIVE: usize = N;
}

/// Why [`Dopri5::integrate`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopReason {
    /// `t == t_end` exactly.
    Reached,
    /// Event `index` was located at `t`; the state is the state at `t` (before any reset,
    /// which is the caller's business). The FSAL derivative is discarded.
    Event {
        /// Index of the event function.
        index: usize,
        /// Event time.
        t: f64,
    },
    /// The step budget ran out; the state is the last accepted one.
    Budget,
    /// The controller asked for a step below the minimum step size.
    StepTooSmall {
        /// The step size that was refused.
        h: f64,
    },
    /// The state or its derivative is not finite at the current point, or trial steps kept
    /// producing non-finite values down to the minimum step size.
    NonFinite,
}

/// Counters of a solver's work since its creation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error too large or non-finite trial).
    pub rejected: u64,
    /// Evaluations of the right-hand side.
    pub rhs_evals: u64,
    /// Located events.
    pub events: u64,
}

/// Relative time resolution of event location.
pub const EVENT_RTOL: f64 = 1e-13;
