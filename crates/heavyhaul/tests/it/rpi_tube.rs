//! The RPI Tube-MPC follower in the closed loop (docs/method.md §13): the one-step tube error
//! x(k) − x̄(1 | k−1) stays in Z for every bounded disturbance, leaves it for ρ = 1.5, the
//! programs need no softening or fallback after the transient, and both backends agree on them.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::{self, Overrides};
use heavyhaul::solver::{
    new_solver, Backend, HorizonProblem, HorizonSolver, SolveStatus, SolverSettings,
};
use proptest::prelude::*;

use crate::common::{paper, spec};

fn run(s: &Scenario, cond: RailCondition, rho: f64, seed: u64, steps: usize) -> sim::RunResult {
    let spec = spec(s, ControllerKind::RpiTubeMpc, cond, rho, seed, steps);
    sim::run(s, spec).unwrap()
}

/// The largest gauge in Z of the recorded tube error over the followers' rows, recomputed
/// from the rows' errors (and checked against the gauge the controller reported).
fn max_gauge(r: &sim::RunResult) -> f64 {
    let z = r.design.rpi().unwrap().z().clone();
    let mut worst = 0.0f64;
    for row in r.rows.iter().filter(|row| row.train > 1) {
        let g = z.gauge([row.tube_error_s_m, row.tube_error_v_mps]);
        assert!(
            (g - row.tube_gauge).abs() <= 1e-9 * g.max(1.0),
            "{g} vs {}",
            row.tube_gauge
        );
        worst = worst.max(g);
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, failure_persistence: None, .. ProptestConfig::default() })]

    /// For every disturbance within the design bound (ρ ≤ 1) the error stays in Z at every step:
    /// W = W_η ⊕ W_m holds the plant's mismatch with the linear model.
    #[test]
    fn rpi_tube_holds_for_bounded_disturbances(seed in 0u64..1_000_000, rho in 0.2f64..=1.0, cond_ix in 0usize..3) {
        let s = paper();
        let cond = RailCondition::ALL[cond_ix];
        let g = max_gauge(&run(&s, cond, rho, seed, 400));
        prop_assert!(g <= 1.0 + 1e-9, "left Z: gauge {g} ({cond}, seed {seed}, rho {rho})");
    }
}

/// Beyond the design bound the tube is left: Z is not padded.
#[test]
fn rpi_tube_is_left_at_rho_1_5() {
    let s = paper();
    let g = max_gauge(&run(&s, RailCondition::Wet, 1.5, 3, 400));
    assert!(g > 1.05, "{g}");
}

/// Recursive feasibility: inside the statistics window no program needs a softened constraint
/// (slack above 1e-6) and none falls back, in every condition over several seeds.
#[test]
fn rpi_programs_stay_feasible_after_the_transient() {
    let s = paper();
    let start = s.metrics.steady_state_start_s;
    for cond in RailCondition::ALL {
        for seed in 0..2 {
            let r = run(&s, cond, 1.0, seed, 700);
            // The metric counts these rows; from t = 0 it counts every row.
            let m = heavyhaul::metrics::compute(&r, start);
            assert_eq!(
                m.softened_constraint_steps_in_window, 0,
                "{cond} seed {seed}"
            );
            let all = heavyhaul::metrics::compute(&r, 0.0);
            assert_eq!(
                all.softened_constraint_steps_in_window,
                all.softened_constraint_steps
            );
            for row in r
                .rows
                .iter()
                .filter(|row| row.train > 1 && row.time_s >= start)
            {
                assert!(
                    row.fallback.is_none(),
                    "{cond} seed {seed} t {}",
                    row.time_s
                );
                assert!(
                    row.max_slack <= 1e-6,
                    "{cond} seed {seed} t {} train {}: slack {}",
                    row.time_s,
                    row.train,
                    row.max_slack
                );
            }
        }
    }
}

/// The lifted programs (free x̄(0), Z's facets as hard constraints, the terminal set) give the
/// same plan on the fast path and on Clarabel.
#[test]
fn rpi_programs_agree_on_both_backends() {
    let s = paper();
    for cond in [RailCondition::Dry, RailCondition::Snow] {
        let o = Overrides {
            controller: Some(ControllerKind::RpiTubeMpc),
            condition: Some(cond),
            steps: Some(300),
            ..Overrides::default()
        };
        let mut spec = o.resolve(&s);
        spec.record_timing = false;
        spec.capture_problems_every = Some(10);
        let problems = sim::run(&s, spec).unwrap().captured_problems;
        assert!(problems.len() > 50);
        let mut fast = new_solver(Backend::Fast, &SolverSettings::for_backend(Backend::Fast));
        // The reference a little tighter than its default, as in the solver's agreement tests:
        // an active facet's 1e-8 residual costs 1e-4 at the slack weight 1e4.
        let reference = SolverSettings {
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-11,
            tol_feas: 1e-11,
            ..SolverSettings::for_backend(Backend::Clarabel)
        };
        let mut cl = new_solver(Backend::Clarabel, &reference);
        let mut unconverged = 0;
        for c in &problems {
            let p = &c.problem;
            let facets = p.soft.iter().filter(|c| c.stage == 2).count();
            assert!(facets >= 8 && p.horizon == s.control.horizon_steps + 2);
            let (a, b) = (fast.solve(p, c.warm_start.as_ref()), cl.solve(p, None));
            assert!(a.status.is_usable() && b.status.is_usable());
            // A reference that only reached its reduced tolerances is no reference.
            if b.status != SolveStatus::Solved {
                unconverged += 1;
                continue;
            }
            let scale = a.objective.abs().max(1.0);
            assert!(
                (a.objective - b.objective).abs() <= 1e-6 * scale,
                "{} {} {:?} {:?} {} {}",
                a.objective,
                b.objective,
                a.status,
                b.status,
                a.slack.iter().copied().fold(0.0, f64::max),
                b.slack.iter().copied().fold(0.0, f64::max)
            );
            // x̄(0) and the first nominal input.
            for (x, y) in a.x[2].iter().zip(&b.x[2]) {
                assert!((x - y).abs() <= 1e-5, "{:?} {:?}", a.x[2], b.x[2]);
            }
            assert!((a.u[2] - b.u[2]).abs() <= 1e-5, "{} {}", a.u[2], b.u[2]);
        }
        assert!(
            unconverged * 10 <= problems.len(),
            "{unconverged} of {}",
            problems.len()
        );
    }
}

