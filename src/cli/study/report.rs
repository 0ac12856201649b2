//! The claims of the paper decided from the cases, and `report.md`.

use std::fmt::Write as _;

use jointdf::classify::Class;
use serde::Serialize;

use super::claims::{self as decide, Verdict, median};
use super::figures::{Figures, GainMap};
use super::{CaseResult, Controller, Plant, Results};

/// A claim of the paper (docs/model.md sec. 5) and the project's verdict.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub number: usize,
    pub claim: &'static str,
    /// "confirmed", "partly confirmed", "refuted" or "not decided" (no evidence).
    pub verdict: &'static str,
    pub evidence: String,
    /// Ids of the cases that decide it.
    pub cases: Vec<String>,
}

/// Whether the DF prediction the claims use (`CaseResult::judged_df`) has a stable limit
/// cycle.
fn stable_lc(c: &CaseResult) -> bool {
    c.judged_df().0.iter().any(|p| p.stable)
}

fn sim(c: &CaseResult) -> Class {
    c.simulation.class
}

fn is_vsc(c: &CaseResult) -> bool {
    matches!(c.controller, Controller::Vsc { .. })
}

fn order(c: &CaseResult) -> i32 {
    match c.controller {
        Controller::Vsc { order, .. } => order,
        Controller::Pid { .. } => 0,
    }
}

fn ids<'a>(cs: impl IntoIterator<Item = &'a CaseResult>) -> Vec<String> {
    cs.into_iter().map(|c| c.id.clone()).collect()
}

fn claim1(cases: &[CaseResult]) -> Claim {
    let fr: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| matches!(c.plant, Plant::Friction { fs } if fs <= 5.0) && is_vsc(c))
        .collect();
    let no_lc = fr.iter().filter(|c| !stable_lc(c)).count();
    let conv = fr.iter().filter(|c| sim(c) == Class::Converged).count();
    let facts: Vec<(bool, bool)> = fr
        .iter()
        .map(|c| (stable_lc(c), sim(c) == Class::Converged))
        .collect();
    let verdict = decide::claim1(&facts).as_str();
    let offsets: Vec<String> = fr
        .iter()
        .filter(|c| sim(c) == Class::Converged)
        .map(|c| format!("{:.3}", c.simulation.offset))
        .collect();
    Claim {
        number: 1,
        claim: "Friction + VSC: the DFs do not intersect, no limit cycle; the simulation converges.",
        verdict,
        evidence: format!(
            "{no_lc}/{} friction+VSC cases have no stable predicted limit cycle; {conv}/{} simulations converge \
             (static offsets {} rad: friction stops the joint where K|sigma| <= Fs).",
            fr.len(),
            fr.len(),
            offsets.join(", ")
        ),
        cases: ids(fr),
    }
}

fn claim2(cases: &[CaseResult]) -> Claim {
    let pid: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.in_group("friction_pid"))
        .collect();
    let mut lines = Vec::new();
    let mut intersects = Vec::new();
    for c in &pid {
        let Controller::Pid { kp, ki, kd, .. } = c.controller else {
            continue;
        };
        let Plant::Friction { fs } = c.plant else {
            continue;
        };
        let any = !c.judged_df().0.is_empty();
        intersects.push(decide::Claim2Fact {
            stiction: fs
                > c.parameters
                    .get(&format!("Kc{}", c.joint))
                    .copied()
                    .unwrap_or(fs),
            intersects: any,
            df_cycle: stable_lc(c),
            stick_slip_cycle: c
                .prediction_stick_slip
                .as_ref()
                .map(|p| p.cycles.iter().any(|o| o.stable)),
            settled_cycle: sim(c) == Class::LimitCycle,
        });
        // The joint's decoupled inertia and viscous friction, from the case's parameters.
        let (j, b) = (
            c.parameters.get("J_decoupled").copied(),
            c.parameters.get(&format!("Bv{}", c.joint)).copied(),
        );
        let linear = match (j, b) {
            (Some(j), Some(b)) => {
                if decide::pid_linear_loop_unstable(kp, ki, kd, j, b) {
                    format!(
                        "linear loop unstable: Ki J = {} > (Kd + B) Kp = {}",
                        g(ki * j),
                        g((kd + b) * kp)
                    )
                } else {
                    format!(
                        "linear loop stable: Ki J = {} <= (Kd + B) Kp = {}",
                        g(ki * j),
                        g((kd + b) * kp)
                    )
                }
            }
            _ => "linear loop: J or B not recorded".into(),
        };
        lines.push(format!(
            "{} (Kp {kp}, Ki {ki}, Kd {kd}, Fs {fs}; {linear}): {} intersection(s){}; {}; settled simulation {}",
            c.id,
            c.judged_df().0.len(),
            if stable_lc(c) { ", a stable one" } else { "" },
            stick_slip_text(c),
            settled_text(c)
        ));
    }
    let verdict = decide::claim2_settled(&intersects);
    let (df_ok, ss_ok) = decide::claim2_theories(&intersects);
    let says = |ok: Option<bool>| match ok {
        Some(true) => "predicts every settled class",
        Some(false) => "misses some settled classes",
        None => "does not apply",
    };
    let lead = format!(
        "{}; the DF {}, the stick-slip map {} (without stiction the settled loops do not \
         cycle, with stiction they hunt)",
        match verdict {
            Verdict::Confirmed => "Every tuning intersects and cycles",
            Verdict::PartlyConfirmed => "Only one part holds",
            Verdict::Refuted => "Not every tuning intersects, nor does every loop cycle",
            Verdict::NotDecided => "No friction + PID case",
        },
        says(df_ok),
        says(ss_ok)
    );
    Claim {
        number: 2,
        claim: "Friction + PID: the curves always intersect (limit cycle).",
        verdict: verdict.as_str(),
        evidence: format!(
            "{lead}: {}. For pure Coulomb friction an intersection of the imposed-motion DF exists \
             exactly when Ki J > (Kd + B) Kp, J the joint's decoupled inertia and B its viscous \
             friction (tested in jointdf-df).",
            lines.join("; ")
        ),
        cases: ids(pid),
    }
}

