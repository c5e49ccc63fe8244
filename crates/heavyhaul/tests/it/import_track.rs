//! Real lines in: the importers on hand-made fixtures (`tests/fixtures/tracks/`) with known
//! grades, curves and limits; bad files name the place; the written CSV loads back unchanged.

use heavyhaul::track::import::{
    import_bytes, import_track, ImportOptions, ImportedTrack, TrackFormat,
};
use heavyhaul::track::parse_track_csv;
use heavyhaul::track::{Segment, TrackProfile};
use std::path::Path;

use crate::common::fixture;

fn import(format: TrackFormat, name: &str, options: ImportOptions) -> ImportedTrack {
    import_track(format, &fixture(name), &options).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn smooth(m: f64) -> ImportOptions {
    ImportOptions {
        smooth_m: Some(m),
        ..Default::default()
    }
}

/// (start, gradient, radius, limit) of every segment.
fn table(p: &TrackProfile) -> Vec<(f64, f64, Option<f64>, f64)> {
    let r = |x: f64| (x * 1e6).round() / 1e6;
    p.segments()
        .iter()
        .map(|s: &Segment| {
            (
                s.start_m,
                s.gradient_permille,
                s.curve_radius_m,
                r(s.speed_limit_kmh),
            )
        })
        .collect()
}

fn grades(p: &TrackProfile) -> Vec<(f64, f64)> {
    p.gradient_steps()
}

#[test]
fn elevation_grades_are_rise_over_run_per_step() {
    // 100 m steps: the point-to-point grades, equal neighbours merged.
    let t = import(TrackFormat::Elevation, "elevation.csv", smooth(100.0));
    let g: Vec<f64> = grades(&t.profile).iter().map(|s| s.1).collect();
    assert_eq!(g, vec![10.0, 0.0, -5.0, -10.0, 0.0, 30.0, 10.0, 0.0]);
    let starts: Vec<f64> = grades(&t.profile).iter().map(|s| s.0).collect();
    assert_eq!(
        starts,
        vec![0.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0]
    );
    assert_eq!(t.profile.curve_radius_m_at(350.0).unwrap(), Some(800.0));
    // Default 200 m: 10, −2.5, −5, 20, 0 ‰, split where the curve and the 70 km/h begin and end.
    let t = import(
        TrackFormat::Elevation,
        "elevation.csv",
        ImportOptions::default(),
    );
    assert_eq!(
        table(&t.profile),
        vec![
            (0.0, 10.0, None, 80.0),
            (200.0, -2.5, None, 80.0),
            (300.0, -2.5, Some(800.0), 80.0),
            (400.0, -5.0, Some(800.0), 80.0),
            (500.0, -5.0, None, 80.0),
            (600.0, 20.0, None, 70.0),
            (800.0, 0.0, None, 80.0),
        ]
    );
    assert_eq!(t.profile.end_m(), 1000.0);
    assert_eq!(t.report.smoothing_m, Some(200.0));
    assert_eq!(
        (
            t.report.gradient_min_permille,
            t.report.gradient_max_permille
        ),
        (-5.0, 20.0)
    );
    assert_eq!(
        (t.report.curve_count, t.report.min_curve_radius_m),
        (1, Some(800.0))
    );
    assert_eq!(t.report.speed_limit_sections, 3);
}

#[test]
fn elevation_remainder_shorter_than_half_a_step_joins_the_last() {
    // 300 m over 1000 m: steps 0–300, 300–600 and 600–1000 (the 100 m remainder joins).
    let t = import(TrackFormat::Elevation, "elevation.csv", smooth(300.0));
    let g = grades(&t.profile);
    assert!((g[0].1 - 2.0 / 0.3).abs() < 1e-4, "{g:?}");
    assert_eq!(g.iter().find(|s| s.0 == 600.0).unwrap().1, 10.0); // 4 m over 400 m
    let last = g
        .iter()
        .rev()
        .find(|s| s.0 >= 300.0 && s.0 < 600.0)
        .unwrap();
    assert_eq!(last.1, -5.0); // 100.5 − 102 over 300 m
                              // 150 m: a 100 m remainder is two thirds of a step, so it stays a step of its own.
    let b = heavyhaul::track::import::elevation::step_boundaries(0.0, 1000.0, 150.0);
    assert_eq!(
        b,
        vec![0.0, 150.0, 300.0, 450.0, 600.0, 750.0, 900.0, 1000.0]
    );
}

#[test]
fn ttobench_v1_2_gives_limits_gradients_and_mean_clothoid_curvature() {
    let t = import(
        TrackFormat::Ttobench,
        "ttobench_v1_2.json",
        ImportOptions::default(),
    );
    assert_eq!(
        table(&t.profile),
        vec![
            (0.0, 2.5, None, 80.0),
            (1000.0, -4.0, None, 80.0),
            (1200.0, -4.0, Some(2000.0), 80.0), // clothoid ∞ → 1000 m: mean curvature 1/2000
            (1300.0, -4.0, Some(1000.0), 80.0),
            (1500.0, -4.0, Some(1000.0), 60.0),
            (1800.0, -4.0, Some(2000.0), 60.0), // left-hand −1000 m → ∞
            (1900.0, -4.0, None, 60.0),
            (2000.0, -4.0, None, 80.0),
            (3000.0, 0.0, None, 80.0),
        ]
    );
    assert_eq!(t.profile.end_m(), 6000.0); // the last stop
    let r = &t.report;
    assert_eq!(
        (r.curve_count, r.min_curve_radius_m, r.speed_limit_sections),
        (1, Some(1000.0), 3)
    );
    let notes = r.notes.join("\n");
    assert!(notes.contains("2 transition curve(s)"), "{notes}");
    assert!(
        notes.contains("ignored") && notes.contains("tunnels"),
        "{notes}"
    );
}

#[test]
fn ttobench_v1_6_converts_km_and_mps() {
    let t = import(
        TrackFormat::Ttobench,
        "ttobench_v1_6.json",
        ImportOptions::default(),
    );
    assert_eq!(
        table(&t.profile),
        vec![
            (0.0, 5.0, None, 72.0),
            (1500.0, 5.0, None, 90.0),
            (2250.0, -1.5, None, 90.0)
        ]
    );
    assert_eq!(t.profile.end_m(), 3000.0);
    assert!(t.report.notes.iter().any(|n| n.contains("straight track")));
}

#[test]
fn railml_reads_changes_in_the_tracks_direction() {
    let t = import(TrackFormat::Railml, "railml.xml", ImportOptions::default());
    assert_eq!(
        table(&t.profile),
        vec![
            (0.0, 3.5, None, 80.0),
            (500.0, 3.5, Some(800.0), 80.0),
            (900.0, 3.5, None, 80.0),
            (1000.0, 3.5, None, 50.0),
            (1400.0, 3.5, None, 80.0), // vMax="end" restores the limit before the restriction
            (2000.0, -6.0, None, 80.0),
            (3000.0, -6.0, None, 70.0),
            (3500.0, -6.0, Some(1200.0), 70.0),
            (3900.0, -6.0, None, 70.0),
            (4200.3, 1.25, None, 70.0), // pos 4200.25 rounded to the CSV's 0.1 m
        ]
    );
    let r = &t.report;
    assert_eq!((r.curve_count, r.min_curve_radius_m), (2, Some(800.0)));
    assert_eq!((r.speed_limit_min_kmh, r.speed_limit_max_kmh), (50.0, 80.0));
    let notes = r.notes.join("\n");
    assert!(notes.contains("dir=\"down\" skipped"), "{notes}");
    assert!(notes.contains("train-type-specific"), "{notes}");
    assert!(
        notes.contains("curve: straight assumed before 500.0 m"),
        "{notes}"
    );
}

#[test]
fn window_is_cut_and_rebased() {
    let o = ImportOptions {
        from_km: Some(1.2),
        to_km: Some(4.0),
        smooth_m: None,
    };
    let t = import(TrackFormat::Railml, "railml.xml", o);
    assert_eq!(t.profile.start_m(), 0.0);
    assert_eq!(t.profile.end_m(), 2800.0);
    assert!((t.profile.speed_limit_mps_at(0.0).unwrap() - 50.0 / 3.6).abs() < 1e-12);
    assert_eq!(t.profile.gradient_permille_at(800.0).unwrap(), -6.0); // 2.0 km there
    assert_eq!(t.report.window_m, Some((1200.0, 4000.0)));
    assert!(t
        .report
        .notes
        .iter()
        .any(|n| n.contains("0 m here is 1.200 km")));
}

#[test]
fn written_csv_loads_back_as_the_same_profile() {
    let cases = [
        (TrackFormat::Elevation, "elevation.csv", smooth(150.0)),
        (
            TrackFormat::Ttobench,
            "ttobench_v1_2.json",
            ImportOptions::default(),
        ),
        (
            TrackFormat::Ttobench,
            "ttobench_v1_6.json",
            ImportOptions::default(),
        ),
        (
            TrackFormat::Railml,
            "railml.xml",
            ImportOptions {
                from_km: Some(0.35),
                ..Default::default()
            },
        ),
    ];
    for (format, name, options) in cases {
        let t = import(format, name, options);
        let csv = t.to_csv().unwrap();
        let back = parse_track_csv(&csv, Path::new("back.csv")).unwrap();
        assert_eq!(back, t.profile, "{name}");
    }
}

#[test]
fn steep_grades_warn_and_absurd_ones_are_refused() {
    let steep = "position_m,elevation_m\n0,100\n200,109\n400,109\n";
    let t = import_bytes(
        TrackFormat::Elevation,
        steep.as_bytes(),
        Path::new("s.csv"),
        &smooth(200.0),
    )
    .unwrap();
    assert_eq!(t.report.gradient_max_permille, 45.0);
    assert!(
        t.report.warnings[0].contains("45.00 ‰"),
        "{:?}",
        t.report.warnings
    );
    // Positions in km under a metre header: 1 m over 0.1 "m" is 10000 ‰.
    let km = "position_m,elevation_m\n0,100\n0.1,101\n0.2,102\n0.3,101\n";
    let e = import_bytes(
        TrackFormat::Elevation,
        km.as_bytes(),
        Path::new("k.csv"),
        &smooth(1.0),
    );
    let msg = e.unwrap_err().to_string();
    assert!(
        msg.contains("k.csv: line 2") && msg.contains("±60 ‰") && msg.contains("position_km"),
        "{msg}"
    );
}

/// (format, file text, what the message must contain): every bad file names its place.
type BadCase = (TrackFormat, String, &'static [&'static str]);

