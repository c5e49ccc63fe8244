//! `montecarlo --shard K/N` + `merge` give the files of the unsharded campaign, and `merge`
//! refuses shards that do not make up one campaign.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{heavyhaul, paper, stderr, tempdir};

const RUNS: &str = "10";
const STEPS: &str = "240";

/// `montecarlo` of the test campaign (wet rail, ρ = 1.3) into `out`, with `extra` flags.
fn campaign(out: &Path, extra: &[&str]) {
    campaign_of(&paper(), out, extra);
}

fn campaign_of(scenario: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "montecarlo",
        scenario.to_str().unwrap(),
        "--runs",
        RUNS,
        "--steps",
        STEPS,
        "--condition",
        "wet",
        "--rho",
        "1.3",
        "--no-timing",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = heavyhaul(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn merge(dirs: &[&Path], out: &Path) -> Output {
    let mut args = vec!["merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    heavyhaul(&args)
}

fn read(path: PathBuf) -> String {
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn four_merged_shards_equal_the_unsharded_campaign() {
    let dir = tempdir();
    let whole = dir.path().join("whole");
    campaign(&whole, &[]);
    assert!(!whole.join("shard.toml").exists());
    let shards: Vec<PathBuf> = (1..=4).map(|k| dir.path().join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        campaign(d, &["--shard", &format!("{}/4", k + 1)]);
    }
    // Each shard writes what an unsharded run writes, for its own runs: 10 = 2 + 3 + 2 + 3.
    let sizes: Vec<usize> = shards
        .iter()
        .map(|d| read(d.join("runs.csv")).lines().count() - 1)
        .collect();
    assert_eq!(sizes, [2, 3, 2, 3]);

    let merged = dir.path().join("merged");
    let refs: Vec<&Path> = shards.iter().rev().map(PathBuf::as_path).collect();
    let o = merge(&refs, &merged);
    assert!(o.status.success(), "{}", stderr(&o));

    let rows = read(whole.join("runs.csv"));
    let merged_rows = read(merged.join("runs.csv"));
    assert_eq!(rows.lines().count(), 11);
    for (a, b) in rows.lines().zip(merged_rows.lines()) {
        assert_eq!(a, b);
    }
    assert_eq!(rows, merged_rows);
    let json = read(whole.join("montecarlo.json"));
    assert_eq!(json, read(merged.join("montecarlo.json")));
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["runs"], 10);
    assert!(value.get("shard").is_none());
    // The shards' rows, in shard order, are the whole campaign's.
    let concatenated: Vec<String> = shards
        .iter()
        .flat_map(|d| {
            read(d.join("runs.csv"))
                .lines()
                .skip(1)
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(concatenated, rows.lines().skip(1).collect::<Vec<_>>());
}

#[test]
fn merge_refuses_shards_of_other_settings_overlaps_and_gaps() {
    let dir = tempdir();
    let d = |name: &str| dir.path().join(name);
    campaign(&d("a1"), &["--shard", "1/3"]);
    campaign(&d("a2"), &["--shard", "2/3"]);
    campaign(&d("b2"), &["--shard", "2/3", "--seed", "9"]);
    let track = paper().parent().unwrap().join("../data/tracks/default.csv");
    let lighter = read(paper())
        .replace("wagon_count = 54", "wagon_count = 50")
        .replace("../data/tracks/default.csv", track.to_str().unwrap());
    std::fs::write(d("lighter.toml"), lighter).unwrap();
    campaign_of(&d("lighter.toml"), &d("c3"), &["--shard", "3/3"]);
    let out = d("out");

    let refused = |o: Output| {
        assert_eq!(o.status.code(), Some(2));
        assert!(!out.join("runs.csv").exists());
        stderr(&o)
    };
    let e = refused(merge(&[&d("a1"), &d("b2")], &out));
    assert!(
        e.contains("settings.base_seed") && e.contains("\"9\""),
        "{e}"
    );
    assert!(e.contains("missing shards: 3/3"), "{e}");

    let e = refused(merge(&[&d("a1"), &d("a2"), &d("b2")], &out));
    assert!(e.contains("shard 2/3 is given twice"), "{e}");

    let e = refused(merge(&[&d("a1"), &d("a2"), &d("c3")], &out));
    assert!(
        e.contains("scenario_fingerprint") && e.contains("lighter.toml"),
        "{e}"
    );
    assert!(!e.contains("missing"), "{e}");

    let e = refused(merge(&[&d("a2"), &d("a1")], &out));
    assert!(e.contains("missing shards: 3/3"), "{e}");

    let e = refused(merge(&[&d("a1"), &d("nowhere")], &out));
    assert!(
        e.contains("nowhere/shard.toml") && e.contains("--shard K/N"),
        "{e}"
    );
}

#[test]
fn bad_shards_are_refused_before_running() {
    let scenario = paper();
    let p = scenario.to_str().unwrap();
    for (shard, runs, word) in [
        ("0/4", "8", "1-based"),
        ("5/4", "8", "1-based"),
        ("two/4", "8", "1-based"),
        ("3/3", "2", "at most 2 shards"),
    ] {
        let o = heavyhaul([
            "montecarlo",
            p,
            "--runs",
            runs,
            "--shard",
            shard,
            "--out",
            "/nonexistent/x",
        ]);
        assert_eq!(o.status.code(), Some(2), "{shard}");
        let e = stderr(&o);
        assert!(e.contains(word) && e.contains(shard), "{shard}: {e}");
    }
    let o = heavyhaul(["montecarlo", p, "--runs", "4", "--shard", "1/2"]);
    assert!(stderr(&o).contains("needs --out"));
}
