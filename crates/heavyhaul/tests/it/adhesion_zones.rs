//! Rail-condition zones: the zone a locomotive is in at its boundaries and time
//! limits, the plant's μ′ from it in a run, the file's errors for bad zones, the round trip and
//! `check`'s list.

use heavyhaul::adhesion::{mu0_at, zone_at, AdhesionZone, RailCondition};
use heavyhaul::scenario::{self, Scenario};
use heavyhaul::sim::{run, Overrides};

use crate::common::{paper_text, shipped};

/// paper.toml with `extra` appended (and the disturbance off with `quiet`).
fn scenario_on(extra: &str, quiet: bool) -> Result<Scenario, String> {
    let mut base = paper_text();
    if quiet {
        base = base.replace("kind = \"uniform\"", "kind = \"none\"");
    }
    let text = format!("{base}\n{extra}");
    let path = shipped("zones-test.toml");
    scenario::parse(&text, &path).map_err(|e| e.to_string())
}

fn scenario_with(extra: &str) -> Result<Scenario, String> {
    scenario_on(extra, false)
}

fn snow_zone(from_m: f64, to_m: f64, from_s: Option<f64>, to_s: Option<f64>) -> AdhesionZone {
    AdhesionZone {
        from_m,
        to_m,
        from_s,
        to_s,
        condition: Some(RailCondition::Snow),
        curve: RailCondition::Snow.default_curve(),
    }
}

#[test]
fn a_locomotive_inside_a_zone_gets_its_mu_at_the_boundaries_and_time_limits() {
    let z = snow_zone(1000.0, 2000.0, Some(100.0), Some(200.0));
    let snow = RailCondition::Snow.default_curve().peak().1;
    let dry = 0.29;
    let zones = [z];
    // Space: [from_m, to_m).
    assert_eq!(mu0_at(&zones, 1000.0, 150.0, dry), snow);
    assert_eq!(mu0_at(&zones, 1999.999, 150.0, dry), snow);
    assert_eq!(mu0_at(&zones, 2000.0, 150.0, dry), dry);
    assert_eq!(mu0_at(&zones, 999.999, 150.0, dry), dry);
    // Time: [from_s, to_s).
    assert_eq!(mu0_at(&zones, 1500.0, 100.0, dry), snow);
    assert_eq!(mu0_at(&zones, 1500.0, 199.99, dry), snow);
    assert_eq!(mu0_at(&zones, 1500.0, 200.0, dry), dry);
    assert_eq!(mu0_at(&zones, 1500.0, 99.99, dry), dry);
    // Without a window the zone holds all run; overlapping zones give the poorest.
    let wet = AdhesionZone {
        condition: Some(RailCondition::Wet),
        curve: RailCondition::Wet.default_curve(),
        ..snow_zone(0.0, 1500.0, None, None)
    };
    let both = [wet, z];
    let wet_mu0 = RailCondition::Wet.default_curve().peak().1;
    assert_eq!(mu0_at(&both, 1200.0, 0.0, dry), wet_mu0);
    assert_eq!(mu0_at(&both, 1200.0, 150.0, dry), snow);
    assert_eq!(
        zone_at(&both, 1600.0, 150.0).map(|z| z.label()),
        Some("snow")
    );
}

#[test]
fn each_train_gets_the_mu_of_the_zone_its_locomotive_is_in() {
    // No wander (μ′ = μ0 of the rail): every row's μ′ must be its zone's μ0 at its head.
    let s = scenario_on(
        "[[adhesion.zones]]\nfrom_m = 3000.0\nto_m = 4000.0\ncondition = \"snow\"\n\
         [[adhesion.zones]]\nfrom_m = 0.0\nto_m = 40000.0\nfrom_s = 20.0\nto_s = 30.0\n\
         a = 2.0\nb = 5.0\nc = 0.3\nd = 0.3\n",
        true,
    )
    .unwrap();
    let spec = Overrides {
        steps: Some(80),
        ..Overrides::default()
    }
    .run_spec(&s)
    .unwrap();
    let r = run(&s, spec).unwrap();
    let dry = s.adhesion.mu0(RailCondition::Dry);
    let (mut in_snow, mut in_window) = (0, 0);
    for row in &r.rows {
        let expected = mu0_at(&s.adhesion.zones, row.position_m, row.time_s, dry);
        assert_eq!(
            row.mu_actual, expected,
            "train {} at {} s",
            row.train, row.time_s
        );
        in_snow += usize::from((3000.0..4000.0).contains(&row.position_m));
        in_window += usize::from((20.0..30.0).contains(&row.time_s));
    }
    assert!(in_snow > 0 && in_window > 0, "the run must meet both zones");
}

#[test]
fn bad_zones_are_named_with_key_value_and_rule() {
    let e =
        scenario_with("[[adhesion.zones]]\nfrom_m = 5000.0\nto_m = 4000.0\ncondition = \"wet\"\n")
            .unwrap_err();
    assert!(e.contains("zones-test.toml"), "{e}");
    assert!(e.contains("adhesion.zones[1].to_m"), "{e}");
    assert!(
        e.contains("4000") && e.contains("greater than from_m"),
        "{e}"
    );

    let e = scenario_with("[[adhesion.zones]]\nfrom_m = 0.0\nto_m = 4000.0\nfrom_s = 50.0\nto_s = 10.0\ncondition = \"wet\"\n")
        .unwrap_err();
    assert!(
        e.contains("adhesion.zones[1].to_s") && e.contains("later than from_s"),
        "{e}"
    );

    let e = scenario_with("[[adhesion.zones]]\nfrom_m = 0.0\nto_m = 4000.0\n").unwrap_err();
    assert!(
        e.contains("adhesion.zones[1].condition") && e.contains("a, b, c, d"),
        "{e}"
    );

    let e = scenario_with("[[adhesion.zones]]\nfrom_m = 0.0\nto_m = 1.0\ncondition = \"wet\"\n[[adhesion.zones]]\nform_m = 0.0\nto_m = 4000.0\ncondition = \"snow\"\n")
        .unwrap_err();
    assert!(
        e.contains("adhesion.zones[2]") && e.contains("form_m"),
        "{e}"
    );
    assert!(e.contains("allowed keys: from_m"), "{e}");

    let e = scenario_with("[[adhesion.zones]]\nfrom_m = 0.0\nto_m = 4000.0\ncondition = \"ice\"\n")
        .unwrap_err();
    assert!(e.contains("adhesion.zones[1]") && e.contains("ice"), "{e}");
}

#[test]
fn the_shipped_zone_scenario_round_trips_and_check_lists_its_zones() {
    let path = shipped("changing-adhesion.toml");
    let s = scenario::load(&path).unwrap();
    assert_eq!(s.adhesion.zones.len(), 2);
    let again = Scenario::from_toml_str(&s.to_toml(), &s.source).unwrap();
    assert_eq!(s, again);
    let report = heavyhaul::check(&path).unwrap();
    assert_eq!(report.zones.len(), 2);
    assert!(
        report.text.contains("zone 1: km 6.500-9.000, all run, wet"),
        "{}",
        report.text
    );
    assert!(
        report
            .text
            .contains("zone 2: km 16.500-19.500, all run, snow"),
        "{}",
        report.text
    );
    // The line check's snow warning that falls inside the snow zone is named with it.
    let inside = "inside it, on snow: km 17.4–18.4 cannot climb";
    assert!(report.text.contains(inside), "{}", report.text);
}
