//! Monte Carlo campaigns: N seeded runs in parallel, and the distribution of each metric
//! (min, median, p95, max) with the counts of safety and tube violations.

use super::journal::Journal;
use super::shard::{Shard, ShardRange};
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::error::{Error, Result};
use crate::metrics::{compute, FollowerMetrics, Metrics};
use crate::parallel::{map_range, ProgressHandle};
use crate::scenario::Scenario;
use crate::sim::streams::RandomStream;
use crate::sim::{run, Overrides, RunSpec};
use crate::solver::Backend;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How to run a Monte Carlo campaign: its size, what every run shares, the parallelism.
#[derive(Debug, Clone)]
pub struct CampaignConfig {
    /// Runs of the whole campaign (a shard runs its share of them).
    pub runs: usize,
    /// Controller, condition, ρ, solver and steps of every run; the seed is the base from which
    /// each run's seed is derived.
    pub overrides: Overrides,
    /// Runs at once, worker threads; `None`: rayon's pool, one per core.
    pub jobs: Option<usize>,
    /// Told of each finished run, labelled `seed S`.
    pub progress: ProgressHandle,
    /// Only this shard of the runs (for job arrays; [`super::shard::merge`] puts them together).
    pub shard: Option<Shard>,
    /// Record wall-clock solve times; off, the same campaign gives the same numbers every time.
    pub record_timing: bool,
    /// Where each finished run's record is written at once ([`Journal`]); `None`: nowhere.
    pub journal: Option<Journal>,
    /// Continue the campaign of `journal`: its recorded runs are read, not run again.
    pub resume: bool,
}

/// What every run of a campaign shares: the resolved overrides and the campaign's size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CampaignSettings {
    /// Controller of every follower.
    pub controller: ControllerKind,
    /// Rail condition of every run.
    pub condition: RailCondition,
    /// Actual-to-design disturbance ratio ρ of every run.
    pub rho: f64,
    /// The seed each run's seed derives from, with the run's index ([`run_seed`]).
    #[serde(with = "super::shard::u64_as_text")]
    pub base_seed: u64,
    /// Solver backend of the followers' programs.
    pub solver: Backend,
    /// Control steps of each run.
    pub steps: usize,
    /// Wall-clock solve times were recorded (off: the campaign's numbers repeat exactly).
    pub record_timing: bool,
    /// Runs of the whole campaign (all shards).
    pub runs: usize,
}

/// The seed of run `index` of a campaign: one derivation for whole and sharded campaigns.
pub fn run_seed(base_seed: u64, index: usize) -> u64 {
    RandomStream::CampaignRun(index).seed(base_seed)
}

/// Quantiles of one metric over the runs.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Distribution {
    /// Smallest value.
    pub min: f64,
    /// Nearest-rank median: the ⌈n/2⌉-th smallest of the n values.
    pub median: f64,
    /// Nearest-rank 95th percentile: the ⌈0.95·n⌉-th smallest.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

