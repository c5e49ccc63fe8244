//! The figures of a study on a real heavy-haul line, drawn only for scenarios whose
//! trains carry an air brake or whose leader looks ahead or plans gaps, so that the paper's
//! report stays as it was. Per rail condition at ρ = 1: the speed of every train against the
//! line limit, the air-brake cycles beside the electric brake, the desired and actual gaps with
//! the safety spacing, and the formation feasibility map.

use super::feasibility_map::map_figure;
use super::figures::{train_rows, FigureFile, Planned};
use anyhow::Result;
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::study::{Study, StudyRun};
use heavyhaul::line::{FeasibilityMap, FeasibilityOptions};
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::record::Row;
use heavyhaul::track::Segment;
use heavyhaul::units::mps_to_kmh;
use heavyhaul_plot::{Figure, Panel, Series};
use std::path::Path;

/// Palette indices (Okabe–Ito, see `heavyhaul_plot::PALETTE`).
const BLACK: usize = 6;
const VERMILLION: usize = 1;
const BLUE: usize = 0;
const GREEN: usize = 2;
/// One colour per train (the leader blue), none of them vermillion, which marks trouble.
const TRAIN_COLORS: [usize; 4] = [0, 2, 3, 4];

/// The order the controllers' panels are drawn in: the paper's controller first.
const CONTROLLERS: [ControllerKind; 3] = [
    ControllerKind::TubeMpc,
    ControllerKind::Mpc,
    ControllerKind::Pid,
];

/// Whether a scenario gets the line figures and section: its trains carry an air brake, or its
/// leader looks ahead or plans gaps.
pub fn applies(scenario: &Scenario) -> bool {
    scenario.air_brake.enabled || scenario.leader.look_ahead || scenario.leader.gap_planning
}

/// The formation feasibility map of every rail condition of the study (with the air brake at
/// full service where the trains carry one), or `None` when the scenario gets no line figures.
pub fn feasibility_maps(study: &Study, scenario: &Scenario) -> Result<Option<Vec<FeasibilityMap>>> {
    if !applies(scenario) {
        return Ok(None);
    }
    let extra = heavyhaul::line::ExtraBraking::of_scenario(scenario);
    let maps = study
        .config
        .conditions
        .iter()
        .map(|&c| FeasibilityMap::compute(scenario, c, &extra, FeasibilityOptions::default()))
        .collect::<heavyhaul::error::Result<Vec<_>>>()?;
    Ok(Some(maps))
}

/// Draws the line figures of every condition into `dir`, in condition order.
pub fn write_all(
    study: &Study,
    scenario: &Scenario,
    maps: &[FeasibilityMap],
    dir: &Path,
) -> Result<Vec<FigureFile>> {
    std::fs::create_dir_all(dir)?;
    let mut planned = Vec::new();
    for &c in &study.config.conditions {
        planned.extend(speed_figure(study, scenario, c));
        if let Some(run) = study.get(ControllerKind::TubeMpc, c, 1.0) {
            if scenario.air_brake.enabled {
                planned.push(air_brake_figure(run, scenario, c));
            }
            planned.push(gap_figure(run, c));
        }
        if let Some(map) = maps.iter().find(|m| m.condition == c) {
            planned.push(feasibility_figure(map, scenario));
        }
    }
    planned.into_iter().map(|p| p.write(dir)).collect()
}

fn series(name: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
    Series::line(name, points).color(color)
}

/// The values of train `j`, against its head position in km.
fn by_position(run: &StudyRun, j: usize, f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    train_rows(run, j)
        .map(|r| (r.position_m / 1e3, f(r)))
        .collect()
}

/// The values of train `j` over time.
fn by_time(run: &StudyRun, j: usize, f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    train_rows(run, j).map(|r| (r.time_s, f(r))).collect()
}

/// A per-segment value of the track over `[from_m, to_m]` as a step line in km, with runs of
/// equal values merged (the limit changes far less often than the gradient).
fn track_steps(
    scenario: &Scenario,
    (from_m, to_m): (f64, f64),
    value: impl Fn(&Segment) -> f64,
) -> Vec<(f64, f64)> {
    let track = &scenario.track;
    let segments = track.segments();
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (k, seg) in segments.iter().enumerate() {
        let end = segments.get(k + 1).map_or(track.end_m(), |n| n.start_m);
        let (a, b, y) = (seg.start_m.max(from_m), end.min(to_m), value(seg));
        if a >= b {
            continue;
        }
        match points.last_mut() {
            Some(last) if last.1 == y => last.0 = b / 1e3,
            _ => {
                points.push((a / 1e3, y));
                points.push((b / 1e3, y));
            }
        }
    }
    points
}

