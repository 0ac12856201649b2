//! Imports the packed FMUs `target/fmu/VSC.fmu` and `target/fmu/PID.fmu` with the `fmi`
//! crate (the real shared libraries, loaded through the FMI 2.0 C API, not the Rust
//! types behind them), runs them as Co-Simulation slaves and checks `tau` against the
//! formulas of docs/model.md sec. 3.
//!
//! The FMUs are built by `cargo run --release -p fmu-build` (scripts/test.sh does it
//! before `cargo test`) into `$CARGO_TARGET_DIR/fmu` or `target/fmu`; `JOINTDF_FMU_DIR`
//! overrides the directory they are read from.

use std::path::PathBuf;
use std::sync::{Mutex, Once};

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};

const TOL: f64 = 1e-12;

mod common;

fn fmu_path(name: &str) -> PathBuf {
    let path = common::fmu_dir().join(format!("{name}.fmu"));
    assert!(
        path.is_file(),
        "{} is missing: build the FMUs first with `cargo run --release -p fmu-build`",
        path.display()
    );
    path
}

// ------------------------------------------------------------------ log capture
// The fmi crate forwards the FMU's logger callback to the `log` crate, with the instance
// name as the record's target.
struct Capture;

static RECORDS: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        let entry = (
            record.target().to_owned(),
            record.level(),
            record.args().to_string(),
        );
        RECORDS.lock().unwrap().push(entry);
    }
    fn flush(&self) {}
}

fn capture_logs() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        log::set_logger(&Capture).expect("a logger was already installed");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

fn logged_errors(instance: &str) -> Vec<String> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(target, level, _)| target == instance && *level == log::Level::Error)
        .map(|(_, _, message)| message.clone())
        .collect()
}

// ------------------------------------------------------------------------ access
struct Fmu {
    name: &'static str,
    import: Fmi2Import,
}

impl Fmu {
    fn load(name: &'static str) -> Self {
        let path = fmu_path(name);
        let import: Fmi2Import = fmi::import::from_path(&path)
            .unwrap_or_else(|e| panic!("the fmi crate cannot import {}: {e}", path.display()));
        let md = import.model_description();
        assert_eq!(md.fmi_version, "2.0");
        let cs = md.co_simulation.as_ref().expect("no CoSimulation element");
        assert_eq!(cs.model_identifier, name);
        Self { name, import }
    }

    fn vr(&self, variable: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(variable)
            .unwrap_or_else(|e| panic!("{}: no variable {variable}: {e}", self.name))
            .value_reference
    }

    fn slave(&self, instance_name: &str) -> Slave<'_> {
        let inst = self
            .import
            .instantiate_cs(instance_name, false, false)
            .unwrap_or_else(|e| panic!("{}: instantiate failed: {e}", self.name));
        Slave {
            fmu: self,
            inst,
            t: 0.0,
        }
    }
}

struct Slave<'a> {
    fmu: &'a Fmu,
    inst: InstanceCS,
    t: f64,
}

impl Slave<'_> {
    fn set(&mut self, variable: &str, value: f64) {
        let vr = self.fmu.vr(variable);
        self.inst
            .set_real(&[vr], &[value])
            .unwrap_or_else(|e| panic!("fmi2SetReal({variable} = {value}): {e}"));
    }

    fn set_int(&mut self, variable: &str, value: i32) {
        let vr = self.fmu.vr(variable);
        self.inst
            .set_integer(&[vr], &[value])
            .unwrap_or_else(|e| panic!("fmi2SetInteger({variable} = {value}): {e}"));
    }

    fn set_all(&mut self, values: &[(&str, f64)]) {
        let vrs: Vec<u32> = values.iter().map(|(n, _)| self.fmu.vr(n)).collect();
        let vals: Vec<f64> = values.iter().map(|(_, v)| *v).collect();
        self.inst
            .set_real(&vrs, &vals)
            .unwrap_or_else(|e| panic!("fmi2SetReal({values:?}): {e}"));
    }

    fn get(&mut self, variable: &str) -> f64 {
        let mut value = [f64::NAN];
        self.inst
            .get_real(&[self.fmu.vr(variable)], &mut value)
            .unwrap_or_else(|e| panic!("fmi2GetReal({variable}): {e}"));
        value[0]
    }

    fn init(&mut self) {
        FmiInstance::enter_initialization_mode(&mut self.inst, None, self.t, None)
            .expect("fmi2SetupExperiment/fmi2EnterInitializationMode");
        FmiInstance::exit_initialization_mode(&mut self.inst).expect("fmi2ExitInitializationMode");
    }

    fn step(&mut self, k: usize, h: f64) {
        self.t = k as f64 * h;
        self.inst
            .do_step(self.t, h, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep({}, {h}): {e}", self.t));
        self.t = (k + 1) as f64 * h;
    }
}