impl Distribution {
    /// Nearest-rank quantiles of the finite values (NaN, infinities left out); all NaN when
    /// none is finite.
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

/// One metric's distribution over a campaign's runs. A per-follower metric is taken, in each
/// run, at its worst follower.
#[derive(Debug, Clone, Serialize)]
pub struct MetricDistribution {
    /// The metric, one of [`metric_names`] (its path in `metrics.json`).
    pub metric: String,
    /// Its quantiles over the runs.
    pub distribution: Distribution,
}

/// A campaign's (or a shard's) outcome, written as `montecarlo.json`: every metric's
/// distribution over the runs and the totals of violations, fallbacks and softened steps.
#[derive(Debug, Clone, Serialize)]
pub struct Campaign {
    /// Controller of every follower.
    pub controller: ControllerKind,
    /// Rail condition of every run.
    pub condition: RailCondition,
    /// Actual-to-design disturbance ratio ρ of every run.
    pub rho: f64,
    /// Runs in this campaign (in a shard: the shard's).
    pub runs: usize,
    /// The seed the runs' seeds derive from ([`run_seed`]).
    pub base_seed: u64,
    /// Each run's seed, in run order.
    pub seeds: Vec<u64>,
    /// Which shard of a larger campaign this is; absent for a whole campaign.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardRange>,
    /// One per metric of [`metric_names`], in that order.
    pub distributions: Vec<MetricDistribution>,
    /// Runs with at least one safety-spacing violation.
    pub runs_with_safety_violations: usize,
    /// Rows below the safety spacing (25), every train and the whole run, over all runs.
    pub safety_violations: usize,
    /// Steady-state samples (over all runs and followers) with |ṽ| outside the speed tube.
    pub speed_tube_violations: usize,
    /// Steady-state samples (over all runs and followers) with |s̃| outside the spacing tube.
    pub spacing_tube_violations: usize,
    /// Rows with an actuator violation, every train and the whole run, over all runs.
    pub actuator_violations: usize,
    /// Steps at which a fallback replaced a failed solve, whole runs, over all runs.
    pub solver_fallbacks: usize,
    /// Softened-constraint steps inside the statistics window, over all runs.
    pub softened_constraint_steps_in_window: usize,
    /// RPI steps inside the window whose terminal set was centred on an artificial reference.
    pub artificial_reference_steps_in_window: usize,
    /// What every run shared (written to `shard.toml`, checked by a merge).
    #[serde(skip)]
    pub settings: CampaignSettings,
    /// One record per run, in seed order.
    #[serde(skip)]
    pub records: Vec<RunRecord>,
}

/// What a campaign keeps of one run: its place, its seed, the counts, and the value of every
/// metric of [`metric_names`] (in that order). Enough to rebuild the campaign from shards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's place in the whole campaign (0-based); its seed derives from it.
    pub index: usize,
    /// The run's seed: [`run_seed`] of the base seed and `index`.
    #[serde(with = "super::shard::u64_as_text")]
    pub seed: u64,
    /// Rows below the safety spacing (25), every train, whole run.
    pub safety_violations: usize,
    /// Window samples, over the followers, with |ṽ| outside the speed tube.
    pub speed_tube_violations: usize,
    /// Window samples, over the followers, with |s̃| outside the spacing tube.
    pub spacing_tube_violations: usize,
    /// Rows with an actuator violation, every train, whole run.
    pub actuator_violations: usize,
    /// Steps at which a fallback replaced a failed solve, whole run.
    pub solver_fallbacks: usize,
    /// Absent from shards written before it was kept.
    #[serde(default)]
    pub softened_constraint_steps_in_window: usize,
    /// RPI steps in the window on an artificial reference; absent from older shards.
    #[serde(default)]
    pub artificial_reference_steps_in_window: usize,
    /// The run's value of every metric of [`metric_names`], in that order (an older shard may
    /// lack the last ones).
    pub values: Vec<f64>,
}

impl RunRecord {
    /// The record of run `index`, seeded `seed`, from its metrics.
    pub fn of(index: usize, seed: u64, m: &Metrics) -> Self {
        let count = |f: fn(&FollowerMetrics) -> f64| -> usize {
            m.followers
                .iter()
                .map(|x| (f(x) * m.window.samples_per_train as f64).round() as usize)
                .sum()
        };
        RunRecord {
            index,
            seed,
            safety_violations: m.safety_violations,
            speed_tube_violations: count(|f| f.speed_tube_violation_rate),
            spacing_tube_violations: count(|f| f.spacing_tube_violation_rate),
            actuator_violations: m.actuator_violations,
            solver_fallbacks: m.solver_fallbacks,
            softened_constraint_steps_in_window: m.softened_constraint_steps_in_window,
            artificial_reference_steps_in_window: m.artificial_reference_steps_in_window,
            values: METRICS.iter().map(|(_, get)| get(m)).collect(),
        }
    }

    /// The value of one of [`metric_names`]; `None` for another name or one the record lacks.
    pub fn value(&self, metric: &str) -> Option<f64> {
        let at = METRICS.iter().position(|(name, _)| *name == metric)?;
        self.values.get(at).copied()
    }
}

type Getter = fn(&Metrics) -> f64;

fn max_over(m: &Metrics, f: fn(&FollowerMetrics) -> f64) -> f64 {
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
    // Appended: a shard's values follow this order.
    ("max_tube_gauge", |m| m.max_tube_gauge),
    ("max_gap_plan_deviation_m", |m| {
        m.gap_plan.max_gap_plan_deviation_m
    }),
    ("mean_gap_plan_deviation_m", |m| {
        m.gap_plan.mean_gap_plan_deviation_m
    }),
    ("formation_lost_steps", |m| {
        m.gap_plan.formation_lost_steps as f64
    }),
    ("mean_gap_opening_m", |m| m.mean_gap_opening_m),
    ("trip.min_distance_ratio", |m| m.trip.min_distance_ratio),
];

/// The names of the metrics whose distributions a campaign reports, in its order.
pub fn metric_names() -> impl Iterator<Item = &'static str> {
    METRICS.iter().map(|(name, _)| *name)
}

