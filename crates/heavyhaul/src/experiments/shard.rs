//! Monte Carlo campaigns split for job arrays: shard K of N runs a contiguous share of the
//! campaign's seeds and leaves its run records in `shard.toml`; [`merge`] checks that a set of
//! shards belongs to one campaign and covers it exactly once, and rebuilds the whole campaign
//! from their records through the same [`Campaign::from_records`] as an unsharded run.

use super::montecarlo::{metric_names, run_seed, Campaign, CampaignSettings, RunRecord};
use crate::error::{Error, InputError, InputErrors, Location, Result};
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The file a shard writes beside montecarlo.json and runs.csv.
pub const SHARD_FILE: &str = "shard.toml";

/// Names the layout of [`SHARD_FILE`]; a merge refuses files of another layout.
const FORMAT: &str = "heavyhaul-montecarlo-shard/1";

/// Shard `index` of `count`; `index` is 1-based (1..=count), as Slurm numbers `--array=1-N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1-based (1 ..= `count`).
    pub index: usize,
    /// How many shards the campaign is split into (N ≥ 1).
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    /// `K/N` with 1 ≤ K ≤ N.
    fn from_str(s: &str) -> Result<Self, String> {
        let allowed = "expected K/N with 1 <= K <= N (K is 1-based), e.g. 1/4";
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: {allowed}"))?;
        let parse = |x: &str| x.trim().parse::<usize>().ok();
        match (parse(k), parse(n)) {
            (Some(index), Some(count)) if index >= 1 && index <= count => {
                Ok(Shard { index, count })
            }
            _ => Err(format!("`{s}`: {allowed}")),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The runs `first_run..end_run` (0-based indices) of a campaign of `campaign_runs` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRange {
    /// The shard this range belongs to.
    pub shard: Shard,
    /// First run of the range (0-based, included).
    pub first_run: usize,
    /// End of the range (0-based, excluded).
    pub end_run: usize,
    /// Runs of the whole campaign.
    pub campaign_runs: usize,
}

impl Shard {
    /// Its share of `runs`: N contiguous ranges whose sizes differ by at most one, none empty.
    /// A shard outside 1 ≤ K ≤ N (one read from a file, or built in code) is an error too.
    pub fn range(self, runs: usize) -> Result<ShardRange, String> {
        if !(1..=self.count).contains(&self.index) {
            return Err(format!(
                "shard {self} is not one of N shards: expected K/N with 1 <= K <= N"
            ));
        }
        if self.count > runs {
            return Err(format!(
                "{} shards of {runs} runs would leave shards without runs; use at most {runs} shards",
                self.count
            ));
        }
        // In u128: index · runs overflows usize for counts and runs near its range.
        let at = |i: usize| (i as u128 * runs as u128 / self.count as u128) as usize;
        Ok(ShardRange {
            shard: self,
            first_run: at(self.index - 1),
            end_run: at(self.index),
            campaign_runs: runs,
        })
    }
}

/// What a shard leaves for [`merge`]: where its runs belong and their records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// Layout name of the file (`heavyhaul-montecarlo-shard/1`); a merge refuses any other.
    pub format: String,
    /// The scenario file as given to the shard's command (for messages only).
    pub scenario: String,
    /// A hash of the scenario's settings and track: shards of different scenarios do not merge.
    pub scenario_fingerprint: String,
    /// The metric names of each record's `values`, in order.
    pub metrics: Vec<String>,
    /// The campaign's settings (runs, base seed, ...); shards merge only when these agree.
    pub settings: CampaignSettings,
    /// Which runs of the campaign this shard ran.
    pub range: ShardRange,
    /// One record per run of the range, in run order.
    pub run: Vec<RunRecord>,
}

impl ShardFile {
    /// The shard file of a sharded campaign; `None` for a whole one.
    pub fn of(scenario: &Scenario, campaign: &Campaign) -> Option<ShardFile> {
        Some(ShardFile {
            format: FORMAT.to_string(),
            scenario: scenario.source.display().to_string(),
            scenario_fingerprint: fingerprint(scenario),
            metrics: metric_names().map(str::to_string).collect(),
            settings: campaign.settings,
            range: campaign.shard?,
            run: campaign.records.clone(),
        })
    }

    /// TOML text; floats are written in their shortest exact form, so they read back bit for bit.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Other(format!("cannot write {SHARD_FILE}: {e}")))
    }

    /// Reads `dir/shard.toml` and checks that it is whole: its layout, metric names, and one
    /// record per run of its range with the campaign's seed.
    pub fn read(dir: &Path) -> Result<ShardFile> {
        let path = dir.join(SHARD_FILE);
        let whole = |msg: String| InputError::new(&path, Location::File, "", msg);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            whole(format!(
                "cannot read it ({e}); a shard folder is the --out of `heavyhaul montecarlo --shard K/N`"
            ))
        })?;
        let file: ShardFile = toml::from_str(&text).map_err(|e| whole(e.to_string()))?;
        let problems = file.problems(&path);
        if problems.is_empty() {
            Ok(file)
        } else {
            Err(InputErrors(problems).into())
        }
    }

    fn problems(&self, path: &Path) -> Vec<InputError> {
        let key = |k: &str, v: &dyn fmt::Display, msg: String| InputError::key(path, k, v, msg);
        let mut out = Vec::new();
        if self.format != FORMAT {
            out.push(key("format", &self.format, format!("allowed: {FORMAT}")));
        }
        let names: Vec<&str> = metric_names().collect();
        if self.metrics != names {
            let msg = format!("this version records: {}", names.join(", "));
            out.push(key("metrics", &self.metrics.join(", "), msg));
        }
        match self.range.shard.range(self.settings.runs) {
            Ok(r) if r == self.range => {}
            _ => out.push(key(
                "range",
                &self.range.shard,
                format!(
                    "runs {}..{} are not shard {} of {} runs",
                    self.range.first_run, self.range.end_run, self.range.shard, self.settings.runs
                ),
            )),
        }
        let indices = self.range.first_run..self.range.end_run;
        if self.run.len() != indices.len() {
            let msg = format!(
                "expected {} run records, found {}",
                indices.len(),
                self.run.len()
            );
            out.push(key("run", &self.run.len(), msg));
        }
        for (at, (r, index)) in self.run.iter().zip(indices).enumerate() {
            let seed = run_seed(self.settings.base_seed, index);
            if r.index != index || r.seed != seed || r.values.len() != names.len() {
                let msg = format!(
                    "expected run {index} with seed {seed} and {} values",
                    names.len()
                );
                out.push(key(&format!("run[{at}]"), &r.index, msg));
            }
        }
        out
    }
}