/// A friction case's stick-slip prediction in words.
fn stick_slip_text(c: &CaseResult) -> String {
    match (&c.prediction_stick_slip, &c.prediction_stick_slip_note) {
        (Some(p), _) => match p.cycles.first() {
            Some(o) => format!(
                "stick-slip map: a {} orbit, a {} rad, T {} s",
                o.verdict,
                g(o.amplitude),
                g(o.period)
            ),
            None => format!(
                "stick-slip map: no orbit{}",
                p.small_step_ratio
                    .map(|r| format!(" (steps shrink by |H(e)/e| = {} a stop)", g(r.abs())))
                    .unwrap_or_default()
            ),
        },
        (None, note) => format!(
            "stick-slip map: {}",
            note.as_deref().unwrap_or("not computed")
        ),
    }
}

/// The case table's simulated cell: the class, the settled class, when and on which
/// window.
fn settled_cell(sm: &super::Simulation) -> String {
    let st = &sm.settled;
    format!(
        "{} ({}, {} {} s, windows of {} s)",
        sm.regime.as_str(),
        st.class.as_str(),
        if st.settled {
            "settled by"
        } else {
            "not settled by the cap,"
        },
        g(st.simulated),
        g(st.window)
    )
}

/// A case's settled simulation in words: its settled class and numbers.
fn settled_text(c: &CaseResult) -> String {
    let st = &c.simulation.settled;
    let cycle = if c.simulation.class == Class::LimitCycle {
        format!(
            ", a {} rad, T {} s",
            g(c.simulation.amplitude),
            g(std::f64::consts::TAU / c.simulation.frequency)
        )
    } else {
        String::new()
    };
    let steps = st
        .stick_slip
        .as_ref()
        .filter(|_| st.class == jointdf::classify::SettledClass::Converging)
        .map(|x| format!(", steps shrinking by {} a stop", g(x.step_ratio)))
        .unwrap_or_default();
    format!(
        "{}{cycle}{steps} (after {} s{})",
        st.class.as_str(),
        g(st.simulated),
        if st.settled {
            ""
        } else {
            ", not settled by the cap"
        }
    )
}

fn claim3(cases: &[CaseResult]) -> Claim {
    let bl: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.in_group("backlash_eps"))
        .collect();
    let mut rows = Vec::new();
    for ord in [1, 2] {
        let mut pts: Vec<&&CaseResult> = bl.iter().filter(|c| order(c) == ord).collect();
        pts.sort_by(|a, b| eps(a).total_cmp(&eps(b)));
        let sims: Vec<String> = pts
            .iter()
            .map(|c| {
                format!(
                    "eps {}: sim {}, DF {}",
                    eps(c),
                    sim(c).as_str(),
                    if stable_lc(c) { "LC" } else { "none" }
                )
            })
            .collect();
        rows.push(format!(
            "{}: {}",
            if ord == 1 { "FOM" } else { "SOM" },
            sims.join("; ")
        ));
    }
    let facts: Vec<(f64, bool)> = bl
        .iter()
        .map(|c| (eps(c), sim(c) == Class::LimitCycle))
        .collect();
    let verdict = decide::claim3(&facts).as_str();
    let lc_at = |pred: &dyn Fn(f64) -> bool| {
        let at: Vec<&(f64, bool)> = facts.iter().filter(|(e, _)| pred(*e)).collect();
        match decide::any_of(&at, |(_, lc)| *lc) {
            None => "no case".to_owned(),
            Some(x) => x.to_string(),
        }
    };
    let high = lc_at(&|e| e >= 0.95);
    let low = lc_at(&|e| e <= 0.2);
    Claim {
        number: 3,
        claim: "Backlash + VSC: limit cycle when eps -> 1, disappearing when eps -> 0.",
        verdict,
        evidence: format!(
            "Simulated limit cycles at eps >= 0.95: {high}; at eps <= 0.2: {low}. {}",
            rows.join(". ")
        ),
        cases: ids(bl),
    }
}

fn eps(c: &CaseResult) -> f64 {
    match c.plant {
        Plant::Backlash { eps } => eps,
        _ => f64::NAN,
    }
}

fn claim4(cases: &[CaseResult], maps: &[GainMap]) -> Claim {
    let fl: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.plant == Plant::Flexible && is_vsc(c) && c.decoupled && c.joint == 2)
        .collect();
    let describe = |ord: i32| {
        fl.iter()
            .find(|c| order(c) == ord)
            .map(|c| {
                format!(
                    "{}: DF {}, simulation {}",
                    if ord == 1 { "FOM" } else { "SOM" },
                    if stable_lc(c) {
                        "limit cycle"
                    } else {
                        "no limit cycle"
                    },
                    sim(c).as_str()
                )
            })
            .unwrap_or_default()
    };
    let converged = |ord: i32| -> Vec<bool> {
        fl.iter()
            .filter(|c| order(c) == ord)
            .map(|c| sim(c) == Class::Converged)
            .collect()
    };
    let verdict = decide::claim4(&converged(1), &converged(2)).as_str();
    let map_text: Vec<String> = maps
        .iter()
        .map(|m| {
            let n = m.cells.len();
            let agree = m
                .cells
                .iter()
                .filter(|c| c.predicted == c.simulated.as_str())
                .count();
            let conv = m
                .cells
                .iter()
                .filter(|c| c.simulated == Class::Converged)
                .count();
            format!(
                "{}: DF and simulation agree in {agree}/{n} cells; {conv}/{n} simulations converge",
                m.title
            )
        })
        .collect();
    Claim {
        number: 4,
        claim: "Flexibility: FOM-VSC unstable, SOM-VSC stable with a similar dominant pole.",
        verdict,
        evidence: format!(
            "At the Fig. 5 gains: {}; {}. Over the gains: {}.",
            describe(1),
            describe(2),
            map_text.join("; ")
        ),
        cases: ids(fl),
    }
}