fn bad_elevation_files() -> Vec<BadCase> {
    let cases: [(&str, &'static [&'static str]); 7] = [
        (
            "position_m,elevaton_m\n0,1\n",
            &["line 1", "did you mean `elevation_m`"],
        ),
        ("position_m,position_km,elevation_m\n0,0,1\n", &["not both"]),
        (
            "position_m,elevation_m\n0,100\n100,abc\n",
            &["line 3", "value `abc`", "`elevation_m`"],
        ),
        (
            "position_m,elevation_m\n0,100\n100,101\n50,102\n",
            &["line 4", "value `50`", "increase strictly: line 3"],
        ),
        (
            "position_m,elevation_m\n0,100000\n100,101\n",
            &["line 2", "in another unit than metres"],
        ),
        (
            "position_m,elevation_m,curve_radius_m\n0,100,20\n100,101,0\n",
            &["line 2", "curve_radius_m"],
        ),
        ("position_m,elevation_m\n0,100\n", &["at least 2 points"]),
    ];
    cases
        .into_iter()
        .map(|(t, n)| (TrackFormat::Elevation, t.to_string(), n))
        .collect()
}

const TTO_HEAD: &str = r#""metadata": {"id": "x", "library version": "TTOBench v1.2"}, "stops": {"unit": "m", "values": [0.0, 1000.0]}"#;

