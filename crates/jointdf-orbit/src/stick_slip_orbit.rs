//! Stick-slip ("hunting") orbits of a friction joint with stiction under a PID
//! ([`StickSlipLoop`]): fixed points of the map between breakaways, solved as the rattle
//! orbits are (Newton on the fixed point of a half map, multipliers of the map).
//!
//! # The map
//!
//! The section is the breakaway: the joint has been stuck at `e_t = e_b` while the
//! integral wound up, and `|hold|` has just reached `Fs` on the side `sgn(e_b)`. There
//! the joint's integral is fixed by `hold = sgn(e_b) Fs`, so the unknowns are `e_b` alone
//! for the decoupled joint, and `(e_b, z_o, e_o, v_o)` on the coupled arm (the other
//! joint's state). The half map `H` runs the exact flow: slip, stop (and, when
//! `|hold| > Fs` at the stop, the slip that reverses it), stick, the next breakaway. A map
//! between stops instead has the same nontrivial multipliers and one exact 0 more (the
//! stick collapses the integral onto the breakaway level); the breakaway section leaves
//! that 0 out.
//!
//! The loop is odd (references 0, no gravity), so the hunting orbit that alternates
//! sides is a fixed point of `P(u) = -H(u)`: one stop per half period, `e_b -> -e_b`,
//! every state negated. A one-sided creep (`H(e) = e'` with `e'` of the sign of `e`) has
//! no fixed point (every step moves the joint): it ends in an alternating orbit or at
//! rest. Seeds come from a scan of the one-dimensional map (the other joint at rest at
//! the breakaway) over `e_b` on a log grid: each sign change of `-H(e) - e` is refined by
//! the crate's damped Newton ([`shoot`] on [`Problem::Period`] of the map as a flow), and
//! its multipliers are the eigenvalues of the map's central-difference Jacobian there,
//! computed at two difference steps (their difference the error: a verdict only beyond
//! it).
//!
//! # No orbit
//!
//! With `Fs = Kc` (pure Coulomb) the breakaway leaves no excess torque: the slip from
//! `(e_b, z_b)` is linear homogeneous in `e_b` (its driver is the integral's rate
//! `Ki e_b`), so `H(e) = r e` exactly while no torque saturates: the steps shrink (or
//! grow) geometrically by `|r|` per stop, and there is no orbit. [`predict`] reports the
//! step ratio `H(e) / e` at the smallest amplitude of the scan (`small_step_ratio`).
use crate::fourier::fundamental_of_samples;
use crate::shoot::{Flow, FlowError, Problem, Settings, Stop, shoot};
use crate::stick_slip::{Mode, Segment, State, StickSlipLoop};
use nalgebra::Complex;

/// Why the map from a breakaway has no next breakaway.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapEnd {
    /// A slip did not stop within `max_slip`: the joint creeps to the reference (or
    /// away) without sticking again.
    SlipsOn,
    /// The joint stuck and did not break away within `max_dwell` (or cannot: no integral
    /// action, `Fs` beyond the torque limit, stuck at the reference).
    StuckForever,
    /// More than 8 slips without sticking.
    TooManySlips,
}

/// The map from one breakaway to the next.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfMap {
    /// The state just past the next breakaway.
    pub x: State,
    /// Time slipping and time stuck [s].
    pub slip: f64,
    pub dwell: f64,
    /// Slips (1: the joint stuck at its first stop).
    pub slips: usize,
    pub segments: Vec<Segment>,
}

/// The scan and the Newton iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct StickSlipSettings {
    /// The scan of `e_b` (log grid) [rad].
    pub e_min: f64,
    pub e_max: f64,
    pub points: usize,
    /// The Newton iteration (on the map's unknowns).
    pub newton: Settings,
    /// Samples of the half period for the fundamental.
    pub samples: usize,
}

