//! A climb beyond the consist's means (docs/method.md §12, item 8): the trains stop, and the run says so
//! as an event, with every command inside its input set and every number finite.

use heavyhaul::control::ControllerKind;
use heavyhaul::sim::events::{Event, EventDetail, Stall};
use heavyhaul::sim::{run, EventKind, Overrides, RunResult};
use heavyhaul::track::{Segment, TrackProfile};
use heavyhaul::{Scenario, ScenarioConfig};

/// A straight 80 km/h line to 40 km of the given (start, gradient ‰) segments.
fn line(grades: &[(f64, f64)]) -> TrackProfile {
    let segments: Vec<Segment> = grades
        .iter()
        .map(|&(start_m, gradient_permille)| Segment {
            start_m,
            gradient_permille,
            curve_radius_m: None,
            speed_limit_kmh: 80.0,
        })
        .collect();
    TrackProfile::new(&segments, 40_000.0).unwrap()
}

/// Flat to 3.5 km, then 60 ‰ (no SS4B-hauled 5584 t train climbs that).
fn steep_line() -> TrackProfile {
    line(&[(0.0, 0.0), (3_500.0, 60.0)])
}

/// The leader's `stall_start` event of a run and the stall's data, if it stalled.
fn leader_stall(r: &RunResult) -> Option<(&Event, Stall)> {
    let e = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::StallStart && e.train == 1)?;
    match e.detail {
        EventDetail::Stall(at) => Some((e, at)),
        _ => panic!("a stall without its data: {:?}", e.detail),
    }
}

#[test]
fn a_train_that_stops_on_a_climb_is_an_event_and_its_commands_stay_in_their_sets() {
    let mut c = ScenarioConfig::default();
    c.platoon.trains = 2;
    c.scenario.duration_s = 300.0;
    let scenario = Scenario::new(c, steep_line(), "steep.toml").unwrap();
    for controller in ControllerKind::ALL {
        let spec = Overrides {
            controller: Some(controller),
            ..Overrides::default()
        }
        .run_spec(&scenario)
        .unwrap();
        let r = run(&scenario, spec).unwrap();
        let (stall, at) = leader_stall(&r)
            .unwrap_or_else(|| panic!("{controller}: the leader's stall is not logged"));
        assert_eq!(at.gradient_permille, 60.0, "{}", stall.detail);
        // Its traction cannot hold it: it stalled, it was not braked to a stop.
        assert!(!at.braked_to_stop(), "{}", stall.detail);
        assert!(
            stall.detail.to_string().contains("60.0 ‰"),
            "{}",
            stall.detail
        );
        // The head stops within the climb: the train (686 m) runs onto it with its momentum.
        let km = at.position_m / 1000.0;
        assert!((3.5..4.6).contains(&km), "stopped at km {km}");
        assert!(r.counters.stalled_steps > 0);
        for row in &r.rows {
            assert!(!row.actuator_violation, "{controller}: {row:?}");
            assert!(row.u_commanded_mps2.abs() <= 0.1 + 1e-12);
            assert!(row.u_commanded_mps2.is_finite() && row.position_m.is_finite());
        }
    }
}

/// Level to km 10, then a long +3 ‰ climb that a 5584 t train with one SS4B cannot hold on
/// snowy rail (its traction is adhesion-bound there) but can on dry rail.
fn snow_climb() -> Scenario {
    let track = line(&[(0.0, 0.0), (10_000.0, 3.0)]);
    let mut c = ScenarioConfig::default();
    c.platoon.trains = 2;
    c.platoon.leader_start_m = Some(6_000.0);
    c.scenario.duration_s = 1400.0;
    Scenario::new(c, track, "snow-climb.toml").unwrap()
}

/// The trip check predicts the stop: `check` warns with the km under snow only, the trip is
/// feasible on dry rail, and the run under snow stops its leader on the predicted climb, no
/// earlier than predicted (the prediction counts on the worst actual adhesion).
#[test]
fn a_climb_that_cannot_be_cleared_in_snow_is_predicted_by_the_trip_check() {
    use heavyhaul::adhesion::RailCondition;
    let scenario = snow_climb();
    let report = heavyhaul::check::check_scenario(&scenario, "snow-climb.toml".as_ref()).unwrap();
    let by = |c: RailCondition| report.trip.iter().find(|t| t.condition == c).unwrap();
    assert!(by(RailCondition::Dry).trip_feasible, "{}", report.text);
    let snow = by(RailCondition::Snow);
    assert!(!snow.trip_feasible, "{}", report.text);
    let stop = &snow.stops[0];
    assert!(
        stop.climb.start_m >= 9_900.0 && stop.climb.start_m <= 10_700.0,
        "{stop:?}"
    );
    assert!(
        stop.stop_m > stop.climb.start_m && stop.stop_m < 40_000.0,
        "{stop:?}"
    );
    assert!(
        report.text.contains("snow: not trip-feasible"),
        "{}",
        report.text
    );
    assert!(
        report
            .text
            .contains(&format!("stops at km {:.1}", stop.stop_m / 1000.0)),
        "{}",
        report.text
    );

    let spec = Overrides {
        controller: Some(ControllerKind::TubeMpc),
        condition: Some(RailCondition::Snow),
        ..Overrides::default()
    }
    .run_spec(&scenario)
    .unwrap();
    let r = run(&scenario, spec).unwrap();
    let (_, at) =
        leader_stall(&r).unwrap_or_else(|| panic!("the leader does not stop; predicted {stop:?}"));
    eprintln!(
        "snow: predicted stop at {:.0} m, the run's leader stopped at {:.0} m",
        stop.stop_m, at.position_m
    );
    assert!(
        at.position_m >= stop.stop_m - 100.0 && at.position_m <= stop.climb.end_m,
        "stopped at {} m, predicted {stop:?}",
        at.position_m
    );
}
