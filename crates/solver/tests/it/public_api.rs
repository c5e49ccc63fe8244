//! The solver crate through its public API only: warm starts, bad input, the iteration limit
//! and backend names — what a user of `heavyhaul-solver` relies on. (The agreement of the two
//! backends on random programs, and the tests of the fast backend's switches, are unit tests in
//! `src/agreement_tests.rs`.)

use heavyhaul_solver::{
    evaluate_objective, instances, max_constraint_violation, new_solver, validate, Backend, Error,
    HorizonProblem, SolveStatus, SolverSettings, StateConstraint,
};

#[test]
fn warm_start_gives_the_same_solution() {
    let mut warm = new_solver(Backend::Fast, &SolverSettings::default());
    let cold_settings = SolverSettings {
        warm_start: false,
        ..SolverSettings::default()
    };
    let mut cold = new_solver(Backend::Fast, &cold_settings);
    for seed in 0..20 {
        let p = instances::typical(seed, 40);
        let first = cold.solve(&p, None);
        // Next step: shifted plan as the guess for a slightly different problem.
        let mut q = instances::typical(seed, 40);
        q.x0 = first.x[1];
        let mut guess = first.clone();
        guess.u.rotate_left(1);
        let a = warm.solve(&q, Some(&guess));
        let b = cold.solve(&q, None);
        assert_eq!(a.status, SolveStatus::Solved);
        assert!((a.objective - b.objective).abs() <= 1e-7 * b.objective.abs().max(1.0));
        assert!((a.u[0] - b.u[0]).abs() <= 1e-6);
    }
}

fn bad_problems() -> Vec<(&'static str, HorizonProblem)> {
    let base = instances::typical(3, 5);
    let mut v = Vec::new();
    let mut p = base.clone();
    p.x0[1] = f64::NAN;
    v.push(("NaN x0", p));
    let mut p = base.clone();
    p.a[0][1] = f64::INFINITY;
    v.push(("infinite A", p));
    let mut p = base.clone();
    p.affine.pop();
    v.push(("short affine", p));
    let mut p = base.clone();
    p.reference.push([0.0; 2]);
    v.push(("long reference", p));
    let mut p = base.clone();
    p.u_hi.truncate(2);
    v.push(("short u_hi", p));
    let mut p = base.clone();
    p.soft[0].stage = 99;
    v.push(("stage out of range", p));
    let mut p = base.clone();
    p.hard.push(StateConstraint {
        stage: 0,
        g: [1.0, 0.0],
        h: 0.0,
    });
    v.push(("stage 0", p));
    let mut p = base.clone();
    p.soft[1].h = f64::NAN;
    v.push(("NaN h", p));
    let mut p = base.clone();
    p.slack_weight = -1.0;
    v.push(("negative slack weight", p));
    let mut p = base.clone();
    p.horizon = 0;
    v.push(("zero horizon", p));
    let mut p = base.clone();
    p.u_lo[1] = f64::NEG_INFINITY;
    v.push(("infinite bound", p));
    let mut p = base;
    p.r = f64::NAN;
    v.push(("NaN r", p));
    v
}

#[test]
fn bad_data_gives_an_error_status_not_a_panic() {
    for backend in [Backend::Fast, Backend::Clarabel] {
        let mut s = new_solver(backend, &SolverSettings::default());
        for (what, p) in bad_problems() {
            assert!(
                matches!(validate(&p), Err(Error::InvalidProblem(_))),
                "{what} validates"
            );
            let sol = s.solve(&p, None);
            assert_eq!(
                sol.status,
                SolveStatus::NumericalError,
                "{backend} on {what}"
            );
            assert!(!sol.status.is_usable());
            assert!(sol.u.iter().all(|v| v.is_finite()), "{backend} on {what}");
            assert!(!sol.objective.is_nan());
            // The checkers do not panic on bad data either.
            assert!(!max_constraint_violation(&p, &sol).is_nan());
            assert!(!evaluate_objective(&p, &sol.u, &sol.slack).is_nan());
        }
        // A good problem after bad ones still solves (no poisoned state).
        let p = instances::typical(3, 5);
        assert_eq!(s.solve(&p, None).status, SolveStatus::Solved);
        // A warm start of the wrong length is ignored, not trusted.
        let mut w = s.solve(&p, None);
        w.u.truncate(2);
        assert_eq!(s.solve(&p, Some(&w)).status, SolveStatus::Solved);
    }
    assert_eq!(
        evaluate_objective(&instances::typical(1, 5), &[0.0; 3], &[]),
        f64::INFINITY
    );
}

#[test]
fn iteration_limit_is_reported() {
    for backend in [Backend::Fast, Backend::Clarabel] {
        let settings = SolverSettings {
            max_iterations: 2,
            ..SolverSettings::default()
        };
        let mut s = new_solver(backend, &settings);
        let p = instances::typical(4, 40);
        let sol = s.solve(&p, None);
        assert_eq!(sol.status, SolveStatus::MaxIterations, "{backend}");
        assert!(sol.u.iter().all(|v| v.is_finite()));
        assert!(
            max_constraint_violation(&p, &sol) <= 1e-12,
            "inputs are clamped into bounds"
        );
    }
}

#[test]
fn backend_names_round_trip() {
    for b in [Backend::Clarabel, Backend::Fast] {
        assert_eq!(b.to_string().parse::<Backend>().unwrap(), b);
        let json = serde_json::to_string(&b).unwrap();
        assert_eq!(json, format!("\"{b}\""));
        assert_eq!(serde_json::from_str::<Backend>(&json).unwrap(), b);
    }
    assert_eq!(
        "gurobi".parse::<Backend>(),
        Err(Error::UnknownBackend("gurobi".into()))
    );
    assert_eq!(
        Error::UnknownBackend("gurobi".into()).to_string(),
        "unknown solver backend \"gurobi\" (expected \"clarabel\" or \"fast\")"
    );
    let s: SolverSettings = serde_json::from_str("{\"max_iterations\": 7}").unwrap();
    assert_eq!(s.max_iterations, 7);
    assert_eq!(s.tol_gap_rel, SolverSettings::default().tol_gap_rel);
}
