//! `heavyhaul feasibility`: the formation feasibility map of a scenario's line
//! (docs/line-safety.md) as `feasibility.csv`, a figure (PNG + SVG) and a summary of the infeasible stretches
//! in km, printed and written as `feasibility.json`.

use crate::report::feasibility_map::map_figure;
use anyhow::{Context, Result};
use heavyhaul::adhesion::RailCondition;
use heavyhaul::line::{
    ExtraBraking, FeasibilityMap, FeasibilityOptions, InfeasibleStretch, TripFeasibility,
};
use heavyhaul::output::write_atomic;
use heavyhaul_plot::render;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

pub fn feasibility(
    path: &Path,
    condition: Option<RailCondition>,
    step_m: f64,
    out: &Path,
) -> Result<()> {
    let s = super::commands::load(path)?;
    let options = FeasibilityOptions {
        step_m,
        speed_mps: None,
    };
    options
        .validate_as(&s.track, Path::new("command line"), |f| {
            format!("--{}", f.replace('_', "-"))
        })
        .map_err(anyhow::Error::new)?;
    heavyhaul::check::consistency_report(&s, path)?;
    let condition = condition.unwrap_or(s.condition);
    let map = FeasibilityMap::compute(&s, condition, &ExtraBraking::of_scenario(&s), options)?;
    let trip = heavyhaul::line::trip::of_scenario(&s)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let csv_path = out.join("feasibility.csv");
    write_atomic(&csv_path, &csv(&map)?)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    render(&map_figure(&map, path), &out.join("feasibility"))?;
    let json_path = out.join("feasibility.json");
    write_atomic(
        &json_path,
        &serde_json::to_vec_pretty(&Summary::of(&map, &trip, path))?,
    )
    .with_context(|| format!("writing {}", json_path.display()))?;
    print!("{}", summary_text(&map, path));
    print!("{}", heavyhaul::line::trip::describe(&trip));
    println!(
        "wrote {0}/feasibility.csv, {0}/feasibility.png, {0}/feasibility.svg and {0}/feasibility.json",
        out.display()
    );
    Ok(())
}

