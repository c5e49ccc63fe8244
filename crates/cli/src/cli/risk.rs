//! `risk` (one estimate, or one shard of a job array) and `merge-risk` (the shards' estimates as
//! one): both write risk.json.

use super::commands::{bad_arg, check_consistency, check_jobs, check_overrides, load};
use anyhow::{Context, Result};
use heavyhaul::experiments::risk::{self, RiskEvent, RiskReport, SettingsKey, SubsetSettings};
use heavyhaul::experiments::shard::Shard;
use heavyhaul::output::write_atomic;
use heavyhaul::sim::Overrides;
use std::path::{Path, PathBuf};

/// The flags of `risk`.
pub struct RiskArgs {
    pub event: RiskEvent,
    pub overrides: Overrides,
    pub runs: usize,
    pub per_level: usize,
    pub jobs: Option<usize>,
    pub shard: Option<Shard>,
}

pub fn risk(path: &Path, args: RiskArgs, out: &Path) -> Result<()> {
    check_jobs(args.jobs)?;
    let s = load(path)?;
    check_overrides(&s, &args.overrides)?;
    check_consistency(path, &s)?;
    let spec = args.overrides.run_spec(&s)?;
    let settings = SubsetSettings {
        samples_per_level: args.per_level,
        max_evaluations: args.runs,
        seed: spec.seed,
        ..SubsetSettings::default()
    };
    if let Some((key, msg)) = settings.problem() {
        let flag = match key {
            SettingsKey::SamplesPerLevel => "--per-level",
            SettingsKey::MaxEvaluations => "--runs",
            SettingsKey::LevelProbability => "level probability",
        };
        return Err(bad_arg(flag, msg));
    }
    let cfg = risk::RiskConfig {
        settings,
        shard: args.shard,
        jobs: args.jobs,
        progress: crate::progress::terminal_bar(),
    };
    let r = risk::estimate(&s, spec, args.event, &cfg)?;
    print!("{}", table(&r));
    write(out, &r)
}

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let parts = dirs
        .iter()
        .map(|d| read(d))
        .collect::<Result<Vec<RiskReport>>>()?;
    let r = risk::merge(&parts)?;
    print!("{}", table(&r));
    write(out, &r)
}

fn read(dir: &Path) -> Result<RiskReport> {
    let path = dir.join("risk.json");
    let text = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_slice(&text).with_context(|| {
        format!(
            "{}: not a risk.json of `heavyhaul risk --shard`",
            path.display()
        )
    })
}

fn write(out: &Path, r: &RiskReport) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let path = out.join("risk.json");
    write_atomic(&path, &serde_json::to_vec_pretty(r)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn table(r: &RiskReport) -> String {
    let bound = if r.reached { "" } else { " (upper bound)" };
    let mut t = format!(
        "# Risk of a {} event: {} on {}, rho = {}, {} steps per run\n\n\
         | per run | per train-km | 95 % interval per train-km | c.o.v. | train-km per run | runs |\n\
         |---|---|---|---|---|---|\n\
         | {:.3e}{bound} | {:.3e} | [{:.3e}, {:.3e}] | {:.2} | {:.2} | {} |\n",
        r.event,
        r.controller.label(),
        r.condition.name(),
        r.rho,
        r.steps,
        r.probability_per_run,
        r.probability_per_train_km,
        r.ci95_low,
        r.ci95_high,
        r.cov,
        r.train_km_per_run,
        r.runs
    );
    if let Some(why) = &r.stopped {
        t.push_str(&format!("\nStopped before the event: {why}.\n"));
    }
    t
}
