//! Run metrics (docs/method.md §9), each with its window: tube statistics (Table 4), leader-referenced and
//! adjacent tracking errors (Table 5), solve times (Table 6), forces, limits and spacing
//! (Table 7), and the counts of safety, actuator and solver events.

use crate::adhesion::RailCondition;
use crate::control::design::tube::Tube;
use crate::control::follower::SOFTENED_SLACK;
use crate::control::ControllerKind;
use crate::sim::adaptation::TrainAdaptation;
use crate::sim::record::Row;
use crate::sim::{RunCounters, RunResult};
use crate::solver::SolveStatus;
use serde::Serialize;

mod formation;
pub use formation::{GapPlanDeviation, Trip, FORMATION_LOST_M};

/// Minimum, maximum and mean of a set of samples (all zero when there are none).
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct MinMaxMean {
    /// Smallest sample.
    pub min: f64,
    /// Largest sample.
    pub max: f64,
    /// Arithmetic mean of the samples.
    pub mean: f64,
}

impl MinMaxMean {
    /// The statistics of `xs`; all zero for an empty slice.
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

/// Maximum and mean absolute tracking errors over the statistics window (Table 5): of one
/// follower, or pooled over every follower sample of the platoon.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct TrackingErrors {
    /// Largest |speed error| over the window, m/s.
    pub max_speed_error_mps: f64,
    /// Mean |speed error| over the window, m/s.
    pub mean_speed_error_mps: f64,
    /// Largest |spacing error| over the window, m.
    pub max_spacing_error_m: f64,
    /// Mean |spacing error| over the window, m.
    pub mean_spacing_error_m: f64,
}

/// One follower's metrics. Tube statistics and tracking errors are over the statistics window;
/// spacing, forces, solve times and counts over the whole run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FollowerMetrics {
    /// The follower, 2 ..= N (train 1 is the leader).
    pub train: usize,
    /// Share of window samples with |s̃| above the spacing bound, in [0, 1] (0 without a tube).
    pub spacing_tube_violation_rate: f64,
    /// Share of window samples with |ṽ| above the speed bound, in [0, 1] (0 without a tube).
    pub speed_tube_violation_rate: f64,
    /// Largest |s̃|/spacing bound over the window (the gauge in Z for the RPI controller); above 1
    /// is a violation.
    pub max_spacing_tube_ratio: f64,
    /// Largest |ṽ|/speed bound over the window (the gauge in Z for the RPI controller); above 1
    /// is a violation.
    pub max_speed_tube_ratio: f64,
    /// Largest |s̃| over any window of n_p steps started with s̃ reset to zero, over the bound.
    pub max_windowed_spacing_tube_ratio: f64,
    /// Smallest gap from the predecessor's tail to this train's head over the whole run, m.
    pub min_spacing_m: f64,
    /// Largest applied traction force over the whole run, kN.
    pub max_traction_kn: f64,
    /// Largest applied braking-force magnitude over the whole run, kN.
    pub max_braking_kn: f64,
    /// Errors Δs_i, Δv_i against the leader over the window.
    pub leader_referenced: TrackingErrors,
    /// Its gap against the planned gap over the window.
    #[serde(flatten)]
    pub gap_plan: GapPlanDeviation,
    /// Wall-clock time of this follower's solves over the whole run, s.
    pub solve_time_s: MinMaxMean,
    /// Steps of the whole run with the gap below the safety spacing (25).
    pub safety_violations: usize,
    /// Steps of the whole run at which a fallback replaced a failed solve.
    pub solver_fallbacks: usize,
}

/// The statistics window: from the end of the initial transient to the end of the run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Window {
    /// Start of the window, s (`[metrics] steady_state_start_s`, 60 s by default).
    pub start_s: f64,
    /// Time of the run's last step, s.
    pub end_s: f64,
    /// Steps of one train inside the window.
    pub samples_per_train: usize,
}

