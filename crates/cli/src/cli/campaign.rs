//! `montecarlo` (whole or one shard of a job array) and `merge` (the shards back into one
//! campaign): both write the same montecarlo.json and runs.csv.

use super::commands::{bad_arg, check_consistency, check_jobs, check_overrides, load};
use anyhow::{Context, Result};
use heavyhaul::experiments::journal::Journal;
use heavyhaul::experiments::montecarlo::{campaign_table, run_campaign, Campaign, CampaignConfig};
use heavyhaul::experiments::shard::{self, Shard, ShardFile, SHARD_FILE};
use heavyhaul::output::write_atomic;
use heavyhaul::sim::Overrides;
use std::path::{Path, PathBuf};

/// The campaign flags of `montecarlo`.
pub struct CampaignArgs {
    pub runs: usize,
    pub overrides: Overrides,
    pub jobs: Option<usize>,
    pub shard: Option<Shard>,
    pub record_timing: bool,
    /// Continue the campaign journalled in the output folder.
    pub resume: bool,
}

pub fn montecarlo(path: &Path, args: CampaignArgs, out: Option<&Path>) -> Result<()> {
    check_jobs(args.jobs)?;
    if args.runs == 0 {
        return Err(bad_arg("--runs", "value `0` must be at least 1".into()));
    }
    if let Some(k) = args.shard {
        k.range(args.runs).map_err(|msg| {
            bad_arg(
                "--shard",
                format!("value `{k}` with --runs {}: {msg}", args.runs),
            )
        })?;
        if out.is_none() {
            let msg = format!(
                "value `{k}` needs --out DIR (where shard.toml for `heavyhaul merge` goes)"
            );
            return Err(bad_arg("--shard", msg));
        }
    }
    let s = load(path)?;
    check_overrides(&s, &args.overrides)?;
    check_consistency(path, &s)?;
    let cfg = CampaignConfig {
        runs: args.runs,
        overrides: args.overrides,
        jobs: args.jobs,
        progress: crate::progress::terminal_bar(),
        shard: args.shard,
        record_timing: args.record_timing,
        journal: out.map(Journal::in_folder),
        resume: args.resume,
    };
    let c = run_campaign(&s, &cfg)?;
    print!("{}", campaign_table(&c));
    if let Some(dir) = out {
        write_campaign(dir, &c)?;
        if let Some(file) = ShardFile::of(&s, &c) {
            let path = dir.join(SHARD_FILE);
            write_atomic(&path, file.to_toml()?.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            println!("wrote {} (for `heavyhaul merge`)", path.display());
        }
    }
    Ok(())
}

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let mut shards = Vec::with_capacity(dirs.len());
    let mut problems = Vec::new();
    for dir in dirs {
        match ShardFile::read(dir) {
            Ok(file) => shards.push((dir.clone(), file)),
            Err(heavyhaul::error::Error::Input(e)) => problems.extend(e.0),
            Err(other) => return Err(other.into()),
        }
    }
    if !problems.is_empty() {
        let errors = heavyhaul::error::InputErrors(problems);
        return Err(heavyhaul::error::Error::Input(errors).into());
    }
    let c = shard::merge(&shards)?;
    print!("{}", campaign_table(&c));
    write_campaign(out, &c)
}

/// montecarlo.json (distributions and counts) and runs.csv (one row per run).
fn write_campaign(dir: &Path, c: &Campaign) -> Result<()> {
    write_atomic(&dir.join("montecarlo.json"), &serde_json::to_vec_pretty(c)?)?;
    write_atomic(
        &dir.join("runs.csv"),
        &crate::report::csv_tables::montecarlo_runs_csv(c)?,
    )?;
    println!(
        "wrote {}/montecarlo.json and {}/runs.csv",
        dir.display(),
        dir.display()
    );
    Ok(())
}
