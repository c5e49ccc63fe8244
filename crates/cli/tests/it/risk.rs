//! `heavyhaul risk` through the real binary: risk.json, two shards merged into one estimate
//! that lies between them, and flags refused by name.

use std::path::Path;

use crate::common::{heavyhaul, paper, stderr, tempdir};

fn risk(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args: Vec<String> = vec![
        "risk".into(),
        paper().to_str().unwrap().to_string(),
        "--event".into(),
        "safety".into(),
        "--rho".into(),
        "22".into(),
        "--steps".into(),
        "40".into(),
        "--per-level".into(),
        "50".into(),
        "--runs".into(),
        "500".into(),
        "--jobs".into(),
        "2".into(),
        "--out".into(),
        out.to_str().unwrap().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    heavyhaul(&args)
}

fn read(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("risk.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn two_shards_are_independent_estimates_and_merge_into_their_mean() {
    let dir = tempdir();
    let (a, b, all) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("all"),
    );
    for (out, k) in [(&a, "1/2"), (&b, "2/2")] {
        let o = risk(out, &["--shard", k]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (ra, rb) = (read(&a), read(&b));
    let p = |r: &serde_json::Value| r["probability_per_run"].as_f64().unwrap();
    assert_ne!(p(&ra), p(&rb), "each shard has a seed of its own");
    for r in [&ra, &rb] {
        assert!(r["reached"].as_bool().unwrap());
        let (low, mid, high) = (
            r["ci95_low"].as_f64().unwrap(),
            r["probability_per_train_km"].as_f64().unwrap(),
            r["ci95_high"].as_f64().unwrap(),
        );
        assert!(0.0 < low && low <= mid && mid <= high, "{r}");
        assert!(r["runs"].as_u64().unwrap() <= 500);
    }
    let o = heavyhaul([
        "merge-risk",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        all.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = read(&all);
    assert!((p(&m) - 0.5 * (p(&ra) + p(&rb))).abs() < 1e-15);
    assert_eq!(
        m["runs"].as_u64().unwrap(),
        ra["runs"].as_u64().unwrap() + rb["runs"].as_u64().unwrap()
    );
    // One shard alone is not the campaign.
    let o = heavyhaul([
        "merge-risk",
        a.to_str().unwrap(),
        "--out",
        all.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing shards: 2/2"), "{}", stderr(&o));
}

#[test]
fn bad_flags_are_refused_by_name() {
    let dir = tempdir();
    let o = risk(dir.path(), &["--per-level", "55"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--per-level"), "{}", stderr(&o));
    let o = risk(dir.path(), &["--runs", "50"]);
    assert!(stderr(&o).contains("--runs"), "{}", stderr(&o));
    let o = heavyhaul([
        "risk",
        paper().to_str().unwrap(),
        "--event",
        "derailment",
        "--out",
        "x",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("one of safety, speed, coupler"),
        "{}",
        stderr(&o)
    );
}
