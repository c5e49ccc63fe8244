//! Durable campaigns: `montecarlo --out` writes each finished run's record at once; a campaign
//! killed with SIGKILL loses none of them, and `--resume` runs only the missing ones and writes
//! the files of a campaign never interrupted, byte for byte.

use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{heavyhaul, paper, stderr, tempdir, BIN};

/// The test campaign's flags, with `out` given as `flag` (`--out` or `--resume`).
fn args(flag: &str, out: &Path, runs: &str) -> Vec<String> {
    let paper = paper();
    [
        "montecarlo",
        paper.to_str().unwrap(),
        "--runs",
        runs,
        "--steps",
        "1000",
        "--jobs",
        "1",
        "--no-timing",
        flag,
        out.to_str().unwrap(),
    ]
    .map(str::to_string)
    .to_vec()
}

/// The journal's run records: (file name, inode), sorted by name.
fn records(out: &Path) -> Vec<(String, u64)> {
    let Ok(entries) = std::fs::read_dir(out.join("journal")) else {
        return Vec::new();
    };
    let mut v: Vec<(String, u64)> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("run-"))
        .filter(|e| e.file_name().to_string_lossy().ends_with(".json"))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                e.metadata().unwrap().ino(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_campaign_killed_mid_way_resumes_to_the_files_of_one_never_interrupted() {
    let dir = tempdir();
    let (whole, cut) = (dir.path().join("whole"), dir.path().join("cut"));
    let o = heavyhaul(args("--out", &whole, "6"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(records(&whole).len(), 6);

    let mut child = Command::new(BIN)
        .args(args("--out", &cut, "6"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while records(&cut).len() < 2 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no records written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let kept = records(&cut);
    assert!(kept.len() >= 2 && kept.len() < 6, "{kept:?}");
    assert!(!cut.join("runs.csv").exists());

    let o = heavyhaul(args("--resume", &cut, "6"));
    assert!(o.status.success(), "{}", stderr(&o));
    // The records written before the kill were read, not run and written again.
    let after = records(&cut);
    for k in &kept {
        assert!(after.contains(k), "{k:?} was rewritten: {after:?}");
    }
    assert_eq!(after.len(), 6);
    for file in ["runs.csv", "montecarlo.json"] {
        let (a, b) = (whole.join(file), cut.join(file));
        assert_eq!(
            std::fs::read(a).unwrap(),
            std::fs::read(b).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn resume_refuses_another_campaign_and_a_folder_without_one() {
    let dir = tempdir();
    let out = dir.path().join("mc");
    let o = heavyhaul(args("--out", &out, "2"));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = heavyhaul(args("--resume", &out, "3"));
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("campaign.json") && err.contains("settings differ"),
        "{err}"
    );
    let o = heavyhaul(args("--resume", &dir.path().join("none"), "2"));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--resume needs the --out folder"),
        "{}",
        stderr(&o)
    );
}