impl Default for StickSlipSettings {
    /// `e_b` in `[1e-3, 0.5]` at 40 points; Newton to 1e-12 with steps of 1e-6 relative
    /// (scale 1e-2), 4096 samples per half period.
    fn default() -> Self {
        StickSlipSettings {
            e_min: 1e-3,
            e_max: 0.5,
            points: 40,
            newton: Settings {
                tol: 1e-12,
                max_iterations: 40,
                fd_rel: 1e-6,
                scale: vec![1e-2; 4],
                max_step: 5.0,
                ..Settings::default()
            },
            samples: 4096,
        }
    }
}

/// Stable, unstable, or within the multipliers' error of 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stability {
    Stable,
    Unstable,
    Undecided,
}

impl Stability {
    pub fn as_str(self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
            Stability::Undecided => "undecided",
        }
    }
}

/// A symmetric stick-slip orbit.
#[derive(Clone, Debug, PartialEq)]
pub struct StickSlipOrbit {
    /// The map's unknowns at the fixed point (`e_b`, and the other joint's state).
    pub unknowns: Vec<f64>,
    /// The state at the breakaway on the side `e_b > 0`.
    pub breakaway: State,
    /// Period [s] (two half periods) and frequency `2 pi / T` [rad/s].
    pub period: f64,
    pub frequency: f64,
    /// Amplitude of the fundamental of `e` (the study's measure) and its peak `|e|`.
    pub amplitude: f64,
    pub peak: f64,
    /// Where the joint sticks, `e_b` [rad].
    pub stick_position: f64,
    /// Per half period: time stuck, time slipping [s], slips.
    pub dwell: f64,
    pub slip: f64,
    pub slips_per_half: usize,
    /// The fundamental of the other joint's error (0 decoupled).
    pub other_amplitude: f64,
    /// Multipliers of the half map `P = -H` (decreasing modulus); those of the full
    /// period are their squares.
    pub multipliers: Vec<Complex<f64>>,
    pub max_modulus: f64,
    /// `| |mu|max - |mu|max' |` between difference steps `fd_rel` and `10 fd_rel`.
    pub multiplier_error: f64,
    pub stability: Stability,
    pub iterations: usize,
    pub residual: f64,
}

/// The prediction: the orbits found, else why none.
#[derive(Clone, Debug, PartialEq)]
pub struct StickSlipPrediction {
    pub orbits: Vec<StickSlipOrbit>,
    /// `H(e) / e` at the scan's smallest `e_b` (negative: the steps alternate sides);
    /// with `Fs = Kc` the geometric rate of the steps. `None`: the map failed there.
    pub small_step_ratio: Option<f64>,
    /// When there is no orbit: why.
    pub no_orbit: Option<String>,
}

impl StickSlipLoop {
    /// Number of the map's unknowns: 1 decoupled, 4 on the coupled arm.
    pub fn unknowns_dim(&self) -> usize {
        if self.other.is_some() { 4 } else { 1 }
    }

    /// The breakaway state of the unknowns: `hold = sgn(e_b) Fs` fixes `z_t`. `None`
    /// without integral action, at `e_b = 0`, or when `Fs` is beyond the torque limit
    /// (the joint never breaks away).
    pub fn breakaway_state(&self, u: &[f64]) -> Option<State> {
        let e = u[0];
        if self.pid.ki == 0.0 || e == 0.0 || !e.is_finite() || self.fs >= self.pid.tau_max {
            return None;
        }
        let mut x = [0.0, e, 0.0, 0.0, 0.0, 0.0];
        if self.other.is_some() {
            x[3..6].copy_from_slice(&u[1..4]);
        }
        let tau_o = self.torques(&x)[1];
        x[0] =
            (e.signum() * self.fs + self.m_to / self.m_oo * tau_o - self.pid.kp * e) / self.pid.ki;
        Some(x)
    }

    /// The unknowns of a breakaway state.
    pub fn unknowns(&self, x: &State) -> Vec<f64> {
        if self.other.is_some() {
            vec![x[1], x[3], x[4], x[5]]
        } else {
            vec![x[1]]
        }
    }

