//! The stepper [`Dopri5`]: its settings and the memory carried between calls, the
//! check of a restored solver, the integration loop with Hairer's PI step-size
//! controller, the stages of one step and the initial step-size guess.

use super::tableau::*;
use super::{MAX_EVENTS, OdeSystem, Stats, StopReason};
use crate::memo::LastCall;
use serde::{Deserialize, Serialize};

// Step-size controller (Hairer's DOPRI5 defaults).
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2; // hnew / h >= 0.2
const FAC_MAX: f64 = 10.0; // hnew / h <= 10
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// Embedded Dormand–Prince 5(4) stepper with dense output and event location.
///
/// The public fields are the settings; the private ones the memory carried from one
/// [`integrate`](Self::integrate) call to the next. Cloning a solver clones its memory,
/// so a cloned solver advanced identically gives bit-identical results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dopri5<const N: usize> {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step size.
    pub h_max: f64,
    /// Smallest step size the controller may ask for (a floor of `16 eps |t|` applies too).
    pub h_min: f64,
    /// Default step budget for [`integrate_to`](Self::integrate_to).
    pub max_steps: u32,
    /// Interior points of each accepted step at which the event functions are sampled
    /// (besides both ends), to catch an even number of sign changes inside one step.
    pub event_samples: u32,
    /// Next step size to try (0: not yet chosen).
    h_next: f64,
    /// Previous accepted error, for the PI controller.
    err_old: f64,
    /// `f(t, x)` at the current point, valid until [`invalidate`](Self::invalidate).
    #[serde(with = "opt_array")]
    fsal: Option<[f64; N]>,
    stats: Stats,
    /// `err_old.powf(BETA)`.
    #[serde(skip)]
    beta_pow: LastCall<f64>,
}

/// One accepted step: from `(t, x)` to `(t1, x1)`, of size `h`, `k1 = f(t, x)`.
#[derive(Clone, Copy)]
struct Step<const N: usize> {
    t: f64,
    x: [f64; N],
    t1: f64,
    x1: [f64; N],
    h: f64,
    k1: [f64; N],
}

impl<const N: usize> Dopri5<N> {
    /// A solver with the given tolerances and maximum step size; `h_min = 0` (only the
    /// floating-point floor), `max_steps = 100_000`, 3 event samples per step.
    pub fn new(rtol: f64, atol: f64, h_max: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            h_max,
            h_min: 0.0,
            max_steps: 100_000,
            event_samples: 3,
            h_next: 0.0,
            err_old: 1e-4,
            fsal: None,
            stats: Stats::default(),
            beta_pow: LastCall::default(),
        }
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The step size the next step will try (0 before the first step).
    pub fn next_step(&self) -> f64 {
        self.h_next
    }

    /// Forgets the FSAL derivative: call it whenever the state, the system or its inputs
    /// changed outside the solver (after an event reset, a new input, ...).
    pub fn invalidate(&mut self) {
        self.fsal = None;
    }

    /// Caps the next trial step at `h` (e.g. the predicted duration of a bounce).
    pub fn limit_next_step(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 && (self.h_next <= 0.0 || h < self.h_next) {
            self.h_next = h;
        }
    }

    /// Checks a solver that was not built by [`new`](Self::new) and advanced by
    /// [`integrate`](Self::integrate) (one restored from bytes): its settings those of
    /// `Dopri5::new(rtol, atol, h_max)` with `max_steps`, and its memory what an
    /// integration leaves (the next step size finite and >= 0, the previous error in
    /// `[1e-4, 1]`, the derivative kept for the next step finite).
    pub fn validate(&self, rtol: f64, atol: f64, h_max: f64, max_steps: u32) -> Result<(), String> {
        let mut expected = Dopri5::new(rtol, atol, h_max);
        expected.max_steps = max_steps;
        let settings = |d: &Self| {
            (
                d.rtol.to_bits(),
                d.atol.to_bits(),
                d.h_max.to_bits(),
                d.h_min.to_bits(),
                d.max_steps,
                d.event_samples,
            )
        };
        if settings(self) != settings(&expected) {
            return Err(format!(
                "the solver's settings (rtol {}, atol {}, h_max {}, h_min {}, max_steps {}, \
                 event_samples {}) are not those of the parameters",
                self.rtol, self.atol, self.h_max, self.h_min, self.max_steps, self.event_samples
            ));
        }
        if !(self.h_next.is_finite() && self.h_next >= 0.0) {
            return Err(format!(
                "the solver's next step size {} is not finite and >= 0",
                self.h_next
            ));
        }
        if !(1e-4..=1.0).contains(&self.err_old) {
            return Err(format!(
                "the solver's previous error {} is outside [1e-4, 1]",
                self.err_old
            ));
        }
        if self.fsal.is_some_and(|k| !all_finite(&k)) {
            return Err("the solver's kept derivative is not finite".into());
        }
        Ok(())
    }

