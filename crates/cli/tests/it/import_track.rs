//! `heavyhaul import-track` through the real binary: it writes a track CSV that a scenario's
//! `track_file` runs on, reports what it did, and refuses bad input with exit code 2.

use crate::common::{fixture, paper_text, tempdir};

/// (exit code, stdout, stderr) of `heavyhaul` with `args`.
fn heavyhaul(args: &[&str]) -> (i32, String, String) {
    let out = crate::common::heavyhaul(args);
    let text = |b: &[u8]| String::from_utf8_lossy(b).to_string();
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

/// A 45 km elevation profile every 50 m: a 4 m wave of 8 km period on a 1 ‰ rise, so its grades
/// lie within 1 ± π ‰ (2π·4/8000 = 3.14 ‰).
fn long_elevation_csv() -> String {
    let mut s = String::from("position_m,elevation_m\n");
    for k in 0..=900 {
        let x = k as f64 * 50.0;
        let z = 300.0 + 0.001 * x + 4.0 * (2.0 * std::f64::consts::PI * x / 8000.0).sin();
        s.push_str(&format!("{x},{z:.4}\n"));
    }
    s
}

#[test]
fn imported_line_runs_in_a_scenario() {
    let dir = tempdir();
    let source = dir.path().join("line.csv");
    std::fs::write(&source, long_elevation_csv()).unwrap();
    let track = dir.path().join("imported.csv");
    let (code, out, err) = heavyhaul(&[
        "import-track",
        "--from",
        "elevation",
        source.to_str().unwrap(),
        "--out",
        track.to_str().unwrap(),
        "--smooth-m",
        "250",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("length       45.000 km"), "{out}");
    assert!(out.contains("smoothing    grades over 250 m"), "{out}");
    let profile = heavyhaul::track::load_track_csv(&track).unwrap();
    let extreme = profile
        .gradient_steps()
        .iter()
        .map(|s| (s.1 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        extreme <= std::f64::consts::PI + 1e-3 && extreme > 3.0,
        "{extreme}"
    );

    let paper = paper_text();
    let scenario = dir.path().join("imported.toml");
    let text = paper.replace("\"../data/tracks/default.csv\"", "\"imported.csv\"");
    assert_ne!(text, paper);
    std::fs::write(&scenario, text).unwrap();
    let run_dir = dir.path().join("run");
    let (code, _, err) = heavyhaul(&[
        "run",
        scenario.to_str().unwrap(),
        "--controller",
        "pid",
        "--steps",
        "100",
        "--out",
        run_dir.to_str().unwrap(),
        "--no-timing",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(run_dir.join("metrics.json").exists());
}

#[test]
fn each_format_reports_what_it_found() {
    let dir = tempdir();
    let cases: [(&str, &str, &[&str], &[&str]); 3] = [
        (
            "elevation",
            "elevation.csv",
            &[],
            &[
                "length       1.000 km in 7 sections",
                "gradient     -5.00 to 20.00 ‰",
                "curves       1 (smallest radius 800 m)",
                "(the default; change with --smooth-m)",
            ],
        ),
        (
            "ttobench",
            "ttobench_v1_2.json",
            &[],
            &[
                "length       6.000 km",
                "speed limit  60.0 to 80.0 km/h in 3 section(s)",
                "ignored (no counterpart in our model): altitude, tunnels",
            ],
        ),
        (
            "railml",
            "railml.xml",
            &["--from-km", "1.2", "--to-km", "4"],
            &[
                "length       2.800 km",
                "0 m here is 1.200 km there",
                "dir=\"down\" skipped",
            ],
        ),
    ];
    for (format, file, extra, needles) in cases {
        let out_csv = dir.path().join(format!("{format}.csv"));
        let src = fixture(file);
        let mut args = vec![
            "import-track",
            "--from",
            format,
            src.to_str().unwrap(),
            "--out",
            out_csv.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = heavyhaul(&args);
        assert_eq!(code, 0, "{format}: {err}");
        for n in needles {
            assert!(out.contains(n), "{format}: report lacks {n:?}:\n{out}");
        }
        assert!(
            heavyhaul::track::load_track_csv(&out_csv).is_ok(),
            "{format}"
        );
    }
}

#[test]
fn bad_input_exits_2_and_names_the_place() {
    let dir = tempdir();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "position_m,elevation_m\n0,100\n100,abc\n").unwrap();
    let out_csv = dir.path().join("out.csv");
    let (b, o) = (bad.to_str().unwrap(), out_csv.to_str().unwrap());
    let railml = fixture("railml.xml");
    let cases: [(Vec<&str>, &[&str]); 4] = [
        (
            vec!["import-track", "--from", "elevation", b, "--out", o],
            &["bad.csv: line 3: value `abc`", "elevation_m"],
        ),
        (
            vec![
                "import-track",
                "--from",
                "railml",
                railml.to_str().unwrap(),
                "--out",
                o,
                "--smooth-m",
                "100",
            ],
            &["--smooth-m", "elevation profiles only"],
        ),
        (
            vec![
                "import-track",
                "--from",
                "railml",
                railml.to_str().unwrap(),
                "--out",
                o,
                "--to-km",
                "9",
            ],
            &["--to-km", "0.000 to 5.000 km"],
        ),
        (
            vec![
                "import-track",
                "--from",
                "ttobench",
                "nope.json",
                "--out",
                o,
            ],
            &["nope.json", "cannot read"],
        ),
    ];
    for (args, needles) in cases {
        let (code, _, err) = heavyhaul(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: message lacks {n:?}:\n{err}");
        }
        assert!(!out_csv.exists(), "{args:?} left a file");
    }
}
