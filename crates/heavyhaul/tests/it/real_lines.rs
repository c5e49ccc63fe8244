//! Safety on real lines (docs/method.md §12): with the air brake, the look-ahead leader, gap
//! planning and the safety filter, the platoon keeps the safety spacing (25) and the line limit.
//!
//! Every run here is a whole line (thousands of steps with the air brake, the look-ahead and the
//! gap plan): each test runs its cases at once through rayon, one run per core, and keeps the
//! results in the cases' order for the checks.

use heavyhaul::control::ControllerKind;
use heavyhaul::sim::{run, Overrides, RunResult};
use heavyhaul::{RailCondition, Scenario};
use rayon::prelude::*;

use crate::common::{load, one_core};

fn run_one(s: &Scenario, controller: ControllerKind, condition: RailCondition) -> RunResult {
    let spec = Overrides {
        controller: Some(controller),
        condition: Some(condition),
        rho: Some(1.0),
        ..Overrides::default()
    }
    .run_spec(s)
    .unwrap();
    // The runs are spread over the cores already: no helper threads within a run.
    run(s, one_core(spec)).unwrap()
}

/// The runs of `cases` (scenario, controller, condition), on every core at once, returned in the
/// cases' order. The dearest start first, so that no core is left at the end with one long run
/// started last: the RPI Tube-MPC (two programs where its terminal set is out of reach, 13-41
/// CPU-s a line), then the MPC, the Tube-MPC and PID, each the longest run first.
fn run_all(cases: &[(&Scenario, ControllerKind, RailCondition)]) -> Vec<RunResult> {
    let cost = |&(s, controller, _): &(&Scenario, ControllerKind, RailCondition)| {
        let rank = match controller {
            ControllerKind::RpiTubeMpc => 3,
            ControllerKind::Mpc => 2,
            ControllerKind::TubeMpc => 1,
            ControllerKind::Pid => 0,
        };
        (rank, s.steps())
    };
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&cases[i])));
    // `par_bridge` hands the cases to the cores in this order, each as a core comes free.
    let mut runs: Vec<(usize, RunResult)> = order
        .into_iter()
        .par_bridge()
        .map(|i| {
            let (s, controller, condition) = cases[i];
            (i, run_one(s, controller, condition))
        })
        .collect();
    runs.sort_by_key(|&(i, _)| i);
    runs.into_iter().map(|(_, r)| r).collect()
}

/// Counts of (safety-spacing violations, line-limit violations) over all rows.
fn violations(r: &RunResult) -> (usize, usize) {
    let safety = r.rows.iter().filter(|w| w.safety_violation).count();
    let speed = r.rows.iter().filter(|w| w.speed_limit_violation).count();
    (safety, speed)
}

/// Under snow no common acceleration exists on harsh.toml; the gap plan opens the spacing and
/// no gap falls below the safety spacing, whichever controller follows it.
#[test]
fn gap_planning_keeps_the_safety_spacing_on_harsh_under_snow() {
    let s = load("harsh.toml");
    assert!(s.leader.gap_planning && s.air_brake.enabled);
    let cases = ControllerKind::ALL.map(|controller| (&s, controller, RailCondition::Snow));
    for (&(_, controller, _), r) in cases.iter().zip(run_all(&cases)) {
        assert_eq!(violations(&r), (0, 0), "{controller}");
        assert!(
            r.counters.opened_gap_steps > 0,
            "{controller}: no gap opened"
        );
        for w in r.rows.iter().filter(|w| w.train > 1) {
            assert!(w.gap_m >= w.safety_spacing_m, "{controller}: {w:?}");
        }
    }
}

/// The shipped heavy-haul line: its descents need the air brake in every condition (the
/// electric brake alone cannot hold them); the model-predictive followers hold spacing and
/// limit throughout, without a solver fallback.
#[test]
fn the_heavy_haul_line_is_run_safely_by_the_predictive_controllers() {
    let s = load("heavy-haul-line.toml");
    let mut cases = Vec::new();
    for condition in RailCondition::ALL {
        for controller in [
            ControllerKind::TubeMpc,
            ControllerKind::Mpc,
            ControllerKind::RpiTubeMpc,
        ] {
            cases.push((&s, controller, condition));
        }
    }
    for (&(_, controller, condition), r) in cases.iter().zip(run_all(&cases)) {
        assert_eq!(violations(&r), (0, 0), "{controller} {condition}");
        let fallbacks = r.rows.iter().filter(|w| w.fallback.is_some()).count();
        assert_eq!(fallbacks, 0, "{controller} {condition}");
        assert!(
            r.counters.air_brake_applications >= s.platoon.trains as u64,
            "{controller} {condition}: every train brakes with air on the descents"
        );
        assert!(r.rows.iter().any(|w| w.air_brake_kn > 100.0));
    }
}

