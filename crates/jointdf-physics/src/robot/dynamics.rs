//! The smooth dynamics of the arm for fixed joint modes and torques: the accelerations
//! and constraint torques ([`dynamics`]), the right-hand side the integrator sees
//! ([`Sys`]) and its fast path for joints without modes ([`smooth_rhs`], [`Smooth`]).

use super::model::{Consts, ID, IDQ, IQ, IW, rows};
use super::modes::JointMode;
use crate::ode::{MAX_EVENTS, OdeSystem};
use jointdf_util::solve2;

/// Accelerations and constraint torques at one state.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Dyn {
    pub(super) ddq: [f64; 2],
    /// Motor accelerations (equal to `ddq` for locked motors).
    pub(super) ddqm: [f64; 2],
    /// Stuck friction joint: the friction torque needed to hold it. Backlash contact:
    /// the contact torque passed to the link. Otherwise 0.
    pub(super) hold: [f64; 2],
}

#[inline]
pub(super) fn dynamics(c: &Consts, modes: &[JointMode; 2], x: &[f64; 8], tau: [f64; 2]) -> Dyn {
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let (mut a, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        let jc = &c.j[i];
        b[i] += match modes[i] {
            JointMode::Rigid | JointMode::Stuck => tau[i],
            JointMode::SlidingPos => tau[i] - (jc.kc + jc.bv * dq[i]),
            JointMode::SlidingNeg => tau[i] - (-jc.kc + jc.bv * dq[i]),
            JointMode::Free => 0.0,
            JointMode::ContactPos | JointMode::ContactNeg => {
                a[2 * i] += jc.jm;
                tau[i]
            }
            JointMode::Flexible => jc.km * x[ID + i],
        };
    }
    let mut ddq = [0.0; 2];
    let mut hold = [0.0; 2];
    match (modes[0] == JointMode::Stuck, modes[1] == JointMode::Stuck) {
        (false, false) => {
            ddq = solve2(&rows(&a), b);
        }
        (true, false) => {
            ddq[1] = b[1] / a[2];
            hold[0] = b[0] - a[1] * ddq[1];
        }
        (false, true) => {
            ddq[0] = b[0] / a[0];
            hold[1] = b[1] - a[1] * ddq[0];
        }
        (true, true) => hold = b,
    }
    let mut ddqm = ddq;
    for i in 0..2 {
        let jc = &c.j[i];
        match modes[i] {
            JointMode::Free => ddqm[i] = tau[i] / jc.jm,
            JointMode::Flexible => {
                ddqm[i] = (tau[i] - jc.bm * x[IW + i] - jc.km * x[ID + i]) / jc.jm;
            }
            JointMode::ContactPos | JointMode::ContactNeg => hold[i] = tau[i] - jc.jm * ddq[i],
            _ => {}
        }
    }
    Dyn { ddq, ddqm, hold }
}

/// The right-hand side for joints without modes (each rigid, `F = false`, or flexible,
/// `F = true`): [`dynamics`] and the generic `Sys::rhs` with the mode dispatch
/// resolved at compile time. The same floating-point operations in the same order, so
/// bit-identical to the generic path (tested); it is the integrator's hot path for these
/// joints, where the generic code spends more on dispatching the modes than on the
/// arithmetic. (Joints with modes keep the generic path: specialising it for every pair
/// of modes cut the instructions of the DF map by 3% but cost 3% of its time.)
#[inline(always)]
fn smooth_rhs<const F0: bool, const F1: bool>(
    c: &Consts,
    x: &[f64; 8],
    tau: [f64; 2],
    dx: &mut [f64; 8],
) {
    let flex = [F0, F1];
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let (a, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        b[i] += if flex[i] {
            c.j[i].km * x[ID + i]
        } else {
            tau[i]
        };
    }
    let ddq = solve2(&rows(&a), b);
    dx[IQ] = x[IDQ];
    dx[IQ + 1] = x[IDQ + 1];
    dx[IDQ] = ddq[0];
    dx[IDQ + 1] = ddq[1];
    for i in 0..2 {
        if flex[i] {
            let jc = &c.j[i];
            dx[ID + i] = x[IW + i] - x[IDQ + i];
            dx[IW + i] = (tau[i] - jc.bm * x[IW + i] - jc.km * x[ID + i]) / jc.jm;
        } else {
            dx[ID + i] = 0.0;
            dx[IW + i] = 0.0;
        }
    }
}

/// The ODE seen by the integrator for fixed modes and torques.
pub(super) struct Sys<'a> {
    pub(super) c: &'a Consts,
    pub(super) modes: [JointMode; 2],
    pub(super) tau: [f64; 2],
    pub(super) nev: usize,
    pub(super) norm_dim: usize,
    pub(super) dyn_events: bool,
    /// Both joints without modes: which are flexible (`Robot::advance` then integrates
    /// the [`Smooth`] system).
    pub(super) smooth: Option<[bool; 2]>,
}

impl<'a> Sys<'a> {
    pub(super) fn new(c: &'a Consts, modes: [JointMode; 2], tau: [f64; 2]) -> Self {
        let has_events = modes
            .iter()
            .any(|m| !matches!(m, JointMode::Rigid | JointMode::Flexible));
        let dyn_events = modes.iter().any(|m| {
            matches!(
                m,
                JointMode::Stuck | JointMode::ContactPos | JointMode::ContactNeg
            )
        });
        let norm_dim = 4 + 2 * modes.iter().filter(|m| m.separate()).count();
        let smooth = match modes {
            [
                JointMode::Rigid | JointMode::Flexible,
                JointMode::Rigid | JointMode::Flexible,
            ] => Some(modes.map(|m| m == JointMode::Flexible)),
            _ => None,
        };
        Sys {
            c,
            modes,
            tau,
            nev: if has_events { 4 } else { 0 },
            norm_dim,
            dyn_events,
            smooth,
        }
    }
}

