//! Every CSV table the binary writes, one typed row per line (`csv::Writer::serialize`), with
//! the unit in each column name: the report's Tables 4–7 and montecarlo's `runs.csv`.
//!
//! Numbers are written with Rust's `Display` (shortest round-trip, `1` not `1.0`), not csv's
//! own float format, so the files read as they always have.

use anyhow::Result;
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::montecarlo::Campaign;
use heavyhaul::experiments::tables::{Tables, TubeStats};
use serde::{Serialize, Serializer};

/// A number as `Display` prints it.
fn display<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// A number as `Display` prints it, or an empty cell.
fn display_or_empty<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) => s.collect_str(v),
        None => s.serialize_str(""),
    }
}

/// The CSV bytes of `rows`, header from the row type's field names. An empty table still
/// gets its header: csv writes headers only with a first row, so a default row is written
/// and cut off after the header line.
fn to_csv<R: Serialize + Default>(rows: impl IntoIterator<Item = R>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut empty = true;
    for row in rows {
        w.serialize(row)?;
        empty = false;
    }
    if empty {
        w.serialize(R::default())?;
    }
    let mut bytes = w.into_inner()?;
    if empty {
        let header_end = bytes.iter().position(|&b| b == b'\n').map_or(0, |i| i + 1);
        bytes.truncate(header_end);
    }
    Ok(bytes)
}

#[derive(Serialize, Default)]
struct TubeStatsRow {
    condition: RailCondition,
    train: usize,
    #[serde(serialize_with = "display")]
    rho: f64,
    #[serde(serialize_with = "display")]
    spacing_violation_rate_pct: f64,
    #[serde(serialize_with = "display")]
    speed_violation_rate_pct: f64,
    #[serde(serialize_with = "display")]
    max_spacing_ratio: f64,
    #[serde(serialize_with = "display")]
    max_speed_ratio: f64,
    #[serde(serialize_with = "display_or_empty")]
    paper_spacing_violation_rate_pct: Option<f64>,
    #[serde(serialize_with = "display_or_empty")]
    paper_speed_violation_rate_pct: Option<f64>,
    #[serde(serialize_with = "display_or_empty")]
    paper_max_spacing_ratio: Option<f64>,
    #[serde(serialize_with = "display_or_empty")]
    paper_max_speed_ratio: Option<f64>,
    controller: ControllerKind,
}

#[derive(Serialize, Default)]
struct TrackingErrorRow<'a> {
    condition: RailCondition,
    controller: ControllerKind,
    error_type: &'a str,
    #[serde(serialize_with = "display")]
    max_speed_error_mps: f64,
    #[serde(serialize_with = "display")]
    mean_speed_error_mps: f64,
    #[serde(serialize_with = "display")]
    max_spacing_error_m: f64,
    #[serde(serialize_with = "display")]
    mean_spacing_error_m: f64,
    #[serde(serialize_with = "display")]
    paper_max_speed_error_mps: f64,
    #[serde(serialize_with = "display")]
    paper_mean_speed_error_mps: f64,
    #[serde(serialize_with = "display")]
    paper_max_spacing_error_m: f64,
    #[serde(serialize_with = "display")]
    paper_mean_spacing_error_m: f64,
}

#[derive(Serialize, Default)]
struct ReductionRow<'a> {
    condition: RailCondition,
    error_type: &'a str,
    baseline: ControllerKind,
    #[serde(serialize_with = "display")]
    max_speed_reduction_pct: f64,
    #[serde(serialize_with = "display")]
    max_spacing_reduction_pct: f64,
    #[serde(serialize_with = "display")]
    paper_max_speed_reduction_pct: f64,
    #[serde(serialize_with = "display")]
    paper_max_spacing_reduction_pct: f64,
}

#[derive(Serialize, Default)]
struct SolveTimeRow<'a> {
    controller: ControllerKind,
    level: &'a str,
    #[serde(serialize_with = "display")]
    min_s: f64,
    #[serde(serialize_with = "display")]
    max_s: f64,
    #[serde(serialize_with = "display")]
    mean_s: f64,
    #[serde(serialize_with = "display")]
    paper_min_s: f64,
    #[serde(serialize_with = "display")]
    paper_max_s: f64,
    #[serde(serialize_with = "display")]
    paper_mean_s: f64,
}

#[derive(Serialize, Default)]
struct ForceRow {
    condition: RailCondition,
    #[serde(serialize_with = "display")]
    max_traction_kn: f64,
    #[serde(serialize_with = "display")]
    max_braking_kn: f64,
    #[serde(serialize_with = "display")]
    adhesion_force_kn: f64,
    #[serde(serialize_with = "display")]
    min_spacing_m: f64,
    actuator_violations: usize,
    #[serde(serialize_with = "display")]
    paper_max_traction_kn: f64,
    #[serde(serialize_with = "display")]
    paper_max_braking_kn: f64,
    #[serde(serialize_with = "display")]
    paper_adhesion_force_kn: f64,
    #[serde(serialize_with = "display")]
    paper_min_spacing_m: f64,
    controller: ControllerKind,
}

/// One montecarlo run: its seed and the metrics the campaign summary is built from.
#[derive(Serialize, Default)]
struct MonteCarloRunRow {
    seed: u64,
    #[serde(serialize_with = "display")]
    max_speed_error_mps: f64,
    #[serde(serialize_with = "display")]
    max_spacing_error_m: f64,
    #[serde(serialize_with = "display")]
    min_spacing_m: f64,
    #[serde(serialize_with = "display")]
    max_speed_tube_ratio: f64,
    safety_violations: usize,
    solver_fallbacks: usize,
    softened_constraint_steps_in_window: usize,
    artificial_reference_steps_in_window: usize,
}

