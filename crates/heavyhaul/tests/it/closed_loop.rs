//! Closed-loop properties of the controllers on the default scenario (issue: cooperative control).

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::DisturbanceKind;
use heavyhaul::sim::{self, Overrides, RunSpec};
use proptest::prelude::*;

use crate::common::{paper, spec};

/// Checks the tube of Theorem 1 on a run: |ṽ| within its bound at every step, and the spacing
/// error within its bound over every window of n_p steps started from a zero spacing error.
fn tube_excess(run: &sim::RunResult) -> (f64, f64) {
    let n = run.trains;
    let t = run.design.tube;
    let steps = run.rows.len() / n;
    let (mut v_ratio, mut s_ratio) = (0.0f64, 0.0f64);
    for j in 1..n {
        for k in 0..steps {
            let r = &run.rows[k * n + j];
            v_ratio = v_ratio.max(r.tube_error_v_mps.abs() / t.speed_bound_mps);
            for m in 1..=t.horizon_steps.min(k) {
                let d = r.tube_error_s_m - run.rows[(k - m) * n + j].tube_error_s_m;
                s_ratio = s_ratio.max(d.abs() / t.spacing_bound_m);
            }
        }
    }
    (v_ratio, s_ratio)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, failure_persistence: None, .. ProptestConfig::default() })]

    /// For every bounded disturbance with ρ ≤ 1 the error stays in the tube.
    #[test]
    fn tube_holds_for_bounded_disturbances(seed in 0u64..1_000_000, rho in 0.2f64..=1.0, cond_ix in 0usize..3) {
        let s = paper();
        let cond = RailCondition::ALL[cond_ix];
        let run = sim::run(&s, spec(&s, ControllerKind::TubeMpc, cond, rho, seed, 400)).unwrap();
        let (v, sp) = tube_excess(&run);
        prop_assert!(v <= 1.0 + 1e-9, "speed tube exceeded: ratio {v} ({cond}, seed {seed}, rho {rho})");
        prop_assert!(sp <= 1.0 + 1e-9, "windowed spacing tube exceeded: ratio {sp} ({cond}, seed {seed}, rho {rho})");
    }
}

#[test]
fn tube_holds_in_every_condition_at_rho_one_over_a_long_run() {
    let s = paper();
    for cond in RailCondition::ALL {
        let run = sim::run(&s, spec(&s, ControllerKind::TubeMpc, cond, 1.0, 11, 1200)).unwrap();
        let (v, sp) = tube_excess(&run);
        assert!(
            v <= 1.0 + 1e-9 && sp <= 1.0 + 1e-9,
            "{cond}: ratios {v} {sp}"
        );
        assert!(
            v > 0.2,
            "{cond}: the disturbance should exercise the tube, ratio {v}"
        );
    }
}

#[test]
fn mismatched_disturbance_breaks_the_tube() {
    let s = paper();
    let run = sim::run(
        &s,
        spec(
            &s,
            ControllerKind::TubeMpc,
            RailCondition::Dry,
            1.5,
            3,
            2000,
        ),
    )
    .unwrap();
    let m = heavyhaul::metrics::compute(&run, s.metrics.steady_state_start_s);
    let worst = m
        .followers
        .iter()
        .map(|f| f.max_speed_tube_ratio)
        .fold(0.0, f64::max);
    let rate: f64 = m
        .followers
        .iter()
        .map(|f| f.speed_tube_violation_rate)
        .sum();
    assert!(
        worst > 1.0 && rate > 0.0,
        "no tube violation at rho = 1.5: {worst} {rate}"
    );
}

