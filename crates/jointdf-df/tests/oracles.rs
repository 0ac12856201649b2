//! Textbook oracles for the generic loop (static nonlinearity + linear plant) and the
//! stability criterion, and the controller DFs against numerical harmonic analysis.

use jointdf_df::*;
use jointdf_physics::controllers::{PidParams, SurfaceOrder, VscParams};
use std::f64::consts::PI;

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if (f(m) > 0.0) == (flo > 0.0) {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn saturation_third_order_plant() {
    // Saturation (slope 1, limit 1) + G = 8 / (s^3 + 2 s^2 + 2 s + 1): a = 3.34, w = 1.414.
    let c = ControllerDf::Static(StaticNonlinearity::Saturation {
        slope: 1.0,
        limit: 1.0,
    });
    let p = PlantDf::Linear(TransferFunction::new(vec![8.0], vec![1.0, 2.0, 2.0, 1.0]));
    let sols = predict(&c, &p, Bounds::new(0.05, 100.0, 0.05, 20.0)).unwrap();
    assert_eq!(sols.len(), 1, "{sols:#?}");
    let s = &sols[0];
    // Printed precision.
    assert!((s.amplitude - 3.34).abs() < 0.005, "a = {}", s.amplitude);
    assert!((s.frequency - 1.414).abs() < 0.0005, "w = {}", s.frequency);
    // Exact: w = sqrt 2 where G = -8/3, n_sat(a) = 3/8.
    let a_exact = bisect(|a| n_sat(a) - 3.0 / 8.0, 1.0, 100.0);
    let ea = (s.amplitude - a_exact).abs() / a_exact;
    let ew = (s.frequency - 2f64.sqrt()).abs() / 2f64.sqrt();
    println!(
        "saturation oracle: a = {} (exact {a_exact}, rel err {ea:.2e}), w = {} (rel err {ew:.2e}), distortion {:.3e}, loeb {:.3e}",
        s.amplitude, s.frequency, s.distortion, s.loeb
    );
    assert!(ea < 1e-8 && ew < 1e-8);
    assert!(s.stable, "the textbook limit cycle is stable");
    assert!(s.distortion > 0.0 && s.distortion < 0.2);
}

#[test]
fn ideal_relay_type_one_plant() {
    // Relay M = 1 + 10 / (s (s+1) (s+2)): a = 4 M 10 / (6 pi) = 2.122, w = sqrt 2.
    let c = ControllerDf::Static(StaticNonlinearity::Relay { level: 1.0 });
    let p = PlantDf::Linear(TransferFunction::new(vec![10.0], vec![1.0, 3.0, 2.0, 0.0]));
    let sols = predict(&c, &p, Bounds::new(0.01, 100.0, 0.05, 20.0)).unwrap();
    assert_eq!(sols.len(), 1, "{sols:#?}");
    let s = &sols[0];
    assert!((s.amplitude - 2.122).abs() < 0.0005, "a = {}", s.amplitude);
    assert!((s.frequency - 1.414).abs() < 0.0005);
    let a_exact = 40.0 / (6.0 * PI);
    let ea = (s.amplitude - a_exact).abs() / a_exact;
    let ew = (s.frequency - 2f64.sqrt()).abs() / 2f64.sqrt();
    println!(
        "relay oracle: a = {} (exact {a_exact}, rel err {ea:.2e}), w = {} (rel err {ew:.2e}), distortion {:.3e}",
        s.amplitude, s.frequency, s.distortion
    );
    assert!(ea < 1e-8 && ew < 1e-8);
    assert!(s.stable);
    // Square wave through 1/w^3: third harmonic ~ (1/3) |G(3jw)/G(jw)| ~ 2 %.
    assert!(
        s.distortion > 0.005 && s.distortion < 0.05,
        "{}",
        s.distortion
    );
}

#[test]
fn dead_zone_limit_cycle_is_unstable() {
    // Dead zone (slope 1, half width 0.5): N grows with a from 0 to 1, so the cycle where
    // N = 3/8 separates decaying small oscillations from growing large ones: unstable.
    let c = ControllerDf::Static(StaticNonlinearity::DeadZone {
        slope: 1.0,
        width: 0.5,
    });
    let p = PlantDf::Linear(TransferFunction::new(vec![8.0], vec![1.0, 2.0, 2.0, 1.0]));
    let sols = predict(&c, &p, Bounds::new(0.05, 100.0, 0.05, 20.0)).unwrap();
    assert_eq!(sols.len(), 1, "{sols:#?}");
    let s = &sols[0];
    let a_exact = bisect(|a| 1.0 - n_sat(a / 0.5) - 3.0 / 8.0, 0.5, 100.0);
    println!(
        "dead zone: a = {} (exact {a_exact}), w = {}, loeb {:.3e}",
        s.amplitude, s.frequency, s.loeb
    );
    assert!((s.amplitude - a_exact).abs() < 1e-8 * a_exact);
    assert!(!s.stable, "dead-zone cycle must be unstable");
}

#[test]
fn relay_with_hysteresis_lowers_the_frequency() {
    // Relay with hysteresis + 10/(s(s+1)(s+2)): -1/N = -(pi a / 4M)(cos phi + j sin phi),
    // phi = asin(h/a); the intersection has w < sqrt 2, and it is stable.
    let c = ControllerDf::Static(StaticNonlinearity::RelayHysteresis {
        level: 1.0,
        width: 0.3,
    });
    let g = TransferFunction::new(vec![10.0], vec![1.0, 3.0, 2.0, 0.0]);
    let p = PlantDf::Linear(g.clone());
    let sols = predict(&c, &p, Bounds::new(0.01, 100.0, 0.05, 20.0)).unwrap();
    assert_eq!(sols.len(), 1, "{sols:#?}");
    let s = &sols[0];
    let f = c.df(s.amplitude, s.frequency) * g.at(s.frequency) + 1.0;
    assert!(f.abs() < 1e-9);
    assert!(s.frequency < 2f64.sqrt());
    assert!(s.stable);
}

fn controller_cases() -> Vec<ControllerDf> {
    let fom = VscParams::default();
    let som = VscParams {
        order: SurfaceOrder::Second,
        ..VscParams::default()
    };
    vec![
        ControllerDf::Vsc(fom),
        ControllerDf::Vsc(som),
        ControllerDf::Pid(PidParams::default()),
        ControllerDf::Pid(PidParams {
            kp: 8.0,
            ki: 30.0,
            kd: 0.5,
            tau_max: 10.0,
        }),
    ]
}

#[test]
fn controller_dfs_match_numerical_harmonic_analysis() {
    let mut worst_sat: f64 = 0.0;
    let mut worst_lin: f64 = 0.0;
    let mut n_sat_pts = 0;
    let mut n_lin_pts = 0;
    for c in controller_cases() {
        for &w in &[0.3, 1.0, 2.5, 7.0, 10.0, 30.0, 100.0] {
            for &a in &[1e-4, 1e-3, 1e-2, 0.05, 0.2, 1.0, 5.0] {
                let closed = c.df(a, w);
                let num = c.numerical_df(a, w);
                let err = (closed - num).abs() / closed.abs();
                let saturated = c.linear_gain(w).abs() * a > 10.0;
                if saturated {
                    worst_sat = worst_sat.max(err);
                    n_sat_pts += 1;
                } else {
                    worst_lin = worst_lin.max(err);
                    n_lin_pts += 1;
                }
                assert!(
                    err < 1e-9,
                    "{c:?} a={a} w={w}: closed {closed:?} numerical {num:?} err {err:e}"
                );
            }
        }
    }
    println!(
        "controller DFs vs quadrature of the physics controllers: {n_lin_pts} linear points max rel err {worst_lin:.2e}, {n_sat_pts} saturated points max rel err {worst_sat:.2e}"
    );
    assert!(n_sat_pts > 20 && n_lin_pts > 20);
}

#[test]
fn controller_dfs_match_sampled_harmonic_analysis() {
    // Independent of the quadrature: 4096 uniform samples of the output through
    // harmonic::analyse (trapezoidal rule, O(h^2) at the saturation's kinks).
    for c in controller_cases() {
        for &(a, w) in &[(0.01, 3.0), (0.3, 3.0), (2.0, 20.0)] {
            let n = 4096;
            let period = 2.0 * PI / w;
            let y: Vec<f64> = (0..n)
                .map(|k| c.output(a, w, period * k as f64 / n as f64))
                .collect();
            let h = harmonic::analyse(&y, 1, false);
            let closed = c.df(a, w);
            let err = (h.fundamental / a - closed).abs() / closed.abs();
            assert!(err < 1e-5, "{c:?} a={a} w={w}: {err:e}");
        }
    }
}

#[test]
fn vsc_closed_form_is_not_the_printed_6b() {
    // Guard against the paper's eq. (6b): in saturation the FOM DF keeps the phase of
    // c + jw (Im > 0 for w > 0), whatever the amplitude.
    let c = ControllerDf::Vsc(VscParams::default());
    for &a in &[0.5, 2.0, 10.0] {
        let n = c.df(a, 4.0);
        let expect_phase = (4.0f64).atan2(2.5);
        assert!((n.arg() - expect_phase).abs() < 1e-12);
        assert!(n.abs() < 10.0 * (2.5f64.hypot(4.0)));
    }
}
