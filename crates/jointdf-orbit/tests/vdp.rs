//! Van der Pol, `mu = 1`: period 6.6633, one multiplier 1 (period map), the other
//! `exp(int mu (1 - x^2) dt)` by quadrature along the orbit (Liouville).

use jointdf_orbit::{OdeFlow, Problem, Section, Settings, Stop, shoot};
use jointdf_physics::ode::{Dopri5, OdeSystem, StopReason};

struct Vdp(f64);

impl OdeSystem<2> for Vdp {
    fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = self.0 * (1.0 - x[0] * x[0]) * x[1] - x[0];
    }
}

/// Van der Pol with the divergence integrated alongside (the quadrature).
struct VdpDiv(f64);

impl OdeSystem<3> for VdpDiv {
    fn rhs(&self, _t: f64, x: &[f64; 3], dx: &mut [f64; 3]) {
        dx[0] = x[1];
        dx[1] = self.0 * (1.0 - x[0] * x[0]) * x[1] - x[0];
        dx[2] = self.0 * (1.0 - x[0] * x[0]);
    }
}

fn liouville(x0: [f64; 2], t: f64) -> f64 {
    let mut s = Dopri5::<3>::new(1e-12, 1e-13, 0.01);
    let (mut tt, mut x) = (0.0, [x0[0], x0[1], 0.0]);
    assert_eq!(
        s.integrate_to(&VdpDiv(1.0), &mut tt, &mut x, t),
        StopReason::Reached
    );
    x[2].exp()
}

#[test]
fn van_der_pol_period_and_multipliers() {
    let flow = OdeFlow::new(Vdp(1.0), true);
    // phase condition x2 = 0 (the velocity vanishes at the top)
    let section = Section::coordinate(2, 1, 0.0, -1);
    let orbit = shoot(
        &flow,
        &Problem::Autonomous {
            section: section.clone(),
            period_guess: 6.5,
        },
        &[2.1, 0.1],
        &Settings::default(),
    );
    assert_eq!(orbit.stop, Stop::Converged);
    let m = orbit.multipliers.as_ref().unwrap();
    let exact = liouville([orbit.x0[0], orbit.x0[1]], orbit.period);
    println!(
        "period {} x0 {:?} it {} res {:e}; multipliers all {:?} trivial {:?} (defect {:?}) nontrivial {:?}; Liouville {exact}",
        orbit.period,
        orbit.x0,
        orbit.iterations,
        orbit.residual,
        m.all,
        m.trivial,
        m.trivial_defect,
        m.nontrivial
    );
    assert!((orbit.period - 6.6633).abs() < 1e-4);
    assert!((m.trivial.unwrap() - 1.0).abs() < 1e-6);
    assert_eq!(m.nontrivial.len(), 1);
    assert!((m.nontrivial[0].re - exact).abs() < 1e-6 * exact.max(1.0));
    assert!(exact < 1.0 && orbit.stable());
    // the full matrix's eigenvalues are {1, Liouville} too
    assert!(m.all.iter().any(|z| (z.re - 1.0).abs() < 1e-6));
    assert!(m.all.iter().any(|z| (z.re - exact).abs() < 1e-6));

    // the return map on the same section: same period, its one multiplier is the
    // nontrivial one (no trivial multiplier on a section)
    let ret = shoot(
        &flow,
        &Problem::Return {
            section,
            min_time: 1.0,
            max_time: 20.0,
            probe: 0.5,
        },
        &[2.1, 0.1],
        &Settings::default(),
    );
    assert_eq!(ret.stop, Stop::Converged);
    let mr = ret.multipliers.as_ref().unwrap();
    println!(
        "return map: period {} x0 {:?} it {} multipliers {:?}",
        ret.period, ret.x0, ret.iterations, mr.all
    );
    assert!((ret.period - orbit.period).abs() < 1e-8);
    assert!(mr.trivial.is_none() && mr.all.len() == 1);
    assert!((mr.all[0].re - exact).abs() < 1e-6);
}