/// Two runs that needed slacks of 1e-6–4e-5 where the hard program was feasible: the terminal
/// set's rows were short (|K_f A_f^j| ≈ 0.005), so the shared penalty per unit of slack sat
/// below their multipliers. With unit normals the exact penalty is exact again.
#[test]
fn thin_terminal_sets_are_met_without_a_slack() {
    let s = paper();
    let start = s.metrics.steady_state_start_s;
    for (cond, seed, steps) in [
        (RailCondition::Dry, 3_927_652_418_698_952_807, 1_820),
        (RailCondition::Snow, 15_796_728_339_908_084_359, 1_920),
    ] {
        let r = run(&s, cond, 1.0, seed, steps);
        let m = heavyhaul::metrics::compute(&r, start);
        assert_eq!(
            m.softened_constraint_steps_in_window, 0,
            "{cond} seed {seed}"
        );
    }
}

/// Where no acceleration fits the platoon (snow: the leader on a descent, train 4 on a climb,
/// `string_infeasible`), the formation is out of train 4's tightened traction and its terminal
/// set cannot be met: before the artificial reference this run softened it (at t = 366 s).
/// Posed again about the artificial reference, the program keeps a hard solution through the
/// stretch, and the run reports where it did so.
#[test]
fn an_artificial_reference_keeps_the_program_feasible_where_the_formation_is_out_of_reach() {
    let s = paper();
    let r = run(&s, RailCondition::Snow, 1.0, 2_936_881_176_524_048_644, 820);
    assert!(
        r.counters.string_infeasible_steps > 20,
        "the run no longer reaches a string-infeasible stretch"
    );
    let m = heavyhaul::metrics::compute(&r, s.metrics.steady_state_start_s);
    assert_eq!(m.softened_constraint_steps_in_window, 0);
    assert!(m.artificial_reference_steps_in_window > 0);
    // Only the followers' solves are re-posed, and only where the leader could not be followed.
    for row in r.rows.iter().filter(|row| row.artificial_reference) {
        assert!(row.train > 1 && row.max_slack <= 1e-6, "t {}", row.time_s);
    }
    assert!(max_gauge(&r) <= 1.0 + 1e-9);
}

/// Where the program cannot meet everything it gives way on the other rows, not on
/// x(k) − x̄(0) ∈ Z, on which the tube rests: a captured snow program with a spacing row at
/// stage 3 ten metres out of reach. With Z's facet rows as light as the others (unit normals)
/// the same program moves x̄(0) out of Z instead.
#[test]
fn the_tube_outranks_the_other_rows_when_the_program_must_give() {
    let s = paper();
    let o = Overrides {
        controller: Some(ControllerKind::RpiTubeMpc),
        condition: Some(RailCondition::Snow),
        steps: Some(240),
        ..Overrides::default()
    };
    let mut spec = o.resolve(&s);
    spec.record_timing = false;
    spec.capture_problems_every = Some(60);
    let r = sim::run(&s, spec).unwrap();
    let z = r.design.rpi().unwrap().z().clone();
    let mut fast = new_solver(Backend::Fast, &SolverSettings::for_backend(Backend::Fast));
    let mut checked = 0;
    for c in r.captured_problems.iter().skip(4) {
        let mut p = c.problem.clone();
        let x = p.affine[1];
        let plan = fast.solve(&p, None);
        assert_eq!(plan.status, SolveStatus::Solved);
        p.soft.push(heavyhaul::solver::StateConstraint {
            stage: 3,
            g: [1.0, 0.0],
            h: plan.x[3][0] + 10.0,
        });
        let gauge = |p: &HorizonProblem, fast: &mut Box<dyn HorizonSolver + Send>| {
            let sol = fast.solve(p, None);
            assert!(sol.status.is_usable());
            assert!(sol.slack.iter().copied().fold(0.0, f64::max) > 1.0);
            z.gauge([x[0] - sol.x[2][0], x[1] - sol.x[2][1]])
        };
        let g = gauge(&p, &mut fast);
        assert!(g <= 1.0 + 1e-6, "left Z: gauge {g}");
        // The same program with Z's rows at unit length.
        for row in p.soft.iter_mut().filter(|row| row.stage == 2) {
            let len = row.g[0].hypot(row.g[1]);
            row.g = [row.g[0] / len, row.g[1] / len];
            row.h /= len;
        }
        let light = gauge(&p, &mut fast);
        assert!(
            light > 1.001,
            "with unit normals the program kept Z: gauge {light}"
        );
        checked += 1;
    }
    assert!(checked >= 2);
}