fn claim5(cases: &[CaseResult]) -> Claim {
    // A DF cycle counts when its describing function is one of a periodic motion: a
    // long-window average of a non-periodic forced response (the prediction's own flag
    // `plant_periodic`) is no DF prediction of a cycle (the judging rule's reason too).
    let periodic = |c: &&CaseResult| {
        let (p, a) = c.judged_df();
        a.matched.is_some_and(|i| p[i].plant_periodic)
    };
    let all: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.judged_df().1.frequency_error.is_some())
        .collect();
    let (matched, averaged): (Vec<&CaseResult>, Vec<&CaseResult>) =
        all.into_iter().partition(periodic);
    let fe = median(
        matched
            .iter()
            .filter_map(|c| c.judged_df().1.frequency_error.map(f64::abs))
            .collect(),
    );
    let ae = median(
        matched
            .iter()
            .filter_map(|c| c.judged_df().1.amplitude_error.map(f64::abs))
            .collect(),
    );
    let facts: Vec<(f64, f64)> = matched
        .iter()
        .filter_map(|c| {
            let a = c.judged_df().1;
            Some((a.frequency_error?.abs(), a.amplitude_error?.abs()))
        })
        .collect();
    let verdict = decide::claim5(&facts).as_str();
    Claim {
        number: 5,
        claim: "DF frequency predictions agree well with simulation, amplitudes less so.",
        verdict,
        evidence: match (fe, ae) {
            (Some(f), Some(a)) => format!(
                "Over the {} simulated limit cycles matched by a stable DF prediction: median frequency error {:.1} %, \
                 median amplitude error {:.1} %.{}",
                matched.len(),
                100.0 * f,
                100.0 * a,
                if averaged.is_empty() {
                    String::new()
                } else {
                    format!(
                        " Not counted: {} (the DF cycle is from a non-periodic forced response, a \
                         long-window average).",
                        averaged
                            .iter()
                            .map(|c| format!("`{}`", c.id))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            ),
            _ => "No simulated limit cycle was matched by a stable prediction.".into(),
        },
        cases: ids(matched),
    }
}

/// The claims table, filled from the cases.
pub fn claims(cases: &[CaseResult], maps: &[GainMap]) -> Vec<Claim> {
    vec![
        claim1(cases),
        claim2(cases),
        claim3(cases),
        claim4(cases, maps),
        claim5(cases),
    ]
}

fn pct(x: Option<f64>) -> String {
    x.map_or("".into(), |v| format!("{:+.1} %", 100.0 * v))
}

fn g(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e4 {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

/// `report.md`.
pub fn markdown(r: &Results, figs: &Figures) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# jointdf study: limit cycles of a 2R robot with nonlinear joints\n"
    );
    let _ = writeln!(
        s,
        "Every case below was **predicted** with the describing-function (DF) method (decoupled joint, \
         harmonic balance N_c(a, w) = -1/N_p(a, w), Loeb stability) and **co-simulated** with the real FMUs \
         (Robot2R + one controller FMU per joint, Gauss-Seidel, 1 ms communication steps, algebraic loops \
         resolved). The joint under test starts {} rad from its reference 0; the other joint is rigid and \
         regulated at 0. Simulated classes come from the last half of each run.{}\n",
        super::Q0,
        if r.quick {
            " **Quick mode**: fewer cases, shorter runs, coarse grids."
        } else {
            ""
        }
    );
    let n = r.cases.len();
    let agree = r
        .cases
        .iter()
        .filter(|c| c.judged().agreement.class_agrees)
        .count();
    let _ = writeln!(
        s,
        "{n} cases, {agree} where the predicted class matches the simulated one; study time {:.1} s.\n",
        r.seconds
    );
    let _ = writeln!(s, "## The paper's claims\n");
    let _ = writeln!(s, "| # | claim | verdict | evidence |\n|---|---|---|---|");
    for c in &r.claims {
        let _ = writeln!(
            s,
            "| {} | {} | **{}** | {} |",
            c.number,
            c.claim,
            c.verdict,
            c.evidence.replace('|', "/")
        );
    }
    let _ = writeln!(s);
    for (title, path) in &figs.overview {
        let _ = writeln!(s, "### {title}\n\n![{title}]({path})\n");
    }
    let _ = writeln!(s, "## Where the DF is right, and where it fails\n");
    let outside: Vec<&CaseResult> = r
        .cases
        .iter()
        .filter(|c| {
            c.judged_df()
                .1
                .frequency_error
                .is_some_and(|e| e.abs() > 0.1)
        })
        .collect();
    let matched = r
        .cases
        .iter()
        .filter(|c| c.judged_df().1.frequency_error.is_some())
        .count();
    let _ = writeln!(
        s,
        "{matched} simulated limit cycles are matched by a stable DF prediction (the coupled DF for a \
         coupled case); {} of them have a frequency error above 10 %:\n",
        outside.len()
    );
    for c in &outside {
        let _ = writeln!(
            s,
            "- `{}`: frequency error {}; {}",
            c.id,
            pct(c.judged_df().1.frequency_error),
            c.judged_df().1.note.clone().unwrap_or_default()
        );
    }
    let mism: Vec<&CaseResult> = r
        .cases
        .iter()
        .filter(|c| !c.judged().agreement.class_agrees)
        .collect();
    let _ = writeln!(
        s,
        "\nCases whose simulated class differs from the predicted one of the prediction they are \
         judged on ({}):\n",
        mism.len()
    );
    for c in &mism {
        let _ = writeln!(
            s,
            "- `{}`: predicted {} ({}), simulated {}{}",
            c.id,
            c.judged().agreement.predicted_class,
            c.judged_on,
            c.simulation.regime.as_str(),
            c.prediction_error
                .as_ref()
                .map_or(String::new(), |e| format!(" (prediction failed: {e})"))
        );
    }
    s.push('\n');
    s.push_str(&coupled_section(r));
    s.push_str(&exact_orbits_section(&r.cases));
    s.push_str(&judged_on_section(&r.cases));
    s.push_str(&rattle_section(&r.cases));
    s.push_str(&second_start_section(&r.cases));
    let _ = writeln!(s, "\n## All cases\n");
    let _ = writeln!(
        s,
        "| case | predicted limit cycles (a [rad], w [rad/s], stable) | rattle orbit (a, w, verdict, largest (transverse) multiplier a half period) | exact orbit, continuous loop (a, w, max abs multiplier) | simulated | a_sim [rad] | w_sim [rad/s] | offset [rad] | judged on | w error | a error |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for c in &r.cases {
        let sm = &c.simulation;
        let orbit = match (&c.exact_orbit, &c.exact_orbit_note) {
            (Some(o), _) => format!(
                "{} / {} / {} ({})",
                g(o.amplitude),
                g(o.frequency),
                g(o.max_multiplier),
                if o.stable { "stable" } else { "unstable" }
            ),
            (None, Some(why)) => format!("none: {why}"),
            (None, None) => String::new(),
        };
        let j = c.judged();
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.id,
            prediction_cell(c),
            rattle_cell(c),
            orbit,
            settled_cell(sm),
            if sm.class == Class::LimitCycle {
                g(sm.amplitude)
            } else {
                String::new()
            },
            if sm.class == Class::LimitCycle {
                g(sm.frequency)
            } else {
                String::new()
            },
            if sm.class == Class::Converged {
                g(sm.offset)
            } else {
                String::new()
            },
            j.on,
            pct(j.agreement.frequency_error),
            pct(j.agreement.amplitude_error)
        );
    }
    let _ = writeln!(s);
    for (title, path) in &figs.details {
        let _ = writeln!(s, "### {title}\n\n![{title}]({path})\n");
    }
    let _ = writeln!(
        s,
        "## Method\n\n- Plant DFs: rigid and flexible in closed form; friction and backlash from the periodic \
         steady state of the same physics code as the Robot2R FMU under a sinusoidal torque (long-window \
         average where the backlash response is not periodic).\n- Controller DFs: closed forms of docs/model.md \
         sec. 4 (the paper's printed 6b/7b are wrong), checked against numerical harmonic analysis.\n\
         - Classification of a simulation, from the whole state of both joints (positions, velocities, \
         torques, energy, impacts; each case's `simulation.reason` and `evidence` in results.json): \
         converged (at rest, the static offset reported, or settling), limit cycle (sustained and \
         periodic: the fundamental's amplitude of the detrended error and the frequency from the \
         detrended velocity's zero crossings), diverging (energy or the oscillation about the moving \
         mean growing), irregular (sustained, not periodic), drifting (a sustained oscillation whose \
         mean drifts; `class` irregular), unresolved (faster than the samples resolve; `class` \
         irregular, no frequency).\n- Every co-simulation runs until its motion is settled: the \
         case's stop time is the first look (two windows of half of it), the run goes on from where it \
         stopped until two successive windows (each of at least 4 periods of the motion seen) agree on \
         the class and on amplitude (2 %), frequency (1 %) and mean (10 % of the amplitude), at most \
         the case's cap; an aperiodic, drifting or diverging motion needs three windows, after 200 s \
         (a drift one way 600 s). The settled classes (`simulation.settled`): at rest, converging \
         (e.g. stick-slip steps shrinking), limit cycle, drifting, bounded (chatter at the sampling \
         limit named, the reference held or not), diverging; `class` is converged, limit_cycle, \
         irregular (drifting and bounded) or diverging. Two starts are reported bistable only when \
         they settle on different attractors.\n- `results.json` holds every number of \
         this report."
    );
    s
}

