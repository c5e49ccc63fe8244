//! One solve of a typical n = 40 horizon program with each backend, and cold vs warm start of
//! the fast backend on the next receding-horizon step.
//!
//! `cargo bench --bench solvers` (criterion reports the median and its confidence interval).

use criterion::{criterion_group, criterion_main, Criterion};
use heavyhaul_solver::{
    instances, new_solver, Backend, HorizonProblem, HorizonSolution, SolveStatus, SolverSettings,
};
use std::hint::black_box;
use std::time::Duration;

/// The typical instance used for the headline numbers (a median case: 11 fast iterations).
const SEED: u64 = 0;
const N: usize = 40;

/// The next step of a receding-horizon loop: start from the plan's x₁ (slightly disturbed), data
/// shifted by one stage, and the previous plan shifted by one stage as the warm start.
fn next_step(p: &HorizonProblem, sol: &HorizonSolution) -> (HorizonProblem, HorizonSolution) {
    let mut q = p.clone();
    q.x0 = [sol.x[1][0] + 0.05, sol.x[1][1] - 0.01];
    q.affine.rotate_left(1);
    q.reference.rotate_left(1);
    let mut guess = sol.clone();
    guess.u.rotate_left(1);
    let n = guess.u.len();
    guess.u[n - 1] = guess.u[n - 2];
    (q, guess)
}

fn bench_backends(c: &mut Criterion) {
    let settings = SolverSettings::default();
    let p = instances::typical(SEED, N);
    let mix: Vec<HorizonProblem> = (0..20).map(|s| instances::typical(s, N)).collect();

    let mut g = c.benchmark_group("solve_n40");
    g.sample_size(50).measurement_time(Duration::from_secs(6));
    let mut fast = new_solver(Backend::Fast, &settings);
    assert_eq!(fast.solve(&p, None).status, SolveStatus::Solved);
    g.bench_function("fast", |b| b.iter(|| fast.solve(black_box(&p), None)));
    let mut k = 0;
    g.bench_function("fast_mix20", |b| {
        b.iter(|| {
            k = (k + 1) % mix.len();
            fast.solve(black_box(&mix[k]), None)
        })
    });
    g.sample_size(20).measurement_time(Duration::from_secs(10));
    let mut clarabel = new_solver(Backend::Clarabel, &settings);
    assert_eq!(clarabel.solve(&p, None).status, SolveStatus::Solved);
    g.bench_function("clarabel", |b| {
        b.iter(|| clarabel.solve(black_box(&p), None))
    });
    g.bench_function("clarabel_mix20", |b| {
        b.iter(|| {
            k = (k + 1) % mix.len();
            clarabel.solve(black_box(&mix[k]), None)
        })
    });
    g.finish();
}

fn bench_warm_start(c: &mut Criterion) {
    let cold_settings = SolverSettings {
        warm_start: false,
        ..SolverSettings::default()
    };
    let warm_settings = SolverSettings::default();
    let mut cold = new_solver(Backend::Fast, &cold_settings);
    let mut warm = new_solver(Backend::Fast, &warm_settings);
    // The next receding-horizon step of 20 typical instances, with the shifted plans.
    let steps: Vec<(HorizonProblem, HorizonSolution)> = (0..20)
        .map(|s| {
            let p = instances::typical(s, N);
            let first = cold.solve(&p, None);
            next_step(&p, &first)
        })
        .collect();
    let (mut ic, mut iw) = (0, 0);
    for (q, guess) in &steps {
        let a = cold.solve(q, None);
        let b = warm.solve(q, Some(guess));
        assert!((a.u[0] - b.u[0]).abs() < 1e-6);
        ic += a.iterations;
        iw += b.iterations;
    }
    println!("next steps: cold {ic} iterations, warm {iw} iterations (20 instances)");

    let mut g = c.benchmark_group("fast_next_step_n40_mix20");
    g.sample_size(50).measurement_time(Duration::from_secs(6));
    let mut k = 0;
    g.bench_function("cold", |bch| {
        bch.iter(|| {
            k = (k + 1) % steps.len();
            cold.solve(black_box(&steps[k].0), None)
        })
    });
    g.bench_function("warm", |bch| {
        bch.iter(|| {
            k = (k + 1) % steps.len();
            let (q, guess) = &steps[k];
            warm.solve(black_box(q), Some(black_box(guess)))
        })
    });
    g.finish();
}

criterion_group!(benches, bench_backends, bench_warm_start);
criterion_main!(benches);
