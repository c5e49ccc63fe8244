//! Monte Carlo campaigns: N seeded runs in parallel, and the distribution of each metric
//! (min, median, p95, max) with the counts of safety and tube violations.

use super::parallel::{map_jobs, ProgressHandle};
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::error::Result;
use crate::metrics::{compute, Metrics};
use crate::scenario::Scenario;
use crate::sim::{disturbance::stream_seed, run, Overrides, RunSpec};
use serde::Serialize;

#[derive(Debug, Clone)]
pub struct CampaignConfig {
    pub runs: usize,
    /// Controller, condition, ρ, solver and steps of every run; the seed is the base from which
    /// each run's seed is derived.
    pub overrides: Overrides,
    pub jobs: Option<usize>,
    pub progress: ProgressHandle,
}

/// Quantiles of one metric over the runs.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Distribution {
    pub min: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Distribution {
    /// Nearest-rank quantiles of finite values.
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return Distribution {
                min: f64::NAN,
                median: f64::NAN,
                p95: f64::NAN,
                max: f64::NAN,
            };
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Distribution {
            min: v[0],
            median: q(0.5),
            p95: q(0.95),
            max: v[v.len() - 1],
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct MetricDistribution {
    pub metric: String,
    pub distribution: Distribution,
}

#[derive(Debug, Clone, Serialize)]
pub struct Campaign {
    pub controller: ControllerKind,
    pub condition: RailCondition,
    pub rho: f64,
    pub runs: usize,
    pub base_seed: u64,
    pub seeds: Vec<u64>,
    pub distributions: Vec<MetricDistribution>,
    /// Runs with at least one safety-spacing violation, and the total count of violating samples.
    pub runs_with_safety_violations: usize,
    pub safety_violations: usize,
    /// Steady-state samples (over all runs and followers) outside the speed / spacing tube.
    pub speed_tube_violations: usize,
    pub spacing_tube_violations: usize,
    pub actuator_violations: usize,
    pub solver_fallbacks: usize,
    #[serde(skip)]
    pub metrics: Vec<Metrics>,
}

type Getter = fn(&Metrics) -> f64;

fn max_over(m: &Metrics, f: fn(&crate::metrics::FollowerMetrics) -> f64) -> f64 {
    m.followers.iter().map(f).fold(0.0, f64::max)
}

const METRICS: &[(&str, Getter)] = &[
    ("leader_referenced.max_speed_error_mps", |m| {
        m.leader_referenced.max_speed_error_mps
    }),
    ("leader_referenced.mean_speed_error_mps", |m| {
        m.leader_referenced.mean_speed_error_mps
    }),
    ("leader_referenced.max_spacing_error_m", |m| {
        m.leader_referenced.max_spacing_error_m
    }),
    ("leader_referenced.mean_spacing_error_m", |m| {
        m.leader_referenced.mean_spacing_error_m
    }),
    ("adjacent.max_speed_error_mps", |m| {
        m.adjacent.max_speed_error_mps
    }),
    ("adjacent.max_spacing_error_m", |m| {
        m.adjacent.max_spacing_error_m
    }),
    ("min_spacing_m", |m| m.min_spacing_m),
    ("max_traction_kn", |m| m.max_traction_kn),
    ("max_braking_kn", |m| m.max_braking_kn),
    ("max_speed_tube_ratio", |m| {
        max_over(m, |f| f.max_speed_tube_ratio)
    }),
    ("max_spacing_tube_ratio", |m| {
        max_over(m, |f| f.max_spacing_tube_ratio)
    }),
    ("max_windowed_spacing_tube_ratio", |m| {
        max_over(m, |f| f.max_windowed_spacing_tube_ratio)
    }),
    ("speed_tube_violation_rate", |m| {
        max_over(m, |f| f.speed_tube_violation_rate)
    }),
    ("spacing_tube_violation_rate", |m| {
        max_over(m, |f| f.spacing_tube_violation_rate)
    }),
    ("solve_time_s.per_train.mean", |m| {
        m.solve_time_s.per_train.mean
    }),
];

pub fn run_campaign(scenario: &Scenario, cfg: &CampaignConfig) -> Result<Campaign> {
    let base = cfg.overrides.run_spec(scenario)?;
    let seeds: Vec<u64> = (0..cfg.runs as u64)
        .map(|k| stream_seed(base.seed, 1000 + k))
        .collect();
    let metrics = map_jobs(
        &seeds,
        cfg.jobs,
        &cfg.progress,
        |&seed| {
            let r = run(scenario, RunSpec { seed, ..base })?;
            Ok(compute(&r, scenario.metrics.steady_state_start_s))
        },
        |&seed| format!("seed {seed}"),
    )?;
    let distributions = METRICS
        .iter()
        .map(|(name, get)| MetricDistribution {
            metric: name.to_string(),
            distribution: Distribution::of(&metrics.iter().map(get).collect::<Vec<_>>()),
        })
        .collect();
    let count = |f: fn(&crate::metrics::FollowerMetrics) -> f64, m: &Metrics| -> usize {
        m.followers
            .iter()
            .map(|x| (f(x) * m.window.samples_per_train as f64).round() as usize)
            .sum()
    };
    Ok(Campaign {
        controller: base.controller,
        condition: base.condition,
        rho: base.rho,
        runs: cfg.runs,
        base_seed: base.seed,
        runs_with_safety_violations: metrics.iter().filter(|m| m.safety_violations > 0).count(),
        safety_violations: metrics.iter().map(|m| m.safety_violations).sum(),
        speed_tube_violations: metrics
            .iter()
            .map(|m| count(|f| f.speed_tube_violation_rate, m))
            .sum(),
        spacing_tube_violations: metrics
            .iter()
            .map(|m| count(|f| f.spacing_tube_violation_rate, m))
            .sum(),
        actuator_violations: metrics.iter().map(|m| m.actuator_violations).sum(),
        solver_fallbacks: metrics.iter().map(|m| m.solver_fallbacks).sum(),
        seeds,
        distributions,
        metrics,
    })
}

/// A terminal table of a campaign.
pub fn campaign_table(c: &Campaign) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} runs of {} on {} rail at rho = {}",
        c.runs, c.controller, c.condition, c.rho
    );
    let _ = writeln!(
        s,
        "{:<40} {:>12} {:>12} {:>12} {:>12}",
        "metric", "min", "median", "p95", "max"
    );
    for d in &c.distributions {
        let x = d.distribution;
        let _ = writeln!(
            s,
            "{:<40} {:>12.5} {:>12.5} {:>12.5} {:>12.5}",
            d.metric, x.min, x.median, x.p95, x.max
        );
    }
    let _ = writeln!(
        s,
        "safety violations: {} samples in {} runs; speed-tube violations: {}; spacing-tube violations: {}; actuator violations: {}; solver fallbacks: {}",
        c.safety_violations, c.runs_with_safety_violations, c.speed_tube_violations, c.spacing_tube_violations, c.actuator_violations, c.solver_fallbacks
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles() {
        let d = Distribution::of(&[5.0, 1.0, 3.0, 2.0, 4.0, f64::NAN]);
        assert_eq!((d.min, d.median, d.p95, d.max), (1.0, 3.0, 5.0, 5.0));
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let d = Distribution::of(&v);
        assert_eq!((d.median, d.p95), (50.0, 95.0));
    }
}
