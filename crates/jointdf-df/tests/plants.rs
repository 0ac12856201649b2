//! Plant DFs against independent truth: closed forms, limits and energy balance.

use jointdf_df::map::{logspace, plant_map_torque};
use jointdf_df::*;
use jointdf_physics::controllers::PidParams;
use jointdf_physics::robot::{JointModel, RobotParams};
use std::f64::consts::PI;

fn friction(numerics: Numerics) -> PlantDf {
    PlantDf::Friction {
        j: 9.0,
        kc: 5.0,
        bv: 0.5,
        fs: 5.0,
        numerics,
    }
}

fn backlash(h: f64, eps: f64, numerics: Numerics) -> PlantDf {
    PlantDf::Backlash {
        j_link: 4.0,
        j_motor: 5.0,
        h,
        eps,
        numerics,
    }
}

fn rel(a: Complex, b: Complex) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn decoupled_inertias_from_the_robot_parameters() {
    let mut p = RobotParams::default();
    for (joint, rigid, link) in [(0, 15.75, 10.75), (1, 9.0, 4.0)] {
        p.joints[joint].model = JointModel::Rigid;
        assert_eq!(
            PlantDf::from_robot(&p, joint).unwrap(),
            PlantDf::Rigid { j: rigid }
        );
        p.joints[joint].model = JointModel::Backlash;
        match PlantDf::from_robot(&p, joint).unwrap() {
            PlantDf::Backlash {
                j_link,
                j_motor,
                h,
                eps,
                ..
            } => {
                assert_eq!((j_link, j_motor, h, eps), (link, 5.0, 0.018, 0.8));
            }
            other => panic!("{other:?}"),
        }
        p.joints[joint].model = JointModel::Flexible;
        assert!(
            matches!(PlantDf::from_robot(&p, joint).unwrap(), PlantDf::Flexible { km, bm, .. } if km == 2e4 && bm == 1e2)
        );
        p.joints[joint].model = JointModel::Friction;
        assert!(
            matches!(PlantDf::from_robot(&p, joint).unwrap(), PlantDf::Friction { j, kc, bv, fs, .. } if j == rigid && kc == 5.0 && bv == 0.5 && fs == 5.0)
        );
    }
    assert!(PlantDf::from_robot(&p, 2).is_err());
}

#[test]
fn imposed_motion_friction_matches_the_closed_form() {
    // The physics' friction law along q = a cos(w t), harmonic analysis by quadrature,
    // against J w^2 - j (B w + 4 K / (pi a)). Under imposed motion the joint never sticks
    // (the velocity vanishes at isolated instants only), so every point counts.
    let p = friction(Numerics::default());
    let mut worst: f64 = 0.0;
    for &w in &[0.2, 1.0, 3.0, 10.0, 50.0] {
        for &a in &[1e-3, 1e-2, 0.1, 1.0, 10.0] {
            let num = p.friction_imposed_numerical(a, w).unwrap();
            let exact = PlantDf::friction_imposed_closed_form(9.0, 5.0, 0.5, a, w);
            let e = rel(num, exact);
            worst = worst.max(e);
            assert!(e < 1e-4, "a {a} w {w}: {num:?} vs {exact:?}");
        }
    }
    println!(
        "imposed-motion friction, physics vs closed form: max rel err {worst:.2e} (25 points)"
    );
    assert!(
        worst < 1e-9,
        "quadrature should be far better than the 1e-4 requirement: {worst:e}"
    );
}

#[test]
fn torque_driven_friction_tends_to_the_closed_form_where_it_does_not_stick() {
    // Under a sinusoidal *torque* the motion is not a pure sinusoid (the Coulomb square
    // wave's harmonics move the velocity reversals), so the DF differs from the
    // imposed-motion closed form by O(K / T); the difference must vanish as K/T -> 0,
    // and the joint must not stick there.
    let p = friction(Numerics {
        rel_tol: 1e-7,
        steps_per_period: 256,
        ..Numerics::default()
    });
    let w = 3.0;
    let mut last = f64::INFINITY;
    for &ratio in &[4.0, 16.0, 64.0, 256.0] {
        let t = 5.0 * ratio;
        let pt = p.at_torque(t, w).unwrap();
        let m = pt.neg_inv.unwrap();
        let exact = PlantDf::friction_imposed_closed_form(9.0, 5.0, 0.5, pt.amplitude, w);
        // Deviation relative to the friction part of -1/N_p (what the closed form models).
        let fr = exact.im.abs();
        let e = (m - exact).abs() / fr;
        println!(
            "torque-driven friction T/K = {ratio}: -1/N = {m:?}, closed form {exact:?}, |diff|/|Im| = {e:.3e}, distortion {:.2e}",
            pt.distortion
        );
        assert!(e < 0.6 * last, "deviation must shrink with K/T");
        last = e;
    }
    assert!(last < 0.01);
}

