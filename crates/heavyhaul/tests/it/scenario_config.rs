//! The scenario as data: files and configurations built in code round-trip through TOML to equal
//! scenarios, defaults are the paper's, and the checks cover every key of the file.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::brake::EarlyApplication;
use heavyhaul::scenario::{self, DisturbanceModel, Scenario, ScenarioConfig};
use heavyhaul::solver::Backend;
use heavyhaul::track::write_track_csv;
use heavyhaul::track::{Segment, TrackProfile};
use proptest::prelude::*;

use crate::common::{repo, shipped};

/// Writes `s` back and reads it again from the same place.
fn round_trip(s: &Scenario) -> Scenario {
    let text = s.to_toml();
    Scenario::from_toml_str(&text, &s.source)
        .unwrap_or_else(|e| panic!("written scenario does not read back:\n{e}\n{text}"))
}

/// A configuration placed like paper.toml, in code.
fn in_code() -> ScenarioConfig {
    let mut c = ScenarioConfig::default();
    c.scenario.track_file = "../data/tracks/default.csv".into();
    c
}

#[test]
fn shipped_scenarios_write_back_to_equal_scenarios() {
    for name in ["paper.toml", "harsh.toml", "heavy-haul-line.toml"] {
        let s = scenario::load(&shipped(name)).unwrap();
        let again = round_trip(&s);
        assert_eq!(s, again, "{name}");
        assert_eq!(s.to_toml(), again.to_toml(), "{name}");
    }
}

#[test]
fn the_default_configuration_is_the_papers() {
    let paper = scenario::load(&shipped("paper.toml")).unwrap();
    let mut c = in_code();
    c.scenario.name = "paper".into();
    c.scenario.description = paper.description.clone();
    c.scenario.seed = 20260601;
    let s = Scenario::from_config(c, shipped("paper.toml")).unwrap();
    assert_eq!(s, paper);
}

#[test]
fn runtime_defaults_are_the_section_defaults() {
    let c = ScenarioConfig::default();
    assert_eq!(heavyhaul::train::Davis::default(), c.resistance.davis());
    assert_eq!(heavyhaul::train::Consist::default(), c.consist.consist());
    let t = heavyhaul::adhesion::Characteristic::ss4b_traction();
    assert_eq!(t, c.traction.characteristic());
    let b = heavyhaul::adhesion::Characteristic::ss4b_braking();
    assert_eq!(b, c.braking.characteristic());
}

#[test]
fn a_scenario_built_in_code_writes_back_equal() {
    let mut c = in_code();
    c.platoon.trains = 3;
    c.platoon.initial_speed_kmh = 61.3;
    c.control.solver = Backend::Clarabel;
    c.control.horizon_s = 15.0;
    c.adhesion.wet.a = 2.2;
    c.disturbance.kind = DisturbanceModel::Adhesion;
    c.faults.blackout_start_s = vec![100.0, 300.5];
    c.faults.blackout_duration_s = vec![2.0, 4.25];
    c.faults.adhesion_drop_start_s = Some(50.0);
    c.scenario.condition = RailCondition::Snow;
    c.air_brake.enabled = true;
    c.air_brake.min_reduction_kpa = 60.0;
    c.air_brake.shoe_friction_speed_kmh = 140.0;
    c.air_brake.early_application = EarlyApplication::Refuse;
    let s = Scenario::from_config(c.clone(), shipped("paper.toml")).unwrap();
    assert_eq!(s.to_config(), c);
    assert_eq!(round_trip(&s), s);
    // Serde sees the file form too.
    assert_eq!(toml::to_string(&s).unwrap(), s.to_toml());
}

