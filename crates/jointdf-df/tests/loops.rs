//! Robot loops: VSC + flexible joint against a Routh-Hurwitz analysis, VSC + backlash
//! solutions re-checked through the amplitude inversion.

use jointdf_df::*;
use jointdf_physics::controllers::{SurfaceOrder, VscParams};

/// Routh-Hurwitz for a quartic `c0 s^4 + c1 s^3 + c2 s^2 + c3 s + c4`.
fn quartic_stable(c: [f64; 5]) -> bool {
    let [c0, c1, c2, c3, c4] = c;
    c.iter().all(|&x| x > 0.0) && c1 * c2 > c0 * c3 && c1 * c2 * c3 > c0 * c3 * c3 + c1 * c1 * c4
}

/// Closed loop of the flexible joint with the gain `n K P(s)`: `D(s) + Km n K P(s)`.
fn flexible_loop_stable(v: &VscParams, n: f64) -> bool {
    let (jm, l, km, bm) = (5.0, 4.0, 2e4, 1e2);
    // D(s) = (jm s^2 + bm s + km)(l s^2 + km) - km^2
    let mut c = [jm * l, bm * l, jm * km + km * l, bm * km, 0.0];
    let g = n * v.k * km;
    match v.order {
        SurfaceOrder::First => {
            c[3] += g;
            c[4] += g * v.c;
        }
        SurfaceOrder::Second => {
            c[2] += g;
            c[3] += g * 2.0 * v.xi * v.omega_n;
            c[4] += g * v.omega_n * v.omega_n;
        }
    }
    quartic_stable(c)
}

#[test]
fn vsc_and_flexible_joint_agree_with_routh_hurwitz() {
    // N_c = n K P(jw), n = n_sat in (0, 1]: a limit cycle needs the loop with gain n to be
    // marginally stable for some n, and it is stable (Loeb) when the linear loop (n = 1)
    // is unstable while small gains are stable.
    let plant = PlantDf::Flexible {
        j_motor: 5.0,
        j_link: 4.0,
        km: 2e4,
        bm: 1e2,
    };
    for order in [SurfaceOrder::First, SurfaceOrder::Second] {
        let v = VscParams {
            order,
            ..VscParams::default()
        };
        let linear_stable = flexible_loop_stable(&v, 1.0);
        let changes = (1..=1000)
            .filter(|&i| {
                let (n0, n1) = (f64::from(i - 1) / 1000.0 + 1e-6, f64::from(i) / 1000.0);
                flexible_loop_stable(&v, n0) != flexible_loop_stable(&v, n1)
            })
            .count();
        let sols = predict(
            &ControllerDf::Vsc(v.clone()),
            &plant,
            Bounds::new(1e-4, 10.0, 0.5, 1000.0),
        )
        .unwrap();
        println!(
            "flexible + {order:?}: linear loop stable {linear_stable}, stability changes over n in (0,1]: {changes}, predictions {:?}",
            sols.iter()
                .map(|s| (s.amplitude, s.frequency, s.stable, s.distortion))
                .collect::<Vec<_>>()
        );
        assert_eq!(
            sols.len(),
            changes,
            "one intersection per crossing of the stability boundary"
        );
        for s in &sols {
            // The gain n at the solution makes the loop marginal: stable just below.
            let n = n_sat(
                v.k * ControllerDf::Vsc(v.clone()).linear_gain(s.frequency).abs() / v.k
                    * s.amplitude
                    / v.tau_max,
            );
            assert!(flexible_loop_stable(&v, 0.99 * n) != flexible_loop_stable(&v, 1.01 * n));
            assert_eq!(
                s.stable, !linear_stable,
                "Loeb: stable iff larger gains (smaller a) destabilise"
            );
        }
    }
}

#[test]
fn vsc_and_backlash_solutions_are_consistent_through_the_amplitude_inversion() {
    let num = Numerics {
        rel_tol: 1e-5,
        ..Numerics::default()
    };
    // Inelastic gear (eps = 0): the DF analysis finds one limit cycle near a = h/2.
    let plant = PlantDf::Backlash {
        j_link: 4.0,
        j_motor: 5.0,
        h: 0.018,
        eps: 0.0,
        numerics: num,
    };
    let c = ControllerDf::Vsc(VscParams::default());
    let opts = SolveOptions {
        grid_amplitude: 16,
        grid_frequency: 16,
        ..SolveOptions::default()
    };
    let sols = predict_with(&c, &plant, Bounds::new(1e-3, 1.0, 0.5, 50.0), &opts).unwrap();
    println!(
        "FOM-VSC + backlash (eps 0): {:?}",
        sols.iter()
            .map(|s| (
                s.amplitude,
                s.frequency,
                s.stable,
                s.distortion,
                s.plant_periodic,
                s.plant_rel_error
            ))
            .collect::<Vec<_>>()
    );
    assert_eq!(sols.len(), 1, "{sols:#?}");
    assert!(sols[0].amplitude > 0.5 * 0.009 && sols[0].amplitude < 4.0 * 0.009);
    for s in &sols {
        // Independent path: the plant DF at the predicted *position* amplitude.
        let p = plant.at_amplitude(s.amplitude, s.frequency).unwrap();
        let f = Complex::ONE + c.df(s.amplitude, s.frequency) * p.np;
        println!("  re-check at a: |1 + Nc Np| = {:.2e}", f.abs());
        assert!(f.abs() < 1e-2, "{s:#?}");
    }
}
