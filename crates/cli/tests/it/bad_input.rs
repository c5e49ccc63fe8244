//! Table-driven bad-input tests through the real binary: every case must exit non-zero, name the
//! offending place (file and key or line) in its message, and never panic.

use std::path::PathBuf;

use crate::common::{heavyhaul, paper, paper_text, repo, stderr, tempdir};

/// A scratch folder holding a copy of the default track and a scenario variant.
struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        let dir = tempdir();
        std::fs::create_dir_all(dir.path().join("data/tracks")).unwrap();
        std::fs::create_dir_all(dir.path().join("scenarios")).unwrap();
        std::fs::copy(
            repo("data/tracks/default.csv"),
            dir.path().join("data/tracks/default.csv"),
        )
        .unwrap();
        Case { dir }
    }
    fn scenario(&self, text: &str) -> PathBuf {
        let p = self.dir.path().join("scenarios/case.toml");
        std::fs::write(&p, text).unwrap();
        p
    }
    fn track(&self, csv: &str) -> PathBuf {
        let p = self.dir.path().join("data/tracks/default.csv");
        std::fs::write(&p, csv).unwrap();
        p
    }
}

fn replace(old: &str, new: &str) -> String {
    let t = paper_text();
    assert!(t.contains(old), "paper.toml lacks {old:?}");
    t.replacen(old, new, 1)
}

fn run(args: &[&str]) -> (i32, String) {
    let out = heavyhaul(args);
    (out.status.code().unwrap_or(-1), stderr(&out))
}

/// (name, scenario text or None for paper.toml, optional track CSV, extra args, what the message must contain)
type Spec = (
    &'static str,
    Option<String>,
    Option<&'static str>,
    &'static [&'static str],
    &'static [&'static str],
);

fn cases() -> Vec<Spec> {
    vec![
        ("malformed toml", Some(replace("[consist]", "[consist")), None, &[], &["case.toml", "line", "malformed TOML"]),
        ("unknown key with suggestion", Some(replace("wagon_mass_t = 100.0", "wagon_mas_t = 100.0")), None, &[], &["consist.wagon_mas_t", "did you mean `wagon_mass_t`"]),
        ("unknown section", Some(replace("[control]", "[contro]")), None, &[], &["contro", "did you mean `control`"]),
        ("missing duration", Some(replace("duration_s = 1000.0", "")), None, &[], &["scenario.duration_s", "missing"]),
        ("missing track file key", Some(replace("track_file = \"../data/tracks/default.csv\"", "")), None, &[], &["scenario.track_file", "missing"]),
        ("negative mass", Some(replace("wagon_mass_t = 100.0", "wagon_mass_t = -100.0")), None, &[], &["consist.wagon_mass_t", "-100", "must lie in"]),
        ("zero sampling time", Some(replace("sampling_time_s = 0.5", "sampling_time_s = 0.0")), None, &[], &["control.sampling_time_s", "must lie in"]),
        ("zero horizon", Some(replace("horizon_s = 20.0", "horizon_s = 0.0")), None, &[], &["control.horizon_s", "1 to 400 steps"]),
        ("negative headway", Some(replace("time_headway_s = 1.0", "time_headway_s = -1.0")), None, &[], &["platoon.time_headway_s", "-1"]),
        ("adhesion without a positive peak", Some(replace("[adhesion.dry]                # Table 3: mu = c exp(-a vs) - d exp(-b vs)\na = 0.5\nb = 3.0", "[adhesion.dry]\na = 3.0\nb = 0.5")), None, &[], &["adhesion.dry", "no positive peak"]),
        ("k_tube breaks theorem 1", Some(replace("k_tube = 1.0", "k_tube = 5.0")), None, &[], &["k_tube", "Theorem 1"]),
        ("empty tightened input set", Some(replace("power_kw = 6400.0", "power_kw = 1500.0")), None, &[], &["tightened input set", "empty"]),
        ("initial spacing below safety spacing", Some(replace("standstill_spacing_m = 800.0", "standstill_spacing_m = 120.0").replacen("initial_speed_error_mps = -0.5", "initial_speed_error_mps = -5.0", 1)), None, &[], &["safety spacing", "train 2"]),
        ("wrong type", Some(replace("trains = 4", "trains = \"four\"")), None, &[], &["platoon.trains", "\"four\"", "whole number"]),
        ("zero trains", Some(replace("trains = 4", "trains = 0")), None, &[], &["platoon.trains", "[1, 1024]"]),
        ("negative seed", Some(replace("seed = 20260601", "seed = -1")), None, &[], &["scenario.seed", "-1"]),
        ("unknown condition", Some(replace("condition = \"dry\"", "condition = \"drry\"")), None, &[], &["scenario.condition", "did you mean `dry`"]),
        ("unknown solver", Some(replace("solver = \"fast\"", "solver = \"mosek\"")), None, &[], &["control.solver", "fast, clarabel"]),
        ("unknown discretisation", Some(replace("discretisation = \"zoh\"", "discretisation = \"rk4\"")), None, &[], &["control.discretisation", "euler"]),
        ("weights of wrong length", Some(replace("q = [0.5, 0.5]", "q = [0.5]")), None, &[], &["control.q", "exactly 2"]),
        ("weights with text", Some(replace("q = [0.5, 0.5]", "q = [0.5, \"a\"]")), None, &[], &["control.q[1]", "\"a\""]),
        ("section that is a value", Some(format!("plant = 5\n{}", paper_text().replace("[plant]\nsubstep_s = 0.1\n", ""))), None, &[], &["plant", "must be a table"]),
        ("substep too long", Some(replace("substep_s = 0.1", "substep_s = 0.5")), None, &[], &["plant.substep_s", "[0.0001, 0.1]"]),
        ("track file missing", Some(replace("../data/tracks/default.csv", "../data/tracks/nope.csv")), None, &[], &["scenario.track_file", "nope.csv", "cannot read"]),
        ("track empty", None, Some(""), &[], &["default.csv", "empty"]),
        ("track non-monotonic", None, Some("position_m,gradient_permille\n0,1\n500,2\n400,1\n60000,0\n"), &[], &["default.csv", "line 4", "increase strictly"]),
        ("track NaN", None, Some("position_m,gradient_permille\n0,1\n500,NaN\n60000,0\n"), &[], &["default.csv", "line 3", "NaN"]),
        ("track text in number", None, Some("position_m,gradient_permille\n0,1\n500,steep\n60000,0\n"), &[], &["default.csv", "line 3", "steep"]),
        ("track missing column", None, Some("position_m\n0\n60000\n"), &[], &["default.csv", "gradient_permille"]),
        ("track in percent", None, Some("position_m,gradient_permille\n0,1\n500,400\n60000,0\n"), &[], &["default.csv", "line 3", "per mille"]),
        ("duration too long for the track", Some(replace("duration_s = 1000.0", "duration_s = 100000.0")), None, &[], &["scenario.duration_s", "too long for the track"]),
        ("statistics window empty", Some(replace("steady_state_start_s = 60.0", "steady_state_start_s = 5000.0")), None, &[], &["metrics.steady_state_start_s", "empty"]),
        ("replay without file", Some(replace("kind = \"uniform\"", "kind = \"replay\"")), None, &[], &["disturbance.replay_file", "missing"]),
        ("negative rho", Some(replace("rho = 1.0", "rho = -1.0")), None, &[], &["disturbance.rho", "-1"]),
        ("adhesion factor above one", Some(replace("actual_min_factor = 0.8", "actual_min_factor = 1.5")), None, &[], &["adhesion.actual_min_factor", "1.5"]),
        ("blackout arrays of different length", Some(format!("{}\n[faults]\nblackout_start_s = [10.0, 20.0]\nblackout_duration_s = [2.0]\n", paper_text())), None, &[], &["faults.blackout_duration_s", "one entry per"]),
        ("safety margin above standstill spacing", Some(replace("safety_margin_m = 110.0", "safety_margin_m = 900.0")), None, &[], &["platoon.safety_margin_m", "900"]),
    ]
}