fn bad_ttobench_files() -> Vec<BadCase> {
    let tto = |body: &str, needles: &'static [&'static str]| {
        (
            TrackFormat::Ttobench,
            format!("{{{TTO_HEAD}, {body}}}"),
            needles,
        )
    };
    let limits = r#""speed limits": {"units": {"position": "m", "velocity": "km/h"}, "values": [[0.0, 80]]}"#;
    vec![
        tto(
            &format!(
                r#"{limits}, "gradients": {{"units": {{"position": "m", "slope": "percent"}}, "values": [[0.0, 0.4]]}}"#
            ),
            &[
                "key `gradients.units.slope`",
                "value `percent`",
                "allowed: permil",
            ],
        ),
        tto(
            r#""speed limits": [[0.0, 80]]"#,
            &["key `speed limits`", "v1.1+"],
        ),
        tto(
            &format!(
                r#"{limits}, "gradients": {{"units": {{"position": "m", "slope": "permil"}}, "values": [[10.0, 1.0]]}}"#
            ),
            &["key `gradients.values[0]`", "first position must be 0"],
        ),
        tto(
            r#""speed limits": {"units": {"position": "m", "velocity": "km/h"}, "values": [[0.0, 80], [500.0, 70], [400.0, 60]]}"#,
            &[
                "key `speed limits.values[2]`",
                "value `400`",
                "increase strictly",
            ],
        ),
        tto(
            &format!(
                r#"{limits}, "curvatures": {{"units": {{"position": "m", "radius at start": "m", "radius at end": "m"}}, "values": [[0.0, 50.0, 50.0]]}}"#
            ),
            &[
                "key `curvatures.values[0][1]`",
                "value `50.0`",
                "at least 100",
            ],
        ),
        tto(
            r#""speed limits": {"units": {"position": "m"}, "values": [[0.0, 80]]}"#,
            &["key `speed limits.units.velocity`", "missing"],
        ),
        tto(
            r#""gradients": {"units": {"position": "m", "slope": "permil"}, "values": [[0.0, 1.0]]}"#,
            &["key `speed limits`", "requires speed limits"],
        ),
        (
            TrackFormat::Ttobench,
            "{\n  \"stops\": ,\n}".into(),
            &["line 2", "malformed JSON"],
        ),
        (
            TrackFormat::Ttobench,
            format!("{{{limits}}}"),
            &["key `length`", "v1.6"],
        ),
    ]
}