/// The stretch of head positions the runs covered, m: the last train's first to the leader's last.
fn covered_m<'a>(runs: impl Iterator<Item = &'a StudyRun>) -> (f64, f64) {
    runs.flat_map(|r| &r.result.rows)
        .map(|r| r.position_m)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
}

/// The runs of condition `c` at ρ = 1 with their controllers, in [`CONTROLLERS`] order.
fn runs_at_one(study: &Study, c: RailCondition) -> Vec<(ControllerKind, &StudyRun)> {
    CONTROLLERS
        .iter()
        .filter_map(|&k| study.get(k, c, 1.0).map(|r| (k, r)))
        .collect()
}

/// Figure 1, the speed of every train over its head position against the line limit, one panel per
/// controller, and the gradient beneath on the same axis; samples over the limit drawn again,
/// thick, in vermillion.
fn speed_figure(study: &Study, scenario: &Scenario, c: RailCondition) -> Option<Planned> {
    let runs = runs_at_one(study, c);
    if runs.is_empty() {
        return None;
    }
    let span = covered_m(runs.iter().map(|r| r.1));
    let over: usize = runs
        .iter()
        .map(|r| r.1.metrics.speed_limit_violations)
        .sum();
    let rail = c.label().to_lowercase();
    let mut figure = Figure::new(format!("Line — speed against the limit, {rail} rail"), 1)
        .with_panel_size(1200, 360);
    for (k, run) in &runs {
        figure = figure.with_panel(speed_panel(run, scenario, *k, span));
    }
    figure = figure.with_panel(gradient_panel(scenario, span));
    let caption = format!(
        "Speed of every train against the line limit (black step line) over the head's position, {rail} rail, ρ = 1, one panel per controller, the gradient beneath. Look at the long descents and before each limit drop: the trains must slow in time and stay under the line; samples over the limit are redrawn thick in vermillion ({over} over-limit samples in these runs)."
    );
    Some(Planned::new(
        format!("line01_speed_{}", c.name()),
        caption,
        figure,
    ))
}

fn speed_panel(run: &StudyRun, scenario: &Scenario, k: ControllerKind, span: (f64, f64)) -> Panel {
    let limit = track_steps(scenario, span, |s| s.speed_limit_kmh);
    let mut p = Panel::new(
        format!("{} — speed along the line", k.label()),
        "head position [km]",
        "speed [km/h]",
    )
    .with_series(series("line limit", limit, BLACK))
    .with_x_range(span.0 / 1e3, span.1 / 1e3);
    for j in 0..run.result.trains {
        let color = TRAIN_COLORS[j % TRAIN_COLORS.len()];
        let speed = by_position(run, j, |r| mps_to_kmh(r.speed_mps));
        p = p.with_series(series(format!("train {}", j + 1), speed, color).width(1));
    }
    for j in 0..run.result.trains {
        let over = by_position(run, j, |r| {
            if r.speed_limit_violation {
                mps_to_kmh(r.speed_mps)
            } else {
                f64::NAN
            }
        });
        let name = if j == 0 {
            format!(
                "over the limit ({} samples)",
                run.metrics.speed_limit_violations
            )
        } else {
            String::new()
        };
        p = p.with_series(series(name, over, VERMILLION).width(4));
    }
    p
}

fn gradient_panel(scenario: &Scenario, span: (f64, f64)) -> Panel {
    let grade = track_steps(scenario, span, |s| s.gradient_permille);
    Panel::new(
        "Gradient (positive uphill)",
        "position [km]",
        "gradient [‰]",
    )
    .with_series(series("gradient", grade, BLACK).width(1))
    .with_x_range(span.0 / 1e3, span.1 / 1e3)
}

/// Figure 2, each train's air-brake force beside its electric braking force, and its brake-pipe
/// reduction against the minimum and full-service reductions, over its head position (the followers
/// brake at the leader's places, so the panels share the position axis).
fn air_brake_figure(run: &StudyRun, scenario: &Scenario, c: RailCondition) -> Planned {
    let rail = c.label().to_lowercase();
    let span = covered_m(std::iter::once(run));
    let mut figure = Figure::new(format!("Line — air-brake cycles, {rail} rail, Tube-MPC"), 2)
        .with_panel_size(760, 300);
    for j in 0..run.result.trains {
        let forces = Panel::new(
            format!("Train {} — braking forces", j + 1),
            "head position [km]",
            "force [kN]",
        )
        .with_series(series(
            "air brake (wagons)",
            by_position(run, j, |r| r.air_brake_kn),
            VERMILLION,
        ))
        .with_series(
            series(
                "electric brake",
                by_position(run, j, |r| r.braking_kn),
                BLUE,
            )
            .width(1),
        )
        .with_x_range(span.0 / 1e3, span.1 / 1e3);
        figure = figure
            .with_panel(forces)
            .with_panel(pipe_panel(run, scenario, j, span));
    }
    let applications = run.metrics.counters.air_brake_applications;
    Planned::new(
        format!("line02_air_brake_{}", c.name()),
        format!(
            "Air-brake cycles, {rail} rail, Tube-MPC, ρ = 1: per train (rows) the wagons' air-brake force with the electric braking force beside it (left) and the brake-pipe reduction commanded, between the minimum and the full-service reduction (right), over the head's position. Look at the descents: each cycle applies, holds and releases, with the recharge time before the next, while the electric brake does the fine control; every follower should apply at the leader's places ({applications} applications, all trains)."
        ),
        figure,
    )
}