#[test]
fn friction_below_breakaway_does_not_move() {
    let p = friction(Numerics::default());
    let pt = p.at_torque(4.99, 2.0).unwrap();
    assert!(!pt.moving && pt.np == Complex::ZERO && pt.neg_inv.is_none());
    let pt = p.at_torque(5.5, 2.0).unwrap();
    assert!(pt.moving && pt.amplitude > 0.0);
}

#[test]
fn amplitude_inversion_hits_the_requested_amplitude() {
    for p in [
        friction(Numerics::default()),
        backlash(0.018, 0.0, Numerics::default()),
    ] {
        for &(a, w) in &[(0.05, 2.0), (0.5, 10.0)] {
            let pt = p.at_amplitude(a, w).unwrap();
            let e = (pt.amplitude - a).abs() / a;
            println!(
                "inversion {:?}: a {a} w {w}: T {:.6} a {:.8} rel err {e:.1e}",
                p.coordinate(),
                pt.torque,
                pt.amplitude
            );
            assert!(e < 2e-4, "{e}");
        }
    }
}

#[test]
fn pid_and_coulomb_friction_intersect_exactly_beyond_the_linear_stability_boundary() {
    // Unsaturated PID + J, B, K (closed form of the imposed-motion DF): harmonic balance
    // gives w^2 = Kp/J and 4K/(pi a) = Ki/w - (Kd + B) w, which has a solution a > 0
    // exactly when Ki J > (Kd + B) Kp. Sweep both sides of the boundary.
    let (j, kc, bv) = (9.0, 5.0, 0.5);
    let (kp, kd) = (50.0, 20.0);
    let boundary = (kd + bv) * kp / j;
    let plant = PlantDf::FrictionImposed { j, kc, bv };
    let bounds = Bounds::new(1e-4, 1e5, 0.05, 50.0);
    for &r in &[0.3, 0.9, 0.99, 0.999, 1.001, 1.01, 1.1, 2.0, 10.0] {
        let ki = r * boundary;
        let c = ControllerDf::Pid(PidParams {
            kp,
            ki,
            kd,
            tau_max: 1e12,
        });
        let sols = predict(&c, &plant, bounds).unwrap();
        let w = (kp / j).sqrt();
        let a = 4.0 * kc / (PI * (ki / w - (kd + bv) * w));
        if r > 1.0 {
            assert_eq!(sols.len(), 1, "r = {r}: {sols:#?}");
            let s = &sols[0];
            let (ea, ew) = ((s.amplitude - a).abs() / a, (s.frequency - w).abs() / w);
            println!(
                "PID+Coulomb r = {r}: a = {:.6e} (exact {a:.6e}, rel {ea:.1e}), w = {:.6} (rel {ew:.1e}), stable {}",
                s.amplitude, s.frequency, s.stable
            );
            assert!(ea < 1e-7 && ew < 1e-7);
        } else {
            println!("PID+Coulomb r = {r}: {} intersections", sols.len());
            assert!(sols.is_empty(), "r = {r}: {sols:#?}");
        }
    }
}

