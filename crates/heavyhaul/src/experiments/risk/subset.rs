//! Subset simulation (Au & Beck 2001, docs/risk.md) over innovations ξ ∈ [−1, 1]^d drawn
//! uniformly: P(g(ξ) ≤ 0) as a product of conditional probabilities of nested levels
//! g ≤ b_1 ⊃ g ≤ b_2 ⊃ …, each about `level_probability`, the deeper levels sampled by Markov
//! chains started from the previous level's samples.
//!
//! The chains' kernel moves every component by a uniform step in [−σ, σ], reflected at ±1 (a
//! symmetric proposal on the interval, so reversible with respect to the uniform law), and
//! keeps the candidate only if it stays in the level. σ adapts between levels towards an
//! acceptance of 0.44 (Papaioannou et al. 2015). Every sample's draws come from its own seeded stream,
//! so the estimate does not depend on the threads.

use crate::error::{Error, Result};
use crate::sim::streams::RandomStream;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Samples in memory at most (samples per level × dimension): about 400 MB of f64.
pub const MAX_STORED_VALUES: usize = 50_000_000;

/// Levels whose threshold does not fall by more than this share before the event is called out
/// of reach.
const STALL_LEVELS: usize = 3;

/// How a subset simulation runs.
/// The default: N = 500 per level, p0 = 0.1, at most 20,000 runs, seed 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SubsetSettings {
    /// Samples per level N (a multiple of 1 / `level_probability`).
    pub samples_per_level: usize,
    /// The conditional probability p0 of every intermediate level.
    pub level_probability: f64,
    /// The most evaluations of g (runs) it may take.
    pub max_evaluations: usize,
    /// Seed of every draw.
    pub seed: u64,
}

impl Default for SubsetSettings {
    fn default() -> Self {
        SubsetSettings {
            samples_per_level: 500,
            level_probability: 0.1,
            max_evaluations: 20_000,
            seed: 0,
        }
    }
}

/// One level of a finished estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Level {
    /// The level's threshold b (the event's is 0).
    pub threshold: f64,
    /// P(g ≤ b | the previous level).
    pub conditional_probability: f64,
    /// Its coefficient of variation (with the chains' correlation).
    pub cov: f64,
    /// Share of the chains' candidates that stayed in the previous level (none at level 1).
    pub acceptance: Option<f64>,
}

/// What one evaluation gives: the margin g (≤ 0: the event) and a quantity averaged over the
/// unconditional samples (a run's train-km).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The margin to the event (≤ 0: it happened).
    pub margin: f64,
    /// What the estimate averages over the unconditional samples.
    pub exposure: f64,
}

/// The estimate of P(g ≤ 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubsetEstimate {
    /// The estimate; when `reached` is false, an upper bound (the last level's probability).
    pub probability: f64,
    /// Its coefficient of variation.
    pub cov: f64,
    /// The 95 % interval (log-normal); from 0 when the event was not reached.
    pub ci95_low: f64,
    /// The interval's upper end.
    pub ci95_high: f64,
    /// Whether the levels reached the event (g ≤ 0) within the budget.
    pub reached: bool,
    /// Why it stopped short, when it did.
    pub stopped: Option<String>,
    /// Evaluations of g (runs) taken.
    pub evaluations: usize,
    /// Mean exposure of the unconditional samples.
    pub mean_exposure: f64,
    /// The levels, the event's last.
    pub levels: Vec<Level>,
}

struct Sample {
    xi: Vec<f64>,
    margin: f64,
}

/// A setting [`SubsetSettings::problem`] refuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SettingsKey {
    /// `samples_per_level` (the command line's `--per-level`).
    SamplesPerLevel,
    /// `level_probability`.
    LevelProbability,
    /// `max_evaluations` (the command line's `--runs`).
    MaxEvaluations,
}

impl SubsetSettings {
    /// What is wrong with the settings, if anything: the setting and a message that starts
    /// with its value.
    pub fn problem(&self) -> Option<(SettingsKey, String)> {
        let (n, p0) = (self.samples_per_level, self.level_probability);
        if !(p0 > 0.0 && p0 <= 0.5) {
            let msg = format!("value `{p0}`: must lie in (0, 0.5]");
            return Some((SettingsKey::LevelProbability, msg));
        }
        let len = (1.0 / p0).round() as usize;
        if n < 2 * len || !n.is_multiple_of(len) {
            let msg = format!(
                "value `{n}`: must be a multiple of {len} (1/p0) and at least {} (N·p0 ≥ 2 \
                 chains of 1/p0 samples each, p0 = {p0})",
                2 * len
            );
            return Some((SettingsKey::SamplesPerLevel, msg));
        }
        if self.max_evaluations < n {
            let msg = format!(
                "value `{}`: at least the {n} runs of the first level",
                self.max_evaluations
            );
            return Some((SettingsKey::MaxEvaluations, msg));
        }
        None
    }
}

