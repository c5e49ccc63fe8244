//! A campaign's journal (docs/montecarlo.md): each finished run's record is written at once, as
//! its own file and atomically, so that a campaign killed at any point loses no finished run, and
//! a resumed one runs only what is missing and gives the same files as one never interrupted.
//!
//! `DIR/journal/campaign.json` names the campaign (the scenario's fingerprint, the settings, the
//! shard); `DIR/journal/run-<index>.json` holds one [`RunRecord`].

use super::montecarlo::{metric_names, run_seed, CampaignSettings, RunRecord};
use super::shard::{fingerprint, Shard};
use crate::error::{Error, InputError, InputErrors, Location, Result};
use crate::output::write_atomic;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Layout name of the journal's header.
const FORMAT: &str = "heavyhaul-montecarlo-journal/1";

/// What a journal belongs to: a resumed campaign must be this one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    scenario_fingerprint: String,
    metrics: Vec<String>,
    settings: CampaignSettings,
    shard: Option<Shard>,
}

/// The journal of one campaign in its output folder.
#[derive(Debug, Clone)]
pub struct Journal {
    dir: PathBuf,
}

impl Journal {
    /// The journal folder of an output folder.
    pub fn in_folder(out: &Path) -> Journal {
        Journal {
            dir: out.join("journal"),
        }
    }

    /// Starts the journal of a new campaign: any earlier journal in the folder is removed.
    pub(crate) fn start(
        &self,
        scenario: &Scenario,
        settings: &CampaignSettings,
        shard: Option<Shard>,
    ) -> Result<()> {
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir).map_err(|e| self.io("cannot clear", e))?;
        }
        std::fs::create_dir_all(&self.dir).map_err(|e| self.io("cannot create", e))?;
        let header = header(scenario, settings, shard);
        let text = serde_json::to_vec_pretty(&header).map_err(|e| Error::Other(e.to_string()))?;
        let path = self.dir.join("campaign.json");
        write_atomic(&path, &text).map_err(|e| self.io("cannot write", e))
    }

    /// The records of the campaign this journal belongs to, by index; an error naming what
    /// differs when the journal is another campaign's (or none).
    pub(crate) fn resume(
        &self,
        scenario: &Scenario,
        settings: &CampaignSettings,
        shard: Option<Shard>,
    ) -> Result<BTreeMap<usize, RunRecord>> {
        let path = self.dir.join("campaign.json");
        let bad = |msg: String| Error::from(InputError::new(&path, Location::File, "", msg));
        let text = std::fs::read(&path).map_err(|e| {
            bad(format!(
                "cannot read it ({e}): --resume needs the --out folder of a campaign"
            ))
        })?;
        let found: Header = serde_json::from_slice(&text).map_err(|e| bad(e.to_string()))?;
        let want = header(scenario, settings, shard);
        if found != want {
            return Err(bad(differences(&found, &want)));
        }
        self.records(settings)
    }

    /// Every `run-<index>.json` of the journal; a record that is not this campaign's run (its
    /// index, its seed, its metrics) is an error naming the file.
    fn records(&self, settings: &CampaignSettings) -> Result<BTreeMap<usize, RunRecord>> {
        let mut out = BTreeMap::new();
        let mut problems = Vec::new();
        let entries = std::fs::read_dir(&self.dir).map_err(|e| self.io("cannot read", e))?;
        for entry in entries {
            let path = entry.map_err(|e| self.io("cannot read", e))?.path();
            let Some(index) = run_index(&path) else {
                continue; // the header, or a temporary file a killed write left
            };
            let text = std::fs::read(&path).map_err(|e| self.io("cannot read", e))?;
            let record: RunRecord = match serde_json::from_slice(&text) {
                Ok(r) => r,
                Err(e) => {
                    problems.push(InputError::new(&path, Location::File, "", e.to_string()));
                    continue;
                }
            };
            let seed = run_seed(settings.base_seed, index);
            if record.index != index
                || record.seed != seed
                || record.values.len() != metric_names().count()
            {
                let msg = format!("expected run {index} with seed {seed}");
                problems.push(InputError::new(&path, Location::File, "", msg));
                continue;
            }
            out.insert(index, record);
        }
        if problems.is_empty() {
            Ok(out)
        } else {
            Err(InputErrors(problems).into())
        }
    }

    /// Writes one finished run's record, atomically.
    pub(crate) fn record(&self, r: &RunRecord) -> Result<()> {
        let text = serde_json::to_vec(r).map_err(|e| Error::Other(e.to_string()))?;
        let path = self.dir.join(format!("run-{}.json", r.index));
        write_atomic(&path, &text).map_err(|e| self.io("cannot write", e))
    }

    fn io(&self, what: &str, e: std::io::Error) -> Error {
        Error::Other(format!("{what} the journal {}: {e}", self.dir.display()))
    }
}

fn header(scenario: &Scenario, settings: &CampaignSettings, shard: Option<Shard>) -> Header {
    Header {
        format: FORMAT.to_string(),
        scenario_fingerprint: fingerprint(scenario),
        metrics: metric_names().map(str::to_string).collect(),
        settings: *settings,
        shard,
    }
}

/// The index of a `run-<index>.json`, or `None` for any other name.
fn run_index(path: &Path) -> Option<usize> {
    let name = path.file_name()?.to_str()?;
    name.strip_prefix("run-")?
        .strip_suffix(".json")?
        .parse()
        .ok()
}

/// What differs between the journal's campaign and the one asked for, in words.
fn differences(found: &Header, want: &Header) -> String {
    let mut parts = Vec::new();
    if found.format != want.format {
        parts.push(format!(
            "its layout is {} (this version writes {})",
            found.format, want.format
        ));
    }
    if found.scenario_fingerprint != want.scenario_fingerprint {
        parts.push("it is another scenario's (or the scenario or its track changed)".to_string());
    }
    if found.metrics != want.metrics {
        parts.push("it records other metrics (another version)".to_string());
    }
    if found.settings != want.settings {
        parts.push(format!(
            "its settings differ: {:?}, asked for {:?}",
            found.settings, want.settings
        ));
    }
    if found.shard != want.shard {
        parts.push(format!(
            "its shard is {:?}, asked for {:?}",
            found.shard, want.shard
        ));
    }
    format!(
        "--resume: this journal is not the campaign asked for: {}",
        parts.join("; ")
    )
}
