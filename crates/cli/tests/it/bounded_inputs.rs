//! Inputs that would need memory out of proportion to the run, through the real binary under a
//! 4 GB address-space limit: each is a clear error naming the file and line or the flag and its
//! bound, or (where the run can use only part of it) a run that takes what it can use; never
//! an abort or a panic.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use crate::common::{paper_text, repo, tempdir, BIN};

/// The address-space limit, KiB (`ulimit -v`): 4 GiB.
const LIMIT_KIB: u64 = 4 << 20;

/// `heavyhaul args` under the limit.
fn limited(args: &[&str]) -> Command {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("ulimit -v {LIMIT_KIB}; exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args);
    c
}

fn run_limited(args: &[&str]) -> Output {
    limited(args).output().expect("the binary runs")
}

/// Fails unless `o` exited non-zero with a message holding every needle, without a panic or an
/// allocation failure.
fn assert_clear_error(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "exit 0:\n{err}");
    assert!(
        o.status.code().is_some(),
        "killed by a signal (an abort?):\n{err}"
    );
    assert!(!err.contains("panicked"), "panicked:\n{err}");
    assert!(
        !err.contains("memory allocation"),
        "allocation failed:\n{err}"
    );
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}:\n{err}");
    }
}

/// The paper's scenario in `dir` on the track `track_csv`, with `extra` appended.
fn scenario_in(dir: &Path, track_csv: &str, extra: &str) -> String {
    std::fs::write(dir.join("track.csv"), track_csv).unwrap();
    let text = paper_text().replace("../data/tracks/default.csv", "track.csv") + extra;
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn default_track() -> String {
    std::fs::read_to_string(repo("data/tracks/default.csv")).unwrap()
}

#[test]
fn a_track_position_typed_as_1e12_m_is_an_error_at_its_line() {
    let dir = tempdir();
    let track = "position_m,gradient_permille\n0,1\n500,2\n1000000000000,0\n";
    let s = scenario_in(dir.path(), track, "");
    let out = dir.path().join("out");
    for args in [
        vec!["check", &s],
        vec!["run", &s, "--out", out.to_str().unwrap()],
    ] {
        let o = run_limited(&args);
        assert_clear_error(&o, &["track.csv", "line 4", "10000 km"]);
    }
}

#[test]
fn an_elevation_file_reaching_1e12_m_is_an_error_at_its_line() {
    let dir = tempdir();
    let src = dir.path().join("elevation.csv");
    std::fs::write(
        &src,
        "position_m,elevation_m\n0,100\n1000,101\n1000000000000,102\n",
    )
    .unwrap();
    let out = dir.path().join("track.csv");
    let o = run_limited(&[
        "import-track",
        src.to_str().unwrap(),
        "--from",
        "elevation",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_clear_error(&o, &["elevation.csv", "line 4", "position_m", "10000 km"]);
    assert!(!out.exists());
}

#[test]
fn a_feasibility_step_too_fine_for_the_line_is_an_error_naming_the_bound() {
    let dir = tempdir();
    let out = dir.path().join("map");
    let o = run_limited(&[
        "feasibility",
        repo("scenarios/paper.toml").to_str().unwrap(),
        "--step-m",
        "0.000001",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The paper's 40 km line at most 200,000 samples: a step of at least 0.2 m.
    assert_clear_error(
        &o,
        &[
            "--step-m",
            "0.000001",
            "at least 0.2000 m",
            "200000 samples",
        ],
    );
}

/// A replay row may name any step: rows past the run are not kept (a file recorded over a
/// longer run replays its start), so a huge step costs nothing; a step past the integers is a
/// clear error at its line.
#[test]
fn replay_rows_past_the_run_cost_nothing_and_a_step_past_the_integers_is_an_error() {
    let dir = tempdir();
    let replay = dir.path().join("replay.csv");
    let text = paper_text()
        .replace("../data/tracks/default.csv", "track.csv")
        .replace(
            "kind = \"uniform\"",
            "kind = \"replay\"\nreplay_file = \"replay.csv\"",
        );
    std::fs::write(dir.path().join("track.csv"), default_track()).unwrap();
    let s = dir.path().join("case.toml");
    std::fs::write(&s, text).unwrap();
    let out = dir.path().join("out");
    let args = [
        "run",
        s.to_str().unwrap(),
        "--controller",
        "pid",
        "--steps",
        "20",
        "--out",
        out.to_str().unwrap(),
    ];
    std::fs::write(
        &replay,
        "step,train,w_mps2\n0,2,0.001\n1000000000000,2,0.002\n",
    )
    .unwrap();
    let o = run_limited(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(out.join("metrics.json").exists());
    std::fs::write(
        &replay,
        "step,train,w_mps2\n0,2,0.001\n99999999999999999999999,2,0.002\n",
    )
    .unwrap();
    let o = run_limited(&args);
    assert_clear_error(&o, &["replay.csv", "line 3", "need a step"]);
}

/// A campaign of 10^11 runs streams them: it starts and runs within the limit instead of
/// aborting on a per-run allocation (it is stopped after a few seconds).
#[test]
fn a_campaign_of_1e11_runs_starts_within_the_memory_limit() {
    let dir = tempdir();
    let mut child = limited(&[
        "montecarlo",
        repo("scenarios/paper.toml").to_str().unwrap(),
        "--runs",
        "100000000000",
        "--steps",
        "20",
        "--jobs",
        "1",
        "--out",
        dir.path().join("mc").to_str().unwrap(),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_secs(3));
    let status = child.try_wait().unwrap();
    let _ = child.kill();
    let o = child.wait_with_output().unwrap();
    assert!(
        status.is_none(),
        "exited early ({status:?}):\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `--jobs` asks for worker threads: a typo of 100000 is an error naming the bound, not minutes
/// spent starting threads.
#[test]
fn a_jobs_count_beyond_the_bound_is_an_error() {
    let paper = repo("scenarios/paper.toml");
    for cmd in ["montecarlo", "reproduce"] {
        let mut args = vec![cmd];
        if cmd == "montecarlo" {
            args.extend([paper.to_str().unwrap(), "--runs", "2"]);
        } else {
            args.extend(["--scenario", paper.to_str().unwrap()]);
        }
        args.extend(["--steps", "5", "--jobs", "100000"]);
        let o = run_limited(&args);
        assert_clear_error(&o, &["--jobs", "100000", "at most 1024"]);
    }
}