/// Checks the settings against the dimension `dim`; the number of chains per level.
fn chains(settings: &SubsetSettings, dim: usize) -> Result<usize> {
    if let Some((key, msg)) = settings.problem() {
        return Err(Error::Inconsistent(format!("{key:?}: {msg}")));
    }
    let n = settings.samples_per_level;
    if n.saturating_mul(dim.max(1)) > MAX_STORED_VALUES {
        return Err(Error::Inconsistent(format!(
            "{n} samples per level of {dim} innovations each: more than the {MAX_STORED_VALUES} \
             values kept in memory; take fewer samples per level or shorter runs"
        )));
    }
    Ok(n / (1.0 / settings.level_probability).round() as usize)
}

fn rng(seed: u64, level: usize, chain: usize) -> ChaCha8Rng {
    let stream = RandomStream::RiskChain {
        level: level as u32,
        chain: chain as u32,
    };
    stream.rng(seed)
}

/// Estimates P(g(ξ) ≤ 0) for ξ uniform on [−1, 1]^`dim`.
pub fn estimate(
    dim: usize,
    settings: &SubsetSettings,
    g: &(dyn Fn(&[f64]) -> Result<Evaluation> + Sync),
) -> Result<SubsetEstimate> {
    let nc = chains(settings, dim)?;
    let (n, p0, seed) = (
        settings.samples_per_level,
        settings.level_probability,
        settings.seed,
    );
    let first: Vec<(Sample, f64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut r = rng(seed, 0, i);
            let xi: Vec<f64> = (0..dim).map(|_| r.random_range(-1.0..=1.0)).collect();
            let e = g(&xi)?;
            Ok((
                Sample {
                    xi,
                    margin: e.margin,
                },
                e.exposure,
            ))
        })
        .collect::<Result<_>>()?;
    let mean_exposure = first.iter().map(|s| s.1).sum::<f64>() / n as f64;
    let mut samples: Vec<Sample> = first.into_iter().map(|s| s.0).collect();
    let mut chain_of: Vec<usize> = (0..n).collect(); // level 0: independent samples
    let mut run = Run {
        levels: Vec::new(),
        evaluations: n,
        step: 0.5,
        acceptance: None,
    };
    loop {
        let level = run.levels.len() + 1;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            samples[a]
                .margin
                .total_cmp(&samples[b].margin)
                .then(a.cmp(&b))
        });
        let hits = samples.iter().filter(|s| s.margin <= 0.0).count();
        if hits >= nc {
            let p = hits as f64 / n as f64;
            run.push(0.0, p, &samples, &chain_of, n);
            return Ok(run.finish(true, None, mean_exposure));
        }
        let b = 0.5 * (samples[order[nc - 1]].margin + samples[order[nc]].margin);
        run.push(b, p0, &samples, &chain_of, n);
        if let Some(why) = run.stalled().or_else(|| run.over_budget(settings, n - nc)) {
            return Ok(run.finish(false, Some(why), mean_exposure));
        }
        let seeds: Vec<&Sample> = order[..nc].iter().map(|&i| &samples[i]).collect();
        let (next, accepted) = grow(&seeds, n / nc, b, run.step, seed, level, g)?;
        run.evaluations += n - nc;
        run.adapt(accepted as f64 / (n - nc) as f64);
        samples = next;
        chain_of = (0..n).map(|i| i / (n / nc)).collect();
    }
}