#[test]
fn changes_made_in_si_are_written_back() {
    let mut s = scenario::load(&shipped("paper.toml")).unwrap();
    s.platoon.trains = 6;
    s.platoon.leader_start_m += 4000.0;
    s.faults.solver_failure_rate = 0.1;
    s.faults.message_loss_rate = 0.2;
    s.faults.blackouts_s = vec![(300.0, 2.0)];
    s.control.solver = Backend::Clarabel;
    s.seed = 7;
    s.condition = RailCondition::Wet;
    s.disturbance.kind = scenario::DisturbanceKind::None;
    s.air_brake.enabled = true;
    s.air_brake.full_service_reduction_pa = 150.0e3;
    s.air_brake.friction.speed_mps = 40.0;
    assert_eq!(round_trip(&s), s);
    let c = s.to_config();
    assert_eq!(c.air_brake.full_service_reduction_kpa, 150.0);
    assert!((c.air_brake.shoe_friction_speed_kmh - 144.0).abs() < 1e-12);
    assert_eq!(c.platoon.trains, 6);
    assert_eq!(c.platoon.leader_start_m, Some(s.platoon.leader_start_m));
}

#[test]
fn a_track_in_memory_is_used_and_reads_back_from_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let segments: Vec<Segment> = (0..60)
        .map(|i| Segment {
            start_m: 1000.0 * i as f64,
            gradient_permille: [0.5, -1.25, 2.0][i % 3],
            curve_radius_m: (i % 4 == 0).then_some(1200.0),
            speed_limit_kmh: 80.0,
        })
        .collect();
    let track = TrackProfile::new(&segments, 60_000.0).unwrap();
    let mut c = ScenarioConfig::default();
    c.platoon.trains = 2;
    let source = dir.path().join("mine.toml");
    let s = Scenario::new(c.clone(), track.clone(), &source).unwrap();
    assert_eq!(s.track, track);
    // Writing back needs the track where `track_file` says.
    c.scenario.track_file = "mine.csv".into();
    let s = Scenario::new(c, track, &source).unwrap();
    let mut csv = Vec::new();
    write_track_csv(&s.track, &mut csv).unwrap();
    std::fs::write(dir.path().join("mine.csv"), csv).unwrap();
    std::fs::write(&source, s.to_toml()).unwrap();
    assert_eq!(scenario::load(&source).unwrap(), s);
}

#[test]
fn checks_in_code_report_every_problem_at_once() {
    let mut c = in_code();
    c.platoon.trains = 0;
    c.disturbance.rho = -1.0;
    c.control.q = [0.0, 0.0];
    c.control.p = [0.0, 0.0];
    c.consist.adhesive_mass_t = Some(500.0);
    let err = Scenario::from_config(c, shipped("paper.toml"))
        .unwrap_err()
        .to_string();
    for needle in [
        "platoon.trains",
        "[1, 1024]",
        "disturbance.rho",
        "control.q",
        "consist.adhesive_mass_t",
        "paper.toml",
    ] {
        assert!(err.contains(needle), "lacks {needle:?}:\n{err}");
    }
    assert_eq!(err.lines().count(), 4, "{err}");
}

#[test]
fn validate_needs_no_file() {
    let c = ScenarioConfig::default();
    let track = scenario::load(&shipped("paper.toml")).unwrap().track;
    c.validate(&track, "code").unwrap();
    let mut bad = c.clone();
    bad.scenario.duration_s = 1.0e5;
    let err = bad.validate(&track, "code").unwrap_err().to_string();
    assert!(err.contains("too long for the track"), "{err}");
}

#[test]
fn the_config_alone_refuses_unknown_keys() {
    let err = toml::from_str::<ScenarioConfig>("[consist]\nwagon_mas_t = 1.0\n").unwrap_err();
    assert!(err.to_string().contains("wagon_mas_t"), "{err}");
    let partial: ScenarioConfig = toml::from_str("[adhesion.wet]\na = 2.5\n").unwrap();
    assert_eq!(partial.adhesion.wet.a, 2.5);
    assert_eq!(partial.adhesion.wet.b, RailCondition::Wet.default_curve().b);
    assert_eq!(partial.adhesion.dry, RailCondition::Dry.default_curve());
}

