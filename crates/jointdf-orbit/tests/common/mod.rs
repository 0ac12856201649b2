//! The study's flexible-joint case, shared by the loop tests: joint 2 flexible, from
//! q2 = 0.3 rad, integrated tightly; the SOM-VSC at its defaults (K = 10, tau_max = 10,
//! xi = 2.5, omega_n = 10).

#![allow(dead_code)]

use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use jointdf_physics::{JointModel, RobotParams};

/// The arm with joint 2 flexible, `decoupled` or not, `rtol = 1e-10`, `atol = 1e-12`.
pub fn flexible_joint2(decoupled: bool) -> RobotParams {
    let mut p = RobotParams {
        decoupled,
        ..RobotParams::default()
    };
    p.joints[1].model = JointModel::Flexible;
    p.q0 = [0.0, 0.3];
    p.solver.rtol = 1e-10;
    p.solver.atol = 1e-12;
    p
}

/// The SOM-VSC at its defaults.
pub fn som() -> VscParams {
    VscParams {
        order: SurfaceOrder::Second,
        ..VscParams::default()
    }
}
