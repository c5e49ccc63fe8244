//! The report.md section of a study on a real heavy-haul line: per rail condition
//! and controller at ρ = 1 the safety and speed-limit counts and how often each of the line's
//! mechanisms acted (the counters of metrics.json), the formation against its plan (the
//! platoon, then every pair), the trip check, the infeasible stretches of the formation
//! feasibility map in km, and the line figures.

use super::markdown::{md_table, FigureLinks};
use heavyhaul::experiments::study::{Study, StudyRun};
use heavyhaul::line::{FeasibilityMap, InfeasibleStretch, TripFeasibility};
use std::fmt::Write;

/// What the section shows beside the runs: per rail condition of the study, the formation
/// feasibility map and the trip check.
pub struct LineInputs<'a> {
    pub maps: &'a [FeasibilityMap],
    pub trips: &'a [TripFeasibility],
}

/// The counters table's header; the test suite finds the table by its start.
pub const HEADER: [&str; 10] = [
    "rail",
    "controller",
    "safety violations",
    "speed-limit violations",
    "solver fallbacks",
    "safety-override steps",
    "opened-gap steps",
    "air-brake applications",
    "stalled steps",
    "limit-priority steps",
];

/// `## 8.`: the counters, the infeasible stretches and the line figures.
pub(super) fn section(o: &mut String, study: &Study, line: &LineInputs, figs: &FigureLinks) {
    let _ = writeln!(
        o,
        "## 8. On the line: speed limit, air brake, gaps and feasibility\n"
    );
    let _ = writeln!(o, "This scenario's trains carry the wagons' air brake, or its leader plans its speed along the line or opens gaps, so the report shows what the line asked of the platoon. The targets are no safety violation, no speed-limit violation and no solver fallback at ρ = 1. Counts per run, ρ = 1 (train-steps for violations, overrides and stalls; steps for opened gaps and limit priority; applications summed over the trains):\n");
    let rows: Vec<Vec<String>> = at_rho_one(study).map(counter_row).collect();
    md_table(o, &HEADER, &rows);
    verdict(o, study);
    formation(o, study);
    pairs(o, study);
    trips(o, line.trips);
    stretches(o, line.maps);
    for prefix in ["line01", "line02", "line03", "line04"] {
        figs.embed(o, prefix);
    }
}

/// How many runs meet the three targets, and which had a train stalled on a climb.
fn verdict(o: &mut String, study: &Study) {
    let runs: Vec<&StudyRun> = at_rho_one(study).collect();
    let met = runs
        .iter()
        .filter(|r| {
            let m = &r.metrics;
            m.safety_violations == 0 && m.speed_limit_violations == 0 && m.solver_fallbacks == 0
        })
        .count();
    let stalled: Vec<String> = runs
        .iter()
        .filter(|r| r.metrics.counters.stalled_steps > 0)
        .map(|r| format!("{} {}", r.condition.name(), r.controller.label()))
        .collect();
    let _ = write!(o, "The targets hold in {met} of {} runs.", runs.len());
    if stalled.is_empty() {
        let _ = writeln!(o, " No train stalled.\n");
    } else {
        let _ = writeln!(
            o,
            " A train stood still on a climb in: {} (`heavyhaul run` of that condition and controller writes `stall_start` events saying where and why).\n",
            stalled.join(", ")
        );
    }
}

/// The formation table's header.
pub const FORMATION_HEADER: [&str; 7] = [
    "rail",
    "controller",
    "max gap-plan deviation (m)",
    "mean gap-plan deviation (m)",
    "formation-lost steps",
    "mean planned opening (m)",
    "least trip distance / leader's",
];

/// The formation against its plan: the true gaps, never the errors clipped for the controllers.
fn formation(o: &mut String, study: &Study) {
    let _ = writeln!(o, "The formation against its plan, over the statistics window (the gap-plan deviation is |gap − planned gap| of the true gaps; formation-lost steps are follower steps with a deviation above 50 m; the planned opening is what the plan added to t_d·v₁ + S_d; the trip ratio is the least distance any train covered over the leader's):\n");
    let rows: Vec<Vec<String>> = at_rho_one(study)
        .map(|r| {
            let m = &r.metrics;
            vec![
                r.condition.label().to_string(),
                r.controller.label().to_string(),
                format!("{:.1}", m.gap_plan.max_gap_plan_deviation_m),
                format!("{:.2}", m.gap_plan.mean_gap_plan_deviation_m),
                m.gap_plan.formation_lost_steps.to_string(),
                format!("{:.0}", m.mean_gap_opening_m),
                format!("{:.4}", m.trip.min_distance_ratio),
            ]
        })
        .collect();
    md_table(o, &FORMATION_HEADER, &rows);
}

