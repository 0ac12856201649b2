//! The outputs of the arm ([`Outputs`]): computed in full by [`Robot::outputs`], or for
//! joints without modes from the torque-independent part prepared once per state
//! ([`PreparedOutputs`]) and kept in an [`OutputsCache`] keyed by the bits of that state;
//! and the energy.

use super::arm::Robot;
use super::dynamics::dynamics;
use super::model::{Consts, ID, IDQ, IQ, IW, rows};
use super::modes::{Hybrid, JointMode};
use super::params::{JointModel, JointParams, RobotParams};
use jointdf_util::det2;

/// Outputs of the arm at one time (docs/fmus.md's Robot2R outputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Link angles (rad) (`q1`, `q2`).
    pub q: [f64; 2],
    /// Link velocities (rad/s) (`dq1`, `dq2`).
    pub dq: [f64; 2],
    /// Link accelerations (rad/s^2) (`ddq1`, `ddq2`) for the given torques (direct
    /// feedthrough); the constrained ones in stick and contact modes.
    pub ddq: [f64; 2],
    /// Motor angles (rad) (`qm1`, `qm2`); equal to `q` for rigid and friction joints.
    pub qm: [f64; 2],
    /// Motor velocities (rad/s) (`dqm1`, `dqm2`).
    pub dqm: [f64; 2],
    /// Kinetic + spring + gravity potential energy (J) (see the module docs).
    pub energy: f64,
    /// Backlash impacts so far (`impacts1`, `impacts2`).
    pub impacts: [i32; 2],
}

impl Outputs {
    /// Every value as its bit pattern (the floats by `to_bits`, so `-0.0 != 0.0` and a
    /// NaN equals itself): for exact comparisons, "the same outputs bit for bit".
    pub fn bit_pattern(&self) -> Vec<u64> {
        let mut v: Vec<u64> = [self.q, self.dq, self.ddq, self.qm, self.dqm]
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect();
        v.push(self.energy.to_bits());
        v.extend(self.impacts.map(|n| u64::from(n as u32)));
        v
    }
}

impl Robot {
    /// Outputs at the current time for the torques `tau`. `ddq` depends directly on `tau`
    /// (direct feedthrough): the modes are first made consistent with these torques
    /// (a stuck joint that `tau` would break away reports its sliding acceleration), as
    /// the next [`advance`](Self::advance) with the same torques will do. Non-finite
    /// torques give non-finite accelerations and leave the rest valid.
    pub fn outputs(&self, tau: [f64; 2]) -> Outputs {
        let c = self.consts();
        // Joints without modes (rigid, flexible) have nothing to settle: no copy then.
        if self.hy.smooth_modes() {
            return outputs_of(&c, &self.hy, tau);
        }
        let mut hy = self.hy.clone();
        if tau.iter().all(|v| v.is_finite()) {
            hy.settle(&c, tau, self.t);
        }
        outputs_of(&c, &hy, tau)
    }

    /// The torque-independent part of [`outputs`](Self::outputs) at the current state,
    /// when no joint has modes (each rigid or flexible): then only `ddq` depends on the
    /// torques, and [`PreparedOutputs::with_tau`] gives `outputs(tau)` bit for bit for
    /// any `tau` at a fraction of the cost. `None` when a joint has modes (friction,
    /// backlash): which mode the joint settles in depends on the torques.
    pub fn prepare_outputs(&self) -> Option<PreparedOutputs> {
        prepare(&self.consts(), &self.hy)
    }

    /// [`outputs`](Self::outputs)`(tau)`, bit for bit, reusing `cache` when it holds the
    /// prepared outputs of exactly this state (see [`OutputsCache`]) and refilling it
    /// otherwise: for joints without modes, a second call at the same state with other
    /// torques only solves for `ddq`. Joints with modes take the full path (and leave
    /// the cache empty).
    pub fn outputs_cached(&self, cache: &mut OutputsCache, tau: [f64; 2]) -> Outputs {
        if let Some((key, prepared)) = &cache.entry
            && key.is_of(self)
        {
            return prepared.with_tau(tau);
        }
        match self.prepare_outputs() {
            Some(prepared) => cache
                .entry
                .insert((Key::of(self), prepared))
                .1
                .with_tau(tau),
            None => {
                cache.entry = None;
                self.outputs(tau)
            }
        }
    }
}