/// Predicted cycles as "a / w / stable; ...", or "none".
fn cycles_text(preds: &[jointdf_df::Prediction]) -> String {
    if preds.is_empty() {
        return "none".into();
    }
    let v: Vec<String> = preds
        .iter()
        .map(|p| {
            format!(
                "{} / {} / {}",
                g(p.amplitude),
                g(p.frequency),
                if p.stable { "stable" } else { "unstable" }
            )
        })
        .collect();
    v.join("; ")
}

/// The case table's prediction cell: the decoupled prediction, and for a coupled case
/// also the coupled one, the judged one in bold.
fn prediction_cell(c: &CaseResult) -> String {
    let Some(pc) = &c.prediction_coupled else {
        return cycles_text(&c.prediction);
    };
    let bold = |judged: bool, t: String| if judged { format!("**{t}**") } else { t };
    format!(
        "decoupled: {}<br>{}",
        bold(c.judged_on == "decoupled", cycles_text(&c.prediction)),
        bold(
            c.judged_on == "coupled",
            format!(
                "coupled{}: {}",
                hold_text(&pc.model),
                cycles_text(&pc.cycles)
            )
        )
    )
}

/// The case table's rattle cell: each orbit as "a / w / verdict (multiplier +- error)",
/// bold when the case is judged on it; a backlash case without the model says why.
fn rattle_cell(c: &CaseResult) -> String {
    let Some(r) = &c.prediction_rattle else {
        return match (&c.prediction_rattle_note, c.plant) {
            (Some(why), Plant::Backlash { .. }) => format!("none: {why}"),
            _ => String::new(),
        };
    };
    let t: Vec<String> = r
        .cycles
        .iter()
        .map(|o| {
            format!(
                "{} / {} / {} ({:.4} +- {:.0e})",
                g(o.amplitude),
                g(o.frequency),
                o.verdict.as_str(),
                o.max_multiplier,
                o.multiplier_error
            )
        })
        .collect();
    let t = if t.is_empty() {
        "none found".to_owned()
    } else {
        t.join("; ")
    };
    let t = if c.judged_on == "rattle" {
        format!("**{t}**")
    } else {
        t
    };
    match (&r.free_link_cycles, r.free_link_inertia) {
        (Some(free), Some(jl)) => {
            let f: Vec<String> = free
                .iter()
                .map(|o| {
                    format!(
                        "{} / {} / {}",
                        g(o.amplitude),
                        g(o.frequency),
                        o.verdict.as_str()
                    )
                })
                .collect();
            format!(
                "coupled arm: {t}<br>free link ({} kg m^2): {}",
                g(jl),
                if f.is_empty() {
                    "none".into()
                } else {
                    f.join("; ")
                }
            )
        }
        _ => t,
    }
}