/// The metrics of one run (docs/method.md §9). Tube statistics and tracking errors are over
/// [`Metrics::window`]; spacing, forces, solve times and counts over the whole run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    /// The followers' controller.
    pub controller: ControllerKind,
    /// The run's rail condition.
    pub condition: RailCondition,
    /// Ratio ρ of the actual disturbance bound to the design's η.
    pub rho: f64,
    /// Seed of the run's random streams.
    pub seed: u64,
    /// The design's disturbance bound η, m/s².
    pub eta_mps2: f64,
    /// The tube's spacing bound the ratios are taken against, m (the RPI tube's box for
    /// `rpi-tube-mpc`).
    pub tube_bound_spacing_m: f64,
    /// The tube's speed bound the ratios are taken against, m/s.
    pub tube_bound_speed_mps: f64,
    /// Adhesion force limit μ0·M_μ·g of the rail condition, kN.
    pub adhesion_force_limit_kn: f64,
    /// The statistics window used.
    pub window: Window,
    /// One entry per follower, train 2 first.
    pub followers: Vec<FollowerMetrics>,
    /// Per train, leader first, when the run met a rail-condition zone or switched a design:
    /// its estimates, designs and zone entries.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub adaptation: Vec<TrainAdaptation>,
    /// Leader-referenced errors Δs_i, Δv_i, pooled over the followers and the window.
    pub leader_referenced: TrackingErrors,
    /// Adjacent-train errors Δs_i − Δs_{i−1}, Δv_i − Δv_{i−1}, pooled over the followers and the
    /// window.
    pub adjacent: TrackingErrors,
    /// Every follower's gap against the planned gap, pooled over the followers and the window.
    #[serde(flatten)]
    pub gap_plan: GapPlanDeviation,
    /// The planned gap opening averaged over the followers and the window, m: what the plan
    /// gave up of the formation's capacity.
    pub mean_gap_opening_m: f64,
    /// How far each train got.
    pub trip: Trip,
    /// Solve-time statistics over the whole run (Table 6).
    pub solve_time_s: SolveTimes,
    /// Smallest tail-to-head gap of any follower over the whole run, m.
    pub min_spacing_m: f64,
    /// Largest traction force of any follower over the whole run, kN.
    pub max_traction_kn: f64,
    /// Largest braking-force magnitude of any follower over the whole run, kN.
    pub max_braking_kn: f64,
    /// Rows (every train, whole run) with the gap below the safety spacing (25).
    pub safety_violations: usize,
    /// Rows (every train, whole run) with the speed above the line limit.
    pub speed_limit_violations: usize,
    /// Rows (every train, whole run) whose command left U(μ0, v) or whose applied force exceeded
    /// the traction or braking limit under the actual adhesion.
    pub actuator_violations: usize,
    /// Rows (whole run) at which a fallback replaced a failed solve.
    pub solver_fallbacks: usize,
    /// Solves (whole run) that ended neither solved nor almost solved.
    pub solver_failures: usize,
    /// Solves with a non-zero slack on a softened state or terminal constraint.
    pub softened_constraint_steps: usize,
    /// The same inside the statistics window (`window.start_s` on): recursive feasibility
    /// after the initial transient.
    pub softened_constraint_steps_in_window: usize,
    /// RPI solves whose terminal set was centred on an artificial reference (the formation's
    /// out of reach), over the run and inside the window.
    pub artificial_reference_steps: usize,
    /// The same inside the window.
    pub artificial_reference_steps_in_window: usize,
    /// The largest tube gauge over every follower step of the run, the transient included
    /// (the RPI controller's polygon; 0 for the others, which report none).
    pub max_tube_gauge: f64,
    /// The run's event counters (string infeasibility, messages, safety filter, air brake, ...).
    pub counters: RunCounters,
    /// Per train, leader first, on the multi-mass plant (empty on the rigid one): the coupler
    /// force extremes over the whole run and the steps over the limit.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub couplers: Vec<CouplerMetrics>,
}

/// One train's coupler forces over a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CouplerMetrics {
    /// The train, 1 = the leader.
    pub train: usize,
    /// Largest coupler tension over the run, kN.
    pub max_tension_kn: f64,
    /// The consist vehicle (1 = the locomotive) ahead of that coupler, and when.
    pub max_tension_index: usize,
    /// When that tension occurred, s.
    pub max_tension_time_s: f64,
    /// As a positive magnitude.
    pub max_compression_kn: f64,
    /// The consist vehicle (1 = the locomotive) ahead of the most compressed coupler.
    pub max_compression_index: usize,
    /// When that compression occurred, s.
    pub max_compression_time_s: f64,
    /// The coupler force limit of the multi-mass plant, kN.
    pub coupler_force_limit_kn: f64,
    /// Steps in which some coupler's tension or compression exceeded the limit.
    pub coupler_over_limit_steps: usize,
}

