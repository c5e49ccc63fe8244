//! Rare-event risk (docs/risk.md): the probability that one run of a scenario meets an event —
//! a follower below its safety spacing, a train over the line limit, a coupler force over its
//! limit — under the scenario's disturbance model, per train-km, with a 95 % interval. The
//! estimate is a subset simulation over the run's innovations (`subset`), the same ξ that a
//! seeded run draws, so the probability is that of the scenario's own model.

pub mod subset;

use crate::control::ControllerKind;
use crate::error::{Error, Result};
use crate::experiments::shard::{fingerprint, Shard};
use crate::parallel::{in_batch, told, Progress, ProgressHandle};
use crate::scenario::Scenario;
use crate::sim::disturbance::DisturbanceSequence;
use crate::sim::safety::SPEED_TOLERANCE_MPS;
use crate::sim::{run_with_innovations, RunResult, RunSpec};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
pub use subset::{Evaluation, Level, SettingsKey, SubsetEstimate, SubsetSettings};

/// The event a risk campaign estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RiskEvent {
    /// A follower's tail-to-head gap below its safety spacing (25) at some step.
    Safety,
    /// A train above the line's speed limit at some step.
    Speed,
    /// A coupler force beyond the multi-mass plant's limit at some step.
    Coupler,
}

impl RiskEvent {
    /// Every event, in the order the command line lists them.
    pub const ALL: [RiskEvent; 3] = [RiskEvent::Safety, RiskEvent::Speed, RiskEvent::Coupler];

    /// The event's name on the command line and in `risk.json`.
    pub fn name(self) -> &'static str {
        match self {
            RiskEvent::Safety => "safety",
            RiskEvent::Speed => "speed",
            RiskEvent::Coupler => "coupler",
        }
    }

    /// The run's margin to the event, in the event's unit (m, m/s, kN): the least over the
    /// run's steps and trains; ≤ 0 exactly when the event happened.
    pub fn margin(self, r: &RunResult) -> Result<f64> {
        let rows = r.rows.iter();
        let least = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::INFINITY, f64::min);
        Ok(match self {
            RiskEvent::Safety => least(
                &mut rows
                    .filter(|x| x.train > 1)
                    .map(|x| x.gap_m - x.safety_spacing_m),
            ),
            RiskEvent::Speed => {
                least(&mut rows.map(|x| x.speed_limit_mps + SPEED_TOLERANCE_MPS - x.speed_mps))
            }
            RiskEvent::Coupler => {
                let limit = r.coupler_force_limit_kn.ok_or_else(|| {
                    Error::Inconsistent(
                        "--event coupler needs the multi-mass plant ([plant] model = \
                         \"multi_mass\"): the rigid plant has no coupler forces"
                            .into(),
                    )
                })?;
                least(&mut rows.map(|x| {
                    let t = x.coupler_force_max_tension_kn.unwrap_or(0.0);
                    let c = x.coupler_force_max_compression_kn.unwrap_or(0.0).abs();
                    limit - t.max(c)
                }))
            }
        })
    }
}

impl fmt::Display for RiskEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RiskEvent {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        RiskEvent::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("unknown event {s:?}: one of safety, speed, coupler"))
    }
}

/// The train-km a run covered: every train's distance, summed.
pub fn train_km(r: &RunResult) -> f64 {
    let trains = r.rows.iter().map(|x| x.train).max().unwrap_or(0);
    (1..=trains)
        .map(|j| {
            let mut it = r.rows.iter().filter(|x| x.train == j);
            let first = it.next().map_or(0.0, |x| x.position_m);
            it.next_back().map_or(0.0, |x| x.position_m - first)
        })
        .sum::<f64>()
        / 1000.0
}

/// What `heavyhaul risk` writes as `risk.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RiskReport {
    /// [`FORMAT`].
    pub format: String,
    /// The scenario's fingerprint (its TOML form and track): a merge refuses another's.
    pub scenario_fingerprint: String,
    /// The event estimated.
    pub event: RiskEvent,
    /// The followers' controller.
    pub controller: ControllerKind,
    /// The rail condition of the runs.
    pub condition: crate::adhesion::RailCondition,
    /// Actual-to-design disturbance ratio ρ.
    pub rho: f64,
    /// Control steps per run.
    pub steps: usize,
    /// P(the event in one run).
    pub probability_per_run: f64,
    /// Its coefficient of variation.
    pub cov: f64,
    /// Mean train-km of one run (over the unconditional samples).
    pub train_km_per_run: f64,
    /// The per-run probability over the train-km of a run, 1/train-km.
    pub probability_per_train_km: f64,
    /// Its 95 % interval, 1/train-km (from 0 when the event was not reached).
    pub ci95_low: f64,
    /// The interval's upper end, 1/train-km.
    pub ci95_high: f64,
    /// Whether the estimate reached the event; if not, the probability is an upper bound.
    pub reached: bool,
    /// Why it stopped short of the event, when it did.
    pub stopped: Option<String>,
    /// Runs taken.
    pub runs: usize,
    /// The subset simulation's settings (the seed is the shard's own).
    pub settings: SubsetSettings,
    /// The shard this estimate is, if any (each an independent estimate).
    pub shard: Option<Shard>,
    /// The levels of the estimate (none in a merge).
    pub levels: Vec<Level>,
}