#[test]
fn pid_and_numerical_friction_follow_the_same_boundary_where_the_joint_slides() {
    // The same sweep with the torque-driven friction DF (sticking included), in a box of
    // amplitudes where the torque is well above the Coulomb level (a >= 0.5 rad).
    let (j, kc, bv) = (9.0, 5.0, 0.5);
    let (kp, kd) = (50.0, 20.0);
    let boundary = (kd + bv) * kp / j;
    let plant = friction(Numerics::default());
    let bounds = Bounds::new(0.5, 1e3, 0.5, 10.0);
    let opts = SolveOptions {
        grid_amplitude: 16,
        grid_frequency: 12,
        ..SolveOptions::default()
    };
    for &r in &[0.5, 0.9, 1.05, 1.2] {
        let ki = r * boundary;
        let c = ControllerDf::Pid(PidParams {
            kp,
            ki,
            kd,
            tau_max: 1e12,
        });
        let sols = predict_with(&c, &plant, bounds, &opts).unwrap();
        let w = (kp / j).sqrt();
        let a = 4.0 * kc / (PI * (ki / w - (kd + bv) * w));
        println!(
            "PID+friction (numerical) r = {r}: {:?} (imposed-motion closed form a = {a:.4}, w = {w:.4})",
            sols.iter()
                .map(|s| (s.amplitude, s.frequency, s.stable, s.distortion))
                .collect::<Vec<_>>()
        );
        if r > 1.0 {
            assert_eq!(sols.len(), 1, "r = {r}: {sols:#?}");
            // Within the O(K/T) difference between torque-driven and imposed motion
            // (torque_driven_friction_tends_to_the_closed_form...: |diff| ~ 0.15-0.3 K/T
            // of the friction term).
            let k_over_t = kc / sols[0].torque;
            let (ea, ew) = (
                (sols[0].amplitude - a).abs() / a,
                (sols[0].frequency - w).abs() / w,
            );
            println!("   rel diff to closed form: a {ea:.2e}, w {ew:.2e}, K/T = {k_over_t:.3}");
            assert!(ea < 0.5 * k_over_t && ew < 0.05 * k_over_t);
            assert!(!sols[0].stable);
        } else {
            assert!(sols.is_empty(), "r = {r}: {sols:#?}");
        }
    }
}

#[test]
fn sticking_creates_a_small_amplitude_intersection_flagged_by_its_distortion() {
    // Below the boundary (r = 0.95) the torque-driven DF with sticking intersects the
    // PID at a small amplitude, where the joint sticks for part of the period and the
    // response is far from a sinusoid: the prediction must say so (distortion > 10 %).
    let (kp, kd) = (50.0, 20.0);
    let ki = 0.95 * (kd + 0.5) * kp / 9.0;
    let c = ControllerDf::Pid(PidParams {
        kp,
        ki,
        kd,
        tau_max: 1e12,
    });
    let plant = friction(Numerics::default());
    let opts = SolveOptions {
        grid_amplitude: 16,
        grid_frequency: 12,
        ..SolveOptions::default()
    };
    let sols = predict_with(&c, &plant, Bounds::new(1e-3, 0.5, 0.2, 10.0), &opts).unwrap();
    println!(
        "PID r = 0.95 + sticking friction: {:?}",
        sols.iter()
            .map(|s| (s.amplitude, s.frequency, s.stable, s.distortion, s.torque))
            .collect::<Vec<_>>()
    );
    for s in &sols {
        assert!(
            s.torque < 2.0 * 5.0,
            "only where the torque is close to the friction level"
        );
        assert!(s.distortion > 0.1, "{s:#?}");
    }
}

#[test]
fn backlash_tends_to_the_rigid_inertia_as_the_play_vanishes() {
    let w = 5.0;
    let t = 20.0;
    let rigid = Complex::real(9.0 * w * w);
    let mut last = f64::INFINITY;
    for &h in &[1e-2, 1e-3, 1e-4, 1e-5, 0.0] {
        let pt = backlash(h, 0.8, Numerics::default())
            .at_torque(t, w)
            .unwrap();
        let e = rel(pt.neg_inv.unwrap(), rigid);
        println!(
            "backlash h = {h:e}: -1/N = {:?}, rel diff to J w^2 = {e:.2e}, periodic {}, err {:.1e}",
            pt.neg_inv.unwrap(),
            pt.periodic,
            pt.rel_error
        );
        assert!(e <= last * 1.0001 || e < 1e-6);
        last = e;
    }
    assert!(last < 1e-6, "h = 0 must give the rigid inertia: {last:e}");
}

