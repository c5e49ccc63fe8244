//! `heavyhaul adhesion-study` through the real binary: its files, and its CSV row for row the
//! library's study (the same three runs), the table in the markdown, the figure written.

use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::adhesion_study::run_study;

use crate::common::{heavyhaul, repo, stderr, tempdir};

#[test]
fn the_study_writes_the_librarys_rows_a_table_and_a_figure() {
    let dir = tempdir();
    let out = dir.path().join("study");
    let scenario = repo("scenarios/changing-adhesion.toml");
    let o = heavyhaul([
        "adhesion-study",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["csv", "md", "json", "png", "svg"] {
        assert!(out.join(format!("adhesion_study.{f}")).is_file(), "{f}");
    }
    let s = heavyhaul::scenario::load(&scenario).unwrap();
    let study = run_study(&s, ControllerKind::TubeMpc, 1.0).unwrap();
    let mut rd = csv::Reader::from_path(out.join("adhesion_study.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let records: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 3);
    for (rec, row) in records.iter().zip(&study.rows) {
        assert_eq!(&rec[col("way")], row.way.name());
        let num = |name: &str| rec[col(name)].parse::<f64>().unwrap();
        assert_eq!(num("mean_spacing_error_m"), row.mean_spacing_error_m);
        assert_eq!(
            num("speed_tube_violations") as usize,
            row.speed_tube_violations
        );
        assert_eq!(num("safety_violations") as usize, row.safety_violations);
        assert_eq!(num("leader_distance_m"), row.leader_distance_m);
    }
    let md = std::fs::read_to_string(out.join("adhesion_study.md")).unwrap();
    for way in [
        "fixed_run_condition",
        "fixed_worst_case",
        "adaptive_preview",
    ] {
        assert!(md.contains(&format!("| {way} |")), "{md}");
    }
}
