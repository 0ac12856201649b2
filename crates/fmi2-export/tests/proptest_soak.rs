//! Soak test (ignored by default; CI runs it from scripts/test.sh as its own stage with
//! `cargo test --release -p fmi2-export --test proptest_soak -- --ignored soak`):
//! 1e6 communication steps of a closed loop, Robot2R (backlash at joint 1, friction at
//! joint 2: events all the time) and two VSC (first- and second-order surface), through
//! the generic C ABI functions in-process, with the memory-allocating paths exercised on
//! the way (FMU states taken, serialized, restored and freed; refused calls that log;
//! debug logging switched). The resident set size (/proc/self/statm) after the run may
//! exceed the one after a warm-up by a small slack only.
#![allow(unsafe_code)]

mod proptest_common;

use fmi2_export::abi;
use jointdf_fmus::{robot2r::Robot2R, vsc::Vsc};
use proptest_common::{ERROR, Fmu, OK, sys, vr};

/// Resident set size in bytes.
fn rss() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

struct Loop {
    robot: Fmu<Robot2R>,
    vsc: [Fmu<Vsc>; 2],
    r_out: [u32; 6],
    r_tau: [u32; 2],
    v_in: [u32; 6],
    v_tau: u32,
    t: f64,
}

impl Loop {
    fn new() -> Self {
        let robot = Fmu::<Robot2R>::new("soak");
        assert_eq!(robot.set_integer("model1", 2), OK);
        assert_eq!(robot.set_integer("model2", 1), OK);
        assert_eq!(robot.init(0.0), OK, "{:?}", robot.logs());
        let vsc = [Fmu::<Vsc>::new("soak1"), Fmu::<Vsc>::new("soak2")];
        assert_eq!(vsc[1].set_integer("order", 2), OK);
        for v in &vsc {
            assert_eq!(v.init(0.0), OK);
        }
        let names = ["q1", "q2", "dq1", "dq2", "ddq1", "ddq2"];
        let inputs = ["q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq"];
        Loop {
            r_out: names.map(vr::<Robot2R>),
            r_tau: ["tau1", "tau2"].map(vr::<Robot2R>),
            v_in: inputs.map(vr::<Vsc>),
            v_tau: vr::<Vsc>("tau"),
            robot,
            vsc,
            t: 0.0,
        }
    }

    /// One communication step of 1 ms (Gauss-Seidel, the loop through ddq not iterated).
    fn step(&mut self) {
        const H: f64 = 1e-3;
        let mut x = [0.0; 6];
        assert_eq!(self.robot.get_reals(&self.r_out, &mut x), OK);
        let mut tau = [0.0; 2];
        for (j, v) in self.vsc.iter().enumerate() {
            let q_ref = [0.2, -0.3][j] + 0.05 * (2.0 * self.t).sin();
            let inputs = [q_ref, 0.0, 0.0, x[j], x[2 + j], x[4 + j]];
            assert_eq!(v.set_reals(&self.v_in, &inputs), OK);
            let mut out = [0.0];
            assert_eq!(v.get_reals(&[self.v_tau], &mut out), OK);
            tau[j] = out[0];
        }
        assert_eq!(self.robot.set_reals(&self.r_tau, &tau), OK);
        let s = self.robot.step(self.t, H);
        assert_eq!(s, OK, "t = {}: {:?}", self.t, self.robot.logs());
        for v in &self.vsc {
            assert_eq!(v.step(self.t, H), OK);
        }
        self.t += H;
    }

    /// The allocating paths: FMU state round trip, refused calls (logged), logging on/off.
    fn churn(&mut self) {
        let f = &self.robot;
        let bytes = f.state_bytes();
        assert_eq!(f.load_bytes(&bytes), OK);
        assert_eq!(f.load_bytes(&bytes[..bytes.len() / 2]), ERROR);
        let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
        unsafe {
            assert_eq!(abi::get_fmu_state::<Robot2R>(f.c, &mut st), OK);
            assert_eq!(abi::get_fmu_state::<Robot2R>(f.c, &mut st), OK);
            assert_eq!(abi::free_fmu_state::<Robot2R>(f.c, &mut st), OK);
            let cats = [c"logEvents".as_ptr(), c"logCalls".as_ptr()];
            assert_eq!(
                abi::set_debug_logging::<Robot2R>(f.c, 1, 2, cats.as_ptr()),
                OK
            );
            assert_eq!(
                abi::set_debug_logging::<Robot2R>(f.c, 0, 0, std::ptr::null()),
                OK
            );
        }
        assert_eq!(self.vsc[0].step(self.t + 1.0, 1e-3), ERROR);
        assert_eq!(self.vsc[0].set_real("order", 2.0), ERROR);
        // drop what was logged (the capture would otherwise grow)
        f.logs();
        self.vsc[0].logs();
        self.vsc[1].logs();
    }
}

#[test]
#[ignore = "soak: 1e6 communication steps (a few seconds); run with -- --ignored soak"]
fn soak_a_million_steps_in_constant_memory() {
    const STEPS: usize = 1_000_000;
    const WARM_UP: usize = 20_000;
    const SLACK: u64 = 1 << 20;
    let started = std::time::Instant::now();
    let mut l = Loop::new();
    for k in 0..WARM_UP {
        l.step();
        if k % 100 == 99 {
            l.churn();
        }
    }
    let before = rss();
    for k in WARM_UP..STEPS {
        l.step();
        if k % 100 == 99 {
            l.churn();
        }
    }
    let after = rss();
    let impacts = {
        let mut n = [0];
        l.robot.get_integers(&[vr::<Robot2R>("impacts1")], &mut n);
        n[0]
    };
    eprintln!(
        "soak: {STEPS} steps in {:.1} s, t = {:.1} s, {impacts} impacts at joint 1, \
         RSS {:.1} -> {:.1} MiB",
        started.elapsed().as_secs_f64(),
        l.t,
        before as f64 / 1048576.0,
        after as f64 / 1048576.0
    );
    assert!(
        after <= before + SLACK,
        "the resident set grew from {before} to {after} bytes over {} steps",
        STEPS - WARM_UP
    );
    assert!(impacts > 0, "the backlash joint never hit");
}
