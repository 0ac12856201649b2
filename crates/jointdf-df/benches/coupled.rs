//! The coupled prediction's cost: a coupled prediction of one case against the decoupled one, timed
//! in the same run. `cargo bench -p jointdf-df --bench coupled`. The case is the study's
//! `j2-flexible-som-vsc-coupled` (flexible joint 2, SOM-VSC at the Fig. 5 gains, joint 1
//! rigid under the same controller, the study's box a in [1e-6, 10] rad, w in [1, 2000]
//! rad/s), with the co-simulation's 1 ms hold for the coupled one; then the same with the
//! friction joint 2 under the unstable PID (a numerical DF). Each prediction is repeated
//! and the median time reported, with the ratio coupled / decoupled.

use std::time::Instant;

use jointdf_df::*;
use jointdf_physics::controllers::{PidParams, SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};

fn median_ms(reps: usize, mut f: impl FnMut() -> usize) -> (f64, usize) {
    let mut t: Vec<f64> = Vec::with_capacity(reps);
    let mut n = 0;
    for _ in 0..reps {
        let t0 = Instant::now();
        n = std::hint::black_box(f());
        t.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    (t[reps / 2], n)
}

fn main() {
    let threads = rayon::current_num_threads();
    println!("coupled vs decoupled prediction, {threads} rayon threads, median of repeats");
    let som = ControllerDf::Vsc(VscParams {
        order: SurfaceOrder::Second,
        k: 10.0,
        tau_max: 10.0,
        c: 2.5,
        xi: 2.5,
        omega_n: 10.0,
    });
    let pid = ControllerDf::Pid(PidParams {
        kp: 20.0,
        ki: 20.0,
        kd: 2.0,
        tau_max: 10.0,
    });
    let cases = [
        (
            "j2 flexible + SOM-VSC",
            JointModel::Flexible,
            som,
            Bounds::new(1e-6, 10.0, 1.0, 2000.0),
            51,
        ),
        (
            "j2 friction + PID 20/20/2",
            JointModel::Friction,
            pid,
            Bounds::new(1e-4, 10.0, 0.05, 300.0),
            3,
        ),
    ];
    for (name, model, ctrl, bounds, reps) in cases {
        let mut p = RobotParams {
            decoupled: false,
            ..RobotParams::default()
        };
        p.joints[1].model = model;
        let dec = PlantDf::from_robot(&p, 1).unwrap();
        let cpl = CoupledPlant::new(&p, 1, [0.0, 0.0], ctrl.clone())
            .unwrap()
            .with_communication_step(1e-3);
        let (td, nd) = median_ms(reps, || predict(&ctrl, &dec, bounds).unwrap().len());
        let (tc, nc) = median_ms(reps, || predict_coupled(&ctrl, &cpl, bounds).unwrap().len());
        println!(
            "  {name}: decoupled {td:.2} ms ({nd} cycles), coupled {tc:.2} ms ({nc} cycles), \
             ratio {:.2}",
            tc / td
        );
    }
}