/// The coupler metrics of every train of a multi-mass run (empty otherwise).
fn coupler_metrics(s: &Samples, limit_kn: Option<f64>) -> Vec<CouplerMetrics> {
    let Some(limit_kn) = limit_kn else {
        return Vec::new();
    };
    (0..s.trains)
        .map(|j| {
            let mut m = CouplerMetrics {
                train: j + 1,
                max_tension_kn: 0.0,
                max_tension_index: 0,
                max_tension_time_s: 0.0,
                max_compression_kn: 0.0,
                max_compression_index: 0,
                max_compression_time_s: 0.0,
                coupler_force_limit_kn: limit_kn,
                coupler_over_limit_steps: 0,
            };
            for k in 0..s.steps {
                let r = s.at(k, j);
                let tension = r.coupler_force_max_tension_kn.unwrap_or(0.0);
                let compression = r.coupler_force_max_compression_kn.unwrap_or(0.0);
                if tension > m.max_tension_kn {
                    m.max_tension_kn = tension;
                    m.max_tension_index = r.coupler_max_tension_index.unwrap_or(0);
                    m.max_tension_time_s = r.time_s;
                }
                if compression > m.max_compression_kn {
                    m.max_compression_kn = compression;
                    m.max_compression_index = r.coupler_max_compression_index.unwrap_or(0);
                    m.max_compression_time_s = r.time_s;
                }
                m.coupler_over_limit_steps += usize::from(tension.max(compression) > limit_kn);
            }
            m
        })
        .collect()
}

/// Solve-time statistics of the followers' solvers over the whole run (Table 6), s.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SolveTimes {
    /// Over every follower solve.
    pub per_train: MinMaxMean,
    /// Sum over followers at each step.
    pub per_group_step: MinMaxMean,
    /// Mean solver iterations per solve.
    pub mean_iterations: f64,
}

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

/// The rows of a run indexed by step and train, with the steady-state window.
struct Samples<'a> {
    rows: &'a [Row],
    trains: usize,
    steps: usize,
    window_start_s: f64,
}

impl<'a> Samples<'a> {
    fn new(run: &'a RunResult, window_start_s: f64) -> Self {
        let trains = run.trains;
        Samples {
            rows: &run.rows,
            trains,
            steps: run.rows.len() / trains.max(1),
            window_start_s,
        }
    }

    /// Train `j` (0 = leader) at step `k`.
    fn at(&self, k: usize, j: usize) -> &'a Row {
        &self.rows[k * self.trains + j]
    }

    fn in_window(&self, r: &Row) -> bool {
        r.time_s >= self.window_start_s - 1e-9
    }

    /// Steps of one train inside the window.
    fn window_len(&self) -> usize {
        (0..self.steps)
            .filter(|&k| self.in_window(self.at(k, 0)))
            .count()
    }

    /// Steps of follower `j` inside the window.
    fn window_rows(&self, j: usize) -> impl Iterator<Item = (usize, &'a Row)> + '_ {
        (0..self.steps)
            .map(move |k| (k, self.at(k, j)))
            .filter(|(_, r)| self.in_window(r))
    }
}

/// Computes the metrics of a run.
pub fn compute(run: &RunResult, steady_state_start_s: f64) -> Metrics {
    let s = Samples::new(run, steady_state_start_s);
    let polygon = run.spec.controller == crate::control::ControllerKind::RpiTubeMpc;
    let rpi_tube = run.design.rpi.as_ref().ok().map(|d| d.tube);
    let tube = match (polygon, &rpi_tube) {
        (true, Some(t)) => t,
        _ => &run.design.tube,
    };
    let has_tube = run.spec.controller.has_tube();
    let samples = s.window_len();
    let (per_follower_gap_plan, gap_plan) = formation::gap_plan_deviation(&s);
    let followers: Vec<FollowerMetrics> = (1..s.trains)
        .zip(per_follower_gap_plan)
        .map(|(j, gap_plan)| {
            let tube = has_tube.then_some((tube, polygon));
            follower_metrics(&s, j, tube, samples, gap_plan)
        })
        .collect();
    let (leader_referenced, adjacent) = platoon_tracking_errors(&s);
    let counts = EventCounts::of(s.rows);
    let in_window =
        |event: fn(&Row) -> bool| s.rows.iter().filter(|r| s.in_window(r) && event(r)).count();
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
            end_s: s.rows.last().map_or(0.0, |r| r.time_s),
            samples_per_train: samples,
        },
        leader_referenced,
        adjacent,
        gap_plan,
        mean_gap_opening_m: formation::mean_gap_opening_m(&s),
        trip: formation::trip(&s),
        solve_time_s: solve_times(&s),
        min_spacing_m: f
            .iter()
            .map(|x| x.min_spacing_m)
            .fold(f64::INFINITY, f64::min),
        max_traction_kn: f.iter().map(|x| x.max_traction_kn).fold(0.0, f64::max),
        max_braking_kn: f.iter().map(|x| x.max_braking_kn).fold(0.0, f64::max),
        safety_violations: counts.safety_violations,
        speed_limit_violations: counts.speed_limit_violations,
        actuator_violations: counts.actuator_violations,
        solver_fallbacks: counts.solver_fallbacks,
        solver_failures: counts.solver_failures,
        softened_constraint_steps: counts.softened_constraint_steps,
        softened_constraint_steps_in_window: in_window(softened),
        artificial_reference_steps: counts.artificial_reference_steps,
        artificial_reference_steps_in_window: in_window(|r| r.artificial_reference),
        max_tube_gauge: s
            .rows
            .iter()
            .filter(|r| r.train > 1)
            .map(|r| r.tube_gauge)
            .fold(0.0, f64::max),
        counters: run.counters.clone(),
        followers,
        adaptation: adaptation_of(run),
        couplers: coupler_metrics(&s, run.coupler_force_limit_kn),
    }
}