fn table4_csv(t: &Tables) -> Result<Vec<u8>> {
    let paper = |p: Option<TubeStats>, f: fn(&TubeStats) -> f64| p.as_ref().map(f);
    to_csv(t.table4.iter().map(|r| TubeStatsRow {
        controller: r.controller,
        condition: r.condition,
        train: r.train,
        rho: r.rho,
        spacing_violation_rate_pct: r.ours.spacing_violation_rate_pct,
        speed_violation_rate_pct: r.ours.speed_violation_rate_pct,
        max_spacing_ratio: r.ours.max_spacing_ratio,
        max_speed_ratio: r.ours.max_speed_ratio,
        paper_spacing_violation_rate_pct: paper(r.paper, |p| p.spacing_violation_rate_pct),
        paper_speed_violation_rate_pct: paper(r.paper, |p| p.speed_violation_rate_pct),
        paper_max_spacing_ratio: paper(r.paper, |p| p.max_spacing_ratio),
        paper_max_speed_ratio: paper(r.paper, |p| p.max_speed_ratio),
    }))
}

fn table5_csv(t: &Tables) -> Result<Vec<u8>> {
    to_csv(t.table5.iter().map(|r| TrackingErrorRow {
        condition: r.condition,
        controller: r.controller,
        error_type: &r.error_type,
        max_speed_error_mps: r.ours.max_speed_error_mps,
        mean_speed_error_mps: r.ours.mean_speed_error_mps,
        max_spacing_error_m: r.ours.max_spacing_error_m,
        mean_spacing_error_m: r.ours.mean_spacing_error_m,
        paper_max_speed_error_mps: r.paper.max_speed_error_mps,
        paper_mean_speed_error_mps: r.paper.mean_speed_error_mps,
        paper_max_spacing_error_m: r.paper.max_spacing_error_m,
        paper_mean_spacing_error_m: r.paper.mean_spacing_error_m,
    }))
}

fn reductions_csv(t: &Tables) -> Result<Vec<u8>> {
    to_csv(t.table5_reductions.iter().map(|r| ReductionRow {
        condition: r.condition,
        error_type: &r.error_type,
        baseline: r.baseline,
        max_speed_reduction_pct: r.ours_max_speed_pct,
        max_spacing_reduction_pct: r.ours_max_spacing_pct,
        paper_max_speed_reduction_pct: r.paper_max_speed_pct,
        paper_max_spacing_reduction_pct: r.paper_max_spacing_pct,
    }))
}

fn table6_csv(t: &Tables) -> Result<Vec<u8>> {
    to_csv(t.table6.iter().map(|r| SolveTimeRow {
        controller: r.controller,
        level: &r.level,
        min_s: r.ours.min,
        max_s: r.ours.max,
        mean_s: r.ours.mean,
        paper_min_s: r.paper.min,
        paper_max_s: r.paper.max,
        paper_mean_s: r.paper.mean,
    }))
}

fn table7_csv(t: &Tables) -> Result<Vec<u8>> {
    to_csv(t.table7.iter().map(|r| ForceRow {
        controller: r.controller,
        condition: r.condition,
        max_traction_kn: r.ours.max_traction_kn,
        max_braking_kn: r.ours.max_braking_kn,
        adhesion_force_kn: r.ours.adhesion_force_kn,
        min_spacing_m: r.ours.min_spacing_m,
        actuator_violations: r.ours.actuator_violations,
        paper_max_traction_kn: r.paper.max_traction_kn,
        paper_max_braking_kn: r.paper.max_braking_kn,
        paper_adhesion_force_kn: r.paper.adhesion_force_kn,
        paper_min_spacing_m: r.paper.min_spacing_m,
    }))
}

/// Every table of the report as CSV: (file name, bytes).
pub fn tables_csv(t: &Tables) -> Result<Vec<(String, Vec<u8>)>> {
    Ok(vec![
        ("table4_tube_statistics.csv".into(), table4_csv(t)?),
        ("table5_tracking_errors.csv".into(), table5_csv(t)?),
        ("table5_reductions.csv".into(), reductions_csv(t)?),
        ("table6_solve_times.csv".into(), table6_csv(t)?),
        ("table7_forces.csv".into(), table7_csv(t)?),
    ])
}

/// montecarlo's `runs.csv`: one row per run, in seed order.
pub fn montecarlo_runs_csv(c: &Campaign) -> Result<Vec<u8>> {
    to_csv(c.records.iter().map(|r| {
        let value = |metric: &str| r.value(metric).unwrap_or(f64::NAN);
        MonteCarloRunRow {
            seed: r.seed,
            max_speed_error_mps: value("leader_referenced.max_speed_error_mps"),
            max_spacing_error_m: value("leader_referenced.max_spacing_error_m"),
            min_spacing_m: value("min_spacing_m"),
            max_speed_tube_ratio: value("max_speed_tube_ratio"),
            safety_violations: r.safety_violations,
            solver_fallbacks: r.solver_fallbacks,
            softened_constraint_steps_in_window: r.softened_constraint_steps_in_window,
            artificial_reference_steps_in_window: r.artificial_reference_steps_in_window,
        }
    }))
}