fn clamp(x: f64, limit: f64) -> f64 {
    x.clamp(-limit, limit)
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= TOL * (1.0 + want.abs()),
        "{what}: got {got}, expected {want}"
    );
}

/// Inputs at time t: a tracking error that sweeps through the saturation.
fn vsc_inputs(t: f64) -> [(&'static str, f64); 6] {
    [
        ("q_ref", 0.6 * (1.1 * t).sin()),
        ("dq_ref", 0.66 * (1.1 * t).cos()),
        ("ddq_ref", -0.726 * (1.1 * t).sin()),
        ("q", 0.1 * t),
        ("dq", 0.1),
        ("ddq", 0.3 * (2.0 * t).cos()),
    ]
}

struct VscParams {
    order: i32,
    k: f64,
    tau_max: f64,
    c: f64,
    xi: f64,
    omega_n: f64,
}

fn vsc_sigma_tau(p: &VscParams, u: &[(&str, f64); 6]) -> (f64, f64) {
    let v = |name: &str| u.iter().find(|(n, _)| *n == name).unwrap().1;
    let (e, de, dde) = (
        v("q_ref") - v("q"),
        v("dq_ref") - v("dq"),
        v("ddq_ref") - v("ddq"),
    );
    let sigma = if p.order == 1 {
        de + p.c * e
    } else {
        dde + 2.0 * p.xi * p.omega_n * de + p.omega_n * p.omega_n * e
    };
    (sigma, clamp(p.k * sigma, p.tau_max))
}

fn run_vsc(fmu: &Fmu, instance: &str, p: &VscParams, set_params: bool) {
    let mut s = fmu.slave(instance);
    if set_params {
        s.set_int("order", p.order);
        s.set("K", p.k);
        s.set("tau_max", p.tau_max);
        s.set("c", p.c);
        s.set("xi", p.xi);
        s.set("omega_n", p.omega_n);
    }
    s.init();
    let h = 0.01;
    let (mut saturated, mut linear) = (0, 0);
    for k in 0..600 {
        let t = k as f64 * h;
        let u = vsc_inputs(t);
        s.set_all(&u);
        let (sigma, tau) = vsc_sigma_tau(p, &u);
        assert_close(
            s.get("sigma"),
            sigma,
            &format!("{instance}: sigma at t = {t}"),
        );
        assert_close(s.get("tau"), tau, &format!("{instance}: tau at t = {t}"));
        if tau.abs() == p.tau_max {
            saturated += 1;
        } else {
            linear += 1;
        }
        s.step(k, h);
    }
    assert!(
        saturated > 0 && linear > 0,
        "{instance}: {saturated} saturated, {linear} linear steps"
    );
}

#[test]
fn vsc_first_and_second_order_follow_the_formula() {
    let fmu = Fmu::load("VSC");
    for order in [1, 2] {
        let p = VscParams {
            order,
            k: 4.0,
            tau_max: 3.0,
            c: 3.0,
            xi: 0.8,
            omega_n: 5.0,
        };
        run_vsc(&fmu, &format!("vsc_order{order}"), &p, true);
    }
}

#[test]
fn vsc_defaults_are_those_of_the_paper() {
    let fmu = Fmu::load("VSC");
    let p = VscParams {
        order: 1,
        k: 10.0,
        tau_max: 10.0,
        c: 2.5,
        xi: 2.5,
        omega_n: 10.0,
    };
    run_vsc(&fmu, "vsc_defaults", &p, false);
}

#[test]
fn vsc_tunable_and_fixed_parameters_after_initialization() {
    capture_logs();
    let fmu = Fmu::load("VSC");
    let mut s = fmu.slave("vsc_tunable");
    s.init();
    s.set_all(&[("q_ref", 0.1), ("dq_ref", 0.05), ("q", 0.0), ("dq", 0.0)]);
    assert_close(
        s.get("tau"),
        10.0 * (0.05 + 2.5 * 0.1),
        "tau with the defaults",
    );
    s.step(0, 0.01);
    s.set("K", 2.0); // tunable: acts at once
    assert_close(s.get("tau"), 2.0 * (0.05 + 2.5 * 0.1), "tau after K = 2");
    let vr = fmu.vr("order");
    let result = s.inst.set_integer(&[vr], &[2]); // fixed: refused after initialization
    assert!(
        matches!(result, Err(Fmi2Error::Error)),
        "fmi2SetInteger(order) after initialization returned {result:?}, expected Err(Error)"
    );
    assert!(
        !logged_errors("vsc_tunable").is_empty(),
        "the refused fmi2SetInteger(order) logged no error message"
    );
}

#[test]
fn pid_integrates_the_held_error_and_saturates() {
    let fmu = Fmu::load("PID");
    let (kp, ki, kd, tau_max) = (2.0, 5.0, 1.0, 3.0);
    let mut s = fmu.slave("pid_formula");
    s.set("Kp", kp);
    s.set("Ki", ki);
    s.set("Kd", kd);
    s.set("tau_max", tau_max);
    s.init();
    let h = 0.005;
    let mut integral = 0.0;
    let (mut saturated, mut linear) = (0, 0);
    for k in 0..1200 {
        let t = k as f64 * h;
        let (q_ref, dq_ref, q, dq) = ((1.3 * t).sin(), 1.3 * (1.3 * t).cos(), 0.2 * t, 0.2);
        s.set_all(&[("q_ref", q_ref), ("dq_ref", dq_ref), ("q", q), ("dq", dq)]);
        let (e, de) = (q_ref - q, dq_ref - dq);
        let tau = clamp(kp * e + ki * integral + kd * de, tau_max);
        let got = s.get("tau");
        assert!(
            (got - tau).abs() <= 1e-9 * (1.0 + tau.abs()),
            "pid: tau at t = {t}: got {got}, expected {tau}"
        );
        if tau.abs() == tau_max {
            saturated += 1;
        } else {
            linear += 1;
        }
        s.step(k, h);
        integral += e * h; // e held over the step
    }
    assert!(
        saturated > 0 && linear > 0,
        "pid: {saturated} saturated, {linear} linear steps"
    );
}

/// PID inputs for steps k0..k0+n (h = 0.01): set, read tau, step.
fn pid_drive(s: &mut Slave<'_>, k0: usize, n: usize) -> Vec<f64> {
    let h = 0.01;
    (k0..k0 + n)
        .map(|k| {
            let t = k as f64 * h;
            let u = [
                ("q_ref", 0.3 + 0.2 * t.sin()),
                ("dq_ref", 0.2 * t.cos()),
                ("q", 0.0),
                ("dq", 0.0),
            ];
            s.set_all(&u);
            let tau = s.get("tau");
            s.step(k, h);
            tau
        })
        .collect()
}

#[test]
fn pid_state_round_trip_restores_the_integral() {
    let fmu = Fmu::load("PID");
    let mut s = fmu.slave("pid_state");
    s.set("Ki", 4.0);
    s.set("tau_max", 100.0);
    s.init();
    pid_drive(&mut s, 0, 50);
    let state = s.inst.get_fmu_state().expect("fmi2GetFMUstate");
    let reference = pid_drive(&mut s, 50, 30);
    s.inst.set_fmu_state(&state).ok().expect("fmi2SetFMUstate");
    assert_eq!(
        pid_drive(&mut s, 50, 30),
        reference,
        "outputs after fmi2SetFMUstate differ"
    );
    let blob = s
        .inst
        .serialize_fmu_state(&state)
        .expect("fmi2SerializeFMUstate");
    let mut other = fmu.slave("pid_state_other");
    other.set("Ki", 4.0);
    other.set("tau_max", 100.0);
    other.init();
    let restored = other
        .inst
        .deserialize_fmu_state(&blob)
        .expect("fmi2DeSerializeFMUstate");
    other
        .inst
        .set_fmu_state(&restored)
        .ok()
        .expect("fmi2SetFMUstate of the deserialized state");
    assert_eq!(
        pid_drive(&mut other, 50, 30),
        reference,
        "outputs after deserialization differ"
    );
}

#[test]
fn misuse_returns_error_and_logs_it() {
    capture_logs();
    for name in ["VSC", "PID"] {
        let fmu = Fmu::load(name);
        let instance = format!("{}_misuse", name.to_lowercase());
        let s = fmu.slave(&instance);
        let result = s.inst.do_step(0.0, 0.01, true);
        assert!(
            matches!(result, Err(Fmi2Error::Error)),
            "{name}: fmi2DoStep before initialization returned {result:?}, expected Err(Error)"
        );
        assert!(
            !logged_errors(&instance).is_empty(),
            "{name}: fmi2DoStep before initialization logged no error message"
        );
        // the same process goes on: a fresh instance works
        let mut fresh = fmu.slave(&format!("{instance}_fresh"));
        fresh.init();
        fresh.set_all(&[("q_ref", 0.2), ("dq_ref", 0.0), ("q", 0.0), ("dq", 0.0)]);
        assert!(fresh.get("tau").is_finite());
        fresh.step(0, 0.01);
    }
}