/// On a level, straight line without disturbance the nominal and actual errors of every follower
/// converge to zero from the initial offsets (5 m, −0.5 m/s).
#[test]
fn without_disturbance_every_follower_converges() {
    let mut s = paper();
    s.disturbance.kind = DisturbanceKind::None;
    let seg = heavyhaul::track::Segment {
        start_m: 0.0,
        gradient_permille: 2.0,
        curve_radius_m: None,
        speed_limit_kmh: 80.0,
    };
    s.track = heavyhaul::track::TrackProfile::new(&[seg], s.track.end_m()).unwrap();
    for c in [ControllerKind::TubeMpc, ControllerKind::Mpc] {
        let run = sim::run(&s, spec(&s, c, RailCondition::Dry, 1.0, 1, 1200)).unwrap();
        let n = run.trains;
        assert!(run.rows[n + 1].delta_v_mps.abs() > 0.3, "starts off");
        let tail = &run.rows[run.rows.len() - 100 * n..];
        for r in tail.iter().filter(|r| r.train > 1) {
            assert!(
                r.delta_s_m.abs() < 1e-3 && r.delta_v_mps.abs() < 1e-4,
                "{c}: train {} at {} s: {} {}",
                r.train,
                r.time_s,
                r.delta_s_m,
                r.delta_v_mps
            );
            assert!(
                r.nominal_delta_s_m.abs() < 1e-3 && r.nominal_delta_v_mps.abs() < 1e-4,
                "{c}: nominal {} {}",
                r.nominal_delta_s_m,
                r.nominal_delta_v_mps
            );
        }
    }
}

/// On the default line without disturbance the errors stay small: what remains comes from the
/// humps, where a train at its tightened input limit makes the leader slow the platoon.
#[test]
fn without_disturbance_errors_stay_small_on_the_default_line() {
    let mut s = paper();
    s.disturbance.kind = DisturbanceKind::None;
    let run = sim::run(
        &s,
        spec(
            &s,
            ControllerKind::TubeMpc,
            RailCondition::Dry,
            1.0,
            1,
            s.steps(),
        ),
    )
    .unwrap();
    let m = heavyhaul::metrics::compute(&run, s.metrics.steady_state_start_s);
    assert!(
        m.leader_referenced.max_speed_error_mps < 0.05,
        "{:?}",
        m.leader_referenced
    );
    assert!(
        m.leader_referenced.max_spacing_error_m < 0.2,
        "{:?}",
        m.leader_referenced
    );
    assert!(
        m.leader_referenced.mean_spacing_error_m < 0.02,
        "{:?}",
        m.leader_referenced
    );
}

#[test]
fn default_scenario_is_safe_for_every_controller_and_condition() {
    let s = paper();
    for cond in RailCondition::ALL {
        for c in ControllerKind::ALL {
            let run = sim::run(&s, spec(&s, c, cond, 1.0, s.seed, s.steps())).unwrap();
            let m = heavyhaul::metrics::compute(&run, s.metrics.steady_state_start_s);
            assert_eq!(m.safety_violations, 0, "{c} {cond}");
            assert_eq!(m.actuator_violations, 0, "{c} {cond}");
            assert_eq!(m.speed_limit_violations, 0, "{c} {cond}");
            assert_eq!(m.solver_fallbacks, 0, "{c} {cond}");
            assert!(m.min_spacing_m > s.platoon.safety_margin_m, "{c} {cond}");
            for r in &run.rows {
                assert!(
                    r.u_applied_mps2.is_finite()
                        && r.position_m.is_finite()
                        && r.tube_error_s_m.is_finite()
                );
            }
        }
    }
}

#[test]
fn same_seed_gives_byte_identical_timeseries() {
    let s = paper();
    let a = sim::run(
        &s,
        spec(
            &s,
            ControllerKind::TubeMpc,
            RailCondition::Wet,
            1.0,
            42,
            300,
        ),
    )
    .unwrap();
    let b = sim::run(
        &s,
        spec(
            &s,
            ControllerKind::TubeMpc,
            RailCondition::Wet,
            1.0,
            42,
            300,
        ),
    )
    .unwrap();
    let c = sim::run(
        &s,
        spec(
            &s,
            ControllerKind::TubeMpc,
            RailCondition::Wet,
            1.0,
            43,
            300,
        ),
    )
    .unwrap();
    let (ca, cb, cc) = (
        sim::record::write_csv(&a.rows).unwrap(),
        sim::record::write_csv(&b.rows).unwrap(),
        sim::record::write_csv(&c.rows).unwrap(),
    );
    assert_eq!(ca, cb);
    assert_ne!(ca, cc);
}