impl OdeSystem<8> for Sys<'_> {
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64; 8], dx: &mut [f64; 8]) {
        let d = dynamics(self.c, &self.modes, x, self.tau);
        dx[IQ] = x[IDQ];
        dx[IQ + 1] = x[IDQ + 1];
        dx[IDQ] = d.ddq[0];
        dx[IDQ + 1] = d.ddq[1];
        for i in 0..2 {
            if self.modes[i].separate() {
                dx[ID + i] = x[IW + i] - x[IDQ + i];
                dx[IW + i] = d.ddqm[i];
            } else if self.modes[i].contact_side().is_some() {
                // Contact: the gap is fixed, the motor velocity follows the link's
                // (bit-identically: same increments from the same value).
                dx[ID + i] = 0.0;
                dx[IW + i] = d.ddq[i];
            } else {
                // Locked motor: its state is slaved to the link (set at mode changes).
                dx[ID + i] = 0.0;
                dx[IW + i] = 0.0;
            }
        }
    }

    fn n_events(&self) -> usize {
        self.nev
    }

    fn events(&self, _t: f64, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        self.event_functions(x, g);
    }

    fn norm_dim(&self) -> usize {
        self.norm_dim
    }
}

/// A [`Sys`] whose joints have no modes, with the right-hand side [`smooth_rhs`] (rigid
/// or flexible joint `i` as `Fi`): `Robot::advance` integrates it instead of the `Sys`,
/// so that the integrator is compiled for it, without a dispatch per evaluation, and the
/// generic path stays as it is. No events (joints without modes have none).
pub(super) struct Smooth<'s, 'a, const F0: bool, const F1: bool>(pub(super) &'s Sys<'a>);

impl<const F0: bool, const F1: bool> OdeSystem<8> for Smooth<'_, '_, F0, F1> {
    #[inline]
    fn rhs(&self, _t: f64, x: &[f64; 8], dx: &mut [f64; 8]) {
        smooth_rhs::<F0, F1>(self.0.c, x, self.0.tau, dx);
    }

    fn n_events(&self) -> usize {
        self.0.nev
    }

    fn events(&self, t: f64, x: &[f64; 8], g: &mut [f64; MAX_EVENTS]) {
        self.0.events(t, x, g);
    }

    fn norm_dim(&self) -> usize {
        self.0.norm_dim
    }

    /// Two rigid joints: the motor components (`ID..`, `IW..`) have the derivative
    /// `+0.0` and `smooth_rhs` does not read them, so the integrator works on
    /// `[q, dq]` only (bit-identical: it skips sums of zeros).
    const ACTIVE: usize = if F0 || F1 { 8 } else { ID };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::params::RobotParams;
    use crate::robot::testutil::{MODELS, modes_of, uniform};

    /// The fast path of `Sys::rhs` (joints without modes) is bit-identical to the generic
    /// one, for every pair of rigid and flexible joints, coupled and decoupled, with and
    /// without gravity, over many states (zeros and signed zeros included); joints with
    /// modes take the generic path.
    #[test]
    fn smooth_rhs_is_bit_identical_to_the_generic_rhs() {
        use JointMode::*;
        let models = MODELS;
        let mut next = uniform(0x2545_f491_4f6c_dd1du64);
        let mut fast_pairs = 0;
        for m0 in models {
            for m1 in models {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    let c = Consts::new(&p);
                    for &mode0 in &modes_of(m0) {
                        for &mode1 in &modes_of(m1) {
                            let probe = Sys::new(&c, [mode0, mode1], [0.0; 2]);
                            let smooth = |m| matches!(m, Rigid | Flexible);
                            assert_eq!(probe.smooth.is_some(), smooth(mode0) && smooth(mode1));
                            if probe.smooth.is_none() {
                                continue;
                            }
                            fast_pairs += 1;
                            for n in 0..500 {
                                let tau = if n % 50 == 0 {
                                    [0.0, -0.0]
                                } else {
                                    [10.0 * next(), 10.0 * next()]
                                };
                                let sys = Sys::new(&c, [mode0, mode1], tau);
                                let x: [f64; 8] = std::array::from_fn(|i| {
                                    if n % 50 == 1 {
                                        -0.0
                                    } else if i < 2 {
                                        3.0 * next()
                                    } else {
                                        20.0 * next() * next()
                                    }
                                });
                                let (mut fast, mut generic) = ([0.0; 8], [0.0; 8]);
                                match sys.smooth {
                                    Some([false, false]) => {
                                        Smooth::<false, false>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([false, true]) => {
                                        Smooth::<false, true>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([true, false]) => {
                                        Smooth::<true, false>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    Some([true, true]) => {
                                        Smooth::<true, true>(&sys).rhs(0.0, &x, &mut fast)
                                    }
                                    None => unreachable!(),
                                }
                                sys.rhs(0.0, &x, &mut generic);
                                assert_eq!(
                                    fast.map(f64::to_bits),
                                    generic.map(f64::to_bits),
                                    "{mode0:?}/{mode1:?} decoupled {decoupled} g {g} at {x:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
        assert_eq!(fast_pairs, 4 * 3, "rigid/flexible pairs x 3 plants");
    }
}
