//! The air brake in the closed loop: released brakes change nothing but the safety spacing, a
//! commanded application
//! shows in the rows and reaches the steady full-service force.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::{ClosedLoop, RunResult, RunSpec};

use crate::common::{paper, steps_spec};

fn spec(s: &Scenario, steps: usize) -> RunSpec {
    steps_spec(s, ControllerKind::Pid, RailCondition::Dry, steps)
}

/// Runs `steps` steps; `leader_pa` is the leader's brake-valve setting from the start.
fn run(s: &Scenario, steps: usize, leader_pa: Option<f64>) -> RunResult {
    let mut sim = ClosedLoop::new(s, spec(s, steps)).unwrap();
    if let Some(r) = leader_pa {
        sim.set_air_brake_command(1, r).unwrap();
    }
    while !sim.is_done() {
        sim.step().unwrap();
    }
    sim.finish()
}

#[test]
fn released_air_brakes_leave_the_run_unchanged() {
    let plain = paper();
    assert!(!plain.air_brake.enabled);
    let mut braked = plain.clone();
    braked.air_brake.enabled = true;
    let (a, b) = (run(&plain, 200, None), run(&braked, 200, None));
    // The trains move the same; only the safety spacing counts the brake they could apply,
    // so it is never longer than eq. (25) and shorter wherever a follower closes in.
    let without_spacing = |r: &RunResult| {
        let mut rows = r.rows.clone();
        rows.iter_mut().for_each(|w| w.safety_spacing_m = 0.0);
        rows
    };
    assert_eq!(without_spacing(&a), without_spacing(&b));
    let pairs = || a.rows.iter().zip(&b.rows);
    assert!(pairs().all(|(x, y)| y.safety_spacing_m <= x.safety_spacing_m + 1e-9));
    assert!(pairs().any(|(x, y)| y.safety_spacing_m < x.safety_spacing_m - 1.0));
    assert!(b
        .rows
        .iter()
        .all(|r| r.air_brake_kn == 0.0 && r.brake_pipe_reduction_kpa == 0.0));
}

#[test]
fn a_commanded_full_service_shows_in_the_rows_and_reaches_the_steady_force() {
    let mut s = paper();
    s.air_brake.enabled = true;
    // Nominal brakes: no per-train efficiency drawn from the spread.
    s.air_brake.pressure_spread_fraction = 0.0;
    let full_pa = s.air_brake.full_service_reduction_pa;
    let steps = 200;
    let r = run(&s, steps, Some(full_pa));
    let n = r.trains;
    let leader: Vec<_> = r.rows.iter().step_by(n).collect();
    assert!(leader
        .iter()
        .all(|row| row.brake_pipe_reduction_kpa == 170.0));
    // The force at a step's start: none at the first step (the command has not reached any
    // wagon), then rising while the cylinders fill.
    assert_eq!(leader[0].air_brake_kn, 0.0);
    for w in leader[..60].windows(2) {
        assert!(w[1].air_brake_kn > w[0].air_brake_kn, "step {}", w[1].step);
    }
    let last = leader[steps - 1];
    let wagons = s.train.consist.vehicles.len() - 1;
    let steady_kn = s.air_brake.full_service_force_n(last.speed_mps, wagons) / 1000.0;
    assert!(
        (last.air_brake_kn - steady_kn).abs() < 1e-3 * steady_kn,
        "{} vs {steady_kn}",
        last.air_brake_kn
    );
    // The followers' valves were not set by hand: whatever air brake they used, the safety
    // filter asked for (the leader ahead braking hard), and each such train logged it.
    for train in 2..=n {
        let braked = r
            .rows
            .iter()
            .any(|row| row.train == train && row.air_brake_kn > 0.0);
        let overridden = r
            .events
            .iter()
            .any(|e| e.train == train && e.kind == heavyhaul::EventKind::SafetyOverrideStart);
        assert!(
            !braked || overridden,
            "train {train} braked with air unasked"
        );
    }
    // 1600 kN of air brake slow the leader beyond what its speed loop can make up.
    let free = run(&s, steps, None);
    let end = |run: &RunResult| run.rows[(steps - 1) * n].speed_mps;
    assert!(end(&r) < end(&free) - 1.0, "{} vs {}", end(&r), end(&free));
}

#[test]
fn commands_need_an_air_brake_a_train_and_an_admissible_reduction() {
    let plain = paper();
    let mut sim = ClosedLoop::new(&plain, spec(&plain, 10)).unwrap();
    let err = sim.set_air_brake_command(1, 100e3).unwrap_err().to_string();
    assert!(err.contains("no air brake"), "{err}");
    let mut s = plain.clone();
    s.air_brake.enabled = true;
    let mut sim = ClosedLoop::new(&s, spec(&s, 10)).unwrap();
    assert_eq!(sim.air_brakes().len(), s.platoon.trains);
    for (train, r) in [(0, 100e3), (5, 100e3), (1, 10e3), (1, 500e3)] {
        let err = sim.set_air_brake_command(train, r).unwrap_err().to_string();
        assert!(err.contains("trains are 1..=4"), "{err}");
    }
    sim.set_air_brake_command(4, 0.0).unwrap();
}
