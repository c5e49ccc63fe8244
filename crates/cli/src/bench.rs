//! `heavyhaul bench`: solver and closed-loop benchmarks as a table (or JSON). Solver rows time
//! both backends on the same real instances, captured from closed-loop runs of the scenario; the
//! closed-loop rows time whole control steps; the scaling rows time one control step of platoons
//! of 4 to 256 trains.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::error::Result;
use heavyhaul::experiments::study::{run_study, StudyConfig};
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::{run, RunSpec};
use heavyhaul::solver::{new_solver, Backend, SolverSettings};
use heavyhaul::solver::{CapturedSolve, HorizonSolution};
use heavyhaul::track::synthetic::{Preset, SyntheticSpec};
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    pub name: String,
    /// `clarabel` or `fast`.
    pub backend: String,
    pub condition: String,
    pub median_s: f64,
    pub p95_s: f64,
    /// The 99th percentile (the tail an on-board controller must answer within).
    pub p99_s: f64,
    /// Median solver iterations (0 where no single solve is timed).
    pub iterations: f64,
    pub samples: usize,
    /// For platoon rows: trains and the median time per train.
    pub trains: usize,
    pub per_train_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub machine: String,
    pub rows: Vec<BenchRow>,
}

#[derive(Debug, Clone, Copy)]
pub struct BenchOptions {
    /// Skip the whole-reproduction row and the Clarabel closed loop, with fewer timing passes
    /// (a quick look).
    pub quick: bool,
}

impl BenchOptions {
    /// Timed passes over the captured instances: a solve's time is the median of its passes,
    /// which are interleaved (pass after pass over all instances) so that a slow stretch of a
    /// shared machine lands in one pass of many instances rather than in all passes of a few.
    /// A row's median and p95 are then over these per-instance medians (a one-off spike of a
    /// single solve no longer reaches the p95).
    fn solve_passes(self) -> usize {
        if self.quick {
            3
        } else {
            5
        }
    }
    /// Runs of the fast 2000-step closed loop (the row is the median run; Clarabel's runs once).
    fn loop_runs(self) -> usize {
        if self.quick {
            1
        } else {
            3
        }
    }
}

fn quantile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

fn row(
    name: &str,
    backend: Backend,
    cond: &str,
    times: &mut [f64],
    iters: &mut [f64],
    trains: usize,
) -> BenchRow {
    let median = quantile(times, 0.5);
    BenchRow {
        name: name.into(),
        backend: backend.to_string(),
        condition: cond.into(),
        median_s: median,
        p95_s: quantile(times, 0.95),
        p99_s: quantile(times, 0.99),
        iterations: if iters.is_empty() {
            0.0
        } else {
            quantile(iters, 0.5)
        },
        samples: times.len(),
        trains,
        per_train_s: if trains > 0 {
            median / trains as f64
        } else {
            0.0
        },
    }
}

/// Real programs of a controller on a condition, with the warm starts they were solved from:
/// every 5th step of a 600-step run.
fn capture(s: &Scenario, c: ControllerKind, cond: RailCondition) -> Result<Vec<CapturedSolve>> {
    let mut spec = RunSpec::new(s, c, cond);
    spec.steps = 600.min(s.steps());
    spec.capture_problems_every = Some(5);
    spec.record_timing = false;
    Ok(run(s, spec)?.captured_problems)
}

/// Times every instance with one backend (one solver object, reused), each solve given the warm
/// start its controller handed over (`warm`) or none, in `passes` interleaved passes; per
/// instance the median of its passes (see [`BenchOptions`]) and its iterations.
fn time_solves(
    problems: &[CapturedSolve],
    backend: Backend,
    warm: bool,
    passes: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut solver = new_solver(backend, &SolverSettings::for_backend(backend));
    fn start(c: &CapturedSolve, warm: bool) -> Option<&HorizonSolution> {
        c.warm_start.as_ref().filter(|_| warm)
    }
    for c in problems.iter().take(3) {
        solver.solve(&c.problem, start(c, warm));
    }
    let passes = passes.max(1);
    let mut samples = vec![Vec::with_capacity(passes); problems.len()];
    let mut iters = Vec::with_capacity(problems.len());
    for pass in 0..passes {
        for (c, own) in problems.iter().zip(&mut samples) {
            let t0 = Instant::now();
            let sol = solver.solve(&c.problem, start(c, warm));
            own.push(t0.elapsed().as_secs_f64());
            if pass == 0 {
                iters.push(sol.iterations as f64);
            }
        }
    }
    let times = samples.iter_mut().map(|own| quantile(own, 0.5)).collect();
    (times, iters)
}