/// The per-train adaptation record of a run that met a zone or switched a design (empty
/// otherwise, so that runs without zones keep their metrics).
fn adaptation_of(run: &RunResult) -> Vec<TrainAdaptation> {
    let any = run
        .adaptation
        .iter()
        .any(|a| !a.entries.is_empty() || !a.switches.is_empty());
    if any {
        run.adaptation.clone()
    } else {
        Vec::new()
    }
}

/// The metrics of follower `j`; `tube` is `None` for controllers without one, and says whether
/// the tube is the RPI polygon.
fn follower_metrics(
    s: &Samples,
    j: usize,
    tube: Option<(&Tube, bool)>,
    samples: usize,
    gap_plan: GapPlanDeviation,
) -> FollowerMetrics {
    let rows = || (0..s.steps).map(|k| s.at(k, j));
    let solve: Vec<f64> = follower_solve_times(s, j).collect();
    let tube_stats = tube.map_or_else(FollowerTubeStats::default, |(t, polygon)| {
        follower_tube_stats(s, j, t, polygon)
    });
    let denom = samples.max(1) as f64;
    FollowerMetrics {
        train: j + 1,
        spacing_tube_violation_rate: tube_stats.spacing_violations as f64 / denom,
        speed_tube_violation_rate: tube_stats.speed_violations as f64 / denom,
        max_spacing_tube_ratio: tube_stats.max_spacing_ratio,
        max_speed_tube_ratio: tube_stats.max_speed_ratio,
        max_windowed_spacing_tube_ratio: tube_stats.max_windowed_spacing_ratio,
        min_spacing_m: rows().map(|r| r.gap_m).fold(f64::INFINITY, f64::min),
        max_traction_kn: rows().map(|r| r.traction_kn).fold(0.0, f64::max),
        max_braking_kn: rows().map(|r| r.braking_kn).fold(0.0, f64::max),
        leader_referenced: follower_tracking_errors(s, j),
        gap_plan,
        solve_time_s: MinMaxMean::of(&solve),
        safety_violations: rows().filter(|r| r.safety_violation).count(),
        solver_fallbacks: rows().filter(|r| r.fallback.is_some()).count(),
    }
}

/// Solve times of follower `j` at the steps it solved, over the whole run.
fn follower_solve_times<'a>(s: &'a Samples, j: usize) -> impl Iterator<Item = f64> + 'a {
    (0..s.steps)
        .map(move |k| s.at(k, j))
        .filter(|r| r.solver_status.is_some())
        .map(|r| r.solve_time_s)
}

/// Leader-referenced tracking errors of follower `j` over the window.
fn follower_tracking_errors(s: &Samples, j: usize) -> TrackingErrors {
    let mut errs = (0.0, 0.0, 0.0, 0.0, 0);
    for (_, r) in s.window_rows(j) {
        accumulate(&mut errs, r.delta_s_m, r.delta_v_mps);
    }
    finish(errs)
}

/// Leader-referenced and adjacent (to the train ahead) tracking errors over every follower.
fn platoon_tracking_errors(s: &Samples) -> (TrackingErrors, TrackingErrors) {
    let mut leader_referenced = (0.0, 0.0, 0.0, 0.0, 0);
    let mut adjacent = (0.0, 0.0, 0.0, 0.0, 0);
    for j in 1..s.trains {
        for (k, r) in s.window_rows(j) {
            accumulate(&mut leader_referenced, r.delta_s_m, r.delta_v_mps);
            let p = s.at(k, j - 1);
            let (pds, pdv) = if j == 1 {
                (0.0, 0.0)
            } else {
                (p.delta_s_m, p.delta_v_mps)
            };
            accumulate(&mut adjacent, r.delta_s_m - pds, r.delta_v_mps - pdv);
        }
    }
    (finish(leader_referenced), finish(adjacent))
}