/// Which prediction each case is judged on, and why, grouped by the reason.
pub fn judged_on_section(cases: &[CaseResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "\n## Which prediction each case is judged on\n");
    let _ = writeln!(
        s,
        "A case is judged on the rattle orbit when it is a backlash joint under a VSC with \
         0 <= eps < 1 that has one and the DF that applies has no stable cycle inside the play \
         (amplitude below h/2); else on the coupled DF for a coupled case, the decoupled DF \
         otherwise. A rattle orbit counts as a predicted limit cycle when it is stable, a stable \
         band (`stable_band`: a torque saturated over every half period leaves the mean \
         position and the common velocity of motor and link neutral, so the orbit shifted \
         within a band of mean offsets is again an orbit; beyond the band's edges the torque \
         leaves saturation and turns the mean back, which iterating the orbit's map from \
         starts beyond an edge and with a common velocity checks: the amplitude and frequency \
         attract, the mean stays in the band), or stable apart from a neutral drift whose band \
         is not shown to hold (`stable_but_neutral_drift`). The paper's claims (above) use the \
         DF's predictions only.\n"
    );
    let mut groups: Vec<(&str, &str, Vec<&str>)> = Vec::new();
    for c in cases {
        match groups
            .iter_mut()
            .find(|(on, why, _)| *on == c.judged_on && *why == c.judged_on_reason)
        {
            Some(gr) => gr.2.push(&c.id),
            None => groups.push((c.judged_on, &c.judged_on_reason, vec![&c.id])),
        }
    }
    let _ = writeln!(s, "| judged on | why | cases |\n|---|---|---|");
    for (on, why, ids) in groups {
        let ids: Vec<String> = ids.iter().map(|i| format!("`{i}`")).collect();
        let _ = writeln!(
            s,
            "| {on} | {} | {} |",
            why.replace('|', "/"),
            ids.join(", ")
        );
    }
    s
}

