//! Disturbance sequences (docs/method.md §8), drawn once per run from the seed and independent of the
//! controller, so that every controller of a comparison sees the same sequence.
//! - uniform: w_i(k) = ρ·η·ξ_i(k), ξ i.i.d. uniform in [−1, 1], held over δ;
//! - adhesion: μ'_i(k)/μ0 wanders in [1 − ρ(1 − f), 1] (an AR(1) process through a logistic map,
//!   with the given correlation time) and w arises through saturation (15)–(17);
//! - replay: w per step and train from a CSV file (`step, train, w_mps2`).

use super::streams::RandomStream;
use crate::adhesion::RailCondition;
use crate::error::{InputError, InputErrors, Location};
use crate::scenario::{DisturbanceKind, Scenario};
use rand::RngExt;
use std::path::Path;

/// The realised sequence for one run: per step, per train (index 0 = leader).
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceSequence {
    /// Additive acceleration w, m/s².
    pub w_mps2: Vec<Vec<f64>>,
    /// Actual adhesion as a fraction of μ0.
    pub mu_factor: Vec<Vec<f64>>,
}

impl DisturbanceSequence {
    /// Draws the sequence for `steps` steps of `trains` trains. Each rail condition has streams
    /// of its own, and every controller of one comparison uses the same `(seed, condition)` and
    /// so the same sequence.
    pub fn draw(
        s: &Scenario,
        eta: f64,
        rho: f64,
        seed: u64,
        condition: RailCondition,
        steps: usize,
        trains: usize,
    ) -> Result<Self, InputErrors> {
        let stream = match &s.disturbance.kind {
            DisturbanceKind::Adhesion { .. } => RandomStream::AdhesionWander { condition },
            _ => RandomStream::UniformDisturbance { condition },
        };
        let mut rng = stream.rng(seed);
        let mut draw = || rng.random_range(-1.0..=1.0);
        Self::from_innovations(s, eta, rho, steps, trains, &mut draw)
    }

    /// The sequence of the scenario's disturbance model from given innovations ξ ∈ [−1, 1]
    /// (uniform, one per step and train, step by step, leader first): `next` yields them in
    /// that order. Seeded runs draw them from their stream; a rare-event campaign chooses them.
    pub fn from_innovations(
        s: &Scenario,
        eta: f64,
        rho: f64,
        steps: usize,
        trains: usize,
        next: &mut dyn FnMut() -> f64,
    ) -> Result<Self, InputErrors> {
        let mut w = vec![vec![0.0; trains]; steps];
        let mut mu = vec![vec![1.0; trains]; steps];
        let leader_on = s.disturbance.disturb_leader;
        match &s.disturbance.kind {
            DisturbanceKind::None => {}
            DisturbanceKind::Uniform => {
                for row in w.iter_mut() {
                    for (j, x) in row.iter_mut().enumerate() {
                        let xi = next();
                        if j > 0 || leader_on {
                            *x = rho * eta * xi;
                        }
                    }
                }
            }
            DisturbanceKind::Adhesion { correlation_s } => {
                let phi = (-s.control.sampling_time_s / correlation_s).exp();
                let spread = (rho * (1.0 - s.adhesion.actual_min_factor)).min(1.0);
                let mut z = vec![0.0f64; trains];
                for row in mu.iter_mut() {
                    for (j, f) in row.iter_mut().enumerate() {
                        let xi = next() * 3f64.sqrt();
                        z[j] = phi * z[j] + (1.0 - phi * phi).sqrt() * xi;
                        if j > 0 || leader_on {
                            let logistic = 1.0 / (1.0 + (-1.5 * z[j]).exp());
                            *f = 1.0 - spread * logistic;
                        }
                    }
                }
            }
            DisturbanceKind::Replay { file } => {
                let table = load_replay(file, trains, steps)?;
                for (k, row) in w.iter_mut().enumerate() {
                    for (j, x) in row.iter_mut().enumerate() {
                        if j > 0 || leader_on {
                            *x = table.get(k).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
                        }
                    }
                }
            }
        }
        if let Some((start, dur, factor)) = s.faults.adhesion_drop {
            let dt = s.control.sampling_time_s;
            for (k, row) in mu.iter_mut().enumerate() {
                let t = k as f64 * dt;
                if t >= start && t < start + dur {
                    row.iter_mut().for_each(|f| *f = f.min(factor));
                }
            }
        }
        Ok(DisturbanceSequence {
            w_mps2: w,
            mu_factor: mu,
        })
    }

    /// How many innovations a run of the scenario's model takes (0: none is random).
    pub fn innovations(s: &Scenario, steps: usize, trains: usize) -> usize {
        match s.disturbance.kind {
            DisturbanceKind::Uniform | DisturbanceKind::Adhesion { .. } => steps * trains,
            DisturbanceKind::None | DisturbanceKind::Replay { .. } => 0,
        }
    }
}

/// Reads `step, train, w_mps2` (train 1 = leader) into rows per step, for a run of `steps`
/// steps: rows of later steps are checked but not kept (a file recorded over a longer run
/// replays its start), so the table never outgrows the run whatever step a row names.
pub fn load_replay(path: &Path, trains: usize, steps: usize) -> Result<Vec<Vec<f64>>, InputErrors> {
    let err = |loc, v: &str, m: String| InputError::new(path, loc, v, m);
    let text = std::fs::read(path).map_err(|e| {
        err(
            Location::File,
            "",
            format!("cannot read the replay file: {e}"),
        )
    })?;
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(&text[..]);
    let headers = rd
        .headers()
        .map_err(|e| {
            err(
                Location::Line(1),
                "",
                format!("cannot read the header: {e}"),
            )
        })?
        .clone();
    let want = ["step", "train", "w_mps2"];
    let cols: Vec<Option<usize>> = want
        .iter()
        .map(|c| headers.iter().position(|h| h == *c))
        .collect();
    if cols.iter().any(|c| c.is_none()) {
        return Err(err(
            Location::Line(1),
            &headers.iter().collect::<Vec<_>>().join(","),
            "the header must have the columns step, train, w_mps2".into(),
        )
        .into());
    }
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut errors = Vec::new();
    for rec in rd.records() {
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                errors.push(err(
                    Location::Line(e.position().map_or(0, |p| p.line() as usize)),
                    "",
                    format!("malformed CSV: {e}"),
                ));
                continue;
            }
        };
        let line = rec.position().map_or(0, |p| p.line() as usize);
        let get = |k: usize| rec.get(cols[k].expect("checked")).unwrap_or("");
        let step = get(0).parse::<usize>();
        let train = get(1).parse::<usize>();
        let w = get(2).parse::<f64>();
        match (step, train, w) {
            (Ok(s), Ok(t), Ok(w)) if t >= 1 && t <= trains && w.is_finite() && w.abs() < 10.0 => {
                if s < steps {
                    if out.len() <= s {
                        out.resize(s + 1, vec![0.0; trains]);
                    }
                    out[s][t - 1] = w;
                }
            }
            _ => errors.push(err(
                Location::Line(line),
                &rec.iter().collect::<Vec<_>>().join(","),
                format!(
                    "need a step ≥ 0, a train in 1..={trains} and a finite w_mps2 with |w| < 10"
                ),
            )),
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(InputErrors(errors))
    }
}