/// The outputs of the arm in the settled hybrid state `hy` for the torques `tau`.
#[inline]
pub(super) fn outputs_of(c: &Consts, hy: &Hybrid, tau: [f64; 2]) -> Outputs {
    let d = dynamics(c, &hy.modes, &hy.x, tau);
    Outputs {
        ddq: d.ddq,
        ..state_outputs(c, hy)
    }
}

/// The outputs that depend on the state only (all but `ddq`, which is 0 here).
#[inline]
fn state_outputs(c: &Consts, hy: &Hybrid) -> Outputs {
    let x = &hy.x;
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let mut qm = q;
    let mut dqm = dq;
    for i in 0..2 {
        if c.j[i].model.has_separate_motor() {
            qm[i] = q[i] + x[ID + i];
            if hy.modes[i].separate() {
                dqm[i] = x[IW + i];
            }
        }
    }
    Outputs {
        q,
        dq,
        ddq: [0.0; 2],
        qm,
        dqm,
        energy: energy(c, hy),
        impacts: hy.impacts.map(|n| i32::try_from(n).unwrap_or(i32::MAX)),
    }
}

/// The part of [`Robot::outputs`] that does not depend on the torques, for joints
/// without modes (each rigid or flexible), from [`Robot::prepare_outputs`]: every output
/// but `ddq`, and what [`dynamics`] computes for `ddq` before the torques enter, i.e. the
/// link inertia `M(q)`, its determinant, and `-(c + g)` (plus `Km_i (qm_i - q_i)` at a
/// flexible joint, where the motor torque does not reach the link directly).
/// [`with_tau`](Self::with_tau) adds the torques of the rigid joints and solves for
/// `ddq` with the same floating-point operations in the same order as `outputs`: its
/// outputs are bit-identical to `outputs(tau)` of the robot it was prepared from (tested).
///
/// It belongs to the state it was prepared from; advancing the robot makes it stale.
/// [`Robot::outputs_cached`] keeps one keyed by that state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedOutputs {
    /// The outputs, `ddq` 0.
    rest: Outputs,
    /// `M(q)` as `[M11, M12, M22]`.
    m: [f64; 3],
    /// `M11 M22 - M12^2`.
    det: f64,
    /// The right-hand side of `M q'' = b` without the motor torques of rigid joints.
    b: [f64; 2],
    /// Which joints are rigid (their motor torque adds to `b`).
    rigid: [bool; 2],
}

impl PreparedOutputs {
    /// The outputs for the torques `tau`: bit-identical to [`Robot::outputs`]`(tau)` of
    /// the robot in the state this was prepared from.
    #[inline]
    pub fn with_tau(&self, tau: [f64; 2]) -> Outputs {
        // As `dynamics` for these modes: `b_i = -bias_i + tau_i` (rigid) or
        // `-bias_i + Km_i d_i` (flexible, in `self.b`), then the 2x2 solve.
        let a = &self.m;
        let mut b = self.b;
        for i in 0..2 {
            if self.rigid[i] {
                b[i] += tau[i];
            }
        }
        let det = self.det;
        Outputs {
            ddq: [
                (a[2] * b[0] - a[1] * b[1]) / det,
                (a[0] * b[1] - a[1] * b[0]) / det,
            ],
            ..self.rest
        }
    }
}

