//! Robot2R's directional derivatives: the arm's Model Exchange Jacobian applied to the
//! known direction (states and torques).

use super::*;

impl Robot2R {
    /// The value reference of each state of [`STATES`] and of the torques.
    fn references() -> ([u32; ME_STATES], [u32; 2]) {
        let vr = |name: &str| {
            VARIABLES
                .iter()
                .position(|v| v.name == name)
                .map_or(u32::MAX, |k| k as u32)
        };
        (STATES.map(vr), [vr("tau1"), vr("tau2")])
    }
    /// fmi2GetDirectionalDerivative from the arm's Model Exchange Jacobian.
    pub(super) fn directional(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        let robot = arm(&self.robot)?;
        let (states, torques) = Self::references();
        // The known direction in the physics' state layout and the torques.
        let (mut ds, mut dtau) = ([0.0; ME_STATES], [0.0; 2]);
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            if let Some(k) = states.iter().position(|&s| s == vr) {
                ds[PHYSICS[k]] += dv;
            } else if let Some(k) = torques.iter().position(|&s| s == vr) {
                dtau[k] += dv;
            } else {
                return Err(format!(
                    "value reference {vr} is no continuous state or input of Robot2R"
                ));
            }
        }
        let jac = robot.me_jacobian(self.tau);
        let row = |i: usize| -> f64 {
            (0..ME_STATES).map(|j| jac.dx[i][j] * ds[j]).sum::<f64>()
                + jac.dtau[i][0] * dtau[0]
                + jac.dtau[i][1] * dtau[1]
        };
        for (&vr, out) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let name = VARIABLES.get(vr as usize).map_or("", |v| v.name);
            // Physics indices: joint `j` at `4 j`, `q dq qrel dqrel` by `p % 4`; the
            // rows of the Jacobian are their derivatives.
            let j = usize::from(name.ends_with('2'));
            let sep = robot.modes()[j].separate();
            *out = match name {
                "energy" => {
                    let g = robot.me_energy_gradient();
                    (0..ME_STATES).map(|k| g[k] * ds[k]).sum()
                }
                // States: themselves (a slaved one is a constant).
                "q1" | "q2" => ds[4 * j],
                "qrel1" | "qrel2" => {
                    if sep {
                        ds[4 * j + 2]
                    } else {
                        0.0
                    }
                }
                "qm1" | "qm2" => ds[4 * j] + if sep { ds[4 * j + 2] } else { 0.0 },
                "dq1" | "dq2" => row(4 * j),
                "ddq1" | "ddq2" => row(4 * j + 1),
                "dqrel1" | "dqrel2" => row(4 * j + 2),
                "ddqrel1" | "ddqrel2" => row(4 * j + 3),
                "dqm1" | "dqm2" => row(4 * j) + row(4 * j + 2),
                _ => {
                    return Err(format!(
                        "value reference {vr} is no derivative or Real output of Robot2R"
                    ));
                }
            };
        }
        Ok(())
    }
}