/// The simulated limit cycles against the prediction each is judged on (matched
/// within 10 % in frequency and 30 % in amplitude by a stable prediction), and the
/// rattle orbits of the backlash cases.
pub fn rattle_section(cases: &[CaseResult]) -> String {
    let mut s = String::new();
    let lcs: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.simulation.class == Class::LimitCycle)
        .collect();
    if lcs.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "\n## Every simulated limit cycle against its judged prediction\n"
    );
    let _ = writeln!(
        s,
        "| case | a_sim / w_sim | judged on | predicted a / w | w error / a error | stability of the matched cycle | within 10 % / 30 % |\n|---|---|---|---|---|---|---|"
    );
    let mut within = (0, 0, 0, 0);
    for c in &lcs {
        let j = c.judged();
        let a = j.agreement;
        let (pred, stability) = match a.matched {
            Some(i) => {
                let (pa, pw, _) = j.cycles[i];
                let st = match (&c.prediction_rattle, j.on) {
                    (Some(r), "rattle") => {
                        let o = &r.cycles[i];
                        let band = match (o.band, a.band_position) {
                            (Some(b), Some(pos)) => format!(
                                "; band +-{} rad, co-simulated mean error at {:+.2} of it",
                                g(b.half_width),
                                pos
                            ),
                            _ => String::new(),
                        };
                        format!(
                            "{} ({} {:.4} +- {:.0e} a half period{band})",
                            o.verdict.as_str(),
                            if o.drift_neutral {
                                "transverse multiplier"
                            } else {
                                "largest multiplier modulus"
                            },
                            o.max_multiplier,
                            o.multiplier_error
                        )
                    }
                    _ => "stable (Loeb)".into(),
                };
                (format!("{} / {}", g(pa), g(pw)), st)
            }
            None => ("none".into(), String::new()),
        };
        let ok = match (a.frequency_error, a.amplitude_error) {
            (Some(f), Some(e)) => f.abs() <= 0.1 && e.abs() <= 0.3,
            _ => false,
        };
        if ok {
            within.0 += 1;
            if stability.starts_with("stable_band") {
                within.2 += 1;
            } else if stability.starts_with("stable_but") {
                within.3 += 1;
            } else {
                within.1 += 1;
            }
        }
        let _ = writeln!(
            s,
            "| `{}` | {} / {} | {} | {} | {} / {} | {} | {} |",
            c.id,
            g(c.simulation.amplitude),
            g(c.simulation.frequency),
            j.on,
            pred,
            pct(a.frequency_error),
            pct(a.amplitude_error),
            stability,
            if ok { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        s,
        "\n{} of the {} simulated limit cycles are matched within 10 % in frequency and 30 % in \
         amplitude: {} by an asymptotically stable prediction, {} by a stable band (a rattle \
         orbit whose amplitude and frequency attract and whose mean stays in a band that holds \
         it, `stable_band`), {} by a rattle orbit stable apart from a neutral drift not shown to \
         be held.\n",
        within.0,
        lcs.len(),
        within.1,
        within.2,
        within.3
    );
    // What pins the mean of the saturated rattles in the co-simulation, and what the
    // free-link model leaves out on the coupled arm.
    let neutral: Vec<(&CaseResult, &jointdf_orbit::rattle::Rattle)> = cases
        .iter()
        .filter(|c| matches!(c.simulation.regime, Class::LimitCycle | Class::Drifting))
        .filter_map(|c| {
            let r = c.prediction_rattle.as_ref()?;
            let free = r.free_link_cycles.as_ref().unwrap_or(&r.cycles);
            let o = free.iter().find(|o| o.drift_neutral)?;
            Some((c, o))
        })
        .collect();
    if neutral.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "The rattle orbits with a torque saturated over every half period (`drift_neutral`) have \
         two neutral modes: the mean position and the common velocity of motor and link (a common \
         velocity makes the mean drift at a constant rate; nothing in the saturated loop restores \
         it, the 1 ms hold included). The drift is held by the band's edges (`band`, \
         jointdf-orbit `rattle::band`): past `|mean| = m_e` the torque leaves saturation for part of \
         the half period and the surface's position term turns the mean back. The co-simulated \
         mean error is predicted inside the band (its position in the band below, +-1 at the \
         edges); inside the band it is neutral: a cycle sits where its transient leaves it, at \
         an edge (with some unsaturated torque samples) or drifting. The link accelerates between impacts only on the coupled arm (the \
         other joint's loop answering the impacts' reaction), which lowers the gap's relative \
         acceleration `tau_max / J_M` and with it the free link's saturated orbit's frequency, \
         `w ~ sqrt(tau_max / J_M - a_link)`; the coupled-arm model computes that motion:\n"
    );
    let _ = writeln!(
        s,
        "| case | simulated | mean drift [rad/s] | band m_e [rad] | co-simulated mean error [rad] (of m_e) | unsaturated torque samples | link acceleration along the torque [rad/s^2] | w_sim | free-link rattle w | free link at that link acceleration | coupled-arm rattle w |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (c, o) in neutral {
        let sm = &c.simulation;
        let r = c.prediction_rattle.as_ref();
        let jm = r.map_or(f64::NAN, |r| r.model.motor_inertia);
        let at = sm
            .link_acceleration_along_torque
            .map_or(String::new(), |a| {
                g(o.frequency * (1.0 - a * jm / c.controller.tau_max()).sqrt())
            });
        let coupled = r
            .filter(|r| r.free_link_cycles.is_some())
            .and_then(|r| r.cycles.iter().find(|x| x.drift_neutral))
            .map_or(String::new(), |x| g(x.frequency));
        let judged_band = r
            .and_then(|r| r.cycles.iter().find(|x| x.drift_neutral))
            .and_then(|x| x.band);
        let (band, mean) = match judged_band {
            Some(b) => (
                g(b.half_width),
                format!(
                    "{:+.4} ({:+.2})",
                    sm.mean_error,
                    sm.mean_error / b.half_width
                ),
            ),
            None => (String::new(), format!("{:+.4}", sm.mean_error)),
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.2e} | {band} | {mean} | {:.1} % | {} | {} | {} | {} | {} |",
            c.id,
            sm.regime.as_str(),
            sm.drift_rate,
            100.0 * sm.torque_unsaturated_fraction,
            sm.link_acceleration_along_torque
                .map_or(String::new(), |a| format!("{a:.3}")),
            g(sm.frequency),
            g(o.frequency),
            at,
            coupled
        );
    }
    s
}

