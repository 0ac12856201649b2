//! The two loops of the arm on the study's case: decoupled arm, joint 2 flexible with the
//! SOM-VSC (K = 10, tau_max = 10, xi = 2.5, omega_n = 10) from q2 = 0.3 rad.

#![allow(clippy::needless_range_loop)]

mod common;

use jointdf_orbit::arm::{ArmState, ContinuousJoint, Controller, JointOde, SampledLoop};
use jointdf_orbit::{
    Flow, OdeFlow, Problem, Section, Settings, Stop, fundamental, next_crossing, shoot,
};

use jointdf_physics::{Robot, RobotParams};

fn params() -> RobotParams {
    common::flexible_joint2(true)
}

use common::som;

/// Mean interval between upward crossings of the mean (linear interpolation) of `v`
/// sampled at `times` (the offset drifts slowly, the cycle is fast).
fn period_of(times: &[f64], v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let v: Vec<f64> = v.iter().map(|x| x - mean).collect();
    let mut ups = Vec::new();
    for k in 1..v.len() {
        if v[k - 1] < 0.0 && v[k] >= 0.0 {
            let s = v[k - 1] / (v[k - 1] - v[k]);
            ups.push(times[k - 1] + s * (times[k] - times[k - 1]));
        }
    }
    assert!(ups.len() >= 3, "{} crossings", ups.len());
    (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
}

#[test]
fn continuous_joint_matches_the_robot_under_constant_torque() {
    let p = params();
    let mut cj = ContinuousJoint::of(&p, 1, Controller::None).unwrap();
    cj.tau_const = 3.0;
    let flow = OdeFlow::new(JointOde::<4>(cj), true);
    let x = flow.advance(&[0.3, 0.0, 0.0, 0.0], 0.0, 1.0).unwrap();
    let mut r = Robot::new(p.clone()).unwrap();
    r.advance(1.0, [0.0, 3.0]).unwrap();
    let y = ArmState::new(p).unwrap().state(&r).unwrap();
    println!("own {x:?} robot {:?}", &y[2..]);
    for i in 0..4 {
        assert!(
            (x[i] - y[2 + i]).abs() < 1e-7 * (1.0 + y[2 + i].abs()),
            "{i}: {} vs {}",
            x[i],
            y[2 + i]
        );
    }
    // rigid joint 1 too
    let mut cj = ContinuousJoint::of(&params(), 0, Controller::None).unwrap();
    cj.tau_const = -2.0;
    let flow = OdeFlow::new(JointOde::<2>(cj), true);
    let x = flow.advance(&[0.0, 0.0], 0.0, 1.0).unwrap();
    let q = r.outputs([0.0; 2]).q[0];
    assert_eq!(q, 0.0);
    let exact = -2.0 / (10.75 + 5.0) * 0.5;
    assert!((x[0] - exact).abs() < 1e-12 && (x[1] - 2.0 * exact).abs() < 1e-12);
}

#[test]
fn sampled_loop_cycle_is_not_locked_to_the_sampling_and_newton_says_so() {
    let lp = SampledLoop {
        arm: ArmState::new(params()).unwrap(),
        controllers: [Controller::Vsc(som()), Controller::Vsc(som())],
        reference: [0.0; 2],
        h: 1e-3,
    };
    assert_eq!(lp.dim(), 6);
    let x0 = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
    let (mut times, mut q2) = (Vec::new(), Vec::new());
    let last = lp
        .run(&x0, 0.0, 10000, |t, q, _| {
            if t >= 9.0 {
                times.push(t);
                q2.push(q[1]);
            }
        })
        .unwrap();
    let t_sim = period_of(&times, &q2);
    let a_sim = jointdf_orbit::fourier::fundamental_of_samples(
        &q2[q2.len() - (t_sim / 1e-3).round() as usize..],
    );
    let n = (t_sim / lp.h).round() as usize;
    println!(
        "simulation: period {t_sim} (N = {n}), amplitude ~ {}",
        a_sim.amplitude
    );
    let settings = Settings {
        tol: 1e-9,
        max_iterations: 20,
        fd_rel: 1e-6,
        ..Settings::default()
    };
    let orbit = shoot(
        &lp,
        &Problem::Period {
            period: n as f64 * lp.h,
            t0: 10.0,
        },
        &last,
        &settings,
    );
    println!(
        "sampled orbit: {:?} it {} res {:e} x0 {:?}",
        orbit.stop, orbit.iterations, orbit.residual, orbit.x0
    );
    // The sampled cycle's period (59.7 steps) is not a whole number of steps: the
    // sampled loop's cycle is not a fixed point of the N-step map (it lies on an
    // invariant circle, and the offset drifts slowly), and the Newton iteration says so
    // (the documented limit) instead of returning a false orbit.
    assert!((t_sim / lp.h - n as f64).abs() > 0.1, "{t_sim}");
    assert!(
        matches!(
            orbit.stop,
            Stop::Stalled | Stop::MaxIterations | Stop::Diverged
        ),
        "{:?}",
        orbit.stop
    );
}

#[test]
fn continuous_loop_orbit_agrees_with_its_simulation() {
    let cj = ContinuousJoint::of(&params(), 1, Controller::Vsc(som())).unwrap();
    let flow = OdeFlow::new(JointOde::<4>(cj), true);
    let dt = 1e-3;
    let mut x = vec![0.3, 0.0, 0.0, 0.0];
    let (mut times, mut q) = (Vec::new(), Vec::new());
    for k in 0..20000 {
        x = flow.advance(&x, k as f64 * dt, dt).unwrap();
        if k >= 19000 {
            times.push((k + 1) as f64 * dt);
            q.push(x[0]);
        }
    }
    let t_sim = period_of(&times, &q);
    let section = Section::coordinate(4, 0, 0.0, 1);
    let (seed, _) = next_crossing(&flow, &x, 0.0, &section, 0.0, 2.0 * t_sim, 0.1 * t_sim)
        .unwrap()
        .unwrap();
    let orbit = shoot(
        &flow,
        &Problem::Return {
            section,
            min_time: 0.1 * t_sim,
            max_time: 3.0 * t_sim,
            probe: 0.05 * t_sim,
        },
        &seed,
        &Settings {
            fd_rel: 1e-7,
            ..Settings::default()
        },
    );
    println!(
        "continuous: simulation period {t_sim}; orbit {:?} period {} it {} res {:e} x0 {:?}",
        orbit.stop, orbit.period, orbit.iterations, orbit.residual, orbit.x0
    );
    assert_eq!(orbit.stop, Stop::Converged);
    let m = orbit.multipliers.as_ref().unwrap();
    let fu = fundamental(&flow, &orbit.x0, 0.0, orbit.period, 0, 512).unwrap();
    println!(
        "multipliers {:?} max {} stable {}; q amplitude {} mean {}",
        m.all, m.max_modulus, m.stable, fu.amplitude, fu.mean
    );
    assert!((orbit.period - t_sim).abs() < 1e-3 * t_sim);
}
