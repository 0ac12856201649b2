//! Event location: which sign changes of an event function count ([`Direction`]), the
//! sampling of the event functions on the continuous extension of an accepted step and
//! the refinement of the first bracket (Illinois method).

use super::dense::Dense;
use super::{Dopri5, EVENT_RTOL, MAX_EVENTS, OdeSystem};
use serde::{Deserialize, Serialize};

/// Which sign changes of an event function count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// From `g >= 0` to `g < 0`.
    Falling,
    /// From `g <= 0` to `g > 0`.
    Rising,
    /// Either of the two.
    Either,
}

impl Direction {
    /// Whether `(ga, gb)` at consecutive sample points brackets an event.
    fn crosses(self, ga: f64, gb: f64) -> bool {
        let falling = ga >= 0.0 && gb < 0.0;
        let rising = ga <= 0.0 && gb > 0.0;
        match self {
            Direction::Falling => falling,
            Direction::Rising => rising,
            Direction::Either => falling || rising,
        }
    }
}

impl<const N: usize> Dopri5<N> {
    /// Finds the earliest event in the accepted step `[t, t + h]`; returns its index and
    /// the fraction `theta` of the step at which it happens (the first point on the
    /// *after* side).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate<S: OdeSystem<N>>(
        &self,
        sys: &S,
        nev: usize,
        t: f64,
        x: &[f64; N],
        x1: &[f64; N],
        h: f64,
        k: &[[f64; N]; 7],
        g0: &[f64; MAX_EVENTS],
        g1: &[f64; MAX_EVENTS],
    ) -> Option<(usize, f64)> {
        let dense = Dense::new(x, x1, h, k);
        let eval = |theta: f64, g: &mut [f64; MAX_EVENTS]| {
            let xs = dense.at(theta);
            sys.events(t + theta * h, &xs, g);
        };
        // Samples: theta_0 = 0 < ... < theta_{m+1} = 1.
        let m = self.event_samples.min(16) as usize;
        let mut best: Option<(usize, f64)> = None;
        let mut prev_theta = 0.0;
        let mut prev_g = *g0;
        for j in 1..=m + 1 {
            let theta = if j == m + 1 {
                1.0
            } else {
                j as f64 / (m + 1) as f64
            };
            let mut gj = [0.0; MAX_EVENTS];
            if j == m + 1 {
                gj = *g1;
            } else {
                eval(theta, &mut gj);
            }
            for ev in 0..nev {
                let dir = sys.direction(ev);
                if dir.crosses(prev_g[ev], gj[ev]) {
                    let root =
                        self.refine(&eval, ev, dir, prev_theta, prev_g[ev], theta, gj[ev], t, h);
                    match best {
                        Some((_, b)) if b <= root => {}
                        _ => best = Some((ev, root)),
                    }
                }
            }
            if best.is_some() {
                // Roots in later sample intervals cannot be earlier.
                return best;
            }
            prev_theta = theta;
            prev_g = gj;
        }
        None
    }

    /// Illinois (modified regula falsi) with bisection safeguard on `[a, b]`, where `ga`
    /// is on the *before* side and `gb` on the *after* side; returns the final `b`.
    #[allow(clippy::too_many_arguments)]
    fn refine<F: Fn(f64, &mut [f64; MAX_EVENTS])>(
        &self,
        eval: &F,
        ev: usize,
        dir: Direction,
        mut a: f64,
        mut ga: f64,
        mut b: f64,
        mut gb: f64,
        t: f64,
        h: f64,
    ) -> f64 {
        // Orientation of the bracket: falling (after side g < 0) or rising (g > 0).
        let falling = match dir {
            Direction::Falling => true,
            Direction::Rising => false,
            Direction::Either => gb < 0.0,
        };
        let after = |g: f64| if falling { g < 0.0 } else { g > 0.0 };
        let tol = (EVENT_RTOL * (t.abs() + h.abs()).max(h.abs()) / h.abs()).max(4.0 * f64::EPSILON);
        let mut g = [0.0; MAX_EVENTS];
        let mut side = 0i8;
        for _ in 0..200 {
            if b - a <= tol {
                break;
            }
            let mut mid = if gb != ga {
                b - gb * (b - a) / (gb - ga)
            } else {
                f64::NAN
            };
            if !(mid > a && mid < b) {
                mid = 0.5 * (a + b);
            }
            if !(mid > a && mid < b) {
                break; // a and b are adjacent floats
            }
            eval(mid, &mut g);
            let gm = g[ev];
            if !gm.is_finite() {
                // Fall back to bisection on a non-finite value: treat as after.
                b = mid;
                gb = -ga;
                side = 0;
                continue;
            }
            if after(gm) {
                b = mid;
                gb = gm;
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                a = mid;
                ga = gm;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::StopReason;

    /// Falling ball with event at x = 0.
    struct Ball;
    impl OdeSystem<2> for Ball {
        fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -9.81;
        }
        fn n_events(&self) -> usize {
            1
        }
        fn events(&self, _t: f64, x: &[f64; 2], g: &mut [f64; MAX_EVENTS]) {
            g[0] = x[0];
        }
    }

    #[test]
    fn bouncing_ball_event_times_are_exact() {
        // Elastic bounces from 1 m: impacts at t0 (2k + 1), t0 = sqrt(2/9.81).
        let t0 = (2.0f64 / 9.81).sqrt();
        let mut s = Dopri5::<2>::new(1e-8, 1e-10, 0.5);
        let (mut t, mut x) = (0.0, [1.0, 0.0]);
        let mut k = 0;
        loop {
            match s.integrate_to(&Ball, &mut t, &mut x, 5.0) {
                StopReason::Event { index, t: te } => {
                    assert_eq!(index, 0);
                    let exact = t0 * (2 * k + 1) as f64;
                    assert!(
                        (te - exact).abs() < 1e-12 * exact.max(1.0),
                        "{te} vs {exact}"
                    );
                    assert!(x[0].abs() < 1e-12, "x at event {}", x[0]);
                    x[0] = 0.0;
                    x[1] = -x[1];
                    k += 1;
                }
                StopReason::Reached => break,
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(k, (5.0 / t0 + 1.0) as usize / 2);
    }

    /// x' = 2 (1 - t): x = 2t - t^2 is a bump of height 1 at t = 1; the event
    /// `x > 0.75` lasts from t = 0.5 to 1.5. DP5 is exact here (zero error estimate),
    /// so the steps grow tenfold and one step straddles the whole bump.
    struct Bump;
    impl OdeSystem<1> for Bump {
        fn rhs(&self, t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
            dx[0] = 2.0 * (1.0 - t);
        }
        fn n_events(&self) -> usize {
            1
        }
        fn events(&self, _t: f64, x: &[f64; 1], g: &mut [f64; MAX_EVENTS]) {
            g[0] = 0.75 - x[0];
        }
    }

    #[test]
    fn event_inside_one_step_found_by_samples() {
        let run = |samples: u32| {
            let mut s = Dopri5::<1>::new(1e-6, 1e-8, 100.0);
            s.event_samples = samples;
            s.limit_next_step(0.4);
            let (mut t, mut x) = (0.0, [0.0]);
            // First step to 0.4 (below the bump), then the next one is 10x longer.
            let r1 = s.integrate_to(&Bump, &mut t, &mut x, 0.4);
            assert_eq!(r1, StopReason::Reached);
            (s.integrate_to(&Bump, &mut t, &mut x, 5.0), t)
        };
        // Without interior samples the bump is stepped over: the check can fail.
        assert_eq!(run(0).0, StopReason::Reached);
        match run(3) {
            (StopReason::Event { index: 0, t: te }, _) => {
                assert!((te - 0.5).abs() < 1e-12, "{te}");
            }
            other => panic!("missed the event: {other:?}"),
        }
    }
}