/// A copy of the scenario with `n` trains on a line long enough for them.
fn scaled(s: &Scenario, n: usize, steps: usize) -> Result<Scenario> {
    let mut t = s.clone();
    let gap = s.platoon.time_headway_s * s.platoon.initial_speed_mps
        + s.platoon.standstill_spacing_m
        + s.platoon.train_length_m;
    let start = s.train.length_m() + (n as f64 - 1.0) * gap + 200.0;
    let mut spec = SyntheticSpec::preset(Preset::Gentle);
    spec.length_m = ((start + 3000.0 + steps as f64 * 25.0) / 1000.0).ceil() * 1000.0;
    t.track = spec.build()?;
    t.platoon.trains = n;
    t.platoon.leader_start_m = start;
    Ok(t)
}

pub fn run_benchmarks(s: &Scenario, opts: BenchOptions) -> Result<BenchReport> {
    let mut rows = Vec::new();
    for cond in RailCondition::ALL {
        for (name, c) in [
            ("tube_mpc_solve", ControllerKind::TubeMpc),
            ("mpc_solve", ControllerKind::Mpc),
            ("rpi_tube_mpc_solve", ControllerKind::RpiTubeMpc),
        ] {
            let problems = capture(s, c, cond)?;
            for backend in [Backend::Clarabel, Backend::Fast] {
                let (mut t, mut i) = time_solves(&problems, backend, false, opts.solve_passes());
                rows.push(row(name, backend, cond.name(), &mut t, &mut i, 0));
            }
            // The same programs with the warm start their controller handed over (the shifted
            // previous solution), as the fast path solves them in the closed loop.
            let (mut t, mut i) = time_solves(&problems, Backend::Fast, true, opts.solve_passes());
            rows.push(row(
                &format!("{name}_warm"),
                Backend::Fast,
                cond.name(),
                &mut t,
                &mut i,
                0,
            ));
        }
    }
    // Whole control steps of the default platoon, and the whole 2000-step run.
    for backend in [Backend::Fast, Backend::Clarabel] {
        if opts.quick && backend == Backend::Clarabel {
            continue;
        }
        let mut sc = s.clone();
        sc.control.solver = backend;
        // RunSpec records timing by default: the per-step times come from it. The fast loop
        // runs `loop_runs` times and the median run is reported (runs are byte-identical but for
        // their timing).
        let runs = if backend == Backend::Fast {
            opts.loop_runs()
        } else {
            1
        };
        let mut timed = Vec::with_capacity(runs);
        for _ in 0..runs {
            let spec = RunSpec::new(&sc, ControllerKind::TubeMpc, RailCondition::Dry);
            let t0 = Instant::now();
            let r = run(&sc, spec)?;
            timed.push((t0.elapsed().as_secs_f64(), r));
        }
        timed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (total, r) = timed.swap_remove(timed.len() / 2);
        let mut steps = r.step_times_s.clone();
        rows.push(row(
            "control_step",
            backend,
            "dry",
            &mut steps,
            &mut [],
            sc.platoon.trains,
        ));
        let mut worst = worst_follower_steps(&r);
        rows.push(row(
            &format!("closed_loop_{}_steps_p99_step", r.step_times_s.len()),
            backend,
            "dry",
            &mut worst,
            &mut [],
            0,
        ));
        rows.push(BenchRow {
            name: format!("closed_loop_{}_steps", r.step_times_s.len()),
            backend: backend.to_string(),
            condition: "dry".into(),
            median_s: total,
            p95_s: total,
            p99_s: total,
            iterations: 0.0,
            samples: 1,
            trains: sc.platoon.trains,
            per_train_s: 0.0,
        });
    }
    rows.push(multi_mass_loop(s, opts)?);
    // Scaling of one control step with the platoon size.
    for n in [4usize, 16, 64, 256] {
        let steps = 30;
        let sc = scaled(s, n, steps)?;
        let mut spec = RunSpec::new(&sc, ControllerKind::TubeMpc, RailCondition::Dry);
        spec.steps = steps;
        let r = run(&sc, spec)?;
        let mut t: Vec<f64> = r.step_times_s[5..].to_vec();
        rows.push(row(
            &format!("platoon_step_{n}_trains"),
            sc.control.solver,
            "dry",
            &mut t,
            &mut [],
            n,
        ));
    }
    if !opts.quick {
        let t0 = Instant::now();
        run_study(
            s,
            StudyConfig {
                progress: Default::default(),
                ..Default::default()
            },
        )?;
        let total = t0.elapsed().as_secs_f64();
        rows.push(BenchRow {
            name: "reproduce".into(),
            backend: s.control.solver.to_string(),
            condition: "all".into(),
            median_s: total,
            p95_s: total,
            p99_s: total,
            iterations: 0.0,
            samples: 1,
            trains: s.platoon.trains,
            per_train_s: 0.0,
        });
    }
    Ok(BenchReport {
        machine: crate::report::machine_description(),
        rows,
    })
}