/// The per-pair table's header.
pub const PAIR_HEADER: [&str; 7] = [
    "rail",
    "controller",
    "pair",
    "max gap-plan deviation (m)",
    "mean gap-plan deviation (m)",
    "formation-lost steps",
    "distance (km, leader's)",
];

/// Plan against reality for every pair: follower i behind train i − 1, and how far it got.
fn pairs(o: &mut String, study: &Study) {
    let _ = writeln!(o, "Every pair against its plan (train i behind train i − 1), and the distance each follower covered beside the leader's:\n");
    let mut rows = Vec::new();
    for r in at_rho_one(study) {
        let m = &r.metrics;
        for f in &m.followers {
            let km = |i: usize| m.trip.distance_m.get(i).map_or(f64::NAN, |d| d / 1e3);
            rows.push(vec![
                r.condition.label().to_string(),
                r.controller.label().to_string(),
                format!("{}–{}", f.train, f.train - 1),
                format!("{:.1}", f.gap_plan.max_gap_plan_deviation_m),
                format!("{:.2}", f.gap_plan.mean_gap_plan_deviation_m),
                f.gap_plan.formation_lost_steps.to_string(),
                format!("{:.2} ({:.2})", km(f.train - 1), km(0)),
            ]);
        }
    }
    md_table(o, &PAIR_HEADER, &rows);
}

/// The trip check per rail: where one train cannot carry the line even entering each climb at
/// the best speed the line allows, so that a stall in the tables is never a surprise.
fn trips(o: &mut String, trips: &[TripFeasibility]) {
    let _ = writeln!(o, "The trip check (`heavyhaul check`, `trip` of `feasibility.json`): one train on the worst actual adhesion, at the traction the plan may use, entering every climb at the best speed the line allows:\n");
    for t in trips {
        let verdict = if t.trip_feasible {
            "every climb is cleared".to_string()
        } else {
            let stops: Vec<String> = t.stops.iter().map(ToString::to_string).collect();
            format!("not trip-feasible: {}", stops.join("; "))
        };
        let _ = writeln!(
            o,
            "- **{}** (μ {:.3}, {:.4} m/s² kept back): {verdict}.",
            t.condition.label(),
            t.mu_counted,
            t.planning_margin_mps2
        );
    }
    o.push('\n');
}

/// The study's runs at ρ = 1, in the study's order (condition, then controller).
pub(crate) fn at_rho_one(study: &Study) -> impl Iterator<Item = &StudyRun> {
    study.runs.iter().filter(|r| (r.rho - 1.0).abs() < 1e-12)
}

fn counter_row(r: &StudyRun) -> Vec<String> {
    let (m, c) = (&r.metrics, &r.metrics.counters);
    vec![
        r.condition.label().to_string(),
        r.controller.label().to_string(),
        m.safety_violations.to_string(),
        m.speed_limit_violations.to_string(),
        m.solver_fallbacks.to_string(),
        c.safety_override_steps.to_string(),
        c.opened_gap_steps.to_string(),
        c.air_brake_applications.to_string(),
        c.stalled_steps.to_string(),
        c.limit_priority_steps.to_string(),
    ]
}

/// Per condition the stretches of leader positions where the formation has no common
/// acceleration, nominal and Tube-MPC-tightened, with their total length.
fn stretches(o: &mut String, maps: &[FeasibilityMap]) {
    let _ = writeln!(o, "Where the formation cannot be held at cruise speed (the feasibility map, leader positions every {} m):\n", maps.first().map_or(0.0, |m| m.step_m));
    for m in maps {
        let air = if m.extra_braking {
            "air brake at full service counted"
        } else {
            "electric brake only"
        };
        let _ = writeln!(
            o,
            "- **{}** ({air}): nominal sets {}; Tube-MPC-tightened sets (margin {:.4} m/s²) {}.",
            m.condition.label(),
            listed(&m.nominal_stretches, m.step_m),
            m.tube_margin_mps2,
            listed(&m.tightened_stretches, m.step_m)
        );
    }
    o.push('\n');
}

/// `none`, or `N stretches, X.X km: km A.B–C.D, ...`; a stretch of one sample counts one step.
fn listed(stretches: &[InfeasibleStretch], step_m: f64) -> String {
    if stretches.is_empty() {
        return "none".into();
    }
    let km: f64 = stretches
        .iter()
        .map(|s| (s.stretch.end_m - s.stretch.start_m + step_m) / 1e3)
        .sum();
    let names: Vec<String> = stretches.iter().map(|s| s.stretch.km()).collect();
    format!(
        "{} stretch{}, {km:.1} km: {}",
        stretches.len(),
        if stretches.len() == 1 { "" } else { "es" },
        names.join(", ")
    )
}