/// Tube errors of one follower over the window, relative to the tube bounds.
#[derive(Default)]
struct FollowerTubeStats {
    spacing_violations: usize,
    speed_violations: usize,
    max_spacing_ratio: f64,
    max_speed_ratio: f64,
    max_windowed_spacing_ratio: f64,
}

/// For Tube-MPC the ratios are |s̃|/bound and |ṽ|/bound of its interval tube; for the RPI
/// controller (`polygon`) both are the gauge of the error in Z, min{λ : x − x̄ ∈ λZ}, since Z
/// bounds the pair, not each error alone.
fn follower_tube_stats(s: &Samples, j: usize, tube: &Tube, polygon: bool) -> FollowerTubeStats {
    let horizon = tube.horizon_steps.max(1);
    let mut st = FollowerTubeStats::default();
    for (k, r) in s.window_rows(j) {
        // The row's own bounds: an adaptive follower's tube changes with its design.
        let (bs, bv) = row_bounds(r, tube);
        let (rs, rv) = if polygon {
            (r.tube_gauge, r.tube_gauge)
        } else {
            (
                r.tube_error_s_m.abs() / bs.max(1e-300),
                r.tube_error_v_mps.abs() / bv.max(1e-300),
            )
        };
        st.spacing_violations += usize::from(rs > 1.0);
        st.speed_violations += usize::from(rv > 1.0);
        st.max_spacing_ratio = st.max_spacing_ratio.max(rs);
        st.max_speed_ratio = st.max_speed_ratio.max(rv);
        // Windowed spacing error: s̃(k) − s̃(k0) for k0 = k − m, m ≤ n_p.
        if k >= horizon {
            for m in 1..=horizon {
                let d = (r.tube_error_s_m - s.at(k - m, j).tube_error_s_m).abs();
                st.max_windowed_spacing_ratio =
                    st.max_windowed_spacing_ratio.max(d / bs.max(1e-300));
            }
        }
    }
    st
}

/// The tube bounds a row was recorded with, the design's when it has none.
fn row_bounds(r: &Row, tube: &Tube) -> (f64, f64) {
    if r.tube_bound_s_m > 0.0 {
        (r.tube_bound_s_m, r.tube_bound_v_mps)
    } else {
        (tube.spacing_bound_m, tube.speed_bound_mps)
    }
}

/// Solve times per follower solve and per step of the group, and the mean iteration count.
fn solve_times(s: &Samples) -> SolveTimes {
    let per_train: Vec<f64> = (1..s.trains)
        .flat_map(|j| follower_solve_times(s, j))
        .collect();
    let group: Vec<f64> = (0..s.steps)
        .filter(|&k| (1..s.trains).any(|j| s.at(k, j).solver_status.is_some()))
        .map(|k| (1..s.trains).map(|j| s.at(k, j).solve_time_s).sum())
        .collect();
    let iters: Vec<f64> = s
        .rows
        .iter()
        .filter(|r| r.solver_status.is_some())
        .map(|r| r.solve_iterations as f64)
        .collect();
    SolveTimes {
        per_train: MinMaxMean::of(&per_train),
        per_group_step: MinMaxMean::of(&group),
        mean_iterations: if iters.is_empty() {
            0.0
        } else {
            iters.iter().sum::<f64>() / iters.len() as f64
        },
    }
}

/// A solve that needed a softened constraint.
fn softened(r: &Row) -> bool {
    r.max_slack > SOFTENED_SLACK
}

/// Rows (over every train and step) with each kind of event.
struct EventCounts {
    safety_violations: usize,
    speed_limit_violations: usize,
    actuator_violations: usize,
    solver_fallbacks: usize,
    solver_failures: usize,
    softened_constraint_steps: usize,
    artificial_reference_steps: usize,
}

impl EventCounts {
    fn of(rows: &[Row]) -> Self {
        let count = |event: fn(&Row) -> bool| rows.iter().filter(|r| event(r)).count();
        EventCounts {
            safety_violations: count(|r| r.safety_violation),
            speed_limit_violations: count(|r| r.speed_limit_violation),
            actuator_violations: count(|r| r.actuator_violation),
            solver_fallbacks: count(|r| r.fallback.is_some()),
            solver_failures: count(|r| {
                r.solver_status
                    .is_some_and(|s| !matches!(s, SolveStatus::Solved | SolveStatus::AlmostSolved))
            }),
            softened_constraint_steps: count(softened),
            artificial_reference_steps: count(|r| r.artificial_reference),
        }
    }
}