    /// From a breakaway state (its slip towards `sgn(hold)`) to the next breakaway, by
    /// the exact flow; else how the motion ended ([`MapEnd`]).
    pub fn half_map(&self, x: &State) -> Result<HalfMap, MapEnd> {
        let mut segments = Vec::new();
        let (mut slip, mut slips) = (0.0, 0);
        let h = self.hold(x);
        if h == 0.0 {
            return Err(MapEnd::StuckForever);
        }
        let mut s = -h.signum();
        let mut x = *x;
        while slips < 8 {
            slips += 1;
            let (xs, t) = self
                .run(Mode::Slip(s), &x, self.numerics.max_slip, &mut segments)
                .ok_or(MapEnd::SlipsOn)?;
            slip += t;
            x = xs;
            x[2] = 0.0;
            let h = self.hold(&x);
            if h.abs() > self.fs {
                s = -h.signum();
                continue;
            }
            let (xb, dwell) = self
                .run(Mode::Stuck, &x, self.numerics.max_dwell, &mut segments)
                .ok_or(MapEnd::StuckForever)?;
            return Ok(HalfMap {
                x: xb,
                slip,
                dwell,
                slips,
                segments,
            });
        }
        Err(MapEnd::TooManySlips)
    }

    /// `P(u) = -H(u)` on the unknowns, with the half map.
    pub fn symmetric_map(&self, u: &[f64]) -> Result<(Vec<f64>, HalfMap), MapEnd> {
        let hm = self.half_map(&self.breakaway_state(u).ok_or(MapEnd::StuckForever)?)?;
        let v = self.unknowns(&hm.x).iter().map(|v| -v).collect();
        Ok((v, hm))
    }
}

/// The symmetric map as a [`Flow`] for [`shoot`]'s period map (the duration ignored).
struct MapFlow<'a>(&'a StickSlipLoop);

impl Flow for MapFlow<'_> {
    fn dim(&self) -> usize {
        self.0.unknowns_dim()
    }
    fn advance(&self, u: &[f64], _t0: f64, _duration: f64) -> Result<Vec<f64>, FlowError> {
        self.0
            .symmetric_map(u)
            .map(|(v, _)| v)
            .map_err(|e| FlowError(format!("no next breakaway from {u:?}: {e:?}")))
    }
    fn autonomous(&self) -> bool {
        false
    }
}

/// The stick-slip orbits of `lp`: a scan of the one-dimensional map, Newton from each
/// sign change, the distinct converged orbits (decreasing amplitude).
pub fn predict(lp: &StickSlipLoop, s: &StickSlipSettings) -> StickSlipPrediction {
    let n = lp.unknowns_dim();
    let seed = |e: f64| {
        let mut u = vec![0.0; n];
        u[0] = e;
        u
    };
    let grid: Vec<f64> = (0..s.points)
        .map(|k| s.e_min * (s.e_max / s.e_min).powf(k as f64 / (s.points - 1).max(1) as f64))
        .collect();
    let g: Vec<Result<f64, MapEnd>> = grid
        .iter()
        .map(|&e| lp.symmetric_map(&seed(e)).map(|(v, _)| v[0] - e))
        .collect();
    let small_step_ratio = g[0].ok().map(|g0| -(g0 + grid[0]) / grid[0]);
    let mut orbits: Vec<StickSlipOrbit> = Vec::new();
    for k in 1..grid.len() {
        let (Ok(a), Ok(b)) = (g[k - 1], g[k]) else {
            continue;
        };
        if a.signum() == b.signum() {
            continue;
        }
        // the secant root as the seed
        let e0 = grid[k - 1] - a * (grid[k] - grid[k - 1]) / (b - a);
        if let Some(o) = solve(lp, &seed(e0), s)
            && !orbits
                .iter()
                .any(|p| (p.stick_position - o.stick_position).abs() <= 1e-6 * o.stick_position)
        {
            orbits.push(o);
        }
    }
    orbits.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    let no_orbit = orbits
        .is_empty()
        .then(|| no_orbit_reason(lp, small_step_ratio, &g));
    StickSlipPrediction {
        orbits,
        small_step_ratio,
        no_orbit,
    }
}