/// Seeds use all 64 bits but TOML integers are signed: in a shard file they are decimal text.
pub(crate) mod u64_as_text {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let text = String::deserialize(d)?;
        text.parse()
            .map_err(|_| serde::de::Error::custom(format!("`{text}` is not a 64-bit seed")))
    }
}

/// A 64-bit FNV-1a hash of the scenario's TOML form and its track profile, as hex.
pub(crate) fn fingerprint(scenario: &Scenario) -> String {
    let mut track = Vec::new();
    // Writing to a Vec cannot fail.
    let _ = crate::track::load::write_track_csv(&scenario.track, &mut track);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in scenario.to_toml().bytes().chain(track) {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The whole campaign from its shards (given in any order): refuses shards of another scenario
/// or other settings, a shard given twice, and missing shards, listing every problem.
pub fn merge(shards: &[(PathBuf, ShardFile)]) -> Result<Campaign> {
    let Some((first_dir, first)) = shards.first() else {
        return Err(Error::Other("merge needs at least one shard folder".into()));
    };
    let first_path = first_dir.join(SHARD_FILE);
    let mut problems = Vec::new();
    for (dir, s) in &shards[1..] {
        problems.extend(mismatches(&first_path, first, &dir.join(SHARD_FILE), s));
    }
    problems.extend(coverage(shards));
    if !problems.is_empty() {
        return Err(InputErrors(problems).into());
    }
    let mut sorted: Vec<&ShardFile> = shards.iter().map(|(_, s)| s).collect();
    sorted.sort_by_key(|s| s.range.shard);
    let records = sorted.iter().flat_map(|s| s.run.iter().cloned()).collect();
    Ok(Campaign::from_records(first.settings, None, records))
}

/// Where shard `b` differs from shard `a` in scenario, settings or shard count.
fn mismatches(a_path: &Path, a: &ShardFile, b_path: &Path, b: &ShardFile) -> Vec<InputError> {
    let differs = |k: &str, va: String, vb: String| {
        let msg = format!("differs from `{va}` in {}", a_path.display());
        InputError::key(b_path, k, vb, msg)
    };
    let mut out = Vec::new();
    if a.scenario_fingerprint != b.scenario_fingerprint {
        out.push(differs(
            "scenario_fingerprint",
            format!("{} ({})", a.scenario_fingerprint, a.scenario),
            format!("{} ({})", b.scenario_fingerprint, b.scenario),
        ));
    }
    let as_map = |s: &CampaignSettings| match serde_json::to_value(s) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    };
    let (sa, sb) = (as_map(&a.settings), as_map(&b.settings));
    for (k, va) in &sa {
        let vb = sb.get(k).cloned().unwrap_or_default();
        if *va != vb {
            out.push(differs(
                &format!("settings.{k}"),
                va.to_string(),
                vb.to_string(),
            ));
        }
    }
    if a.range.shard.count != b.range.shard.count {
        let (ca, cb) = (a.range.shard.count, b.range.shard.count);
        out.push(differs("range.shard.count", ca.to_string(), cb.to_string()));
    }
    out
}

/// Shards given twice and shards missing (judged against the first shard's count). The count
/// comes from a file, so only the shards given are held, and the missing ones are listed up to
/// [`MISSING_LISTED`] with their number.
fn coverage(shards: &[(PathBuf, ShardFile)]) -> Vec<InputError> {
    let count = shards[0].1.range.shard.count;
    let mut seen: std::collections::BTreeMap<usize, &Path> = std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for (dir, s) in shards {
        let k = s.range.shard.index;
        if k > count {
            continue; // a different count, reported by `mismatches`
        }
        if let Some(earlier) = seen.insert(k, dir) {
            let msg = format!(
                "shard {} is given twice (also in {}); its runs would overlap",
                s.range.shard,
                earlier.display()
            );
            out.push(InputError::key(
                dir.join(SHARD_FILE),
                "range.shard",
                s.range.shard,
                msg,
            ));
        }
    }
    let missing = count - seen.len();
    if missing > 0 {
        let listed: Vec<String> = (1..=count)
            .filter(|k| !seen.contains_key(k))
            .take(MISSING_LISTED)
            .map(|k| format!("{k}/{count}"))
            .collect();
        let more = if missing > listed.len() {
            format!(" and {} more ({missing} in all)", missing - listed.len())
        } else {
            String::new()
        };
        let msg = format!("missing shards: {}{more}", listed.join(", "));
        out.push(InputError::new("merge", Location::File, "", msg));
    }
    out
}

/// Missing shards named one by one in a merge's error; the rest are counted.
const MISSING_LISTED: usize = 20;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_syntax_is_checked() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "4", "a/4", "1/0", "-1/4", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("1-based"), "{bad}: {e}");
        }
    }

    #[test]
    fn shards_cover_the_runs_once_in_near_equal_parts() {
        for runs in 1..40 {
            for count in 1..=runs {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(runs).unwrap();
                    assert_eq!(r.first_run, next);
                    let len = r.end_run - r.first_run;
                    assert!(len == runs / count || len == runs / count + 1);
                    next = r.end_run;
                }
                assert_eq!(next, runs);
            }
        }
        assert!(Shard { index: 1, count: 5 }.range(4).is_err());
        // Not a shard at all (a hand-edited shard file): an error, not a division by zero.
        for (index, count) in [(0, 0), (1, 0), (0, 3), (4, 3)] {
            assert!(Shard { index, count }.range(0).is_err());
            assert!(Shard { index, count }.range(10).is_err());
        }
    }

    #[test]
    fn records_read_back_bit_for_bit() {
        let values = vec![
            0.1,
            1.0 / 3.0,
            1e-300,
            123456.789e10,
            f64::MAX,
            -0.0,
            5e-324,
        ];
        let record = RunRecord {
            index: 0,
            seed: u64::MAX,
            safety_violations: 1,
            speed_tube_violations: 2,
            spacing_tube_violations: 3,
            actuator_violations: 4,
            solver_fallbacks: 5,
            softened_constraint_steps_in_window: 6,
            artificial_reference_steps_in_window: 7,
            values: values.clone(),
        };
        let text = toml::to_string(&record).unwrap();
        let back: RunRecord = toml::from_str(&text).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.values), bits(&values));
        assert_eq!(back.seed, u64::MAX);
    }
}
