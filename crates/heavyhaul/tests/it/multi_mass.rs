//! The closed loop on the multi-mass plant: the paper's platoon stays safe and
//! solvable on it, its rows carry the coupler forces the rigid rows leave empty, and the
//! `[plant]` keys are checked.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::{self, PlantModel, Scenario};
use heavyhaul::sim::{run, RunSpec};

use crate::common::{paper, paper_text, shipped, steps_spec};

fn spec(s: &Scenario, c: ControllerKind, steps: usize) -> RunSpec {
    steps_spec(s, c, RailCondition::Wet, steps)
}

/// 300 steps (150 s) of every controller: no safety violation, no fallback, forces recorded
/// on every row, below the coupler limit and above the cruise's pull at the locomotive.
#[test]
fn the_paper_platoon_runs_safely_on_the_multi_mass_plant() {
    let mut s = paper();
    s.plant.model = PlantModel::MultiMass;
    for c in [
        ControllerKind::TubeMpc,
        ControllerKind::Mpc,
        ControllerKind::Pid,
    ] {
        let r = run(&s, spec(&s, c, 300)).unwrap();
        let m = heavyhaul::compute_metrics(&r, 60.0);
        assert_eq!(m.safety_violations, 0, "{c:?}");
        assert_eq!(m.solver_fallbacks, 0, "{c:?}");
        assert_eq!(m.couplers.len(), 4);
        for t in &m.couplers {
            assert!(
                t.max_tension_kn > 50.0 && t.max_tension_kn < 2250.0,
                "{t:?}"
            );
            assert_eq!(t.coupler_over_limit_steps, 0);
            assert!((1..55).contains(&t.max_tension_index));
        }
        assert!(r
            .rows
            .iter()
            .all(|row| row.coupler_force_max_tension_kn.is_some()));
    }
}

#[test]
fn rigid_rows_leave_the_coupler_columns_empty() {
    let s = paper();
    let r = run(&s, spec(&s, ControllerKind::Pid, 20)).unwrap();
    assert!(r
        .rows
        .iter()
        .all(|row| row.coupler_force_max_tension_kn.is_none()
            && row.coupler_max_compression_index.is_none()));
    let m = heavyhaul::compute_metrics(&r, 0.0);
    assert!(m.couplers.is_empty());
    let json = serde_json::to_string(&m).unwrap();
    assert!(!json.contains("couplers"));
}

#[test]
fn plant_keys_are_checked() {
    let text = paper_text();
    let bad = text.replace(
        "[plant]\nsubstep_s = 0.1",
        "[plant]\nsubstep_s = 0.1\nmodel = \"multimass\"\nlocked_stiffness_mn_per_m = 1.0",
    );
    let origin = shipped("bad.toml");
    let err = scenario::parse(&bad, &origin).unwrap_err().to_string();
    assert!(
        err.contains("plant.model") && err.contains("multi_mass"),
        "{err}"
    );
    assert!(err.contains("locked_stiffness_mn_per_m"), "{err}");
}

/// `input_rate_limit_mps3`: a follower's command moves at most r·δ a step (where the safety
/// filter did not act), the clamp is counted, and a run without it is not clamped.
#[test]
fn the_input_rate_limit_bounds_the_command_steps() {
    let mut s = paper();
    let rate = 0.01;
    s.control.input_rate_limit_mps3 = Some(rate);
    for c in [ControllerKind::TubeMpc, ControllerKind::Pid] {
        let r = run(&s, spec(&s, c, 200)).unwrap();
        assert!(r.counters.rate_limited_steps > 0, "{c:?}: the clamp acted");
        assert_eq!(r.counters.safety_override_steps, 0);
        let reach = rate * s.control.sampling_time_s + 1e-12;
        for j in 1..r.trains {
            let u: Vec<f64> = r
                .rows
                .iter()
                .filter(|row| row.train == j + 1)
                .map(|row| row.u_commanded_mps2)
                .collect();
            let worst = u
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            assert!(worst <= reach, "{c:?} train {}: {worst}", j + 1);
        }
    }
    let free = run(&paper(), spec(&paper(), ControllerKind::Pid, 200)).unwrap();
    assert_eq!(free.counters.rate_limited_steps, 0);
}