/// Layout name of `risk.json`.
pub const FORMAT: &str = "heavyhaul-risk/1";

/// How a risk campaign runs.
#[derive(Debug, Clone, Default)]
pub struct RiskConfig {
    /// The subset simulation's settings (a shard derives its own seed from theirs).
    pub settings: SubsetSettings,
    /// Shard K of N: an independent estimate for [`merge`].
    pub shard: Option<Shard>,
    /// Threads (default: one per core); the estimate does not depend on it.
    pub jobs: Option<usize>,
    /// Told of every run, against the budget of runs.
    pub progress: ProgressHandle,
}

/// Estimates the probability of `event` in runs of `spec` of scenario `s`.
pub fn estimate(
    s: &Scenario,
    spec: RunSpec,
    event: RiskEvent,
    cfg: &RiskConfig,
) -> Result<RiskReport> {
    let budget = cfg.settings.max_evaluations;
    in_batch(budget, cfg.jobs, &cfg.progress, |report| {
        estimate_here(s, spec, event, cfg, report)
    })?
}

fn estimate_here(
    s: &Scenario,
    spec: RunSpec,
    event: RiskEvent,
    cfg: &RiskConfig,
    report: Option<&dyn Progress>,
) -> Result<RiskReport> {
    let (settings, shard) = (&cfg.settings, cfg.shard);
    let dim = DisturbanceSequence::innovations(s, spec.steps, s.platoon.trains);
    if dim == 0 {
        return Err(Error::Inconsistent(
            "[disturbance] kind: nothing is random in a run of kind \"none\" or \"replay\", so \
             there is no probability to estimate (risk needs kind = \"uniform\" or \"adhesion\")"
                .into(),
        ));
    }
    // Solve times are the machine's, not the run's: off, so that the estimate is reproducible.
    // A shard's own seed also draws the runs' other randomness (message loss, solver faults,
    // the air brake's spread), so merged shards average over them too.
    let mut spec = RunSpec {
        record_timing: false,
        ..spec
    };
    let mut settings = *settings;
    if let Some(sh) = shard {
        settings.seed = shard_seed(settings.seed, sh);
        spec.seed = shard_seed(spec.seed, sh);
    }
    let g = |xi: &[f64]| -> Result<Evaluation> {
        let r = told(report, run_with_innovations(s, spec, xi), || {
            "risk run".into()
        })?;
        Ok(Evaluation {
            margin: event.margin(&r)?,
            exposure: train_km(&r),
        })
    };
    let e = subset::estimate(dim, &settings, &g)?;
    Ok(to_report(s, spec, event, settings, shard, e))
}

/// Each shard is an independent estimate with seeds of its own.
fn shard_seed(seed: u64, shard: Shard) -> u64 {
    crate::sim::streams::RandomStream::CampaignRun(shard.index).seed(seed)
}

fn to_report(
    s: &Scenario,
    spec: RunSpec,
    event: RiskEvent,
    settings: SubsetSettings,
    shard: Option<Shard>,
    e: SubsetEstimate,
) -> RiskReport {
    let km = e.mean_exposure.max(f64::MIN_POSITIVE);
    RiskReport {
        format: FORMAT.into(),
        scenario_fingerprint: fingerprint(s),
        event,
        controller: spec.controller,
        condition: spec.condition,
        rho: spec.rho,
        steps: spec.steps,
        probability_per_run: e.probability,
        cov: e.cov,
        train_km_per_run: e.mean_exposure,
        probability_per_train_km: e.probability / km,
        ci95_low: e.ci95_low / km,
        ci95_high: e.ci95_high / km,
        reached: e.reached,
        stopped: e.stopped,
        runs: e.evaluations,
        settings,
        shard,
        levels: e.levels,
    }
}

