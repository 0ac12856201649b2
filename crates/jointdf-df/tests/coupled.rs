//! The coupled prediction ([`jointdf_df::coupled`]) against independent checks:
//! (a) the eigenvalues of the linearized coupled closed loop, a state matrix built here
//! from the physics crate's own mass matrix (read from its accelerations) and docs/model.md's
//! joint equations, decomposed by nalgebra; (b) the Schur-complement limits of a free
//! and a clamped other joint; (c) the flexible joint 2's resonance on the coupled arm.

use jointdf_df::coupled::link_matrices;
use jointdf_df::*;
use jointdf_physics::controllers::{PidParams, SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, Robot, RobotParams};
use nalgebra::DMatrix;

fn fom(k: f64) -> VscParams {
    VscParams {
        order: SurfaceOrder::First,
        k,
        tau_max: 10.0,
        c: 2.5,
        xi: 2.5,
        omega_n: 10.0,
    }
}

fn som(k: f64) -> VscParams {
    VscParams {
        order: SurfaceOrder::Second,
        ..fom(k)
    }
}

fn arm(models: [JointModel; 2]) -> RobotParams {
    let mut p = RobotParams {
        decoupled: false,
        ..RobotParams::default()
    };
    p.joints[0].model = models[0];
    p.joints[1].model = models[1];
    p
}

/// The rigid arm's mass matrix `H(q)` as the physics computes it: `ddq = H^-1 tau` at
/// rest, read column by column from its accelerations.
fn physics_mass_matrix(p: &RobotParams, q: [f64; 2]) -> [[f64; 2]; 2] {
    let mut pp = p.clone();
    pp.joints[0].model = JointModel::Rigid;
    pp.joints[1].model = JointModel::Rigid;
    pp.q0 = q;
    pp.dq0 = [0.0, 0.0];
    let r = Robot::new(pp).unwrap();
    let d0 = r.outputs([0.0, 0.0]).ddq;
    let c0 = r.outputs([1.0, 0.0]).ddq;
    let c1 = r.outputs([0.0, 1.0]).ddq;
    let hinv = [
        [c0[0] - d0[0], c1[0] - d0[0]],
        [c0[1] - d0[1], c1[1] - d0[1]],
    ];
    let det = hinv[0][0] * hinv[1][1] - hinv[0][1] * hinv[1][0];
    [
        [hinv[1][1] / det, -hinv[0][1] / det],
        [-hinv[1][0] / det, hinv[0][0] / det],
    ]
}

/// A linear controller on `e = -q`: `tau = k2 e'' + k1 e' + k0 e + ki int e`.
#[derive(Clone, Copy)]
struct Lin {
    k2: f64,
    k1: f64,
    k0: f64,
    ki: f64,
}

fn lin_of(c: &ControllerDf) -> Lin {
    match c {
        ControllerDf::Vsc(v) => match v.order {
            SurfaceOrder::First => Lin {
                k2: 0.0,
                k1: v.k,
                k0: v.k * v.c,
                ki: 0.0,
            },
            SurfaceOrder::Second => Lin {
                k2: v.k,
                k1: v.k * 2.0 * v.xi * v.omega_n,
                k0: v.k * v.omega_n * v.omega_n,
                ki: 0.0,
            },
        },
        ControllerDf::Pid(p) => Lin {
            k2: 0.0,
            k1: p.kd,
            k0: p.kp,
            ki: p.ki,
        },
        ControllerDf::Static(_) => panic!("not an arm controller"),
    }
}