#[test]
fn parallel_followers_give_the_same_run_as_one_core() {
    // Six trains so that the five followers really spread over the threads; faults on so that
    // the sequential fault stream is exercised as well.
    let mut s = paper();
    s.platoon.trains = 6;
    s.platoon.leader_start_m += 4000.0;
    s.faults.solver_failure_rate = 0.1;
    s.faults.message_loss_rate = 0.2;
    for c in [ControllerKind::TubeMpc, ControllerKind::Mpc] {
        let mut par = spec(&s, c, RailCondition::Snow, 1.0, 7, 200);
        par.parallel_followers = true;
        let mut seq = par;
        seq.parallel_followers = false;
        // From this thread the followers' share goes to lockstep helpers; inside a rayon pool
        // (as in a study's parallel runs) through rayon.
        let (a, b) = (sim::run(&s, par).unwrap(), sim::run(&s, seq).unwrap());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let r = pool.install(|| sim::run(&s, par).unwrap());
        for (other, path) in [(&b, "one thread"), (&r, "rayon")] {
            assert_eq!(
                sim::record::write_csv(&a.rows).unwrap(),
                sim::record::write_csv(&other.rows).unwrap(),
                "{c}: helpers vs {path}"
            );
            assert_eq!(a.events, other.events, "{c}: helpers vs {path}");
            assert_eq!(a.counters, other.counters, "{c}: helpers vs {path}");
        }
        assert!(a.counters.injected_solver_failures > 0);
    }
}

#[test]
fn controllers_in_a_comparison_see_identical_disturbances() {
    let s = paper();
    let runs: Vec<_> = ControllerKind::ALL
        .iter()
        .map(|&c| sim::run(&s, spec(&s, c, RailCondition::Snow, 1.0, 5, 200)).unwrap())
        .collect();
    for r in &runs[1..] {
        assert_eq!(r.disturbance, runs[0].disturbance);
        let w: Vec<f64> = r.rows.iter().map(|x| x.disturbance_mps2).collect();
        let w0: Vec<f64> = runs[0].rows.iter().map(|x| x.disturbance_mps2).collect();
        assert_eq!(w, w0);
    }
    assert!(runs[0]
        .disturbance
        .w_mps2
        .iter()
        .flatten()
        .any(|&w| w != 0.0));
}

/// Stepping a `ClosedLoop` by hand is `sim::run`: the same rows, events, counters and
/// disturbance; each step's record holds exactly that step's rows and events.
#[test]
fn stepping_by_hand_gives_the_same_run_as_sim_run() {
    let mut s = paper();
    // Faults on, so that events, the fault stream and the links are exercised.
    s.faults.solver_failure_rate = 0.05;
    s.faults.message_loss_rate = 0.1;
    s.faults.blackouts_s = vec![(20.0, 10.0)];
    for c in ControllerKind::ALL {
        // With the followers' helper threads, which a loop stepped by hand keeps between steps.
        let spec = RunSpec {
            parallel_followers: true,
            ..spec(&s, c, RailCondition::Snow, 1.0, 9, 150)
        };
        let whole = sim::run(&s, spec).unwrap();
        let mut lp = sim::ClosedLoop::new(&s, spec).unwrap();
        let (mut rows, mut events) = (Vec::new(), Vec::new());
        let mut k = 0;
        while !lp.is_done() {
            assert_eq!(lp.current_step(), k);
            let rec = lp.step().unwrap();
            assert_eq!((rec.step, rec.rows.len()), (k, s.platoon.trains));
            assert!(rec.rows.iter().all(|r| r.step == k));
            assert!(rec.events.iter().all(|e| e.step == k));
            assert_eq!(rec.leader_plan.step, k);
            rows.extend_from_slice(rec.rows);
            events.extend_from_slice(rec.events);
            k += 1;
        }
        assert_eq!(k, 150);
        assert!(lp.step().is_err(), "{c}: a step past the end is an error");
        let by_hand = lp.finish();
        assert_eq!(rows, by_hand.rows, "{c}");
        assert_eq!(events, by_hand.events, "{c}");
        assert_eq!(
            sim::record::write_csv(&whole.rows).unwrap(),
            sim::record::write_csv(&by_hand.rows).unwrap(),
            "{c}"
        );
        assert_eq!(whole.events, by_hand.events, "{c}");
        assert_eq!(whole.counters, by_hand.counters, "{c}");
        assert_eq!(whole.disturbance, by_hand.disturbance, "{c}");
        assert_eq!((whole.rho, whole.seed), (by_hand.rho, by_hand.seed));
        assert!(
            !whole.events.is_empty(),
            "{c}: the faults should log events"
        );
    }
}