/// The file form with every optional key set, as a table.
fn full_table() -> toml::Table {
    let mut c = in_code();
    c.consist.adhesive_mass_t = Some(100.0);
    c.platoon.train_length_m = Some(700.0);
    c.platoon.leader_start_m = Some(6000.0);
    c.disturbance.replay_file = Some("w.csv".into());
    c.faults.adhesion_drop_start_s = Some(1.0);
    toml::Table::try_from(&c).unwrap()
}

/// Every leaf key of a table as its path.
fn leaves(t: &toml::Table, path: &[String], out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        let mut p = path.to_vec();
        p.push(k.clone());
        match v {
            toml::Value::Table(sub) => leaves(sub, &p, out),
            _ => out.push(p),
        }
    }
}

fn set(t: &mut toml::Table, path: &[String], value: toml::Value) {
    let (last, parents) = path.split_last().unwrap();
    let mut t = t;
    for k in parents {
        t = t.get_mut(k).unwrap().as_table_mut().unwrap();
    }
    t.insert(last.clone(), value);
}

/// The checks know every key serde knows: a value of the wrong type anywhere is reported
/// with its key (not silently replaced by the default).
#[test]
fn a_wrong_type_is_reported_for_every_key() {
    let full = full_table();
    let mut keys = Vec::new();
    leaves(&full, &[], &mut keys);
    assert!(keys.len() > 70, "{}", keys.len());
    let sections: Vec<Vec<String>> = full.keys().map(|k| vec![k.clone()]).collect();
    let wrong = toml::Value::Table(toml::toml! { wrong = 1 });
    let a_date: toml::Value = "1979-05-27"
        .parse::<toml::value::Datetime>()
        .unwrap()
        .into();
    for path in keys.iter().chain(&sections) {
        let value = if path.len() == 1 {
            a_date.clone()
        } else {
            wrong.clone()
        };
        let mut t = full.clone();
        set(&mut t, path, value);
        let text = toml::to_string(&t).unwrap();
        let key = path.join(".");
        let err = scenario::parse(&text, &shipped("paper.toml"))
            .expect_err(&format!("{key}: a wrong type was accepted"))
            .to_string();
        assert!(err.contains(&format!("`{key}`")), "{key}: {err}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn random_configurations_round_trip(
        trains in 1usize..8,
        seed in 0u64..1_000_000_000,
        v0 in 40.0f64..75.0,
        wagons in 20usize..60,
        wagon_t in 60.0f64..120.0,
        rho in 0.0f64..2.0,
        q0 in 0.01f64..10.0,
        r in 1.0f64..100.0,
        headway in 0.0f64..3.0,
        correlation in 1.0f64..100.0,
        cond in prop::sample::select(RailCondition::ALL.to_vec()),
        kind in prop::sample::select(vec![DisturbanceModel::None, DisturbanceModel::Uniform, DisturbanceModel::Adhesion]),
        solver in prop::sample::select(vec![Backend::Fast, Backend::Clarabel]),
        band in any::<bool>(),
    ) {
        let mut c = in_code();
        c.scenario.seed = seed;
        c.scenario.duration_s = 600.0;
        c.scenario.condition = cond;
        c.platoon.trains = trains;
        c.platoon.initial_speed_kmh = v0;
        c.platoon.time_headway_s = headway;
        c.consist.wagon_count = wagons;
        c.consist.wagon_mass_t = wagon_t;
        c.disturbance.rho = rho;
        c.disturbance.kind = kind;
        c.disturbance.adhesion_correlation_s = correlation;
        c.control.q[0] = q0;
        c.control.r = r;
        c.control.solver = solver;
        if band {
            c.adhesion.eta_speed_range = scenario::EtaRange::Band;
        }
        let s = Scenario::from_config(c.clone(), shipped("paper.toml")).unwrap();
        prop_assert_eq!(&s.to_config(), &c);
        let again = round_trip(&s);
        prop_assert_eq!(&again, &s);
        prop_assert_eq!(again.to_config(), c);
    }
}

#[test]
fn serde_reads_a_scenario_with_its_track() {
    let track = repo().join("data/tracks/default.csv");
    let c = ScenarioConfig::default().with_track_file(track.display().to_string());
    let s: Scenario = toml::from_str(&c.to_toml()).unwrap();
    assert_eq!(s, Scenario::from_config(c, "scenario.toml").unwrap());
    let bad = ScenarioConfig::default().with_trains(0).to_toml();
    let err = toml::from_str::<Scenario>(&bad).unwrap_err().to_string();
    assert!(err.contains("platoon.trains"), "{err}");
}

/// The shipped files spell `[air_brake]` out with the defaults: off for the paper's study, on
/// for the real-line scenarios; a file without the section has no air brake.
#[test]
fn the_air_brake_section_is_optional_and_off_in_the_paper_file() {
    for (name, on) in [
        ("paper.toml", false),
        ("harsh.toml", true),
        ("heavy-haul-line.toml", true),
    ] {
        let text = std::fs::read_to_string(shipped(name)).unwrap();
        assert!(text.contains("[air_brake]"), "{name}");
        let s = scenario::load(&shipped(name)).unwrap();
        let expected = heavyhaul::brake::AirBrakeSettings {
            enabled: on,
            ..heavyhaul::brake::AirBrakeSettings::default()
        };
        assert_eq!(s.air_brake, expected, "{name}");
    }
    let text = std::fs::read_to_string(shipped("paper.toml")).unwrap();
    let start = text.find("[air_brake]").unwrap();
    let end = start + text[start..].find("\n[").unwrap();
    let without = format!("{}{}", &text[..start], &text[end + 1..]);
    assert!(!without.contains("air_brake"));
    let s = scenario::parse(&without, &shipped("paper.toml")).unwrap();
    assert_eq!(s, scenario::load(&shipped("paper.toml")).unwrap());
}

#[test]
fn air_brake_checks_name_the_key_the_value_and_the_rule() {
    let base = "[scenario]\ntrack_file = \"../data/tracks/default.csv\"\nduration_s = 100.0\n[air_brake]\n";
    let cases = [
        (
            "min_reduction_kpa = 180.0",
            "air_brake.min_reduction_kpa",
            "must not exceed full_service_reduction_kpa (170 kPa)",
        ),
        (
            "full_service_reduction_kpa = 600.0",
            "air_brake.full_service_reduction_kpa",
            "below brake_pipe_pressure_kpa (600 kPa)",
        ),
        (
            "cylinder_kpa_per_reduction_kpa = 4.0",
            "air_brake.cylinder_kpa_per_reduction_kpa",
            "above the brake-pipe pressure",
        ),
        (
            "propagation_speed_mps = 0.0",
            "air_brake.propagation_speed_mps",
            "[10, 1000] m/s",
        ),
        (
            "release_time_constant_s = -1.0",
            "air_brake.release_time_constant_s",
            "[0.01, 600] s",
        ),
        (
            "pressure_spread_fraction = 1.5",
            "air_brake.pressure_spread_fraction",
            "[0, 0.9]",
        ),
        (
            "early_application = \"refus\"",
            "air_brake.early_application",
            "did you mean `refuse`",
        ),
        ("enabled = 1", "air_brake.enabled", "must be true or false"),
        (
            "shoe_force_kn = 1.0",
            "air_brake.shoe_force_kn",
            "shoe_force_full_service_kn",
        ),
    ];
    for (line, key, needle) in cases {
        let text = format!("{base}{line}\n");
        let err = scenario::parse(&text, &shipped("paper.toml"))
            .expect_err(line)
            .to_string();
        assert!(err.contains(&format!("`{key}`")), "{line}: {err}");
        assert!(err.contains(needle), "{line}: {err}");
        assert_eq!(err.lines().count(), 1, "{line}: {err}");
    }
}