/// The platoon on lines nobody tuned it for ("any other real line of grades within
/// ±10 ‰"): seeded random lines of the heavy-haul kind and the shipped line run the other way,
/// each in `heavy-haul-line.toml` in place of its track. On every line the Tube-MPC runs every
/// rail and every controller runs snow, the hardest; each keeps the safety spacing and the line
/// limit without a solver fallback. The whole grid is the ignored test below.
#[test]
fn other_lines_within_ten_permille_are_run_safely() {
    other_lines(|controller, condition| {
        controller == ControllerKind::TubeMpc || condition == RailCondition::Snow
    });
}

/// Every controller on every rail of every line above (72 whole-line runs, about 8 CPU-minutes):
/// `cargo test --release -p heavyhaul --test it -- --ignored`.
#[test]
#[ignore = "the whole grid of held-out lines: run it with --ignored"]
fn other_lines_within_ten_permille_are_run_safely_by_every_controller_on_every_rail() {
    other_lines(|_, _| true);
}

/// The held-out lines, with the (controller, condition) pairs `pick` selects.
fn other_lines(pick: impl Fn(ControllerKind, RailCondition) -> bool) {
    use heavyhaul::track::random_line;
    use heavyhaul::track::synthetic::{Preset, SyntheticSpec};
    let base = load("heavy-haul-line.toml");
    let on = |track: heavyhaul::track::TrackProfile, start_m: f64, duration_s: f64| {
        let mut s = base.clone();
        s.track = track;
        s.platoon.leader_start_m = start_m;
        s.duration_s = duration_s;
        s
    };
    let reversed = SyntheticSpec::preset(Preset::HeavyHaul)
        .build()
        .unwrap()
        .reversed()
        .unwrap();
    let lines = [
        (
            // A follower stalls behind a stalled train on its +9.4 ‰ climb under wet rail:
            // its errors are saturated (recovery) and its program stays well scaled.
            "random line 1 from km 14",
            on(random_line(1).build().unwrap(), 14_000.0, 2_200.0),
        ),
        (
            "random line 1",
            on(random_line(1).build().unwrap(), 25_000.0, 1_500.0),
        ),
        (
            "random line 2",
            on(random_line(2).build().unwrap(), 14_000.0, 2_200.0),
        ),
        (
            "random line 4",
            on(random_line(4).build().unwrap(), 25_000.0, 1_500.0),
        ),
        (
            "random line 5",
            on(random_line(5).build().unwrap(), 25_000.0, 1_500.0),
        ),
        ("heavy-haul line reversed", on(reversed, 36_000.0, 1_100.0)),
    ];
    let (mut names, mut cases) = (Vec::new(), Vec::new());
    for (name, s) in &lines {
        let grades = s.track.segments();
        assert!(grades.iter().all(|g| g.gradient_permille.abs() <= 10.0));
        for condition in RailCondition::ALL {
            for controller in ControllerKind::ALL {
                if pick(controller, condition) {
                    names.push(*name);
                    cases.push((s, controller, condition));
                }
            }
        }
    }
    let results = run_all(&cases);
    for ((name, &(_, controller, condition)), r) in names.into_iter().zip(&cases).zip(results) {
        assert_eq!(violations(&r), (0, 0), "{name}: {controller} {condition}");
        let fallbacks = r.rows.iter().filter(|w| w.fallback.is_some()).count();
        assert_eq!(fallbacks, 0, "{name}: {controller} {condition}");
        if name.ends_with("from km 14")
            && condition == RailCondition::Wet
            && controller != ControllerKind::Pid
        {
            assert!(
                r.counters.recovery_steps > 0,
                "{name}: {controller} {condition}"
            );
        }
    }
}

/// A platoon placed so that a train starts above the line limit is refused with the fix named,
/// not run into a violation no controller could avoid.
#[test]
fn a_train_starting_above_the_line_limit_is_a_clear_error() {
    let mut s = load("heavy-haul-line.toml");
    s.platoon.leader_start_m = 41_000.0; // inside the 60 km/h stretch, at 68 km/h
    let spec = Overrides::default().run_spec(&s).unwrap();
    let err = run(&s, spec)
        .err()
        .expect("the start must be refused")
        .to_string();
    assert!(
        err.contains("train 1 starts at km 41.00 at 68.0 km/h"),
        "{err}"
    );
    assert!(
        err.contains("initial_speed_kmh") && err.contains("leader_start_m"),
        "{err}"
    );
}