fn pipe_panel(run: &StudyRun, scenario: &Scenario, j: usize, span: (f64, f64)) -> Panel {
    let ab = &scenario.air_brake;
    let (x0, x1) = (span.0 / 1e3, span.1 / 1e3);
    let (min_kpa, full_kpa) = (
        ab.min_reduction_pa / 1e3,
        ab.full_service_reduction_pa / 1e3,
    );
    Panel::new(
        format!("Train {} — brake-pipe reduction", j + 1),
        "head position [km]",
        "reduction [kPa]",
    )
    .with_series(series(
        "brake-pipe reduction",
        by_position(run, j, |r| r.brake_pipe_reduction_kpa),
        BLACK,
    ))
    .with_series(
        series(
            format!("full service ({full_kpa:.0} kPa)"),
            vec![(x0, full_kpa), (x1, full_kpa)],
            VERMILLION,
        )
        .dotted(),
    )
    .with_series(
        series(
            format!("minimum ({min_kpa:.0} kPa)"),
            vec![(x0, min_kpa), (x1, min_kpa)],
            GREEN,
        )
        .dotted(),
    )
    .with_x_range(x0, x1)
    .with_y_range(-0.05 * full_kpa, 1.15 * full_kpa)
}

/// Figure 3, per follower the actual gap, the desired gap (with the planned opening) and the safety
/// spacing (25), over time.
fn gap_figure(run: &StudyRun, c: RailCondition) -> Planned {
    let mut figure = Figure::new(
        format!(
            "Line — desired and actual gaps, {} rail, Tube-MPC",
            c.label().to_lowercase()
        ),
        1,
    )
    .with_panel_size(1200, 300);
    for j in 1..run.result.trains {
        let p = Panel::new(
            format!("Train {} behind train {j}", j + 1),
            "time [s]",
            "tail-to-head gap [m]",
        )
        .with_series(series("actual gap", by_time(run, j, |r| r.gap_m), BLUE))
        .with_series(
            series(
                "desired gap",
                by_time(run, j, |r| r.desired_spacing_m),
                GREEN,
            )
            .dashed(),
        )
        .with_series(
            series(
                "safety spacing (25)",
                by_time(run, j, |r| r.safety_spacing_m),
                VERMILLION,
            )
            .dotted(),
        );
        figure = figure.with_panel(p);
    }
    let m = &run.metrics;
    Planned::new(
        format!("line03_gaps_{}", c.name()),
        format!(
            "Desired gap (dashed, t_d·v_1 + S_d plus the opening the leader plans), actual gap (solid) and safety spacing (25) (dotted) of every follower, {} rail, Tube-MPC, ρ = 1. Look where the desired gap rises before a stretch the formation cannot hold and falls after it, whether the actual gap follows, and whether it ever comes down to the safety spacing ({} safety violations, {} steps with a gap opened).",
            c.label().to_lowercase(),
            m.safety_violations,
            m.counters.opened_gap_steps
        ),
        figure,
    )
}

/// Figure 4, the formation feasibility map, drawn as `heavyhaul feasibility` draws it.
fn feasibility_figure(map: &FeasibilityMap, scenario: &Scenario) -> Planned {
    let air = if map.extra_braking {
        "the air brake at full service counted on the braking side"
    } else {
        "electric brake only"
    };
    Planned::new(
        format!("line04_feasibility_{}", map.condition.name()),
        format!(
            "Formation feasibility map, {} rail, at {:.0} km/h ({air}): each train's holdable acceleration band with its head where the formation puts it, and their intersection (dark grey). Look for stretches shaded in vermillion: leader positions where no common acceleration exists, before which the gap plan must open the spacing ({} nominal, {} Tube-MPC-tightened stretches).",
            map.condition.label().to_lowercase(),
            map.speed_mps * 3.6,
            map.nominal_stretches.len(),
            map.tightened_stretches.len()
        ),
        map_figure(map, &scenario.source),
    )
}