/// The backlash cases under a VSC from their second start near the reference, against
/// the first start and the prediction each case is judged on.
pub fn second_start_section(cases: &[CaseResult]) -> String {
    let mut s = String::new();
    let with: Vec<&CaseResult> = cases.iter().filter(|c| c.second_start.is_some()).collect();
    let Some(start) = with
        .first()
        .and_then(|c| c.second_start.as_ref())
        .map(|s2| s2.start)
    else {
        return s;
    };
    let _ = writeln!(
        s,
        "\n## A second start near the reference\n\nEvery backlash case under a VSC is \
         co-simulated a second time from {} rad off its reference (the first start is {} rad), \
         and judged on the same prediction. Settled motions of the two starts on different \
         attractors (rest and a rattle inside the play, say) are a loop with more than one: the \
         prediction \
         is then checked against the cycle the loop has, whichever start reaches it.\n",
        g(start),
        g(super::Q0)
    );
    let _ = writeln!(
        s,
        "| case | from {} rad: regime, a / w | from {} rad: regime, a / w | judged on | w error / a error (second start) | within 10 % / 30 % |\n|---|---|---|---|---|---|",
        g(super::Q0),
        g(start)
    );
    let desc = |sm: &super::Simulation| {
        if matches!(sm.regime, Class::LimitCycle | Class::Drifting) {
            format!(
                "{}, {} / {}",
                sm.regime.as_str(),
                g(sm.amplitude),
                g(sm.frequency)
            )
        } else {
            sm.regime.as_str().to_string()
        }
    };
    let (mut differ, mut matched, mut lcs, mut drifting) = (Vec::new(), 0, 0, 0);
    for c in &with {
        let (Some(s2), Some(a)) = (&c.second_start, &c.agreement_second_start) else {
            continue;
        };
        let ok = match (a.frequency_error, a.amplitude_error) {
            (Some(f), Some(e)) => f.abs() <= 0.1 && e.abs() <= 0.3,
            _ => false,
        };
        if s2.simulation.class == Class::LimitCycle {
            lcs += 1;
            matched += usize::from(ok);
        }
        if s2.simulation.regime == Class::Drifting && a.class_agrees {
            drifting += 1;
        }
        if !s2.same_attractor {
            differ.push(format!("`{}`", c.id));
        }
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} / {} | {} |",
            c.id,
            desc(&c.simulation),
            desc(&s2.simulation),
            c.judged_on,
            pct(a.frequency_error),
            pct(a.amplitude_error),
            match (s2.simulation.regime, ok) {
                (Class::LimitCycle, true) => "yes",
                (Class::Drifting, true) if a.class_agrees => "yes, drifting in the band",
                (Class::LimitCycle | Class::Drifting, _) if a.matched.is_some() => "no",
                _ => "",
            }
        );
    }
    let _ = writeln!(
        s,
        "\nFrom the second start {matched} of {lcs} limit cycles are matched within 10 % / 30 % by \
         a stable prediction, and {drifting} drifting oscillations by a stable band (the orbit, \
         its mean inside the band). The two starts settle on different attractors for {}: {}.\n",
        differ.len(),
        if differ.is_empty() {
            "none".to_string()
        } else {
            differ.join(", ")
        }
    );
    s
}

fn hold_text(m: &super::predictions::CoupledModel) -> String {
    if m.hold_modelled {
        format!(" ({} ms hold)", g(1e3 * m.communication_step))
    } else {
        String::new()
    }
}

/// The section on the coupled cases: both predictions against the co-simulation, and
/// which one the claims use.
pub fn coupled_section(r: &Results) -> String {
    let mut s = String::new();
    let coupled: Vec<&CaseResult> = r
        .cases
        .iter()
        .filter(|c| c.prediction_coupled.is_some())
        .collect();
    if coupled.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "## Coupled cases: the decoupled and the coupled prediction
"
    );
    let _ = writeln!(
        s,
        "Each coupled case is predicted twice: with the decoupled joint (the paper's DF, `prediction`) \
         and on the coupled arm (`prediction_coupled`: the arm linearized at the references, the other \
         joint's loop closed by its controller's DF, both torques held over the communication step). \
         **The claims and the headline agreement use the coupled prediction for these cases**: it is \
         the physics of the arm that is co-simulated, and the co-simulation's sampling (the 1 ms \
         zero-order hold of the torques) is part of the loop being judged; the decoupled prediction is \
         the paper's approximation and is kept for comparison.\n"
    );
    let _ = writeln!(
        s,
        "| case | simulated (a, w) | decoupled prediction | w / a error | coupled prediction | w / a error |\n|---|---|---|---|---|---|"
    );
    for c in coupled {
        let Some(pc) = &c.prediction_coupled else {
            continue;
        };
        let sm = &c.simulation;
        let err = |a: &super::Agreement| match (a.frequency_error, a.amplitude_error) {
            (Some(f), Some(e)) => format!("{} / {}", pct(Some(f)), pct(Some(e))),
            _ => format!(
                "class {}",
                if a.class_agrees { "agrees" } else { "differs" }
            ),
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {}{} | {} |",
            c.id,
            if sm.class == Class::LimitCycle {
                format!("{} / {}", g(sm.amplitude), g(sm.frequency))
            } else {
                sm.regime.as_str().to_string()
            },
            cycles_text(&c.prediction),
            err(&c.agreement),
            cycles_text(&pc.cycles),
            pc.error
                .as_ref()
                .map_or(String::new(), |e| format!(" (failed: {e})")),
            c.agreement_coupled.as_ref().map_or(String::new(), err),
        );
    }
    let _ = writeln!(s);
    s
}

fn cycle(a: f64, w: f64) -> String {
    format!("{} / {}", g(a), g(w))
}

/// The case's DF prediction against the exact cycle `o` ([`decide::df_against_orbit`]).
fn df_against(c: &CaseResult, o: &super::orbits::ExactOrbit) -> Option<(f64, f64)> {
    let pred: Vec<(f64, f64, bool)> = c
        .prediction
        .iter()
        .map(|p| (p.amplitude, p.frequency, p.stable))
        .collect();
    decide::df_against_orbit(&pred, o.amplitude, o.frequency)
}