fn bad_railml_files() -> Vec<BadCase> {
    let xml = |elements: &str| {
        let t = format!(
            "<railml>\n<infrastructure><tracks><track id=\"t\">\n<trackTopology><trackBegin pos=\"0\"/><trackEnd pos=\"1000\"/></trackTopology>\n<trackElements>\n{elements}\n</trackElements></track></tracks></infrastructure></railml>"
        );
        (TrackFormat::Railml, t)
    };
    let r = |elements: &str, needles: &'static [&'static str]| {
        let (f, t) = xml(elements);
        (f, t, needles)
    };
    vec![
        r("<gradientChanges>\n<gradientChange id=\"g1\" pos=\"0\" slope=\"1\"/>\n<gradientChange id=\"g2\" pos=\"10\" slope=\"abc\"/>\n</gradientChanges>",
            &["line 7", "value `abc`", "<gradientChange id=\"g2\"> attribute `slope`", "‰"]),
        r("<speedChanges><speedChange id=\"s1\" pos=\"0\"/></speedChanges>", &["line 5", "<speedChange id=\"s1\"> attribute `vMax` is missing", "km/h"]),
        r("<speedChanges><speedChange id=\"s1\" pos=\"2000\" vMax=\"80\"/></speedChanges>", &["attribute `pos`", "value `2000`", "must lie on the track"]),
        r("<gradientChanges><gradientChange id=\"g1\" pos=\"0\" slope=\"70\"/></gradientChanges>", &["attribute `slope`", "value `70`", "per mille"]),
        r("<radiusChanges><radiusChange id=\"r1\" pos=\"0\" radius=\"30\"/></radiusChanges>", &["attribute `radius`", "at least 100"]),
        (TrackFormat::Railml, "<railml>\n<track>\n</railml>".into(), &["line 3", "malformed XML"]),
        (TrackFormat::Railml, "<railml><track id=\"t\"><gradientChange pos=\"0\" slope=\"1\"/></track></railml>".into(), &["trackEnd"]),
    ]
}

#[test]
fn bad_files_name_the_place() {
    let all = [
        bad_elevation_files(),
        bad_ttobench_files(),
        bad_railml_files(),
    ]
    .concat();
    for (format, text, needles) in all {
        let r = import_bytes(
            format,
            text.as_bytes(),
            Path::new("bad.file"),
            &ImportOptions::default(),
        );
        let msg = match r {
            Ok(_) => panic!("{format:?} accepted {text:?}"),
            Err(e) => e.to_string(),
        };
        assert!(msg.contains("bad.file"), "{msg}");
        for n in needles {
            assert!(
                msg.contains(n),
                "{format:?} {text:?}: message {msg:?} lacks {n:?}"
            );
        }
    }
}

#[test]
fn smoothing_is_for_elevation_profiles_only() {
    let msg = import_track(TrackFormat::Railml, &fixture("railml.xml"), &smooth(100.0))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("--smooth-m") && msg.contains("elevation profiles only"),
        "{msg}"
    );
    let msg = import_track(
        TrackFormat::Elevation,
        &fixture("elevation.csv"),
        &smooth(0.0),
    )
    .unwrap_err()
    .to_string();
    assert!(
        msg.contains("--smooth-m") && msg.contains("[1, 10000] m"),
        "{msg}"
    );
}