#[test]
fn backlash_energy_loss_sets_the_imaginary_part() {
    // Torque on the motor, so the energy balance concerns the motor's fundamental: the
    // work per period of the (sinusoidal) torque is pi Im(T1 conj Qm1). eps = 1 loses no
    // energy: zero work, the motor fundamental in phase with the torque. eps = 0 loses it
    // at every impact: positive work, and the link lags more (Im(-1/N_p) larger).
    let w = 10.0;
    for &t in &[13.5, 45.0, 135.0] {
        let num = Numerics::default();
        let p0 = backlash(0.018, 0.0, num.clone()).at_torque(t, w).unwrap();
        let p1 = backlash(0.018, 1.0, num.clone()).at_torque(t, w).unwrap();
        let r0 = p0.response.unwrap();
        let r1 = p1.response.unwrap();
        let m0 = p0.neg_inv.unwrap();
        let m1 = p1.neg_inv.unwrap();
        let fund_work = |r: &ForcedResponse| PI * (r.torque_fundamental * r.motor.conj()).im;
        let scale = |r: &ForcedResponse| PI * r.torque_fundamental.abs() * r.motor.abs();
        println!(
            "T {t}: eps=0 -1/N {m0:?} work {:.4e} (fundamental {:.4e}) periodic {} | eps=1 -1/N {m1:?} work {:.3e} (fundamental {:.3e}) periodic {} spread {:.1e}",
            r0.work_per_period,
            fund_work(&r0),
            r0.periodic,
            r1.work_per_period,
            fund_work(&r1),
            r1.periodic,
            r1.rel_error
        );
        // Energy: eps = 1 conserves it.
        assert!(
            r1.work_per_period.abs() < 1e-3 * scale(&r1),
            "eps=1 work {}",
            r1.work_per_period
        );
        assert!(fund_work(&r1).abs() < 2e-2 * scale(&r1));
        // eps = 0 dissipates, and the fundamental accounts for the work done.
        assert!(r0.work_per_period > 1e-2 * scale(&r0));
        assert!((fund_work(&r0) - r0.work_per_period).abs() < 1e-3 * r0.work_per_period);
        // The charts: first quadrant, larger Im for the inelastic gear.
        assert!(m0.re > 0.0 && m0.im > 0.0);
        assert!(m0.im > m1.im, "eps = 0 must lie above eps = 1");
    }
}

#[test]
fn backlash_below_the_threshold_does_not_move_the_link() {
    // The free motor's amplitude T1/(J_M w^2) below h/2: the link stays at rest.
    let w = 10.0;
    let thr = 5.0 * w * w * 0.009;
    let p = backlash(0.018, 0.8, Numerics::default());
    let pt = p.at_torque(0.95 * thr, w).unwrap();
    assert!(!pt.moving && pt.np == Complex::ZERO);
    let pt = p.at_torque(1.2 * thr, w).unwrap();
    assert!(pt.moving);
}

#[test]
fn parallel_map_equals_sequential_evaluation() {
    let p = backlash(0.018, 0.8, Numerics::default());
    let ts = logspace(5.0, 500.0, 6);
    let ws = logspace(5.0, 20.0, 3);
    let m = plant_map_torque(&p, &ts, &ws);
    for (iw, &w) in ws.iter().enumerate() {
        for (it, &t) in ts.iter().enumerate() {
            let seq = p.at_torque(t, w).unwrap();
            assert_eq!(m.get(it, iw).point.as_ref().unwrap(), &seq);
        }
    }
}

/// Why the DF misses the backlash loops' small cycles (claim 3): under a sinusoidal
/// torque the link of the free backlash joint either stays at rest (the motor swings
/// inside the play, below the threshold `T = J_M w^2 h / 2`) or moves with at least
/// ~0.3 h: the forced response jumps at the threshold, so link amplitudes in between have
/// no DF. Also the scaling law of a plant whose only length is `h` and whose only forces
/// are inertial: the amplitude depends on `T / (J_M w^2 h)` alone, not on `w`.
#[test]
fn backlash_forced_response_jumps_at_the_contact_threshold() {
    let h = 0.018;
    for eps in [0.0, 0.5, 0.8, 1.0] {
        let p = backlash(h, eps, Numerics::default());
        for w in [2.0, 15.6] {
            let thr = 5.0 * w * w * h / 2.0;
            let below = p.at_torque(0.999 * thr, w).unwrap();
            assert!(!below.moving, "eps {eps}, w {w}: moves below the threshold");
            for f in [1.001, 1.01, 1.1, 1.5] {
                let pt = p.at_torque(f * thr, w).unwrap();
                assert!(
                    pt.moving && pt.amplitude > 0.28 * h,
                    "eps {eps}, w {w}, T = {f} x threshold: amplitude {} ({} h)",
                    pt.amplitude,
                    pt.amplitude / h
                );
            }
        }
    }
    // the scaling law, where the response is periodic
    let p = backlash(h, 0.8, Numerics::default());
    let at = |w: f64| p.at_torque(1.2 * 5.0 * w * w * h / 2.0, w).unwrap();
    let (slow, fast) = (at(2.0), at(69.0));
    assert!(slow.periodic && fast.periodic);
    assert!(
        (slow.amplitude / fast.amplitude - 1.0).abs() < 1e-3,
        "{} vs {}",
        slow.amplitude,
        fast.amplitude
    );
}