/// Followers built by the caller (here the library's own, through `with_followers`) run the
/// same loop as `ClosedLoop::new`.
#[test]
fn followers_plugged_in_by_the_caller_run_the_same_loop() {
    let s = paper();
    // With the followers' helper threads, as `ClosedLoop::new` gives them by default.
    let spec = RunSpec {
        parallel_followers: true,
        ..spec(&s, ControllerKind::Mpc, RailCondition::Wet, 1.0, 4, 60)
    };
    let mut plugged = sim::ClosedLoop::with_followers(&s, spec, |ctx, options| {
        heavyhaul::control::new_follower(ControllerKind::Mpc, ctx.scenario, ctx.design, options)
    })
    .unwrap();
    while !plugged.is_done() {
        plugged.step().unwrap();
    }
    let a = plugged.finish();
    let b = sim::run(&s, spec).unwrap();
    assert_eq!(
        sim::record::write_csv(&a.rows).unwrap(),
        sim::record::write_csv(&b.rows).unwrap()
    );
}

/// Overrides resolve against the scenario: unset values are the scenario's; bad values are
/// input errors naming the field, all of them in one pass.
#[test]
fn overrides_resolve_against_the_scenario_and_check_their_values() {
    let s = paper();
    let none = Overrides::default().run_spec(&s).unwrap();
    assert_eq!(
        (
            none.controller,
            none.condition,
            none.rho,
            none.seed,
            none.solver,
            none.steps
        ),
        (
            Overrides::DEFAULT_CONTROLLER,
            s.condition,
            s.disturbance.rho,
            s.seed,
            s.control.solver,
            s.steps()
        )
    );
    assert_eq!(
        RunSpec::new(&s, ControllerKind::Pid, RailCondition::Wet),
        Overrides {
            controller: Some(ControllerKind::Pid),
            condition: Some(RailCondition::Wet),
            ..Overrides::default()
        }
        .resolve(&s)
    );
    let o = Overrides {
        rho: Some(1.5),
        seed: Some(3),
        solver: Some(heavyhaul::solver::Backend::Clarabel),
        steps: Some(10),
        ..Overrides::default()
    };
    let spec = o.run_spec(&s).unwrap();
    assert_eq!((spec.rho, spec.seed, spec.steps), (1.5, 3, 10));
    assert_eq!(spec.solver, heavyhaul::solver::Backend::Clarabel);
    let bad = Overrides {
        rho: Some(-2.0),
        steps: Some(s.steps() + 1),
        ..Overrides::default()
    };
    let e = bad.run_spec(&s).unwrap_err().to_string();
    assert!(
        e.contains("key `rho`") && e.contains("value `-2` must lie in [0, 100]"),
        "{e}"
    );
    assert!(
        e.contains("key `steps`") && e.contains("exceeds the scenario's"),
        "{e}"
    );
    let zero = Overrides {
        steps: Some(0),
        ..Overrides::default()
    };
    let e = zero
        .validate_as(&s, "command line", |f| format!("--{f}"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("command line: key `--steps`") && e.contains("at least 1"),
        "{e}"
    );
    for rho in [f64::NAN, f64::INFINITY, 100.5] {
        let o = Overrides {
            rho: Some(rho),
            ..Overrides::default()
        };
        assert!(o.validate(&s).is_err(), "rho {rho}");
    }
}