/// Per control step of a run, the longest follower solve: the step's critical path when the
/// followers solve in parallel (each on its own on-board computer).
fn worst_follower_steps(r: &heavyhaul::sim::RunResult) -> Vec<f64> {
    let mut worst = vec![0.0f64; r.step_times_s.len()];
    for w in r.rows.iter().filter(|w| w.train > 1) {
        if let Some(slot) = worst.get_mut(w.step) {
            *slot = slot.max(w.solve_time_s);
        }
    }
    worst
}

/// The fast closed loop on the multi-mass plant (its target: at most 5× the rigid
/// `closed_loop_2000_steps` row of the same bench run), the median of `loop_runs` runs.
fn multi_mass_loop(s: &Scenario, opts: BenchOptions) -> Result<BenchRow> {
    let mut sc = s.clone();
    sc.control.solver = Backend::Fast;
    sc.plant.model = heavyhaul::scenario::PlantModel::MultiMass;
    let mut times = Vec::with_capacity(opts.loop_runs());
    let mut steps = 0;
    for _ in 0..opts.loop_runs() {
        let spec = RunSpec::new(&sc, ControllerKind::TubeMpc, RailCondition::Dry);
        let t0 = Instant::now();
        let r = run(&sc, spec)?;
        times.push(t0.elapsed().as_secs_f64());
        steps = r.step_times_s.len();
    }
    let median = quantile(&mut times, 0.5);
    Ok(BenchRow {
        name: format!("closed_loop_{steps}_steps_multi_mass"),
        backend: Backend::Fast.to_string(),
        condition: "dry".into(),
        median_s: median,
        p95_s: median,
        p99_s: median,
        iterations: 0.0,
        samples: opts.loop_runs(),
        trains: sc.platoon.trains,
        per_train_s: 0.0,
    })
}

/// The report as a terminal table.
pub fn table(r: &BenchReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "machine: {}", r.machine);
    let _ = writeln!(
        s,
        "{:<34} {:<9} {:<5} {:>12} {:>12} {:>12} {:>8} {:>8} {:>13}",
        "benchmark", "backend", "rail", "median", "p95", "p99", "iters", "samples", "per train"
    );
    let fmt = |x: f64| {
        if x >= 1.0 {
            format!("{x:.2} s")
        } else if x >= 1e-3 {
            format!("{:.2} ms", x * 1e3)
        } else {
            format!("{:.1} µs", x * 1e6)
        }
    };
    for row in &r.rows {
        let _ = writeln!(
            s,
            "{:<34} {:<9} {:<5} {:>12} {:>12} {:>12} {:>8.1} {:>8} {:>13}",
            row.name,
            row.backend,
            row.condition,
            fmt(row.median_s),
            fmt(row.p95_s),
            fmt(row.p99_s),
            row.iterations,
            row.samples,
            if row.trains > 0 && row.per_train_s > 0.0 {
                fmt(row.per_train_s)
            } else {
                "-".into()
            }
        );
    }
    // The tail of a step's critical path against its median.
    for row in r.rows.iter().filter(|x| x.name.ends_with("_p99_step")) {
        let _ = writeln!(
            s,
            "worst follower step, {}: p99 {:.1}× its median",
            row.backend,
            row.p99_s / row.median_s
        );
    }
    // Speed-ups of the fast path on the same instances.
    for name in ["tube_mpc_solve", "mpc_solve"] {
        for cond in ["dry", "wet", "snow"] {
            let find = |b: &str| {
                r.rows
                    .iter()
                    .find(|x| x.name == name && x.backend == b && x.condition == cond)
                    .map(|x| x.median_s)
            };
            if let (Some(c), Some(f)) = (find("clarabel"), find("fast")) {
                let _ = writeln!(
                    s,
                    "speed-up of fast over clarabel, {name} {cond}: {:.1}×",
                    c / f
                );
            }
        }
    }
    s
}
