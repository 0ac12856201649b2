//! `jointdf study --quick` end to end (the real FMUs must be built: the test script runs
//! `cargo run --release -p fmu-build` first): what the physics guarantees, and the keys
//! of docs/fmus.md's results.json.

use std::process::Command;

mod common;
use common::fmu_dir;

#[test]
fn quick_study_reproduces_what_the_physics_guarantees() {
    let out = std::env::temp_dir().join(format!("jointdf-study-quick-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_jointdf"))
        .args(["study", "--quick", "--out"])
        .arg(&out)
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .status()
        .expect("run jointdf");
    assert!(status.success());
    let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
    let r: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let cases = r["cases"].as_array().expect("cases");
    assert!(cases.len() >= 10, "{} cases", cases.len());
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    for c in cases {
        let id = c["id"].as_str().expect("id");
        // docs/fmus.md keys.
        for key in [
            "id",
            "joint",
            "plant",
            "controller",
            "parameters",
            "prediction",
            "simulation",
        ] {
            assert!(!c[key].is_null(), "{id}: no {key}");
        }
        for p in c["prediction"].as_array().expect("prediction list") {
            for key in ["amplitude", "frequency", "stable"] {
                assert!(!p[key].is_null(), "{id}: prediction without {key}");
            }
        }
        let sim = &c["simulation"];
        // Every key is there; `offset` is a number where the joint comes to rest
        // (converged), `frequency` where it is measured (null when unresolved).
        for key in [
            "class",
            "amplitude",
            "frequency",
            "offset",
            "regime",
            "reason",
            "evidence",
        ] {
            assert!(sim.get(key).is_some(), "{id}: simulation without {key}");
        }
        for key in ["class", "amplitude", "regime", "reason", "evidence"] {
            assert!(!sim[key].is_null(), "{id}: simulation with a null {key}");
        }
        let regime = sim["regime"].as_str().unwrap();
        assert!(
            [
                "converged",
                "limit_cycle",
                "diverging",
                "irregular",
                "drifting",
                "unresolved"
            ]
            .contains(&regime),
            "{id}: {regime}"
        );
        if regime == "converged" {
            assert!(sim["offset"].is_f64(), "{id}: converged without offset");
        } else {
            assert!(sim["offset"].is_null(), "{id}: an offset without rest");
        }
        if regime == "limit_cycle" {
            assert!(
                sim["frequency"].is_f64(),
                "{id}: a limit cycle without frequency"
            );
        }
        assert_eq!(
            sim["frequency"].is_null(),
            sim["frequency_resolved"] == false,
            "{id}: frequency {} resolved {}",
            sim["frequency"],
            sim["frequency_resolved"]
        );
        // Every case has a prediction (computed without error) and a classified simulation.
        assert!(
            c["prediction_error"].is_null(),
            "{id}: prediction failed: {}",
            c["prediction_error"]
        );
        let class = sim["class"].as_str().unwrap();
        assert!(
            ["converged", "limit_cycle", "diverging", "irregular"].contains(&class),
            "{id}: {class}"
        );
        assert!(report.contains(id), "{id} missing from report.md");
        // What the physics guarantees: a rigid joint under a VSC, and a friction joint
        // under a VSC, converge, and the DF predicts no stable limit cycle.
        let plant = c["plant"].as_str().unwrap();
        let controller = c["controller"].as_str().unwrap();
        if (plant == "rigid" || plant == "friction") && controller.ends_with("VSC") {
            assert_eq!(class, "converged", "{id}");
            let stable = c["prediction"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p["stable"] == true);
            assert!(!stable, "{id}: a stable limit cycle predicted");
            if plant == "friction" {
                // Friction stops the joint where K |sigma| <= Fs: |e| <= Fs / (K c) = 0.2 rad (FOM).
                let offset = sim["offset"].as_f64().unwrap();
                assert!(offset.abs() <= 0.2 + 1e-9, "{id}: offset {offset}");
            }
        }
    }
    // Both predictions of the coupled case: the decoupled one unchanged in `prediction`,
    // the coupled one (with the co-simulation's 1 ms hold) in `prediction_coupled`, the
    // one judged; it matches the simulated cycle within 10 % / 30 %.
    let coupled = cases
        .iter()
        .find(|c| c["id"] == "j2-flexible-som-vsc-coupled")
        .expect("the coupled flexible SOM case");
    assert_eq!(coupled["judged_on"], "coupled");
    let pc = &coupled["prediction_coupled"];
    assert_eq!(pc["model"]["hold_modelled"], true);
    assert_eq!(pc["model"]["other_controller"], "FOM-VSC");
    assert!(pc["cycles"].as_array().unwrap().iter().all(|p| {
        ["amplitude", "frequency", "stable"]
            .iter()
            .all(|k| !p[*k].is_null())
    }));
    let ag = &coupled["agreement_coupled"];
    assert_eq!(coupled["simulation"]["class"], "limit_cycle");
    assert!(ag["frequency_error"].as_f64().unwrap().abs() < 0.1, "{ag}");
    assert!(ag["amplitude_error"].as_f64().unwrap().abs() < 0.3, "{ag}");
    assert!(report.contains("overlay-j2-flexible-som-vsc-coupled.svg"));
    for c in cases.iter().filter(|c| c["decoupled"] == true) {
        // judged on the decoupled DF, on the rattle orbit (below), or on the stick-slip map
        assert!(c["prediction_coupled"].is_null());
        assert!(["decoupled", "rattle", "stick_slip"].contains(&c["judged_on"].as_str().unwrap()));
    }
    // The rattle stage: every backlash case under a VSC with 0 <= eps < 1 has its
    // periodic-impact orbits; the others say why not. Where the DF has no stable cycle
    // inside the play the case is judged on the rattle orbit, and the co-simulated FMU
    // loop (an independent implementation of the physics, with its 1 ms hold) settles on
    // it: the FOM one asymptotically stable, the SOM one stable apart from its neutral
    // drift family (a torque saturated over every half period).
    for c in cases {
        let id = c["id"].as_str().unwrap();
        assert!(
            c["judged_on_reason"]
                .as_str()
                .is_some_and(|r| !r.is_empty()),
            "{id}: no judged_on_reason"
        );
        let eps = c["parameters"]
            .as_object()
            .unwrap()
            .iter()
            .find(|(k, _)| k.starts_with("eps"))
            .and_then(|(_, v)| v.as_f64());
        let rattle_applies = c["plant"] == "backlash"
            && c["controller"].as_str().unwrap().ends_with("VSC")
            && eps.is_some_and(|e| (0.0..1.0).contains(&e));
        let pr = &c["prediction_rattle"];
        if !rattle_applies {
            assert!(pr.is_null(), "{id}: a rattle prediction");
            assert!(c["prediction_rattle_note"].is_string(), "{id}: no reason");
            assert_ne!(c["judged_on"], "rattle", "{id}");
            continue;
        }
        let model = if c["decoupled"] == true {
            "periodic_impact"
        } else {
            "periodic_impact_coupled_arm"
        };
        assert_eq!(pr["model"]["model"], model, "{id}");
        for o in pr["cycles"].as_array().unwrap() {
            for key in [
                "amplitude",
                "frequency",
                "stable",
                "verdict",
                "max_multiplier",
                "multiplier_error",
                "drift_neutral",
            ] {
                assert!(!o[key].is_null(), "{id}: rattle orbit without {key}");
            }
        }
        let df_inside_play = c["prediction"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["stable"] == true && p["amplitude"].as_f64().unwrap() < 0.009);
        if !df_inside_play && !pr["cycles"].as_array().unwrap().is_empty() {
            assert_eq!(c["judged_on"], "rattle", "{id}");
        }
    }
    for (id, verdict) in [
        ("j2-backlash-eps0.8-fom-vsc-decoupled", "stable"),
        ("j2-backlash-eps0.8-som-vsc-decoupled", "stable_band"),
    ] {
        let c = cases
            .iter()
            .find(|c| c["id"] == id)
            .unwrap_or_else(|| panic!("{id}"));
        // The SOM rattle's mean is neutral inside its band: the settled motion (run on
        // until it turns back, tests/settled_cases.rs) is a drifting oscillation.
        if verdict == "stable_band" {
            assert_eq!(c["simulation"]["regime"], "drifting", "{id}");
            assert_eq!(c["simulation"]["settled"]["turns_back"], true, "{id}");
        } else {
            assert_eq!(c["simulation"]["class"], "limit_cycle", "{id}");
        }
        assert_eq!(c["judged_on"], "rattle", "{id}");
        let ag = &c["agreement_rattle"];
        let i = ag["matched"].as_u64().expect("a matched rattle orbit") as usize;
        let o = &c["prediction_rattle"]["cycles"][i];
        assert_eq!(o["verdict"], verdict, "{id}");
        assert_eq!(o["stable"], true, "{id}");
        assert_eq!(o["drift_neutral"], verdict != "stable", "{id}");
        if verdict == "stable_band" {
            // The band holds the cycle, and the co-simulated mean error is inside it.
            assert_eq!(o["band"]["bounded"], true, "{id}");
            let pos = ag["band_position"].as_f64().expect("a band position");
            assert!(pos.abs() <= 1.1, "{id}: mean at {pos} of the band");
            assert_eq!(ag["mean_in_band"], true, "{id}");
        } else {
            assert!(o["band"].is_null(), "{id}");
        }
        // Within a few percent: the hold (absent from the model) lowers the frequency.
        assert!(
            ag["frequency_error"].as_f64().unwrap().abs() < 0.03,
            "{id}: {ag}"
        );
        assert!(
            ag["amplitude_error"].as_f64().unwrap().abs() < 0.03,
            "{id}: {ag}"
        );
        assert!(report.contains(&format!("`{id}` | ")));
    }
    // The coupled backlash SOM case: judged on the coupled-arm rattle, matched within
    // 10 % / 30 %, its co-simulated mean error inside the band.
    {
        let id = "j2-backlash-eps0.8-som-vsc-coupled";
        let c = cases
            .iter()
            .find(|c| c["id"] == id)
            .unwrap_or_else(|| panic!("{id}"));
        let pr = &c["prediction_rattle"];
        assert_eq!(pr["model"]["model"], "periodic_impact_coupled_arm", "{id}");
        assert_eq!(c["judged_on"], "rattle", "{id}");
        if c["simulation"]["class"] == "limit_cycle" {
            let ag = &c["agreement_rattle"];
            let i = ag["matched"].as_u64().expect("a matched orbit") as usize;
            assert_eq!(pr["cycles"][i]["verdict"], "stable_band", "{id}");
            assert!(ag["frequency_error"].as_f64().unwrap().abs() < 0.1, "{ag}");
            assert!(ag["amplitude_error"].as_f64().unwrap().abs() < 0.3, "{ag}");
            assert!(ag["band_position"].as_f64().unwrap().abs() <= 1.1, "{ag}");
        }
    }
    // The second start: exactly the backlash cases under a VSC, from 0.02 rad; each of
    // its limit cycles judged on a rattle is matched within 10 % / 30 %.
    for c in cases {
        let id = c["id"].as_str().unwrap();
        let wanted = c["plant"] == "backlash" && c["controller"] != "PID";
        let s2 = &c["second_start"];
        assert_eq!(!s2.is_null(), wanted, "{id}: second start");
        if !wanted {
            continue;
        }
        assert_eq!(s2["start"], 0.02, "{id}");
        let ag = &c["agreement_second_start"];
        if s2["simulation"]["class"] == "limit_cycle" && c["judged_on"] == "rattle" {
            assert!(
                ag["frequency_error"].as_f64().unwrap().abs() < 0.1,
                "{id}: {ag}"
            );
            assert!(
                ag["amplitude_error"].as_f64().unwrap().abs() < 0.3,
                "{id}: {ag}"
            );
        }
    }
    // The settled motions (tests/settled_cases.rs): the stick-slip stage judges the PID
    // friction cases; stiction hunts on the predicted orbit, pure Coulomb converges by
    // shrinking steps where the DF predicts a cycle; eps = 1 chatters at the sampling
    // limit, bounded, the reference lost.
    let case = |id: &str| {
        cases
            .iter()
            .find(|c| c["id"] == id)
            .unwrap_or_else(|| panic!("{id}"))
    };
    let hunt = case("j2-friction-Fs8-pid-50-10-20-decoupled");
    assert_eq!(hunt["judged_on"], "stick_slip");
    assert_eq!(hunt["simulation"]["class"], "limit_cycle");
    assert_eq!(hunt["simulation"]["settled"]["settled"], true);
    let ag = &hunt["agreement_stick_slip"];
    assert!(ag["frequency_error"].as_f64().unwrap().abs() < 5e-3, "{ag}");
    assert!(ag["amplitude_error"].as_f64().unwrap().abs() < 5e-3, "{ag}");
    let steps = case("j2-friction-pid-20-20-2-decoupled");
    assert_eq!(steps["judged_on"], "stick_slip");
    assert_eq!(steps["simulation"]["class"], "converged");
    assert_eq!(steps["simulation"]["settled"]["class"], "converging");
    assert_eq!(steps["agreement_stick_slip"]["class_agrees"], true);
    assert_eq!(steps["agreement"]["class_agrees"], false, "the DF's cycle");
    for id in [
        "j2-backlash-eps1-fom-vsc-decoupled",
        "j2-backlash-eps1-som-vsc-decoupled",
    ] {
        let st = &case(id)["simulation"]["settled"];
        assert_eq!(case(id)["simulation"]["class"], "irregular", "{id}");
        assert_eq!(st["class"], "bounded", "{id}");
        assert_eq!(st["chatter"], true, "{id}");
        assert_eq!(st["reference_held"], false, "{id}");
    }
    for c in cases {
        let st = &c["simulation"]["settled"];
        assert!(st["window"].as_f64().unwrap() > 0.0);
        assert!(!st["why"].as_str().unwrap().is_empty());
    }
    assert!(report.contains("## A second start near the reference"));
    assert!(report.contains("## Which prediction each case is judged on"));
    assert!(report.contains("| rattle orbit (a, w, verdict"));
    // The sampled loop's cycle (a long run of the pure-Rust step map) is the cycle the
    // FMU co-simulation settles on (a second implementation of the same sampled loop);
    // the continuous-time orbit of the flexible SOM-VSC loop is faster (the hold's lag).
    let flex = cases
        .iter()
        .find(|c| c["id"] == "j2-flexible-som-vsc-decoupled")
        .expect("the flexible SOM case");
    let orbits = flex["exact_orbits"].as_array().expect("exact_orbits");
    assert_eq!(orbits.len(), 2, "continuous and sampled");
    assert_eq!(orbits[0]["loop"], "continuous");
    assert_eq!(orbits[0]["frequency"], flex["exact_orbit"]["frequency"]);
    let sampled = &orbits[1];
    assert_eq!(sampled["loop"], "sampled");
    let (ws, wsim) = (
        sampled["frequency"].as_f64().unwrap(),
        flex["simulation"]["frequency"].as_f64().unwrap(),
    );
    assert!(
        (ws - wsim).abs() < 1e-3 * wsim,
        "sampled {ws} vs co-simulated {wsim}"
    );
    let gap = flex["sampling_gap"]["frequency"].as_f64().unwrap();
    assert!(gap < -0.01 && gap > -0.05, "sampling gap {gap}");
    assert!(sampled["points"].as_array().unwrap().len() >= 40);
    assert!(out.join("phase-plane-exact-orbits.svg").exists());
    // The claims table is filled from the cases.
    let claims = r["claims"].as_array().expect("claims");
    assert_eq!(claims.len(), 5);
    for cl in claims {
        let cited = cl["cases"].as_array().unwrap();
        assert!(
            !cited.is_empty() || cl["verdict"] == "undecided",
            "claim {} cites no case",
            cl["number"]
        );
        for id in cited {
            assert!(
                cases.iter().any(|c| &c["id"] == id),
                "claim {} cites unknown case {id}",
                cl["number"]
            );
        }
        assert!(report.contains(cl["verdict"].as_str().unwrap()));
    }
    assert_eq!(
        claims[0]["verdict"], "confirmed",
        "claim 1: friction + VSC converges"
    );
    assert_eq!(claims[1]["verdict"], "refuted", "claim 2: {}", claims[1]);
    assert!(
        claims[1]["evidence"]
            .as_str()
            .unwrap()
            .contains("the stick-slip map predicts every settled class")
    );
    for fig in [
        "fig3-backlash.svg",
        "fig5-som-vsc.svg",
        "predicted-vs-simulated-frequency.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(fig)).unwrap_or_default();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{fig}");
        assert!(report.contains(fig), "{fig} not embedded in report.md");
    }
    let _ = std::fs::remove_dir_all(&out);
}