#[test]
fn every_bad_scenario_is_a_clear_error() {
    let all = cases();
    assert!(all.len() >= 30, "only {} cases", all.len());
    for (name, text, track, _extra, needles) in all {
        let case = Case::new();
        let path = case.scenario(&text.unwrap_or_else(paper_text));
        if let Some(csv) = track {
            case.track(csv);
        }
        let out_dir = case.dir.path().join("out");
        let out_str = out_dir.to_str().unwrap().to_string();
        for cmd in ["check", "run"] {
            let p = path.to_str().unwrap();
            let args: Vec<&str> = if cmd == "check" {
                vec!["check", p]
            } else {
                vec!["run", p, "--controller", "pid", "--out", &out_str]
            };
            let (code, err) = run(&args);
            assert!(code != 0, "{name} ({cmd}): exit 0\n{err}");
            assert!(!err.contains("panicked"), "{name} ({cmd}): panicked\n{err}");
            for n in needles {
                assert!(
                    err.contains(n),
                    "{name} ({cmd}): message lacks {n:?}:\n{err}"
                );
            }
            if cmd == "run" {
                assert!(
                    !case.dir.path().join("out/metrics.json").exists(),
                    "{name}: output left behind"
                );
            }
        }
    }
}

#[test]
fn bad_command_line_values_are_clear_errors() {
    let scenario = paper();
    let s = scenario.to_str().unwrap();
    let dir = tempdir();
    let out = dir.path().to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["run", s, "--controller", "lqr", "--out", out],
            "--controller",
        ),
        (
            vec!["run", s, "--condition", "icy", "--out", out],
            "--condition",
        ),
        (vec!["run", s, "--rho=-2", "--out", out], "--rho"),
        (
            vec!["run", s, "--solver", "mosek", "--out", out],
            "--solver",
        ),
        (
            vec!["check", "/nonexistent/scenario.toml"],
            "/nonexistent/scenario.toml",
        ),
        (
            vec!["adhesion", "--scenario", "/nonexistent/s.toml"],
            "/nonexistent/s.toml",
        ),
    ];
    for (args, needle) in cases {
        let (code, err) = run(&args);
        assert!(code != 0, "{args:?}: exit 0");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: message lacks {needle:?}: {err}"
        );
    }
}

#[test]
fn the_shipped_scenario_checks_clean() {
    let out = heavyhaul(["check", paper().to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("ok") && text.contains("stability condition (35)"),
        "{text}"
    );
}