    /// Forgets the step-size memory (the next call chooses an initial step again).
    pub fn reset_step_size(&mut self) {
        self.h_next = 0.0;
        self.err_old = 1e-4;
        self.fsal = None;
    }

    /// [`integrate`](Self::integrate) with a fresh budget of `max_steps`.
    pub fn integrate_to<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: &mut f64,
        x: &mut [f64; N],
        t_end: f64,
    ) -> StopReason {
        let mut budget = self.max_steps;
        self.integrate(sys, t, x, t_end, &mut budget)
    }

    /// Advances `(t, x)` towards `t_end`.
    ///
    /// Each trial step (accepted or rejected) takes one unit of `budget`. On return `t`
    /// and `x` hold the last accepted point (or the event point); they are never
    /// non-finite if they were finite on entry. `t == t_end` exactly on
    /// [`StopReason::Reached`].
    pub fn integrate<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: &mut f64,
        x: &mut [f64; N],
        t_end: f64,
        budget: &mut u32,
    ) -> StopReason {
        if !t.is_finite() || !t_end.is_finite() || !all_finite(x) {
            return StopReason::NonFinite;
        }
        if *t >= t_end {
            return StopReason::Reached;
        }
        let Some(mut k1) = self.first_derivative(sys, *t, x) else {
            return StopReason::NonFinite;
        };
        let nev = sys.n_events().min(MAX_EVENTS);
        let mut g0 = [0.0; MAX_EVENTS];
        if nev > 0 {
            sys.events(*t, x, &mut g0);
        }
        if !(self.h_next > 0.0 && self.h_next.is_finite()) {
            self.h_next = self.initial_step(sys, *t, x, &k1);
        }
        let norm_dim = sys.norm_dim().clamp(1, N.max(1)) as f64;
        let mut last_rejected = false;
        let mut k = [[0.0; N]; 7];
        loop {
            let remaining = t_end - *t;
            if remaining <= 0.0 {
                *t = t_end;
                return StopReason::Reached;
            }
            if *budget == 0 {
                return StopReason::Budget;
            }
            let h_prop = self.h_next.min(self.h_max);
            let clipped = remaining <= h_prop;
            let t1 = if clipped { t_end } else { *t + h_prop };
            let h = t1 - *t;
            if h.is_nan() || h <= 0.0 {
                // t + h == t: the step size is below the resolution of t.
                return StopReason::StepTooSmall { h: h_prop };
            }
            *budget -= 1;

            k[0] = k1;
            let mut x1 = *x;
            self.stages(sys, *t, x, h, &mut k, &mut x1);
            let err = Self::error_norm::<S>(self.atol, self.rtol, h, x, &x1, &k, norm_dim);
            let h_floor = self.h_min.max(16.0 * f64::EPSILON * t.abs());

            if !err.is_finite() || !all_finite(&x1) || !all_finite(&k[6]) {
                self.stats.rejected += 1;
                last_rejected = true;
                self.h_next = 0.1 * h;
                if self.h_next < h_floor {
                    return StopReason::NonFinite;
                }
                continue;
            }

            if err > 1.0 {
                self.stats.rejected += 1;
                last_rejected = true;
                self.h_next = h / (err.powf(EXPO1) / SAFE).min(1.0 / FAC_MIN);
                if self.h_next < h_floor {
                    return StopReason::StepTooSmall { h: self.h_next };
                }
                continue;
            }

            self.accept(err, h, h_prop, clipped, last_rejected);
            last_rejected = false;
            if nev > 0 {
                let step = Step {
                    t: *t,
                    x: *x,
                    t1,
                    x1,
                    h,
                    k1,
                };
                if let Some(stop) = self.event_in_step(sys, nev, &step, &k, &mut g0, t, x) {
                    return stop;
                }
            }
            *t = t1;
            *x = x1;
            k1 = k[6];
            self.fsal = Some(k1);
        }
    }

    /// `f(t, x)`: the derivative kept from the last step (FSAL) or a new evaluation;
    /// `None` (and nothing kept) when it is not finite.
    fn first_derivative<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &[f64; N],
    ) -> Option<[f64; N]> {
        let k1 = match self.fsal {
            Some(k) => k,
            None => {
                let mut k = [0.0; N];
                sys.rhs(t, x, &mut k);
                self.stats.rhs_evals += 1;
                k
            }
        };
        if !all_finite(&k1) {
            self.fsal = None;
            return None;
        }
        self.fsal = Some(k1);
        Some(k1)
    }

    /// The scaled RMS norm of the embedded error estimate of a step of size `h` from `x`
    /// to `x1` (Hairer's DOPRI5), over the first `S::ACTIVE` components.
    #[inline]
    fn error_norm<S: OdeSystem<N>>(
        atol: f64,
        rtol: f64,
        h: f64,
        x: &[f64; N],
        x1: &[f64; N],
        k: &[[f64; N]; 7],
        norm_dim: f64,
    ) -> f64 {
        let mut err_sq = 0.0;
        for i in 0..S::ACTIVE.min(N) {
            let e = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
            let sk = atol + rtol * x[i].abs().max(x1[i].abs());
            let r = e / sk;
            err_sq += r * r;
        }
        (err_sq / norm_dim).sqrt()
    }

    /// An accepted step of error `err`: the next step size (the PI controller) and the
    /// error kept for it.
    #[inline]
    fn accept(&mut self, err: f64, h: f64, h_prop: f64, clipped: bool, last_rejected: bool) {
        self.stats.accepted += 1;
        self.h_next = if clipped && h_prop >= self.h_max {
            // min(max(h / fac, h_prop), h_max) is h_max whatever fac: the next step
            // is the largest, without the two powers of the controller (a short
            // communication step of a smooth system: every step of a rigid arm)
            self.h_max
        } else {
            let fac = (err.powf(EXPO1) / self.beta_pow.get(self.err_old, |e| e.powf(BETA)) / SAFE)
                .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            let mut h_new = h / fac;
            if last_rejected {
                h_new = h_new.min(h);
            }
            if clipped {
                // A step shortened to hit t_end says little about the natural step
                // size.
                h_new = h_new.max(h_prop);
            }
            h_new.min(self.h_max)
        };
        self.err_old = err.max(1e-4);
    }

    /// The first event inside the accepted `step` (indicators `g0` at its start, updated
    /// to its end when there is none): `(t, x)` moved to the event point and the stop
    /// reason; `None` when no indicator changed sign.
    #[allow(clippy::too_many_arguments)]
    fn event_in_step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        nev: usize,
        step: &Step<N>,
        k: &[[f64; N]; 7],
        g0: &mut [f64; MAX_EVENTS],
        t: &mut f64,
        x: &mut [f64; N],
    ) -> Option<StopReason> {
        let Step {
            t: t0,
            x: ref x0,
            t1,
            x1,
            h,
            k1,
        } = *step;
        let mut g1 = [0.0; MAX_EVENTS];
        sys.events(t1, &x1, &mut g1);
        let Some((index, theta)) = self.locate(sys, nev, t0, x0, &x1, h, k, g0, &g1) else {
            *g0 = g1;
            return None;
        };
        self.stats.events += 1;
        let (t_ev, x_ev) = if theta >= 1.0 {
            (t1, x1)
        } else {
            let h_ev = theta * h;
            let mut x_ev = *x0;
            let mut kk = [[0.0; N]; 7];
            kk[0] = k1;
            self.stages(sys, t0, x0, h_ev, &mut kk, &mut x_ev);
            (t0 + h_ev, x_ev)
        };
        if all_finite(&x_ev) {
            *t = t_ev;
            *x = x_ev;
        } else {
            // Cannot happen with a finite accepted step; keep the safe side.
            *t = t1;
            *x = x1;
        }
        self.fsal = None;
        Some(StopReason::Event { index, t: *t })
    }

    /// The six new stages of one step of size `h` from `(t, x)` with `k[0] = f(t, x)`;
    /// writes the 5th-order solution into `x1` and `f(t + h, x1)` into `k[6]`.
    #[inline]
    fn stages<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &[f64; N],
        h: f64,
        k: &mut [[f64; N]; 7],
        x1: &mut [f64; N],
    ) {
        // Components from `S::ACTIVE` on keep their value (`x1` comes in as a copy of `x`).
        let n = S::ACTIVE.min(N);
        let mut xs = *x;
        for i in 0..n {
            xs[i] = x[i] + h * A21 * k[0][i];
        }
        sys.rhs(t + C2 * h, &xs, &mut k[1]);
        for i in 0..n {
            xs[i] = x[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        sys.rhs(t + C3 * h, &xs, &mut k[2]);
        for i in 0..n {
            xs[i] = x[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        sys.rhs(t + C4 * h, &xs, &mut k[3]);
        for i in 0..n {
            xs[i] = x[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        sys.rhs(t + C5 * h, &xs, &mut k[4]);
        for i in 0..n {
            xs[i] = x[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        sys.rhs(t + h, &xs, &mut k[5]);
        for i in 0..n {
            x1[i] = x[i]
                + h * (A71 * k[0][i]
                    + A73 * k[2][i]
                    + A74 * k[3][i]
                    + A75 * k[4][i]
                    + A76 * k[5][i]);
        }
        sys.rhs(t + h, x1, &mut k[6]);
        self.stats.rhs_evals += 6;
    }

    /// Hairer's initial step-size guess.
    fn initial_step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &[f64; N],
        f0: &[f64; N],
    ) -> f64 {
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..N {
            let sk = self.atol + self.rtol * x[i].abs();
            dnf += (f0[i] / sk).powi(2);
            dny += (x[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(self.h_max);
        let mut x1 = [0.0; N];
        for i in 0..N {
            x1[i] = x[i] + h * f0[i];
        }
        let mut f1 = [0.0; N];
        sys.rhs(t + h, &x1, &mut f1);
        self.stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..N {
            let sk = self.atol + self.rtol * x[i].abs();
            der2 += ((f1[i] - f0[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if !der12.is_finite() {
            h * 1e-3
        } else if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        let h = (100.0 * h).min(h1).min(self.h_max);
        if h.is_finite() && h > 0.0 {
            h
        } else {
            1e-6_f64.min(self.h_max)
        }
    }
}

#[inline]
fn all_finite<const N: usize>(x: &[f64; N]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Serde for `Option<(f64; N)>` with a const-generic `N` (serde's own impls stop at
/// fixed lengths): written as an optional sequence.
mod opt_array {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, const N: usize>(
        v: &Option<[f64; N]>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        v.as_ref().map(|a| a.as_slice()).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        let v: Option<Vec<f64>> = Option::deserialize(d)?;
        match v {
            None => Ok(None),
            Some(v) => {
                let len = v.len();
                <[f64; N]>::try_from(v).map(Some).map_err(|_| {
                    serde::de::Error::invalid_length(len, &"an array of the state dimension")
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The memory check of `Dopri5::validate`: what integrations leave passes (a fresh
    /// solver, one after rejected and accepted steps, one invalidated), each corruption
    /// of the memory or a setting is refused, naming it.
    #[test]
    fn validate_checks_settings_and_memory() {
        struct Decay;
        impl OdeSystem<1> for Decay {
            fn rhs(&self, _t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
                dx[0] = -50.0 * x[0];
            }
        }
        let fresh = Dopri5::<1>::new(1e-8, 1e-10, 0.01);
        assert_eq!(fresh.validate(1e-8, 1e-10, 0.01, 100_000), Ok(()));
        let mut s = fresh.clone();
        let (mut t, mut x, mut budget) = (0.0, [1.0], 10_000);
        for k in 1..=50 {
            s.integrate(&Decay, &mut t, &mut x, k as f64 * 0.013, &mut budget);
            assert_eq!(s.validate(1e-8, 1e-10, 0.01, 100_000), Ok(()), "after {k}");
        }
        s.invalidate();
        assert_eq!(s.validate(1e-8, 1e-10, 0.01, 100_000), Ok(()));
        let refused = |d: &Dopri5<1>, needle: &str| {
            let e = d.validate(1e-8, 1e-10, 0.01, 100_000).unwrap_err();
            assert!(e.contains(needle), "{needle}: {e}");
        };
        let mut bad = s.clone();
        bad.h_next = -1e-3;
        refused(&bad, "next step size");
        bad.h_next = f64::INFINITY;
        refused(&bad, "next step size");
        let mut bad = s.clone();
        bad.err_old = 0.5e-4;
        refused(&bad, "previous error");
        bad.err_old = f64::NAN;
        refused(&bad, "previous error");
        let mut bad = s.clone();
        bad.fsal = Some([f64::NAN]);
        refused(&bad, "kept derivative");
        let mut bad = s.clone();
        bad.h_min = 1e-3;
        refused(&bad, "h_min 0.001");
        assert!(
            s.validate(1e-6, 1e-10, 0.01, 100_000).is_err(),
            "another rtol"
        );
        assert!(
            s.validate(1e-8, 1e-10, 0.01, 99).is_err(),
            "another max_steps"
        );
    }

    /// A damped pendulum in the first two of four components, the last two inert
    /// (derivative +0.0, never read): with `ACTIVE = 2` the integrator skips them.
    struct Padded<const ACTIVE: usize>;
    impl<const A: usize> OdeSystem<4> for Padded<A> {
        fn rhs(&self, _t: f64, x: &[f64; 4], dx: &mut [f64; 4]) {
            dx[0] = x[1];
            dx[1] = -9.81 * x[0].sin() - 0.3 * x[1];
            dx[2] = 0.0;
            dx[3] = 0.0;
        }
        const ACTIVE: usize = A;
    }

    /// Skipping inert components changes no bit: the same accepted steps, the same
    /// state at every output point, and the inert components keep their value.
    #[test]
    fn inactive_components_are_skipped_exactly() {
        let run = |active: bool| {
            let mut s = Dopri5::<4>::new(1e-9, 1e-12, 0.05);
            let (mut t, mut x) = (0.0, [1.2, -0.4, 0.0, 0.0]);
            let mut trace = Vec::new();
            for k in 1..=200 {
                let t_end = k as f64 * 0.013;
                let stop = if active {
                    s.integrate_to(&Padded::<2>, &mut t, &mut x, t_end)
                } else {
                    s.integrate_to(&Padded::<4>, &mut t, &mut x, t_end)
                };
                assert_eq!(stop, StopReason::Reached);
                trace.push(x.map(f64::to_bits));
            }
            (trace, s.stats())
        };
        let (full, full_stats) = run(false);
        let (skip, skip_stats) = run(true);
        assert_eq!(full, skip);
        assert_eq!(full_stats, skip_stats);
        assert!(skip.iter().all(|x| x[2] == 0 && x[3] == 0));
        assert!(full_stats.accepted > 100, "{full_stats:?}");
    }

    /// Components from `ACTIVE` on are really left alone: a derivative there (which
    /// the contract forbids) moves them only when they are active.
    #[test]
    fn components_from_active_on_are_not_integrated() {
        struct Drift<const A: usize>;
        impl<const A: usize> OdeSystem<3> for Drift<A> {
            fn rhs(&self, _t: f64, _x: &[f64; 3], dx: &mut [f64; 3]) {
                *dx = [1.0, 1.0, 1.0];
            }
            const ACTIVE: usize = A;
        }
        let end = |sys: &dyn Fn(&mut Dopri5<3>, &mut f64, &mut [f64; 3])| {
            let mut s = Dopri5::<3>::new(1e-9, 1e-12, 0.1);
            let (mut t, mut x) = (0.0, [0.0; 3]);
            sys(&mut s, &mut t, &mut x);
            x
        };
        let two = end(&|s, t, x| {
            s.integrate_to(&Drift::<2>, t, x, 1.0);
        });
        let three = end(&|s, t, x| {
            s.integrate_to(&Drift::<3>, t, x, 1.0);
        });
        assert!((two[0] - 1.0).abs() < 1e-12 && (two[1] - 1.0).abs() < 1e-12);
        assert_eq!(two[2], 0.0);
        assert!((three[2] - 1.0).abs() < 1e-12);
    }

    /// Harmonic oscillator x'' = -w^2 x.
    struct Osc {
        w: f64,
    }
    impl OdeSystem<2> for Osc {
        fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -self.w * self.w * x[0];
        }
    }

    #[test]
    fn oscillator_matches_exact_solution() {
        let sys = Osc { w: 3.0 };
        let mut s = Dopri5::<2>::new(1e-10, 1e-12, 0.1);
        let mut t = 0.0;
        let mut x = [1.0, 0.0];
        let mut worst: f64 = 0.0;
        for n in 1..=100 {
            let te = 0.1 * n as f64;
            assert_eq!(
                s.integrate_to(&sys, &mut t, &mut x, te),
                StopReason::Reached
            );
            assert_eq!(t, te);
            worst = worst.max((x[0] - (3.0 * te).cos()).abs());
            worst = worst.max((x[1] + 3.0 * (3.0 * te).sin()).abs());
        }
        assert!(worst < 1e-8, "max error {worst:e}");
        // Smooth continuation: the step size is kept across calls, so 100 calls cost at
        // most about one extra (clipped) step each compared with one call.
        let mut one = Dopri5::<2>::new(1e-10, 1e-12, 0.1);
        let (mut t1, mut x1) = (0.0, [1.0, 0.0]);
        one.integrate_to(&sys, &mut t1, &mut x1, 10.0);
        let (chunked, single) = (s.stats().accepted, one.stats().accepted);
        assert!(
            chunked <= single + 100,
            "{chunked} steps in 100 calls vs {single} in one"
        );
    }

    #[test]
    fn error_scales_with_tolerance() {
        // Global error should shrink roughly with the tolerance (5th order method).
        let sys = Osc { w: 1.0 };
        let run = |tol: f64| {
            let mut s = Dopri5::<2>::new(tol, tol * 1e-2, 1.0);
            let (mut t, mut x) = (0.0, [1.0, 0.0]);
            s.integrate_to(&sys, &mut t, &mut x, 10.0);
            (x[0] - 10f64.cos()).abs()
        };
        let e1 = run(1e-6);
        let e2 = run(1e-9);
        assert!(e2 < e1 / 50.0, "{e1:e} {e2:e}");
    }

    #[test]
    fn budget_and_non_finite() {
        let sys = Osc { w: 1.0 };
        let mut s = Dopri5::<2>::new(1e-10, 1e-12, 1e-3);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut budget = 5;
        assert_eq!(
            s.integrate(&sys, &mut t, &mut x, 1.0, &mut budget),
            StopReason::Budget
        );
        assert!(t > 0.0 && t < 1.0 && budget == 0);
        struct Blow;
        impl OdeSystem<1> for Blow {
            fn rhs(&self, _t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
                dx[0] = x[0] * x[0];
            }
        }
        let mut s1 = Dopri5::<1>::new(1e-10, 1e-12, 1e-3);
        let (mut t, mut x) = (0.0, [1.0]);
        let r = s1.integrate_to(&Blow, &mut t, &mut x, 2.0);
        assert!(
            matches!(r, StopReason::StepTooSmall { .. } | StopReason::NonFinite),
            "{r:?}"
        );
        assert!(x[0].is_finite() && t < 1.0);
    }

    #[test]
    fn step_below_time_resolution_stops_instead_of_spinning() {
        let sys = Osc { w: 1.0 };
        let mut s = Dopri5::<2>::new(1e-8, 1e-10, 1e-300);
        let (mut t, mut x) = (1.0, [1.0, 0.0]);
        let mut budget = u32::MAX;
        let r = s.integrate(&sys, &mut t, &mut x, 2.0, &mut budget);
        assert!(matches!(r, StopReason::StepTooSmall { .. }), "{r:?}");
        assert_eq!((t, budget), (1.0, u32::MAX));
    }

    #[test]
    fn serde_roundtrip_keeps_memory() {
        let sys = Osc { w: 1.0 };
        let mut s = Dopri5::<2>::new(1e-8, 1e-10, 1.0);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        s.integrate_to(&sys, &mut t, &mut x, 0.5);
        let bytes = postcard::to_allocvec(&s).unwrap();
        let mut s2: Dopri5<2> = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(s, s2);
        let (mut t2, mut x2) = (t, x);
        s.integrate_to(&sys, &mut t, &mut x, 1.0);
        s2.integrate_to(&sys, &mut t2, &mut x2, 1.0);
        assert_eq!(x.map(f64::to_bits), x2.map(f64::to_bits));
    }
}