/// The chains of one level: each seed and `len − 1` states after it, all within g ≤ `b`;
/// and how many candidates were accepted.
fn grow(
    seeds: &[&Sample],
    len: usize,
    b: f64,
    step: f64,
    seed: u64,
    level: usize,
    g: &(dyn Fn(&[f64]) -> Result<Evaluation> + Sync),
) -> Result<(Vec<Sample>, usize)> {
    let grown: Vec<(Vec<Sample>, usize)> = seeds
        .par_iter()
        .enumerate()
        .map(|(c, s)| {
            let mut r = rng(seed, level, c);
            let mut state = Sample {
                xi: s.xi.clone(),
                margin: s.margin,
            };
            let mut chain = Vec::with_capacity(len);
            let mut accepted = 0;
            for _ in 1..len {
                let xi: Vec<f64> = state
                    .xi
                    .iter()
                    .map(|&x| reflect(x + step * r.random_range(-1.0..=1.0)))
                    .collect();
                let margin = g(&xi)?.margin;
                let next = if margin <= b {
                    accepted += 1;
                    Sample { xi, margin }
                } else {
                    Sample {
                        xi: state.xi.clone(),
                        margin: state.margin,
                    }
                };
                chain.push(std::mem::replace(&mut state, next));
            }
            chain.push(state);
            Ok((chain, accepted))
        })
        .collect::<Result<_>>()?;
    let accepted = grown.iter().map(|c| c.1).sum();
    Ok((grown.into_iter().flat_map(|c| c.0).collect(), accepted))
}

/// `x` folded back into [−1, 1] by reflection at its ends.
fn reflect(x: f64) -> f64 {
    let y = (x + 1.0).rem_euclid(4.0); // period 4: up the interval and back down
    if y <= 2.0 {
        y - 1.0
    } else {
        3.0 - y
    }
}

/// The levels so far and the kernel's state.
struct Run {
    levels: Vec<Level>,
    evaluations: usize,
    /// The kernel's step σ.
    step: f64,
    acceptance: Option<f64>,
}

impl Run {
    /// Records a level of threshold `b` whose conditional probability is `p`, with its
    /// coefficient of variation from the samples' chains (Au & Beck 2001, eqs. 26–29).
    fn push(&mut self, b: f64, p: f64, samples: &[Sample], chain_of: &[usize], n: usize) {
        let gamma = chain_correlation(samples, chain_of, b, p);
        let cov = ((1.0 - p) / (n as f64 * p) * (1.0 + gamma)).sqrt();
        self.levels.push(Level {
            threshold: b,
            conditional_probability: p,
            cov,
            acceptance: self.acceptance,
        });
    }

    /// Out of reach: the thresholds have not fallen for [`STALL_LEVELS`] levels.
    fn stalled(&self) -> Option<String> {
        let l = &self.levels;
        if l.len() <= STALL_LEVELS {
            return None;
        }
        let then = l[l.len() - 1 - STALL_LEVELS].threshold;
        let now = l[l.len() - 1].threshold;
        (now >= then - 1e-9 * then.abs().max(1.0)).then(|| {
            format!(
                "the margin did not fall below {now:.6} in {STALL_LEVELS} levels: the event looks \
                 out of reach of the disturbance model"
            )
        })
    }

    fn over_budget(&self, settings: &SubsetSettings, more: usize) -> Option<String> {
        (self.evaluations + more > settings.max_evaluations).then(|| {
            format!(
                "the budget of {} runs ends before the next level",
                settings.max_evaluations
            )
        })
    }

    fn adapt(&mut self, acceptance: f64) {
        self.acceptance = Some(acceptance);
        self.step = (self.step * (acceptance - 0.44).exp()).clamp(1e-4, 2.0);
    }

    fn finish(self, reached: bool, stopped: Option<String>, mean_exposure: f64) -> SubsetEstimate {
        let probability: f64 = self
            .levels
            .iter()
            .map(|l| l.conditional_probability)
            .product();
        // The levels' estimates are correlated through the chains' seeds: Au & Beck bound the
        // coefficient of variation by √Σδ² (uncorrelated) below and Σδ (fully correlated)
        // above. The interval takes the upper bound, which holds the known cases' probability in
        // at least 95 % of repetitions where the lower one does not (docs/risk.md).
        let cov: f64 = self.levels.iter().map(|l| l.cov).sum();
        let cov2 = cov * cov;
        let sigma = (1.0 + cov2).ln().sqrt();
        let (low, high) = if reached {
            (
                probability * (-1.96 * sigma).exp(),
                probability * (1.96 * sigma).exp(),
            )
        } else {
            (0.0, probability * (1.96 * sigma).exp())
        };
        SubsetEstimate {
            probability,
            cov: cov2.sqrt(),
            ci95_low: low,
            ci95_high: high,
            reached,
            stopped,
            evaluations: self.evaluations,
            mean_exposure,
            levels: self.levels,
        }
    }
}