fn no_orbit_reason(lp: &StickSlipLoop, ratio: Option<f64>, g: &[Result<f64, MapEnd>]) -> String {
    if lp.pid.ki == 0.0 {
        return "no integral action: the joint stays stuck at its first stop".into();
    }
    if lp.fs >= lp.pid.tau_max {
        return format!(
            "Fs = {} >= tau_max = {}: the joint never breaks away",
            lp.fs, lp.pid.tau_max
        );
    }
    if let Some(Err(e)) = g.first().filter(|_| g.iter().all(Result::is_err)) {
        return format!(
            "no next breakaway from any e_b of the scan ({e:?}): the joint creeps to the \
             reference in one slip and stays there, the motion converges without stick-slip"
        );
    }
    match ratio {
        Some(r) if r.abs() < 1.0 => format!(
            "no fixed point of the half map: the stick-slip steps shrink by |H(e)/e| = {:.4} per stop ({}), the motion converges",
            r.abs(),
            if r < 0.0 {
                "alternating sides"
            } else {
                "one-sided"
            }
        ),
        Some(r) => format!(
            "no fixed point of the half map: the steps grow by |H(e)/e| = {:.4} per stop",
            r.abs()
        ),
        None => "no fixed point of the half map on the scan".into(),
    }
}

/// Newton from `u0`, then the orbit's figures and multipliers.
pub fn solve(lp: &StickSlipLoop, u0: &[f64], s: &StickSlipSettings) -> Option<StickSlipOrbit> {
    let flow = MapFlow(lp);
    let problem = Problem::Period {
        period: 1.0,
        t0: 0.0,
    };
    let o = shoot(&flow, &problem, u0, &s.newton);
    if o.stop != Stop::Converged || o.x0[0].is_nan() || o.x0[0] <= 0.0 {
        return None;
    }
    let mu = o.multipliers?;
    // the multipliers again at ten times the difference step: their error
    let coarse = Settings {
        fd_rel: 10.0 * s.newton.fd_rel,
        ..s.newton.clone()
    };
    let err = shoot(&flow, &problem, &o.x0, &coarse)
        .multipliers
        .map_or(f64::INFINITY, |m| (m.max_modulus - mu.max_modulus).abs());
    let stability = if mu.max_modulus + err < 1.0 {
        Stability::Stable
    } else if mu.max_modulus - err > 1.0 {
        Stability::Unstable
    } else {
        Stability::Undecided
    };
    let x = lp.breakaway_state(&o.x0)?;
    let hm = lp.half_map(&x).ok()?;
    let half = hm.slip + hm.dwell;
    let et = sample(lp, &hm.segments, half, s.samples, 1);
    let eo = sample(lp, &hm.segments, half, s.samples, 4);
    let full =
        |v: Vec<f64>| -> Vec<f64> { v.iter().copied().chain(v.iter().map(|e| -e)).collect() };
    let f = fundamental_of_samples(&full(et.clone()));
    let peak = et.iter().fold(x[1].abs(), |m, e| m.max(e.abs()));
    Some(StickSlipOrbit {
        unknowns: o.x0.clone(),
        breakaway: x,
        period: 2.0 * half,
        frequency: std::f64::consts::PI / half,
        amplitude: f.amplitude,
        peak,
        stick_position: x[1],
        dwell: hm.dwell,
        slip: hm.slip,
        slips_per_half: hm.slips,
        other_amplitude: fundamental_of_samples(&full(eo)).amplitude,
        multipliers: mu.all.clone(),
        max_modulus: mu.max_modulus,
        multiplier_error: err,
        stability,
        iterations: o.iterations,
        residual: o.residual,
    })
}

/// Component `c` of the state along the segments, at `n` equally spaced times over
/// `[0, total)`, by the exact flow of each segment.
pub fn sample(lp: &StickSlipLoop, segs: &[Segment], total: f64, n: usize, c: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    let (mut k, mut t0) = (0, 0.0);
    for i in 0..n {
        let t = total * i as f64 / n as f64;
        while k + 1 < segs.len() && t >= t0 + segs[k].duration {
            t0 += segs[k].duration;
            k += 1;
        }
        let sg = &segs[k];
        out.push(lp.flow(sg.mode, sg.sat, &sg.x0, t - t0)[c]);
    }
    out
}
