//! The command line's overrides are the library's: `heavyhaul run` with every override flag
//! writes the rows and events that `Overrides` → `RunSpec` → `sim::run` gives.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::sim::{self, Overrides};
use heavyhaul::solver::Backend;

use crate::common::{heavyhaul, paper, stderr, tempdir};

#[test]
fn run_flags_give_the_library_run_of_the_same_overrides() {
    let path = paper();
    let dir = tempdir();
    let out = dir.path().join("run");
    let args = [
        "run",
        path.to_str().unwrap(),
        "--controller",
        "mpc",
        "--condition",
        "wet",
        "--rho",
        "1.2",
        "--seed",
        "77",
        "--solver",
        "clarabel",
        "--steps",
        "40",
        "--no-timing",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = heavyhaul(args);
    assert!(o.status.success(), "{}", stderr(&o));

    let s = heavyhaul::scenario::load(&path).unwrap();
    let overrides = Overrides {
        condition: Some(RailCondition::Wet),
        rho: Some(1.2),
        seed: Some(77),
        solver: Some(Backend::Clarabel),
        controller: Some(ControllerKind::Mpc),
        steps: Some(40),
    };
    let mut spec = overrides.run_spec(&s).unwrap();
    spec.record_timing = false;
    let r = sim::run(&s, spec).unwrap();
    let csv = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert_eq!(csv, sim::record::write_csv(&r.rows).unwrap());
    assert_eq!(r.rows.len(), 40 * s.platoon.trains);
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(
        (m["controller"].as_str(), m["condition"].as_str()),
        (Some("mpc"), Some("wet"))
    );
    assert_eq!(
        (m["rho"].as_f64(), m["seed"].as_u64()),
        (Some(1.2), Some(77))
    );
}

#[test]
fn bad_override_values_name_their_flag() {
    let path = paper();
    let p = path.to_str().unwrap();
    let dir = tempdir();
    let out = dir.path().to_str().unwrap();
    for (args, needles) in [
        (
            vec!["run", p, "--steps", "0", "--out", out],
            &["--steps", "at least 1"][..],
        ),
        (
            vec!["run", p, "--steps", "999999", "--out", out],
            &["--steps", "exceeds the scenario's 2000 steps"][..],
        ),
        (
            vec!["montecarlo", p, "--runs", "2", "--rho", "101"],
            &["--rho", "must lie in [0, 100]"][..],
        ),
        (
            vec!["reproduce", "--scenario", p, "--steps", "0", "--out", out],
            &["--steps", "at least 1"][..],
        ),
        (
            vec!["montecarlo", p, "--runs", "2", "--controller", "lqr"],
            &["--controller", "tube-mpc", "mpc", "pid"][..],
        ),
        (
            vec!["reproduce", "--scenario", p, "--conditions", "dry,icy"],
            &["--conditions", "icy", "dry, wet, snow"][..],
        ),
    ] {
        let o = heavyhaul(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}: exit 0");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: message lacks {n:?}: {err}");
        }
    }
}