/// γ of Au & Beck (2001, eq. 29): the correlation of the level's indicator g ≤ `b` along the
/// chains (0 for independent samples).
fn chain_correlation(samples: &[Sample], chain_of: &[usize], b: f64, p: f64) -> f64 {
    let chains = chain_of.iter().copied().max().map_or(0, |c| c + 1);
    let len = samples.len() / chains.max(1);
    if len <= 1 || p <= 0.0 || p >= 1.0 {
        return 0.0;
    }
    let hit: Vec<f64> = samples
        .iter()
        .map(|s| f64::from(u8::from(s.margin <= b)))
        .collect();
    let r0 = p * (1.0 - p);
    let mut gamma = 0.0;
    for k in 1..len {
        let mut sum = 0.0;
        for c in 0..chains {
            let chain = &hit[c * len..(c + 1) * len];
            sum += (0..len - k).map(|t| chain[t] * chain[t + k]).sum::<f64>();
        }
        let rk = sum / ((len - k) * chains) as f64 - p * p;
        gamma += 2.0 * (1.0 - k as f64 / len as f64) * rk / r0;
    }
    gamma.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P(ξ_1 … ξ_m all above `a`) = ((1 − a)/2)^m, in `dim` dimensions.
    fn corner(m: usize, a: f64) -> impl Fn(&[f64]) -> Result<Evaluation> + Sync {
        move |xi: &[f64]| {
            let least = xi[..m].iter().copied().fold(f64::INFINITY, f64::min);
            Ok(Evaluation {
                margin: a - least,
                exposure: 1.0,
            })
        }
    }

    fn settings(seed: u64) -> SubsetSettings {
        SubsetSettings {
            samples_per_level: 500,
            level_probability: 0.1,
            max_evaluations: 100_000,
            seed,
        }
    }

    #[test]
    fn a_known_corner_probability_lies_in_its_interval_in_at_least_19_of_20_repetitions() {
        let (m, a) = (6, 0.6);
        let exact = ((1.0 - a) / 2.0f64).powi(m as i32);
        let g = corner(m, a);
        let mut inside = 0;
        for seed in 1..=20 {
            let e = estimate(40, &settings(seed), &g).unwrap();
            assert!(e.reached);
            inside += usize::from(e.ci95_low <= exact && exact <= e.ci95_high);
            assert!((e.probability / exact).ln().abs() < 1.5, "{seed}: {e:?}");
        }
        assert!(inside >= 19, "{inside} of 20 intervals hold {exact}");
    }

    #[test]
    fn reflection_folds_into_the_interval_and_keeps_it() {
        for (x, y) in [
            (0.3, 0.3),
            (1.2, 0.8),
            (-1.5, -0.5),
            (3.5, -0.5),
            (-3.2, 0.8),
            (1.0, 1.0),
        ] {
            assert!((reflect(x) - y).abs() < 1e-12, "{x} -> {}", reflect(x));
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_estimate_and_another_seed_another() {
        let g = corner(3, 0.5);
        let a = estimate(10, &settings(7), &g).unwrap();
        assert_eq!(a, estimate(10, &settings(7), &g).unwrap());
        assert_ne!(
            a.probability,
            estimate(10, &settings(8), &g).unwrap().probability
        );
    }

    #[test]
    fn an_event_out_of_reach_stops_with_an_upper_bound_not_a_number() {
        // ξ never exceeds 1: the margin 1.5 − ξ_1 stays ≥ 0.5.
        let g = |xi: &[f64]| {
            Ok(Evaluation {
                margin: 1.5 - xi[0],
                exposure: 1.0,
            })
        };
        let e = estimate(5, &settings(3), &g).unwrap();
        assert!(!e.reached && e.stopped.is_some());
        assert_eq!(e.ci95_low, 0.0);
        assert!(e.probability > 0.0 && e.ci95_high >= e.probability);
    }

    #[test]
    fn a_frequent_event_is_counted_at_the_first_level() {
        let g = corner(1, 0.0); // P = 1/2
        let e = estimate(3, &settings(11), &g).unwrap();
        assert_eq!(e.levels.len(), 1);
        assert!((e.probability - 0.5).abs() < 0.07, "{e:?}");
        assert_eq!(e.evaluations, 500);
    }

    #[test]
    fn bad_settings_are_refused_with_what_is_allowed() {
        let g = corner(1, 0.0);
        let mut s = settings(1);
        s.samples_per_level = 55;
        let msg = estimate(3, &s, &g).unwrap_err().to_string();
        assert!(msg.contains("1/p0"), "{msg}");
        s.samples_per_level = 1000;
        s.max_evaluations = 10;
        assert!(estimate(3, &s, &g).is_err());
        let msg = estimate(usize::MAX / 1000, &settings(1), &g)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("memory"), "{msg}");
    }
}