/// [`PreparedOutputs`] of the hybrid state `hy`; `None` if a joint has modes.
fn prepare(c: &Consts, hy: &Hybrid) -> Option<PreparedOutputs> {
    let x = &hy.x;
    let q = [x[IQ], x[IQ + 1]];
    let dq = [x[IDQ], x[IDQ + 1]];
    let mut rigid = [false; 2];
    let (m, bias) = c.mass_bias(q, dq);
    let mut b = [-bias[0], -bias[1]];
    for i in 0..2 {
        match hy.modes[i] {
            JointMode::Rigid => rigid[i] = true,
            JointMode::Flexible => b[i] += c.j[i].km * x[ID + i],
            _ => return None,
        }
    }
    Some(PreparedOutputs {
        rest: state_outputs(c, hy),
        m,
        det: det2(&rows(&m)),
        b,
        rigid,
    })
}

/// A memo of [`Robot::prepare_outputs`] for [`Robot::outputs_cached`]: the prepared
/// outputs of one robot state, with the bits of everything they were computed from
/// (the continuous state, the modes, the impact counts and the parameters that enter
/// the outputs). It answers only for a robot that matches these bits, so it cannot be
/// stale, whatever robot it is used with (a clone, a restored or deserialized one, one
/// with other parameters). Empty by default; not serialized (rebuilt on first use).
#[derive(Clone, Debug, Default)]
pub struct OutputsCache {
    entry: Option<(Key, PreparedOutputs)>,
}

impl OutputsCache {
    /// Whether it holds prepared outputs (of some state).
    pub fn is_filled(&self) -> bool {
        self.entry.is_some()
    }

    /// Forgets the prepared outputs.
    pub fn clear(&mut self) {
        self.entry = None;
    }
}

/// What the outputs of a robot whose joints have no modes are a function of, as bits
/// (`==` on `f64` would take `-0.0` for `0.0`): not the time, the last event, the
/// solver's memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Key {
    x: [u64; 8],
    modes: [JointMode; 2],
    impacts: [u32; 2],
    params: ParamsKey,
}

/// The parameters that enter the outputs of joints without modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ParamsKey {
    /// `m1, m2, r1, r2, J1m, J2m, J1g, J2g, g, Km1, Km2`.
    values: [u64; 11],
    models: [JointModel; 2],
    decoupled: bool,
}

impl ParamsKey {
    #[inline]
    fn of(p: &RobotParams) -> Self {
        // Every field is named: a new parameter must be put in the key or said not to
        // enter the outputs (`outputs_cache_key_holds_every_parameter_of_the_outputs`
        // checks both).
        let RobotParams {
            m1,
            m2,
            r1,
            r2,
            j1m,
            j2m,
            j1g,
            j2g,
            g,
            joints: [j0, j1],
            decoupled,
            // The initial state and the solver settings.
            q0: _,
            dq0: _,
            solver: _,
        } = p;
        let joint = |j: &JointParams| {
            // Friction and backlash constants (no joint of a key has these models) and
            // the motor damping (it enters the motor acceleration only).
            let JointParams {
                model,
                km,
                kc: _,
                bv: _,
                fs: _,
                h: _,
                eps: _,
                bm: _,
            } = j;
            (*model, *km)
        };
        let ((model0, km0), (model1, km1)) = (joint(j0), joint(j1));
        ParamsKey {
            values: [*m1, *m2, *r1, *r2, *j1m, *j2m, *j1g, *j2g, *g, km0, km1].map(f64::to_bits),
            models: [model0, model1],
            decoupled: *decoupled,
        }
    }
}

impl Key {
    fn of(robot: &Robot) -> Self {
        Key {
            x: robot.hy.x.map(f64::to_bits),
            modes: robot.hy.modes,
            impacts: robot.hy.impacts,
            params: ParamsKey::of(&robot.params),
        }
    }

    /// `*self == Key::of(robot)`, the state first (after a step the first angle
    /// differs), without building the key.
    #[inline]
    fn is_of(&self, robot: &Robot) -> bool {
        let hy = &robot.hy;
        self.x.iter().zip(&hy.x).all(|(k, x)| *k == x.to_bits())
            && self.modes == hy.modes
            && self.impacts == hy.impacts
            && self.params == ParamsKey::of(&robot.params)
    }
}