/// The shards' independent estimates as one: the mean of their per-run probabilities, its
/// coefficient of variation from theirs (independent shards), the interval log-normal as in
/// each. Refuses shards of other campaigns, one given twice and missing ones.
pub fn merge(parts: &[RiskReport]) -> Result<RiskReport> {
    let first = parts
        .first()
        .ok_or_else(|| Error::Inconsistent("no shard to merge".into()))?;
    let total = first.shard.map(|s| s.count).ok_or_else(|| {
        Error::Inconsistent("a risk.json without a shard: nothing to merge".into())
    })?;
    let mut seen = vec![false; total];
    for p in parts {
        let same = p.scenario_fingerprint == first.scenario_fingerprint
            && p.event == first.event
            && p.controller == first.controller
            && p.condition == first.condition
            && p.rho == first.rho
            && p.steps == first.steps
            && p.settings.samples_per_level == first.settings.samples_per_level
            && p.settings.level_probability == first.settings.level_probability;
        let sh = p.shard.filter(|s| s.count == total);
        match (same, sh) {
            (true, Some(sh)) if !seen[sh.index - 1] => seen[sh.index - 1] = true,
            (true, Some(sh)) => return Err(Error::Inconsistent(format!("shard {sh} twice"))),
            _ => {
                return Err(Error::Inconsistent(format!(
                    "shard {:?} is of another campaign (scenario, event, controller, rail, ρ, \
                     steps or settings differ)",
                    p.shard.map(|s| s.to_string())
                )))
            }
        }
    }
    let missing: Vec<String> = (1..=total)
        .filter(|k| !seen[k - 1])
        .take(20)
        .map(|k| format!("{k}/{total}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Inconsistent(format!(
            "missing shards: {}",
            missing.join(", ")
        )));
    }
    Ok(merged(first, parts))
}

fn merged(first: &RiskReport, parts: &[RiskReport]) -> RiskReport {
    let k = parts.len() as f64;
    let p = parts.iter().map(|x| x.probability_per_run).sum::<f64>() / k;
    let var = parts
        .iter()
        .map(|x| (x.probability_per_run * x.cov).powi(2))
        .sum::<f64>()
        / (k * k);
    let cov = if p > 0.0 { var.sqrt() / p } else { 0.0 };
    let km = parts.iter().map(|x| x.train_km_per_run).sum::<f64>() / k;
    let reached = parts.iter().all(|x| x.reached);
    let sigma = (1.0 + cov * cov).ln().sqrt();
    let low = if reached {
        p * (-1.96 * sigma).exp()
    } else {
        0.0
    };
    let km_div = km.max(f64::MIN_POSITIVE);
    RiskReport {
        probability_per_run: p,
        cov,
        train_km_per_run: km,
        probability_per_train_km: p / km_div,
        ci95_low: low / km_div,
        ci95_high: p * (1.96 * sigma).exp() / km_div,
        reached,
        stopped: parts.iter().find_map(|x| x.stopped.clone()),
        runs: parts.iter().map(|x| x.runs).sum(),
        shard: None,
        levels: Vec::new(),
        ..first.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::streams::RandomStream;
    use crate::sim::{run, Overrides};
    use rand::RngExt;

    fn paper() -> Scenario {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        crate::scenario::load(&dir.join("../../scenarios/paper.toml")).unwrap()
    }

    #[test]
    fn the_innovations_of_a_runs_own_stream_give_that_run() {
        for kind in ["uniform", "adhesion"] {
            let mut s = paper();
            if kind == "adhesion" {
                s.disturbance.kind = crate::scenario::DisturbanceKind::Adhesion {
                    correlation_s: 20.0,
                };
            }
            let spec = Overrides {
                steps: Some(40),
                rho: Some(3.0),
                ..Overrides::default()
            }
            .run_spec(&s)
            .unwrap();
            let spec = RunSpec {
                record_timing: false,
                ..spec
            };
            let stream = match kind {
                "uniform" => RandomStream::UniformDisturbance {
                    condition: spec.condition,
                },
                _ => RandomStream::AdhesionWander {
                    condition: spec.condition,
                },
            };
            let mut rng = stream.rng(spec.seed);
            let dim = DisturbanceSequence::innovations(&s, spec.steps, s.platoon.trains);
            let xi: Vec<f64> = (0..dim).map(|_| rng.random_range(-1.0..=1.0)).collect();
            let seeded = run(&s, spec).unwrap();
            let given = run_with_innovations(&s, spec, &xi).unwrap();
            assert!(seeded.rows == given.rows, "{kind}: not the seeded run");
            // Other innovations, another run; too few, a clear error.
            let other: Vec<f64> = xi.iter().map(|x| -x).collect();
            assert!(run_with_innovations(&s, spec, &other).unwrap().rows != seeded.rows);
            let Err(short) = run_with_innovations(&s, spec, &xi[1..]) else {
                panic!("{kind}: one innovation short must be refused");
            };
            let short = short.to_string();
            assert!(short.contains("innovations"), "{short}");
        }
    }
}