/// Runs the campaign (or its shard) in parallel. Fails on overrides the scenario refuses, more
/// shards than runs, worker threads that cannot start, or the first failed run in run order.
pub fn run_campaign(scenario: &Scenario, cfg: &CampaignConfig) -> Result<Campaign> {
    let mut base = cfg.overrides.run_spec(scenario)?;
    base.record_timing = cfg.record_timing;
    let settings = CampaignSettings {
        controller: base.controller,
        condition: base.condition,
        rho: base.rho,
        base_seed: base.seed,
        solver: base.solver,
        steps: base.steps,
        record_timing: base.record_timing,
        runs: cfg.runs,
    };
    let range = match cfg.shard {
        Some(shard) => Some(
            shard
                .range(cfg.runs)
                .map_err(|msg| Error::Inconsistent(format!("shard {shard}: {msg}")))?,
        ),
        None => None,
    };
    let indices = range.map_or(0..cfg.runs, |r| r.first_run..r.end_run);
    let done = match &cfg.journal {
        Some(j) if cfg.resume => j.resume(scenario, &settings, cfg.shard)?,
        Some(j) => {
            j.start(scenario, &settings, cfg.shard)?;
            BTreeMap::new()
        }
        None => BTreeMap::new(),
    };
    // Streamed: a campaign holds the records of the runs done, never one per requested run.
    let records = map_range(
        indices,
        cfg.jobs,
        &cfg.progress,
        |index| {
            if let Some(r) = done.get(&index) {
                return Ok(r.clone());
            }
            let seed = run_seed(base.seed, index);
            let r = run(scenario, RunSpec { seed, ..base })?;
            let m = compute(&r, scenario.metrics.steady_state_start_s);
            let record = RunRecord::of(index, seed, &m);
            if let Some(j) = &cfg.journal {
                j.record(&record)?;
            }
            Ok(record)
        },
        |index| format!("seed {}", run_seed(base.seed, index)),
    )?;
    Ok(Campaign::from_records(settings, range, records))
}

impl Campaign {
    /// The distributions and counts of these runs (in index order): one path for a whole
    /// campaign, a shard and merged shards, so that merging gives the same numbers.
    pub fn from_records(
        settings: CampaignSettings,
        shard: Option<ShardRange>,
        records: Vec<RunRecord>,
    ) -> Campaign {
        let distributions = METRICS
            .iter()
            .enumerate()
            .map(|(at, (name, _))| MetricDistribution {
                metric: name.to_string(),
                distribution: Distribution::of(
                    &records
                        .iter()
                        .map(|r| r.values.get(at).copied().unwrap_or(f64::NAN))
                        .collect::<Vec<_>>(),
                ),
            })
            .collect();
        let sum = |f: fn(&RunRecord) -> usize| records.iter().map(f).sum();
        Campaign {
            controller: settings.controller,
            condition: settings.condition,
            rho: settings.rho,
            runs: records.len(),
            base_seed: settings.base_seed,
            seeds: records.iter().map(|r| r.seed).collect(),
            shard,
            distributions,
            runs_with_safety_violations: records.iter().filter(|r| r.safety_violations > 0).count(),
            safety_violations: sum(|r| r.safety_violations),
            speed_tube_violations: sum(|r| r.speed_tube_violations),
            spacing_tube_violations: sum(|r| r.spacing_tube_violations),
            actuator_violations: sum(|r| r.actuator_violations),
            solver_fallbacks: sum(|r| r.solver_fallbacks),
            softened_constraint_steps_in_window: sum(|r| r.softened_constraint_steps_in_window),
            artificial_reference_steps_in_window: sum(|r| r.artificial_reference_steps_in_window),
            settings,
            records,
        }
    }
}

/// A terminal table of a campaign.
pub fn campaign_table(c: &Campaign) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = write!(
        s,
        "{} runs of {} on {} rail at rho = {}",
        c.runs, c.controller, c.condition, c.rho
    );
    if let Some(r) = c.shard {
        let _ = write!(
            s,
            " (shard {}/{}: runs {}..{} of {})",
            r.shard.index, r.shard.count, r.first_run, r.end_run, r.campaign_runs
        );
    }
    s.push('\n');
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
        "safety violations: {} samples in {} runs; speed-tube violations: {}; spacing-tube violations: {}; actuator violations: {}; solver fallbacks: {}; softened-constraint steps in the window: {}; artificial-reference steps in the window: {}",
        c.safety_violations, c.runs_with_safety_violations, c.speed_tube_violations, c.spacing_tube_violations, c.actuator_violations, c.solver_fallbacks, c.softened_constraint_steps_in_window, c.artificial_reference_steps_in_window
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
