//! Fault injection: solver failures, lost and delayed messages, blackouts and a sudden adhesion
//! drop. The default platoon must stay safe through each, and every fault must be counted.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::metrics::{compute, Metrics};
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::{self, EventKind, RunResult};

use crate::common::{paper, steps_spec};

fn run(s: &Scenario, c: ControllerKind, steps: usize) -> (RunResult, Metrics) {
    let r = sim::run(s, steps_spec(s, c, RailCondition::Dry, steps)).unwrap();
    let m = compute(&r, s.metrics.steady_state_start_s);
    (r, m)
}

fn assert_safe(r: &RunResult, m: &Metrics, what: &str) {
    assert_eq!(m.safety_violations, 0, "{what}: safety violations");
    assert!(
        m.min_spacing_m > 110.0,
        "{what}: min spacing {}",
        m.min_spacing_m
    );
    assert!(
        r.rows
            .iter()
            .all(|x| x.u_applied_mps2.is_finite() && x.position_m.is_finite()),
        "{what}: non-finite output"
    );
}

#[test]
fn solver_failures_at_20_percent_of_steps_are_survived_and_counted() {
    let mut s = paper();
    s.faults.solver_failure_rate = 0.2;
    for c in [ControllerKind::TubeMpc, ControllerKind::Mpc] {
        let (r, m) = run(&s, c, 1200);
        assert_safe(&r, &m, c.name());
        let solves = 3 * 1200;
        let share = m.solver_fallbacks as f64 / solves as f64;
        assert!((0.15..0.25).contains(&share), "{c}: fallback share {share}");
        assert!(r.counters.injected_solver_failures as usize <= m.solver_fallbacks + 5);
        let logged = r
            .events
            .iter()
            .filter(|e| e.kind == EventKind::SolverFallback)
            .count();
        assert_eq!(logged, m.solver_fallbacks, "{c}: every fallback is logged");
        // The fallback keeps the follower close: no runaway error.
        assert!(
            m.leader_referenced.max_spacing_error_m < 5.0,
            "{c}: {:?}",
            m.leader_referenced
        );
    }
}

#[test]
fn solver_failures_at_chosen_steps() {
    let mut s = paper();
    s.faults.solver_failure_steps = (400..440).collect();
    let (r, m) = run(&s, ControllerKind::TubeMpc, 800);
    assert_safe(&r, &m, "chosen steps");
    assert_eq!(m.solver_fallbacks, 3 * 40);
    // 40 steps in a row: the shifted plan runs out after n_p − 1 steps, then the terminal law.
    let kinds: std::collections::BTreeSet<&str> = r
        .rows
        .iter()
        .filter_map(|x| x.fallback.map(|f| f.name()))
        .collect();
    assert!(
        kinds.contains("shifted_plan") && kinds.contains("terminal_controller"),
        "{kinds:?}"
    );
}

#[test]
fn thirty_percent_message_loss() {
    let mut s = paper();
    s.faults.message_loss_rate = 0.3;
    for c in [
        ControllerKind::TubeMpc,
        ControllerKind::Mpc,
        ControllerKind::Pid,
    ] {
        let (r, m) = run(&s, c, 1200);
        assert_safe(&r, &m, c.name());
        let lost = r.counters.messages_lost as f64 / r.counters.messages_sent as f64;
        assert!((0.25..0.35).contains(&lost), "{c}: lost share {lost}");
        assert_eq!(m.counters.messages_lost, r.counters.messages_lost);
        assert!(
            r.rows.iter().any(|x| x.message_age_steps > 1),
            "{c}: stale messages are used"
        );
    }
}

#[test]
fn two_second_blackout_and_a_long_one_that_triggers_safe_mode() {
    let mut s = paper();
    s.faults.blackouts_s = vec![(300.0, 2.0)];
    let (r, m) = run(&s, ControllerKind::TubeMpc, 1000);
    assert_safe(&r, &m, "2 s blackout");
    assert!(
        r.counters.messages_lost >= 3 * 4,
        "{}",
        r.counters.messages_lost
    );
    assert_eq!(
        r.counters.safe_mode_steps, 0,
        "2 s is below safe_mode_after_s"
    );
    let max_age = r.rows.iter().map(|x| x.message_age_steps).max().unwrap();
    assert!(max_age >= 4, "age {max_age}");

    s.faults.blackouts_s = vec![(300.0, 30.0)];
    let (r, m) = run(&s, ControllerKind::TubeMpc, 1000);
    assert_safe(&r, &m, "30 s blackout");
    assert!(r.counters.safe_mode_steps > 0);
    // Edge-triggered: one start and one end per follower and safe-mode spell, not one per step.
    for train in 2..=4 {
        let rows: Vec<bool> = r
            .rows
            .iter()
            .filter(|x| x.train == train)
            .map(|x| x.safe_mode)
            .collect();
        let rising = rows.windows(2).filter(|w| !w[0] && w[1]).count() + usize::from(rows[0]);
        let falling = rows.windows(2).filter(|w| w[0] && !w[1]).count();
        let count = |kind| {
            r.events
                .iter()
                .filter(|e| e.kind == kind && e.train == train)
                .count()
        };
        assert!(rising >= 1, "train {train}: no safe-mode spell");
        assert_eq!(count(EventKind::SafeModeStart), rising, "train {train}");
        assert_eq!(count(EventKind::SafeModeEnd), falling, "train {train}");
    }
    // In safe mode the followers brake and open the gap rather than close it.
    for train in 2..=4 {
        let during: Vec<_> = r
            .rows
            .iter()
            .filter(|x| x.safe_mode && x.train == train)
            .collect();
        assert!(!during.is_empty(), "train {train} never in safe mode");
        assert!(
            during
                .iter()
                .all(|x| x.speed_mps <= during[0].speed_mps + 1e-9),
            "train {train} speeds up in safe mode"
        );
        let (first, last) = (during[0], during[during.len() - 1]);
        assert!(
            last.gap_m > first.gap_m,
            "train {train}: gap {} -> {}",
            first.gap_m,
            last.gap_m
        );
    }
}

#[test]
fn delayed_messages() {
    let mut s = paper();
    s.faults.message_delay_steps = 4;
    let (r, m) = run(&s, ControllerKind::TubeMpc, 800);
    assert_safe(&r, &m, "delay");
    assert!(r
        .rows
        .iter()
        .filter(|x| x.train > 1 && x.step > 10)
        .all(|x| x.message_age_steps >= 4));
}

#[test]
fn sudden_adhesion_drop_below_the_design_range() {
    let mut s = paper();
    s.faults.adhesion_drop = Some((200.0, 30.0, 0.4));
    let spec = steps_spec(&s, ControllerKind::TubeMpc, RailCondition::Snow, 1000);
    let r = sim::run(&s, spec).unwrap();
    let m = compute(&r, s.metrics.steady_state_start_s);
    assert_safe(&r, &m, "adhesion drop");
    assert_eq!(r.counters.adhesion_below_design_steps, 4 * 60);
    assert!(r
        .events
        .iter()
        .any(|e| e.kind == EventKind::AdhesionBelowDesignStart));
    // The drop cuts the applied force: the disturbance leaves the design bound.
    let w = r
        .rows
        .iter()
        .map(|x| x.disturbance_mps2.abs())
        .fold(0.0, f64::max);
    assert!(w > r.design.eta_mps2, "{w}");
}