/// Eigenvalues of the closed loop of both joints (rigid or flexible, each with its
/// linear controller), linearized at rest at `q`, from docs/model.md's equations:
/// `L(q) q'' = K_m (q_m - q)` (flexible) or `(L + J_M diag) q'' = tau` (rigid) and
/// `J_M q_m'' + B_m q_m' + K_m (q_m - q) = tau`.
fn closed_loop_eigenvalues(p: &RobotParams, q: [f64; 2], ctrl: [Lin; 2]) -> Vec<(f64, f64)> {
    let h = physics_mass_matrix(p, q);
    let jm = [p.j1m + p.j1g, p.j2m + p.j2g];
    let flex = [0, 1].map(|i| p.joints[i].model == JointModel::Flexible);
    // Coordinates: q1, q2, then the motors of the flexible joints.
    let mut motor = [0usize, 1];
    let mut n = 2;
    for i in 0..2 {
        if flex[i] {
            motor[i] = n;
            n += 1;
        }
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut c = DMatrix::<f64>::zeros(n, n);
    let mut k = DMatrix::<f64>::zeros(n, n);
    for i in 0..2 {
        for j in 0..2 {
            // H holds the locked motors; flexible ones are separate bodies.
            m[(i, j)] = h[i][j] - if i == j && flex[i] { jm[i] } else { 0.0 };
        }
    }
    for i in 0..2 {
        if flex[i] {
            let (km, bm, q_m) = (p.joints[i].km, p.joints[i].bm, motor[i]);
            m[(q_m, q_m)] = jm[i];
            c[(q_m, q_m)] = bm;
            k[(q_m, q_m)] += km;
            k[(i, i)] += km;
            k[(q_m, i)] -= km;
            k[(i, q_m)] -= km;
        }
        // tau_i = -(k2 q_i'' + k1 q_i' + k0 q_i + ki z_i), acting on the motor coordinate.
        m[(motor[i], i)] += ctrl[i].k2;
        c[(motor[i], i)] += ctrl[i].k1;
        k[(motor[i], i)] += ctrl[i].k0;
    }
    let integ: Vec<usize> = (0..2).filter(|&i| ctrl[i].ki != 0.0).collect();
    let nz = integ.len();
    let dim = nz + 2 * n;
    let minv = m
        .clone()
        .try_inverse()
        .expect("closed-loop mass matrix invertible");
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    // z' = q_i
    for (r, &i) in integ.iter().enumerate() {
        a[(r, nz + i)] = 1.0;
    }
    // x' = v
    for i in 0..n {
        a[(nz + i, nz + n + i)] = 1.0;
    }
    // v' = M^-1 (-K x - C v - Ki z)
    let mk = -&minv * &k;
    let mc = -&minv * &c;
    for r in 0..n {
        for col in 0..n {
            a[(nz + n + r, nz + col)] = mk[(r, col)];
            a[(nz + n + r, nz + n + col)] = mc[(r, col)];
        }
        for (zi, &i) in integ.iter().enumerate() {
            a[(nz + n + r, zi)] = -minv[(r, motor[i])] * ctrl[i].ki;
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect()
}

fn max_re(ev: &[(f64, f64)]) -> (f64, f64) {
    ev.iter()
        .copied()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// The gain (by `with_gain`) in `[lo, hi]` where the rightmost eigenvalue crosses the
/// imaginary axis (stable at `lo`, unstable at `hi`), and its frequency.
fn eigen_crossing(lo: f64, hi: f64, eig: impl Fn(f64) -> Vec<(f64, f64)>) -> (f64, f64) {
    let (mut lo, mut hi) = (lo, hi);
    assert!(max_re(&eig(lo)).0 < 0.0, "stable at the low gain");
    assert!(max_re(&eig(hi)).0 > 0.0, "unstable at the high gain");
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if max_re(&eig(mid)).0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let g = 0.5 * (lo + hi);
    (g, max_re(&eig(g)).1.abs())
}

/// The phase crossover of `L(jw) = C(jw) G(jw)` (`Im L = 0`, `Re L < 0`) in `[w0, w1]`
/// and the gain factor `-1 / Re L` that puts `-1` on it.
fn nyquist_crossing(w0: f64, w1: f64, l: impl Fn(f64) -> Complex) -> (f64, f64) {
    let (mut a, mut b) = (w0, w1);
    assert!(
        l(a).im.signum() != l(b).im.signum(),
        "a phase crossover in the bracket"
    );
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if l(m).im.signum() == l(a).im.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    let w = 0.5 * (a + b);
    (w, -1.0 / l(w).re)
}

#[test]
fn the_physics_mass_matrix_is_model_md_s() {
    let p = arm([JointModel::Rigid, JointModel::Rigid]);
    for q2 in [0.0, 0.7, 2.0] {
        let h = physics_mass_matrix(&p, [0.3, q2]);
        let (l, _) = link_matrices(&p, [0.3, q2]);
        for i in 0..2 {
            for j in 0..2 {
                let lock = if i == j { 5.0 } else { 0.0 };
                assert!((h[i][j] - l[i][j] - lock).abs() < 1e-9, "{h:?} {l:?}");
            }
        }
    }
    let h = physics_mass_matrix(&p, [0.0, 0.0]);
    assert!((h[0][0] - 25.75).abs() < 1e-9 && (h[0][1] - 9.0).abs() < 1e-9);
}

/// (a) Flexible joint 2 under a SOM-VSC's linear part `K2 P(s)`, joint 1 rigid under
/// the Fig. 5 SOM-VSC: the gain at which an eigenvalue pair of the state matrix
/// crosses the imaginary axis, and its frequency, are the coupled Nyquist condition's
/// (`1 + K2 P(jw0) G_c(jw0) = 0`), not the decoupled one's.
#[test]
fn flexible_som_boundary_is_the_closed_loop_eigenvalues() {
    let p = arm([JointModel::Rigid, JointModel::Flexible]);
    let other = ControllerDf::Vsc(som(10.0));
    let eig = |k2: f64| {
        closed_loop_eigenvalues(
            &p,
            [0.0, 0.0],
            [lin_of(&other), lin_of(&ControllerDf::Vsc(som(k2)))],
        )
    };
    let (k_eig, w_eig) = eigen_crossing(0.1, 20.0, eig);
    let plant = CoupledPlant::new(&p, 1, [0.0, 0.0], other.clone()).unwrap();
    let unit = ControllerDf::Vsc(som(1.0));
    let (w_ny, k_ny) = nyquist_crossing(0.8 * w_eig, 1.25 * w_eig, |w| {
        unit.linear_gain(w) * plant.linear_plant(w)
    });
    eprintln!(
        "flexible j2 SOM: eigenvalues cross at K2 = {k_eig:.6}, w0 = {w_eig:.4}; \
         coupled Nyquist: K2 = {k_ny:.6}, w = {w_ny:.4}"
    );
    assert!((k_ny / k_eig - 1.0).abs() < 1e-6, "{k_ny} vs {k_eig}");
    assert!((w_ny / w_eig - 1.0).abs() < 1e-6, "{w_ny} vs {w_eig}");
    let f_c = Complex::ONE + unit.linear_gain(w_eig) * plant.linear_plant(w_eig) * k_eig;
    assert!(f_c.abs() < 1e-6, "coupled |1 + C G_c| = {}", f_c.abs());
    // The decoupled plant misses it: its crossing is elsewhere.
    let dec = plant.decoupled().unwrap();
    let f_d = Complex::ONE + unit.linear_gain(w_eig) * dec.linear_part(w_eig) * k_eig;
    eprintln!("  decoupled |1 + C G| there = {:.3}", f_d.abs());
    assert!(f_d.abs() > 0.3, "decoupled |1 + C G| = {}", f_d.abs());
    // The saturated SOM-VSC above the boundary: a limit cycle on the phase crossover
    // (n_sat is real, so the frequency is the crossover's, whatever the amplitude).
    let ctrl = ControllerDf::Vsc(som(1.5 * k_eig));
    let lin = plant.clone().with_other_loop(OtherLoop::Linear);
    let preds = predict_coupled(&ctrl, &lin, Bounds::new(1e-6, 10.0, 1.0, 2000.0)).unwrap();
    eprintln!("  predictions (other loop linear): {:?}", freq_amp(&preds));
    assert!(
        preds
            .iter()
            .any(|pr| (pr.frequency / w_eig - 1.0).abs() < 1e-6 && pr.stable),
        "a stable cycle at w0 = {w_eig}: {preds:?}"
    );
}

fn freq_amp(p: &[Prediction]) -> Vec<(f64, f64, bool)> {
    p.iter()
        .map(|x| (x.frequency, x.amplitude, x.stable))
        .collect()
}

/// (a) Rigid joint 2 under a PID (Ki varied), joint 1 rigid under the Fig. 5 FOM-VSC:
/// the integral gain of the crossing, eigenvalues against the coupled Nyquist
/// condition; the decoupled criterion `Ki J = Kd Kp` (J = 9) gives another gain.
#[test]
fn rigid_pid_boundary_is_the_closed_loop_eigenvalues() {
    let p = arm([JointModel::Rigid, JointModel::Rigid]);
    let other = ControllerDf::Vsc(fom(10.0));
    let pid = |ki: f64| {
        ControllerDf::Pid(PidParams {
            kp: 20.0,
            ki,
            kd: 2.0,
            tau_max: 10.0,
        })
    };
    let eig = |ki: f64| closed_loop_eigenvalues(&p, [0.0, 0.0], [lin_of(&other), lin_of(&pid(ki))]);
    let (ki_eig, w_eig) = eigen_crossing(0.1, 40.0, eig);
    let plant = CoupledPlant::new(&p, 1, [0.0, 0.0], other).unwrap();
    let f_c = Complex::ONE + pid(ki_eig).linear_gain(w_eig) * plant.linear_plant(w_eig);
    let dec = plant.decoupled().unwrap();
    let f_d = Complex::ONE + pid(ki_eig).linear_gain(w_eig) * dec.linear_part(w_eig);
    let ki_dec = 2.0 * 20.0 / 9.0;
    eprintln!(
        "rigid j2 PID: eigenvalues cross at Ki = {ki_eig:.6}, w0 = {w_eig:.5}; \
         |1 + C G_c| = {:.2e}, decoupled |1 + C G| = {:.3}, decoupled Ki = {ki_dec:.4}",
        f_c.abs(),
        f_d.abs()
    );
    assert!(f_c.abs() < 1e-6, "coupled |1 + C G_c| = {}", f_c.abs());
    assert!(f_d.abs() > 0.05, "decoupled |1 + C G| = {}", f_d.abs());
    assert!((ki_eig / ki_dec - 1.0).abs() > 0.05);
}

/// (b) The Schur-complement limits: the other joint free (zero gains) and clamped
/// (a huge proportional gain), for both joints under test; and the same limits reached
/// by a FOM-VSC on the other joint at high (free) and low (clamped) frequency.
#[test]
fn schur_complement_limits() {
    let free = ControllerDf::Pid(PidParams {
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
        tau_max: 10.0,
    });
    let clamp = ControllerDf::Pid(PidParams {
        kp: 1e14,
        ki: 0.0,
        kd: 0.0,
        tau_max: 10.0,
    });
    let vsc = ControllerDf::Vsc(fom(10.0));
    let p = arm([JointModel::Rigid, JointModel::Rigid]);
    let (l, _) = link_matrices(&p, [0.0, 0.0]);
    assert_eq!((l[0][0], l[0][1], l[1][1]), (20.75, 9.0, 4.0));
    let (h11, h22) = (l[0][0] + 5.0, l[1][1] + 5.0);
    let total = |pl: &CoupledPlant, w: f64| -pl.linear_plant(w).inv().re / (w * w);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    // Joint 2: link L22 - L12^2/H11 = 0.854, with its motor 5.854; clamped 4 and 9.
    let schur2 = l[1][1] - l[0][1] * l[0][1] / h11;
    let schur1 = l[0][0] - l[0][1] * l[0][1] / h22;
    eprintln!(
        "Schur: joint 2 link {schur2:.6} (diagonal 4), joint 1 link {schur1:.6} (10.75 / 20.75)"
    );
    for (joint, schur, diag) in [(1usize, schur2, l[1][1]), (0, schur1, l[0][0])] {
        let f = CoupledPlant::new(&p, joint, [0.0, 0.0], free.clone()).unwrap();
        let c = CoupledPlant::new(&p, joint, [0.0, 0.0], clamp.clone()).unwrap();
        let v = CoupledPlant::new(&p, joint, [0.0, 0.0], vsc.clone()).unwrap();
        for w in [0.1, 10.0, 1000.0] {
            assert!(
                rel(f.link_inertia_seen(w), schur) < 1e-12,
                "free link, w = {w}"
            );
            assert!(
                rel(total(&f, w), schur + 5.0) < 1e-12,
                "free total, w = {w}"
            );
        }
        // (clamped: the error is L_to^2 w^2 / Kp)
        for w in [0.1, 10.0] {
            assert!(
                rel(c.link_inertia_seen(w), diag) < 1e-9,
                "clamped link, w = {w}"
            );
            assert!(
                rel(total(&c, w), diag + 5.0) < 1e-9,
                "clamped total, w = {w}"
            );
        }
        let (hi, lo) = (v.link_inertia_seen(1e4), v.link_inertia_seen(1e-3));
        eprintln!(
            "  joint {}: FOM-VSC other: link inertia {hi:.6} at 1e4 rad/s, {lo:.6} at 1e-3 rad/s",
            joint + 1
        );
        assert!(rel(hi, schur) < 1e-4 && rel(lo, diag) < 1e-4, "{hi} {lo}");
        assert!(rel(total(&v, 1e4), schur + 5.0) < 1e-4);
        assert!(rel(total(&v, 1e-3), diag + 5.0) < 1e-4);
    }
    // The numbers.
    assert!((schur2 - 0.8544).abs() < 1e-3 && (schur1 - 11.75).abs() < 1e-12);
    // Flexible joint 2, free joint 1: the link behind the spring sees the Schur
    // complement; low frequency, the motor and that link together.
    let pf = arm([JointModel::Rigid, JointModel::Flexible]);
    let f = CoupledPlant::new(&pf, 1, [0.0, 0.0], free).unwrap();
    assert!(rel(f.link_inertia_seen(170.0), schur2) < 1e-12);
    let low = total(&f, 0.5);
    assert!(rel(low, schur2 + 5.0) < 1e-4, "{low}");
}

/// The decoupled arm (`decoupled = true`): the coupled plant is the decoupled DF.
#[test]
fn decoupled_arm_gives_the_decoupled_plant() {
    for model in [
        JointModel::Rigid,
        JointModel::Flexible,
        JointModel::Friction,
    ] {
        for joint in [0, 1] {
            let mut p = arm([JointModel::Rigid, JointModel::Rigid]);
            p.joints[joint].model = model;
            p.decoupled = true;
            let c = CoupledPlant::new(&p, joint, [0.0, 0.0], ControllerDf::Vsc(fom(10.0))).unwrap();
            let d = c.decoupled().unwrap();
            for w in [3.0, 95.0] {
                let x = if model == JointModel::Friction {
                    30.0
                } else {
                    0.01
                };
                let pc = c.at_natural(x, w).unwrap();
                let pd = d.at_natural(x, w).unwrap();
                assert!(
                    (pc.np - pd.np).abs() <= 1e-12 * pd.np.abs(),
                    "{model:?} joint {joint} w {w}: {:?} vs {:?}",
                    pc.np,
                    pd.np
                );
                assert!((pc.amplitude / pd.amplitude - 1.0).abs() < 1e-12);
            }
        }
    }
}

/// The peak of `|G(jw)|` in `[w0, w1]` (a fine scan, then golden-section refinement).
fn resonance(w0: f64, w1: f64, g: impl Fn(f64) -> Complex) -> f64 {
    let n = 2000;
    let ws: Vec<f64> = (0..=n)
        .map(|i| w0 * (w1 / w0).powf(i as f64 / n as f64))
        .collect();
    let i = (0..=n)
        .max_by(|&a, &b| g(ws[a]).abs().total_cmp(&g(ws[b]).abs()))
        .unwrap();
    let (mut a, mut b) = (ws[i.saturating_sub(1)], ws[(i + 1).min(n)]);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if g(c).abs() > g(d).abs() {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// (c) Flexible joint 2, joint 1 under the Fig. 5 FOM-VSC: the resonance moves from ~95
/// (decoupled) to ~166 rad/s (link 2 sees the Schur complement).
#[test]
fn coupled_flexible_resonance_moves_to_166() {
    let p = arm([JointModel::Rigid, JointModel::Flexible]);
    let plant = CoupledPlant::new(&p, 1, [0.0, 0.0], ControllerDf::Vsc(fom(10.0))).unwrap();
    let dec = plant.decoupled().unwrap();
    let w_c = resonance(50.0, 400.0, |w| plant.linear_plant(w));
    let w_d = resonance(50.0, 400.0, |w| dec.linear_part(w));
    // Undamped: w^2 = K_m (J_M + L) / (J_M L).
    let undamped = |l: f64| (2e4 * (5.0 + l) / (5.0 * l)).sqrt();
    let schur = 4.0 - 81.0 / 25.75;
    eprintln!(
        "flexible j2 resonance: coupled {w_c:.2} rad/s (undamped, L = {schur:.4}: {:.2}), \
         decoupled {w_d:.2} (undamped: {:.2}); link inertia seen at w_c: {:.4}",
        undamped(schur),
        undamped(4.0),
        plant.link_inertia_seen(w_c)
    );
    assert!(
        (w_c - undamped(schur)).abs() < 3.0 && (160.0..172.0).contains(&w_c),
        "{w_c}"
    );
    assert!((w_d - undamped(4.0)).abs() < 3.0, "{w_d}");
}

/// The study's case `j2-flexible-som-vsc-coupled` (joint 1 rigid under the same
/// SOM-VSC, co-simulated at 173.1 rad/s with a 1 ms communication step): the decoupled
/// prediction at ~108 rad/s; the coupled one in continuous time finds the loop linearly
/// stable (its phase crossover at ~200 rad/s has |K P G_c| = 0.946 < 1: no cycle), and
/// with the co-simulation's 1 ms hold (phase lag w h / 2 ~ 5 deg at 173 rad/s, more
/// than the ~3 deg the continuous loop lacks) a stable cycle within 10 % of 173.1.
#[test]
fn study_flexible_som_case_coupled() {
    let p = arm([JointModel::Rigid, JointModel::Flexible]);
    let ctrl = ControllerDf::Vsc(som(10.0));
    let plant = CoupledPlant::new(&p, 1, [0.0, 0.0], ctrl.clone()).unwrap();
    let bounds = Bounds::new(1e-6, 10.0, 1.0, 2000.0);
    let dec = predict(&ctrl, &plant.decoupled().unwrap(), bounds).unwrap();
    let cont = predict_coupled(&ctrl, &plant, bounds).unwrap();
    let held = plant.clone().with_communication_step(1e-3);
    let cpl = predict_coupled(&ctrl, &held, bounds).unwrap();
    eprintln!(
        "j2 flexible SOM-VSC: decoupled {:?}\n  coupled, continuous {:?}\n  coupled, 1 ms hold {:?}",
        freq_amp(&dec),
        freq_amp(&cont),
        freq_amp(&cpl)
    );
    for pr in &cpl {
        let (_, o) = held.plant_at(pr.amplitude, pr.frequency).unwrap();
        eprintln!("  other joint at the coupled cycle: {o:?}");
    }
    assert!(
        dec.iter()
            .any(|x| (x.frequency - 107.8).abs() < 1.0 && x.stable)
    );
    assert!(cont.is_empty(), "{cont:?}");
    assert!(
        cpl.iter()
            .any(|x| x.stable && (x.frequency / 173.1 - 1.0).abs() < 0.1),
        "{cpl:?}"
    );
}
