//! `heavyhaul feasibility` and the line check of `heavyhaul check`, through the real binary: the
//! files, their columns and units, the summary against the CSV, bad input, and a 60 ‰ climb
//! that `check` warns about without refusing the file.

use std::process::Output;

use crate::common::{heavyhaul, paper, paper_text, repo, tempdir};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn the_map_of_harsh_under_snow_is_written_and_consistent() {
    let dir = tempdir();
    let out = dir.path().join("map");
    // harsh.toml with the electric brake only: the map then shows what that brake cannot do.
    let text_of_harsh = std::fs::read_to_string(repo("scenarios/harsh.toml")).unwrap();
    let track = repo("data/tracks/harsh.csv");
    let electric_only = text_of_harsh
        .replace("../data/tracks/harsh.csv", track.to_str().unwrap())
        .replacen("enabled = true", "enabled = false", 1);
    assert_ne!(electric_only, text_of_harsh);
    let harsh = dir.path().join("harsh-electric.toml");
    std::fs::write(&harsh, electric_only).unwrap();
    let o = heavyhaul([
        "feasibility",
        harsh.to_str().unwrap(),
        "--condition",
        "snow",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "feasibility.csv",
        "feasibility.png",
        "feasibility.svg",
        "feasibility.json",
    ] {
        assert!(out.join(f).metadata().unwrap().len() > 100, "{f}");
    }
    let mut r = csv::Reader::from_path(out.join("feasibility.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "position_m");
    for h in &header {
        let unit = ["_m", "_mps2"].iter().any(|u| h.ends_with(u));
        assert!(unit || h.ends_with("feasible"), "column {h} has no unit");
    }
    assert_eq!(header.len(), 1 + 4 * 5 + 6);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (pos, feasible, tube_feasible, lo, hi) = (
        col("position_m"),
        col("feasible"),
        col("tube_feasible"),
        col("common_min_accel_mps2"),
        col("common_max_accel_mps2"),
    );
    // The runs of infeasible rows are the summary's stretches, and "feasible" is lo <= hi.
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        rows += 1;
        let x: f64 = rec[pos].parse().unwrap();
        let ok: bool = rec[feasible].parse().unwrap();
        let (l, h): (f64, f64) = (rec[lo].parse().unwrap(), rec[hi].parse().unwrap());
        assert_eq!(ok, l <= h);
        // The tightened sets are narrower: never feasible where the nominal ones are not.
        let tube_ok: bool = rec[tube_feasible].parse().unwrap();
        assert!(ok || !tube_ok, "at {x} m");
        match (ok, open) {
            (false, None) => open = Some((x, x)),
            (false, Some((a, _))) => open = Some((a, x)),
            (true, Some(run)) => {
                runs.push(run);
                open = None;
            }
            _ => {}
        }
    }
    runs.extend(open);
    assert_eq!(rows, 697, "leader from km 5.2 to 40.0 every 50 m");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("feasibility.json")).unwrap()).unwrap();
    assert_eq!(json["condition"], "snow");
    let nominal = json["nominal"].as_array().unwrap();
    assert!(
        nominal.len() > 10,
        "harsh is infeasible under snow on parts of every period"
    );
    assert_eq!(nominal.len(), runs.len());
    for (s, (a, b)) in nominal.iter().zip(&runs) {
        assert!((s["start_km"].as_f64().unwrap() - a / 1000.0).abs() < 1e-12);
        assert!((s["end_km"].as_f64().unwrap() - b / 1000.0).abs() < 1e-12);
    }
    // The printed summary names the same stretches in km.
    let printed = String::from_utf8_lossy(&o.stdout);
    let first = &runs[0];
    let km = format!("km {:.1}–{:.1}", first.0 / 1000.0, first.1 / 1000.0);
    assert!(printed.contains(&km), "{printed}");
    assert!(!json["tube_tightened"].as_array().unwrap().is_empty());
}

#[test]
fn the_default_condition_is_the_scenarios() {
    let dir = tempdir();
    let paper = paper();
    let o = heavyhaul([
        "feasibility",
        paper.to_str().unwrap(),
        "--step-m",
        "200",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("feasibility.json")).unwrap())
            .unwrap();
    assert_eq!(json["condition"], "dry");
    assert_eq!(json["step_m"], 200.0);
}

#[test]
fn bad_input_is_refused_with_a_clear_message() {
    let dir = tempdir();
    let d = dir.path().to_str().unwrap();
    let paper = paper();
    let p = paper.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["feasibility", "no/such.toml", "--out", d], "no/such.toml"),
        (&["feasibility", p, "--step-m", "0", "--out", d], "--step-m"),
        (
            &["feasibility", p, "--step-m", "nan", "--out", d],
            "--step-m",
        ),
        (&["feasibility", p, "--condition", "ice", "--out", d], "ice"),
    ];
    for (args, needle) in cases {
        let o = heavyhaul(args);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {t}");
        assert!(t.contains(needle), "{args:?}: {t}");
        assert!(!t.contains("panicked"), "{t}");
    }
}

#[test]
fn check_warns_about_a_60_permille_climb_and_stays_ok() {
    let dir = tempdir();
    let mut csv = String::from("position_m,gradient_permille\n");
    for (x, g) in [
        (0, 0.0),
        (10_000, 60.0),
        (11_000, 0.0),
        (20_000, -10.0),
        (25_000, 0.0),
    ] {
        csv.push_str(&format!("{x},{g}\n"));
    }
    csv.push_str("40000,0\n");
    let track = dir.path().join("steep.csv");
    std::fs::write(&track, csv).unwrap();
    let paper_toml = paper_text();
    let text_toml = paper_toml.replace(
        "track_file = \"../data/tracks/default.csv\"",
        &format!("track_file = {:?}", track.to_str().unwrap()),
    );
    assert_ne!(text_toml, paper_toml);
    let scenario = dir.path().join("steep.toml");
    std::fs::write(&scenario, text_toml).unwrap();
    let o = heavyhaul(["check", scenario.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains(": ok"), "{t}");
    assert!(
        t.contains("warning: dry: cannot climb at 51.5 km/h (full traction at mu0): km 10.1–11.6"),
        "{t}"
    );
    assert!(
        t.contains("warning: snow: cannot hold the line limit on the descent with the electric brake alone: km 20.4–25.3"),
        "{t}"
    );
    // The paper's own line gives no warning on dry rail.
    let o = heavyhaul(["check", paper().to_str().unwrap()]);
    assert!(
        o.status.success() && !text(&o).contains("warning: dry"),
        "{}",
        text(&o)
    );
}