/// "Judged against the exact orbits": the DF, the continuous-time orbit, the sampled
/// loop's cycle and the co-simulation side by side for every case with an orbit; the DF's
/// verdict against the continuous-time orbits ([`decide::df_against_orbits`]); the gap
/// the 1 ms hold adds.
fn exact_orbits_section(cases: &[CaseResult]) -> String {
    let mut s = String::new();
    let with: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| !c.exact_orbits.is_empty() || c.exact_orbit_note.is_some())
        .collect();
    let _ = writeln!(
        s,
        "\n### Judged against the exact orbits\n\nThe continuous-time loop's periodic orbit \
         (shooting on a Poincaré section, Floquet multipliers of the return map) is the loop the DF \
         describes; the sampled loop's cycle (torques held over each 1 ms step, as co-simulated) is not \
         locked to the sampling: an invariant circle of the step map, measured on a long run of it \
         (mean period, fundamental, the multipliers of the step map over whole periods, the one along the circle excluded). \
         Columns: a [rad] / w [rad/s]; |mu| the largest nontrivial (continuous) or transverse \
         (sampled) multiplier per period.\n"
    );
    let facts: Vec<(&CaseResult, Option<(f64, f64)>)> = cases
        .iter()
        .filter_map(|c| {
            let o = c.exact_orbit.as_ref()?;
            Some((c, df_against(c, o)))
        })
        .collect();
    let verdict = decide::df_against_orbits(&facts.iter().map(|f| f.1).collect::<Vec<_>>());
    let right: Vec<String> = facts
        .iter()
        .filter(|f| decide::df_right(f.1))
        .map(|f| format!("`{}`", f.0.id))
        .collect();
    let wrong: Vec<String> = facts
        .iter()
        .filter(|f| !decide::df_right(f.1))
        .map(|f| match f.1 {
            Some((fe, ae)) => format!("`{}` (w {}, a {})", f.0.id, pct(Some(fe)), pct(Some(ae))),
            None => format!("`{}` (no stable cycle predicted)", f.0.id),
        })
        .collect();
    let _ = writeln!(
        s,
        "**The DF predicts the exact continuous-time orbits: {}** ({} orbits; right = the nearest stable \
         predicted cycle within {:.0} % in frequency and {:.0} % in amplitude). Right: {}. Fails: {}.\n",
        verdict.as_str(),
        facts.len(),
        100.0 * decide::DF_FREQUENCY_TOL,
        100.0 * decide::DF_AMPLITUDE_TOL,
        if right.is_empty() {
            "none".into()
        } else {
            right.join(", ")
        },
        if wrong.is_empty() {
            "none".into()
        } else {
            wrong.join(", ")
        },
    );
    // where no continuous orbit is computed, the sampled cycle is the exact cycle there is
    let sampled_only: Vec<Option<(f64, f64)>> = cases
        .iter()
        .filter(|c| c.exact_orbit.is_none())
        .filter_map(|c| {
            let o = c.exact_orbits.iter().find(|o| o.r#loop == "sampled")?;
            Some(df_against(c, o))
        })
        .collect();
    let _ = writeln!(
        s,
        "Where no continuous-time orbit is computed (impacts, sticking) but the sampled loop's cycle is: \
         **{}** over {} sampled cycles ({} right).\n",
        decide::df_against_orbits(&sampled_only).as_str(),
        sampled_only.len(),
        sampled_only
            .iter()
            .filter(|e| decide::df_right(**e))
            .count()
    );
    if with.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "| case | DF (stable) | continuous orbit (a / w, abs mu) | sampled cycle (a / w, abs mu, steps/period) | co-simulation | DF vs continuous (w, a) | sampled vs continuous (w, a) |\n|---|---|---|---|---|---|---|"
    );
    for c in with {
        let df: Vec<String> = c
            .prediction
            .iter()
            .filter(|p| p.stable)
            .map(|p| cycle(p.amplitude, p.frequency))
            .collect();
        let find = |l: &str| c.exact_orbits.iter().find(|o| o.r#loop == l);
        let cont = match (find("continuous"), &c.exact_orbit_note) {
            (Some(o), _) => format!(
                "{}, {}",
                cycle(o.amplitude, o.frequency),
                g(o.max_multiplier)
            ),
            (None, Some(n)) => format!("none: {n}"),
            (None, None) => String::new(),
        };
        let samp = match (find("sampled"), &c.sampled_orbit_note) {
            (Some(o), _) => format!(
                "{}, {}, {} ({})",
                cycle(o.amplitude, o.frequency),
                if o.max_multiplier.is_finite() {
                    let undecided = o
                        .stability_note
                        .as_ref()
                        .is_some_and(|n| n.starts_with("undecided"));
                    format!(
                        "{}{}",
                        g(o.max_multiplier),
                        if undecided { " (undecided)" } else { "" }
                    )
                } else {
                    "not computed".into()
                },
                o.steps_per_period
                    .map_or(String::new(), |n| format!("{n:.2}")),
                o.stop
            ),
            (None, Some(n)) => format!("none: {n}"),
            (None, None) => String::new(),
        };
        let sm = &c.simulation;
        let cosim = if sm.frequency.is_finite() {
            format!(
                "{} ({})",
                cycle(sm.amplitude, sm.frequency),
                sm.regime.as_str()
            )
        } else {
            sm.regime.as_str().to_owned()
        };
        let dfc = facts
            .iter()
            .find(|f| f.0.id == c.id)
            .and_then(|f| f.1)
            .map_or(String::new(), |(fe, ae)| {
                format!("{}, {}", pct(Some(fe)), pct(Some(ae)))
            });
        let gap = c.sampling_gap.as_ref().map_or(String::new(), |gp| {
            format!("{}, {}", pct(Some(gp.frequency)), pct(Some(gp.amplitude)))
        });
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            c.id,
            if df.is_empty() {
                "none".into()
            } else {
                df.join("; ")
            },
            cont,
            samp,
            cosim,
            dfc,
            gap
        );
    }
    s
}