fn energy(c: &Consts, hy: &Hybrid) -> f64 {
    let x = &hy.x;
    let dq = [x[IDQ], x[IDQ + 1]];
    let m = c.mass(x[IQ + 1]);
    let mut e = 0.5 * (m[0] * dq[0] * dq[0] + 2.0 * m[1] * dq[0] * dq[1] + m[2] * dq[1] * dq[1]);
    for i in 0..2 {
        let jc = &c.j[i];
        if jc.model.has_separate_motor() {
            let w = if hy.modes[i].separate() {
                x[IW + i]
            } else {
                dq[i]
            };
            e += 0.5 * jc.jm * w * w;
        }
        if jc.model == JointModel::Flexible {
            e += 0.5 * jc.km * x[ID + i] * x[ID + i];
        }
    }
    e + c.potential([x[IQ], x[IQ + 1]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::testutil::{MODELS, modes_of, uniform};

    /// `prepare_outputs` + `with_tau` (and `outputs_cached`) give `outputs(tau)` bit for
    /// bit, for every pair of rigid and flexible joints, coupled and decoupled, with and
    /// without gravity, over many states (signed zeros, angles where `sin`/`cos` vanish)
    /// and torques (signed zeros, huge, infinite and NaN ones, several per state as a
    /// master sets them); joints with modes (friction, backlash) get no prepared outputs
    /// and `outputs_cached` takes the full path with the settling (a stuck joint the
    /// torque breaks away reports its sliding acceleration), leaving the cache empty.
    #[test]
    fn prepared_outputs_are_bit_identical_to_outputs() {
        use JointMode::*;
        let models = MODELS;
        let mut next = uniform(0x9e37_79b9_7f4a_7c15u64);
        let special = [
            0.0,
            -0.0,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
        ];
        let (mut checked, mut full_path) = (0usize, 0usize);
        for m0 in models {
            for m1 in models {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81), (true, 9.81)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    p.m2 = 6.25 * (1.0 + 0.5 * next());
                    p.joints[1].km = 2e4 * (1.0 + 0.5 * next());
                    let mut robot = Robot::new(p).unwrap();
                    let mut cache = OutputsCache::default();
                    for &mode0 in &modes_of(m0) {
                        for &mode1 in &modes_of(m1) {
                            let smooth = matches!(mode0, Rigid | Flexible)
                                && matches!(mode1, Rigid | Flexible);
                            for n in 0..300 {
                                robot.hy.modes = [mode0, mode1];
                                robot.hy.impacts = [n % 3, n % 5];
                                robot.hy.x = std::array::from_fn(|i| match n % 40 {
                                    0 => -0.0,
                                    1 => 0.0,
                                    2 if i < 2 => special[(i + n as usize / 40) % 5],
                                    _ if i < 2 => 3.0 * next(),
                                    _ => 20.0 * next() * next(),
                                });
                                let prepared = robot.prepare_outputs();
                                assert_eq!(prepared.is_some(), smooth, "{mode0:?}/{mode1:?}");
                                for k in 0..4 {
                                    let tau = match (n + k) % 37 {
                                        0 => [0.0, -0.0],
                                        1 => [-0.0, 0.0],
                                        2 => [f64::INFINITY, 1.0],
                                        3 => [f64::NAN, f64::NEG_INFINITY],
                                        4 => [1e300, -1e300],
                                        _ => [10.0 * next(), 10.0 * next()],
                                    };
                                    let want = Outputs::bit_pattern(&robot.outputs(tau));
                                    let what = format!(
                                        "{mode0:?}/{mode1:?} decoupled {decoupled} g {g} \
                                         x {:?} tau {tau:?}",
                                        robot.hy.x
                                    );
                                    if let Some(p) = &prepared {
                                        assert_eq!(
                                            Outputs::bit_pattern(&p.with_tau(tau)),
                                            want,
                                            "{what}"
                                        );
                                    }
                                    let got = robot.outputs_cached(&mut cache, tau);
                                    assert_eq!(Outputs::bit_pattern(&got), want, "cached: {what}");
                                    assert_eq!(cache.is_filled(), smooth, "{what}");
                                    if smooth {
                                        checked += 1;
                                    } else {
                                        full_path += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        // 4 smooth pairs x 4 plants x 300 states x 4 torques.
        assert_eq!(checked, 4 * 4 * 300 * 4);
        assert!(full_path > 0);
    }

    /// The key of `OutputsCache` holds every parameter the outputs of joints without
    /// modes depend on: perturbing a parameter of the key changes the key (and the
    /// cached outputs stay those of the perturbed robot); perturbing any other leaves
    /// the outputs bit-identical, over many states and torques.
    #[test]
    fn outputs_cache_key_holds_every_parameter_of_the_outputs() {
        type Perturb = fn(&mut RobotParams);
        #[rustfmt::skip]
        let fields: [(&str, bool, Perturb); 37] = [
            ("m1", true, |p| p.m1 = p.m1 * 1.37 + 0.1),
            ("m2", true, |p| p.m2 = p.m2 * 1.37 + 0.1),
            ("r1", true, |p| p.r1 = p.r1 * 1.37 + 0.1),
            ("r2", true, |p| p.r2 = p.r2 * 1.37 + 0.1),
            ("j1m", true, |p| p.j1m = p.j1m * 1.37 + 0.1),
            ("j2m", true, |p| p.j2m = p.j2m * 1.37 + 0.1),
            ("j1g", true, |p| p.j1g = p.j1g * 1.37 + 0.1),
            ("j2g", true, |p| p.j2g = p.j2g * 1.37 + 0.1),
            ("g", true, |p| p.g = p.g * 1.37 + 0.1),
            ("g sign of zero", true, |p| p.g = -p.g),
            ("decoupled", true, |p| p.decoupled = !p.decoupled),
            ("model1", true, |p| p.joints[0].model = swap(p.joints[0].model)),
            ("model2", true, |p| p.joints[1].model = swap(p.joints[1].model)),
            ("km1", true, |p| p.joints[0].km = p.joints[0].km * 1.37 + 0.1),
            ("km2", true, |p| p.joints[1].km = p.joints[1].km * 1.37 + 0.1),
            ("kc1", false, |p| p.joints[0].kc = p.joints[0].kc * 1.37 + 0.1),
            ("kc2", false, |p| p.joints[1].kc = p.joints[1].kc * 1.37 + 0.1),
            ("bv1", false, |p| p.joints[0].bv = p.joints[0].bv * 1.37 + 0.1),
            ("bv2", false, |p| p.joints[1].bv = p.joints[1].bv * 1.37 + 0.1),
            ("fs1", false, |p| p.joints[0].fs = p.joints[0].fs * 1.37 + 0.1),
            ("fs2", false, |p| p.joints[1].fs = p.joints[1].fs * 1.37 + 0.1),
            ("h1", false, |p| p.joints[0].h = p.joints[0].h * 1.37 + 0.1),
            ("h2", false, |p| p.joints[1].h = p.joints[1].h * 1.37 + 0.1),
            ("eps1", false, |p| p.joints[0].eps *= 0.5),
            ("eps2", false, |p| p.joints[1].eps *= 0.5),
            ("bm1", false, |p| p.joints[0].bm = p.joints[0].bm * 1.37 + 0.1),
            ("bm2", false, |p| p.joints[1].bm = p.joints[1].bm * 1.37 + 0.1),
            ("q1_0", false, |p| p.q0[0] = p.q0[0] * 1.37 + 0.1),
            ("q2_0", false, |p| p.q0[1] = p.q0[1] * 1.37 + 0.1),
            ("dq1_0", false, |p| p.dq0[0] = p.dq0[0] * 1.37 + 0.1),
            ("dq2_0", false, |p| p.dq0[1] = p.dq0[1] * 1.37 + 0.1),
            ("rtol", false, |p| p.solver.rtol *= 0.5),
            ("atol", false, |p| p.solver.atol *= 0.5),
            ("h_max", false, |p| p.solver.h_max *= 0.5),
            ("max_steps", false, |p| p.solver.max_steps += 1),
            ("kc1 to -0", false, |p| p.joints[0].kc = -0.0),
            ("bm2 to -0", false, |p| p.joints[1].bm = -0.0),
        ];
        fn swap(m: JointModel) -> JointModel {
            match m {
                JointModel::Rigid => JointModel::Flexible,
                _ => JointModel::Rigid,
            }
        }
        let mut seed = 0x5851_f42d_4c95_7f2du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let smooth = [JointModel::Rigid, JointModel::Flexible];
        let mut sensitive = vec![false; fields.len()];
        for m0 in smooth {
            for m1 in smooth {
                for (decoupled, g) in [(false, 0.0), (true, 0.0), (false, 9.81), (true, -0.0)] {
                    let mut p = RobotParams::default();
                    p.joints[0].model = m0;
                    p.joints[1].model = m1;
                    p.decoupled = decoupled;
                    p.g = g;
                    let mut base = Robot::new(p).unwrap();
                    for _ in 0..40 {
                        base.hy.x = std::array::from_fn(|i| {
                            if i < 2 {
                                3.0 * next()
                            } else {
                                20.0 * next() * next()
                            }
                        });
                        let tau = [10.0 * next(), 10.0 * next()];
                        for (k, (name, in_key, perturb)) in fields.iter().enumerate() {
                            let mut other = base.clone();
                            perturb(&mut other.params);
                            // The modes follow the models (as a new robot's would).
                            other.hy.modes =
                                other.params.joints.each_ref().map(|j| match j.model {
                                    JointModel::Flexible => JointMode::Flexible,
                                    _ => JointMode::Rigid,
                                });
                            let want = Outputs::bit_pattern(&other.outputs(tau));
                            let mut cache = OutputsCache::default();
                            base.outputs_cached(&mut cache, tau);
                            let got = Outputs::bit_pattern(&other.outputs_cached(&mut cache, tau));
                            assert_eq!(got, want, "{name}");
                            let same_key = Key::of(&other) == Key::of(&base);
                            assert_eq!(Key::of(&base).is_of(&other), same_key, "{name}");
                            assert!(Key::of(&other).is_of(&other), "{name}");
                            if *in_key {
                                assert!(!same_key, "{name} is not in the key");
                                sensitive[k] |= want != Outputs::bit_pattern(&base.outputs(tau));
                            } else {
                                assert!(same_key, "{name}");
                                assert_eq!(
                                    want,
                                    Outputs::bit_pattern(&base.outputs(tau)),
                                    "{name} is not in the key but changes the outputs"
                                );
                            }
                        }
                    }
                }
            }
        }
        // Each parameter of the key does change the outputs somewhere (but the sign of
        // a zero gravity, which only has to change the key).
        for (k, (name, in_key, _)) in fields.iter().enumerate() {
            if *in_key && *name != "g sign of zero" {
                assert!(sensitive[k], "{name} never changed the outputs");
            }
        }
    }

    /// A stuck friction joint that the torque breaks away: `outputs_cached` reports the
    /// sliding acceleration of the settled mode (the full path), as `outputs` does, and
    /// it differs from the stuck one.
    #[test]
    fn outputs_cached_settles_joints_with_modes() {
        let mut p = RobotParams::default();
        p.joints[0].model = JointModel::Friction;
        let robot = Robot::new(p).unwrap();
        assert_eq!(robot.modes()[0], JointMode::Stuck);
        let mut cache = OutputsCache::default();
        for tau in [[1.0, 0.0], [50.0, 0.0], [-50.0, 3.0], [2.0, 0.0]] {
            let want = robot.outputs(tau);
            let got = robot.outputs_cached(&mut cache, tau);
            assert_eq!(Outputs::bit_pattern(&got), Outputs::bit_pattern(&want));
            assert!(!cache.is_filled());
            let breaks_away = tau[0].abs() > robot.params().joints[0].fs;
            assert_eq!(got.ddq[0] != 0.0, breaks_away, "{tau:?}: {got:?}");
        }
    }
}