/// One row per leader position: `position_m` first, then each train's head and intervals,
/// then the intersections; units in every name (booleans as in timeseries.csv).
fn csv(map: &FeasibilityMap) -> Result<Vec<u8>> {
    let n = map.samples.first().map_or(0, |m| m.trains.len());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["position_m".to_string()];
    for i in 1..=n {
        for col in [
            "head_m",
            "min_accel_mps2",
            "max_accel_mps2",
            "tube_min_accel_mps2",
            "tube_max_accel_mps2",
        ] {
            header.push(format!("train{i}_{col}"));
        }
    }
    header.extend(
        [
            "common_min_accel_mps2",
            "common_max_accel_mps2",
            "feasible",
            "tube_common_min_accel_mps2",
            "tube_common_max_accel_mps2",
            "tube_feasible",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    for m in &map.samples {
        let mut row = vec![m.position_m.to_string()];
        for t in &m.trains {
            for x in [
                t.head_m,
                t.nominal.lo,
                t.nominal.hi,
                t.tightened.lo,
                t.tightened.hi,
            ] {
                row.push(x.to_string());
            }
        }
        row.push(m.nominal.lo.to_string());
        row.push(m.nominal.hi.to_string());
        row.push((!m.nominal.is_empty()).to_string());
        row.push(m.tightened.lo.to_string());
        row.push(m.tightened.hi.to_string());
        row.push((!m.tightened.is_empty()).to_string());
        w.write_record(&row)?;
    }
    Ok(w.into_inner().map_err(|e| e.into_error())?)
}

/// feasibility.json: the settings of the map and its infeasible stretches in km.
#[derive(Serialize)]
struct Summary {
    scenario: String,
    condition: RailCondition,
    mu0: f64,
    speed_kmh: f64,
    gap_m: f64,
    step_m: f64,
    tube_margin_mps2: f64,
    air_brake: bool,
    samples: usize,
    nominal: Vec<StretchKm>,
    tube_tightened: Vec<StretchKm>,
    /// Per rail condition: can one train carry the line, and where it stops if not.
    trip: Vec<TripKm>,
}

#[derive(Serialize)]
struct TripKm {
    condition: RailCondition,
    mu_counted: f64,
    trip_feasible: bool,
    stops: Vec<StopKm>,
}

#[derive(Serialize)]
struct StopKm {
    stop_km: f64,
    climb_start_km: f64,
    climb_end_km: f64,
    entry_speed_kmh: f64,
}

#[derive(Serialize)]
struct StretchKm {
    start_km: f64,
    end_km: f64,
    trains: Vec<usize>,
    worst_conflict_mps2: f64,
}

impl Summary {
    fn of(map: &FeasibilityMap, trip: &[TripFeasibility], path: &Path) -> Self {
        let km = |list: &[InfeasibleStretch]| {
            list.iter()
                .map(|s| StretchKm {
                    start_km: s.stretch.start_m / 1000.0,
                    end_km: s.stretch.end_m / 1000.0,
                    trains: s.trains.clone(),
                    worst_conflict_mps2: s.worst_conflict_mps2,
                })
                .collect()
        };
        Summary {
            scenario: path.display().to_string(),
            condition: map.condition,
            mu0: map.mu0,
            speed_kmh: map.speed_mps * 3.6,
            gap_m: map.gap_m,
            step_m: map.step_m,
            tube_margin_mps2: map.tube_margin_mps2,
            air_brake: map.extra_braking,
            samples: map.samples.len(),
            nominal: km(&map.nominal_stretches),
            tube_tightened: km(&map.tightened_stretches),
            trip: trip.iter().map(TripKm::of).collect(),
        }
    }
}

impl TripKm {
    fn of(t: &TripFeasibility) -> Self {
        TripKm {
            condition: t.condition,
            mu_counted: t.mu_counted,
            trip_feasible: t.trip_feasible,
            stops: t
                .stops
                .iter()
                .map(|s| StopKm {
                    stop_km: s.stop_m / 1000.0,
                    climb_start_km: s.climb.start_m / 1000.0,
                    climb_end_km: s.climb.end_m / 1000.0,
                    entry_speed_kmh: s.entry_speed_mps * 3.6,
                })
                .collect(),
        }
    }
}

fn summary_text(map: &FeasibilityMap, path: &Path) -> String {
    let (first, last) = match (map.samples.first(), map.samples.last()) {
        (Some(a), Some(b)) => (a.position_m / 1000.0, b.position_m / 1000.0),
        _ => (0.0, 0.0),
    };
    let mut out = format!(
        "{}: formation feasibility on {} rail (mu0 {:.4}) at {:.1} km/h, {:.1} m head to head, leader at km {first:.1}–{last:.1} every {} m; air brake: {}\n",
        path.display(),
        map.condition,
        map.mu0,
        map.speed_mps * 3.6,
        map.gap_m,
        map.step_m,
        if map.extra_braking { "at full service" } else { "none" }
    );
    let mut list = |label: String, stretches: &[InfeasibleStretch]| {
        let km: f64 = stretches
            .iter()
            .map(|s| (s.stretch.end_m - s.stretch.start_m + map.step_m) / 1000.0)
            .fold(0.0, |a, b| a + b);
        let _ = writeln!(
            out,
            "  {label}: {} infeasible stretches, {km:.1} km",
            stretches.len()
        );
        for s in stretches {
            let trains: Vec<String> = s.trains.iter().map(|t| t.to_string()).collect();
            let _ = writeln!(
                out,
                "    {} (trains {}; worst conflict {:.4} m/s²)",
                s.stretch.km(),
                trains.join(", "),
                s.worst_conflict_mps2
            );
        }
    };
    list("nominal sets".into(), &map.nominal_stretches);
    list(
        format!(
            "Tube-MPC tightened sets (margin {:.4} m/s²)",
            map.tube_margin_mps2
        ),
        &map.tightened_stretches,
    );
    out
}
