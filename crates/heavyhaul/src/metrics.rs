//! Run metrics (SPEC §9), each with its window: tube statistics (Table 4), leader-referenced and
//! adjacent tracking errors (Table 5), solve times (Table 6), forces, limits and spacing
//! (Table 7), and the counts of safety, actuator and solver events.

use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::sim::record::Row;
use crate::sim::{RunCounters, RunResult};
use serde::Serialize;

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct MinMaxMean {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
}

impl MinMaxMean {
    pub fn of(xs: &[f64]) -> Self {
        if xs.is_empty() {
            return MinMaxMean::default();
        }
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for &x in xs {
            lo = lo.min(x);
            hi = hi.max(x);
            sum += x;
        }
        MinMaxMean {
            min: lo,
            max: hi,
            mean: sum / xs.len() as f64,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct TrackingErrors {
    pub max_speed_error_mps: f64,
    pub mean_speed_error_mps: f64,
    pub max_spacing_error_m: f64,
    pub mean_spacing_error_m: f64,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FollowerMetrics {
    pub train: usize,
    pub spacing_tube_violation_rate: f64,
    pub speed_tube_violation_rate: f64,
    pub max_spacing_tube_ratio: f64,
    pub max_speed_tube_ratio: f64,
    /// Largest |s̃| over any window of n_p steps started with s̃ reset to zero, over the bound.
    pub max_windowed_spacing_tube_ratio: f64,
    pub min_spacing_m: f64,
    pub max_traction_kn: f64,
    pub max_braking_kn: f64,
    pub leader_referenced: TrackingErrors,
    pub solve_time_s: MinMaxMean,
    pub safety_violations: usize,
    pub solver_fallbacks: usize,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Window {
    pub start_s: f64,
    pub end_s: f64,
    pub samples_per_train: usize,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    pub controller: ControllerKind,
    pub condition: RailCondition,
    pub rho: f64,
    pub seed: u64,
    pub eta_mps2: f64,
    pub tube_bound_spacing_m: f64,
    pub tube_bound_speed_mps: f64,
    pub adhesion_force_limit_kn: f64,
    pub window: Window,
    pub followers: Vec<FollowerMetrics>,
    pub leader_referenced: TrackingErrors,
    pub adjacent: TrackingErrors,
    pub solve_time_s: SolveTimes,
    pub min_spacing_m: f64,
    pub max_traction_kn: f64,
    pub max_braking_kn: f64,
    pub safety_violations: usize,
    pub speed_limit_violations: usize,
    pub actuator_violations: usize,
    pub solver_fallbacks: usize,
    pub solver_failures: usize,
    /// Solves with a non-zero slack on a softened state or terminal constraint.
    pub softened_constraint_steps: usize,
    pub counters: RunCounters,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SolveTimes {
    /// Over every follower solve.
    pub per_train: MinMaxMean,
    /// Sum over followers at each step.
    pub per_group_step: MinMaxMean,
    pub mean_iterations: f64,
}

const SLACK_TOL: f64 = 1e-6;

fn accumulate(errs: &mut (f64, f64, f64, f64, usize), ds: f64, dv: f64) {
    errs.0 = errs.0.max(dv.abs());
    errs.1 += dv.abs();
    errs.2 = errs.2.max(ds.abs());
    errs.3 += ds.abs();
    errs.4 += 1;
}

fn finish(e: (f64, f64, f64, f64, usize)) -> TrackingErrors {
    let n = e.4.max(1) as f64;
    TrackingErrors {
        max_speed_error_mps: e.0,
        mean_speed_error_mps: e.1 / n,
        max_spacing_error_m: e.2,
        mean_spacing_error_m: e.3 / n,
    }
}

/// Computes the metrics of a run.
pub fn compute(run: &RunResult, steady_state_start_s: f64) -> Metrics {
    let n = run.trains;
    let rows = &run.rows;
    let steps = rows.len() / n.max(1);
    let by = |k: usize, j: usize| -> &Row { &rows[k * n + j] };
    let tube = &run.design.tube;
    let has_tube = run.spec.controller == crate::control::ControllerKind::TubeMpc;
    let in_window = |r: &Row| r.time_s >= steady_state_start_s - 1e-9;
    let samples = (0..steps).filter(|&k| in_window(by(k, 0))).count();
    let horizon = tube.horizon_steps.max(1);

    let mut followers = Vec::new();
    let mut all_lr = (0.0, 0.0, 0.0, 0.0, 0);
    let mut all_adj = (0.0, 0.0, 0.0, 0.0, 0);
    let mut all_solve = Vec::new();
    for j in 1..n {
        let mut lr = (0.0, 0.0, 0.0, 0.0, 0);
        let (mut s_viol, mut v_viol, mut s_ratio, mut v_ratio, mut win_ratio) =
            (0usize, 0usize, 0.0f64, 0.0f64, 0.0f64);
        let mut solve = Vec::new();
        let (mut min_gap, mut max_t, mut max_b, mut safety, mut fallbacks) =
            (f64::INFINITY, 0.0f64, 0.0f64, 0usize, 0usize);
        for k in 0..steps {
            let r = by(k, j);
            min_gap = min_gap.min(r.gap_m);
            max_t = max_t.max(r.traction_kn);
            max_b = max_b.max(r.braking_kn);
            safety += usize::from(r.safety_violation);
            fallbacks += usize::from(!r.fallback.is_empty());
            if !r.solver_status.is_empty() {
                solve.push(r.solve_time_s);
            }
            if !in_window(r) {
                continue;
            }
            accumulate(&mut lr, r.delta_s_m, r.delta_v_mps);
            accumulate(&mut all_lr, r.delta_s_m, r.delta_v_mps);
            let p = by(k, j - 1);
            let (pds, pdv) = if j == 1 {
                (0.0, 0.0)
            } else {
                (p.delta_s_m, p.delta_v_mps)
            };
            accumulate(&mut all_adj, r.delta_s_m - pds, r.delta_v_mps - pdv);
            if has_tube {
                let rs = r.tube_error_s_m.abs() / tube.spacing_bound_m.max(1e-300);
                let rv = r.tube_error_v_mps.abs() / tube.speed_bound_mps.max(1e-300);
                s_viol += usize::from(rs > 1.0);
                v_viol += usize::from(rv > 1.0);
                s_ratio = s_ratio.max(rs);
                v_ratio = v_ratio.max(rv);
                // Windowed spacing error: s̃(k) − s̃(k0) for k0 = k − m, m ≤ n_p.
                if k >= horizon {
                    for m in 1..=horizon {
                        let d = (r.tube_error_s_m - by(k - m, j).tube_error_s_m).abs();
                        win_ratio = win_ratio.max(d / tube.spacing_bound_m.max(1e-300));
                    }
                }
            }
        }
        let denom = samples.max(1) as f64;
        all_solve.extend_from_slice(&solve);
        followers.push(FollowerMetrics {
            train: j + 1,
            spacing_tube_violation_rate: s_viol as f64 / denom,
            speed_tube_violation_rate: v_viol as f64 / denom,
            max_spacing_tube_ratio: s_ratio,
            max_speed_tube_ratio: v_ratio,
            max_windowed_spacing_tube_ratio: win_ratio,
            min_spacing_m: min_gap,
            max_traction_kn: max_t,
            max_braking_kn: max_b,
            leader_referenced: finish(lr),
            solve_time_s: MinMaxMean::of(&solve),
            safety_violations: safety,
            solver_fallbacks: fallbacks,
        });
    }
    let group: Vec<f64> = (0..steps)
        .filter(|&k| (1..n).any(|j| !by(k, j).solver_status.is_empty()))
        .map(|k| (1..n).map(|j| by(k, j).solve_time_s).sum())
        .collect();
    let iters: Vec<f64> = rows
        .iter()
        .filter(|r| !r.solver_status.is_empty())
        .map(|r| r.solve_iterations as f64)
        .collect();
    let f = &followers;
    Metrics {
        controller: run.spec.controller,
        condition: run.spec.condition,
        rho: run.rho,
        seed: run.seed,
        eta_mps2: run.design.eta_mps2,
        tube_bound_spacing_m: tube.spacing_bound_m,
        tube_bound_speed_mps: tube.speed_bound_mps,
        adhesion_force_limit_kn: run.nominal_adhesion_force_kn,
        window: Window {
            start_s: steady_state_start_s,
            end_s: rows.last().map_or(0.0, |r| r.time_s),
            samples_per_train: samples,
        },
        leader_referenced: finish(all_lr),
        adjacent: finish(all_adj),
        solve_time_s: SolveTimes {
            per_train: MinMaxMean::of(&all_solve),
            per_group_step: MinMaxMean::of(&group),
            mean_iterations: if iters.is_empty() {
                0.0
            } else {
                iters.iter().sum::<f64>() / iters.len() as f64
            },
        },
        min_spacing_m: f
            .iter()
            .map(|x| x.min_spacing_m)
            .fold(f64::INFINITY, f64::min),
        max_traction_kn: f.iter().map(|x| x.max_traction_kn).fold(0.0, f64::max),
        max_braking_kn: f.iter().map(|x| x.max_braking_kn).fold(0.0, f64::max),
        safety_violations: rows.iter().filter(|r| r.safety_violation).count(),
        speed_limit_violations: rows.iter().filter(|r| r.speed_limit_violation).count(),
        actuator_violations: rows.iter().filter(|r| r.actuator_violation).count(),
        solver_fallbacks: rows.iter().filter(|r| !r.fallback.is_empty()).count(),
        solver_failures: rows
            .iter()
            .filter(|r| {
                !r.solver_status.is_empty()
                    && r.solver_status != "solved"
                    && r.solver_status != "almost_solved"
            })
            .count(),
        softened_constraint_steps: rows.iter().filter(|r| r.max_slack > SLACK_TOL).count(),
        counters: run.counters.clone(),
        followers,
    }
}
