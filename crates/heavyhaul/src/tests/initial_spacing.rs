//! `heavyhaul check`'s test of the initial spacing agrees with where the closed loop places the trains:
//! a follower that starts Δs_i(0) behind its place has a gap larger by Δs_i(0), so a positive
//! error is never refused and a negative one is refused exactly when the gap it leaves is below
//! the safety spacing.

use heavyhaul::control::ControllerKind;
use heavyhaul::sim::{run, Overrides};
use heavyhaul::{Scenario, ScenarioConfig};

fn two_trains(spacing_error_m: f64) -> Result<Scenario, heavyhaul::Error> {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut c = ScenarioConfig::default().with_track_file("../data/tracks/default.csv");
    c.platoon.trains = 2;
    // A standstill spacing that puts the safety spacing within the errors a file may give.
    c.platoon.standstill_spacing_m = c.platoon.safety_margin_m + 100.0;
    c.platoon.initial_speed_error_mps = 0.0;
    c.platoon.initial_spacing_error_m = spacing_error_m;
    Ok(Scenario::from_config(
        c,
        repo.join("scenarios/initial.toml"),
    )?)
}

/// The gap train 2 has at the first step of a run, m.
fn first_gap_m(s: &Scenario) -> Result<f64, heavyhaul::Error> {
    let spec = Overrides {
        controller: Some(ControllerKind::Pid),
        steps: Some(1),
        ..Overrides::default()
    }
    .run_spec(s)?;
    let r = run(s, spec)?;
    Ok(r.rows
        .iter()
        .find(|row| row.train == 2)
        .map_or(f64::NAN, |row| row.gap_m))
}

#[test]
fn the_initial_spacing_check_refuses_exactly_the_gaps_below_the_safety_spacing() {
    let base = two_trains(0.0).unwrap();
    let (pl, tol) = (&base.platoon, 1e-6);
    let nominal_gap = pl.time_headway_s * pl.initial_speed_mps + pl.standstill_spacing_m;
    assert!((first_gap_m(&base).unwrap() - nominal_gap).abs() < tol);
    // A train started 40 m further back has a gap 40 m longer and is accepted.
    let behind = two_trains(40.0).unwrap();
    assert!((first_gap_m(&behind).unwrap() - (nominal_gap + 40.0)).abs() < tol);
    // With equal speeds the safety spacing is the margin: a start 1 m inside it is refused,
    // 1 m outside it runs.
    let margin = pl.safety_margin_m;
    let check = |s: &Scenario| heavyhaul::check::check_scenario(s, &s.source);
    let inside = two_trains(margin - nominal_gap - 1.0).unwrap();
    assert!((first_gap_m(&inside).unwrap() - (margin - 1.0)).abs() < tol);
    let err = check(&inside).unwrap_err().to_string();
    assert!(err.contains("below the safety spacing"), "{err}");
    let outside = two_trains(margin - nominal_gap + 1.0).unwrap();
    assert!((first_gap_m(&outside).unwrap() - (margin + 1.0)).abs() < tol);
    check(&outside).unwrap();
    check(&behind).unwrap();
}
