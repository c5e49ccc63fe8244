//! Reading a scenario: TOML text → table → first pass (unknown keys, refused values) → serde →
//! the checks → the track → the SI [`Scenario`]. Every problem of a file is reported at once.

use super::assemble::build;
use super::check::check_config;
use super::checker::{describe, Checker};
use super::config::ScenarioConfig;
use super::geometry::check_geometry;
use super::shape::{sift, Shape};
use super::Scenario;
use crate::error::{InputError, InputErrors, Location};
use crate::track::load::load_track_csv;
use crate::track::TrackProfile;
use std::path::{Path, PathBuf};

/// Reads, parses and checks a scenario file (and the track file it names).
pub fn load(path: &Path) -> Result<Scenario, InputErrors> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        let message = format!("cannot read the scenario file: {e}");
        InputError::new(path, Location::File, "", message)
    })?;
    parse(&text, path)
}

/// Parses scenario text; `path` names it in messages and anchors relative file names.
pub fn parse(text: &str, path: &Path) -> Result<Scenario, InputErrors> {
    let (table, shape, config) = read_config(text, path)?;
    let mut checker = Checker::new(path, Some((&table, &shape)));
    let checked = check_config(&mut checker, &config, false);
    with_track(checker, checked, None)
}

impl ScenarioConfig {
    /// Reads scenario text into its configuration, checked except for the rules that need the
    /// track (unknown keys, types, ranges, cross-field rules: all reported at once).
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Self, InputErrors> {
        let path = path.as_ref();
        let (table, shape, config) = read_config(text, path)?;
        let mut checker = Checker::new(path, Some((&table, &shape)));
        check_config(&mut checker, &config, false);
        match checker.errors.is_empty() {
            true => Ok(config),
            false => Err(InputErrors(checker.errors)),
        }
    }

    /// Every rule at once (ranges, cross-field, the platoon and the run on `track`); `source`
    /// names the scenario in messages and anchors a replay file's path. `track_file` may be
    /// empty, as the track is given.
    pub fn validate(
        &self,
        track: &TrackProfile,
        source: impl AsRef<Path>,
    ) -> Result<(), InputErrors> {
        let mut checker = Checker::new(source.as_ref(), None);
        let checked = check_config(&mut checker, self, true);
        check_geometry(&mut checker, &checked, track);
        match checker.errors.is_empty() {
            true => Ok(()),
            false => Err(InputErrors(checker.errors)),
        }
    }
}

/// Checks a configuration built in code and builds its scenario, with `track` when given, else
/// from its track file (relative to `source`).
pub(super) fn from_config(
    config: &ScenarioConfig,
    track: Option<TrackProfile>,
    source: &Path,
) -> Result<Scenario, InputErrors> {
    let mut checker = Checker::new(source, None);
    let checked = check_config(&mut checker, config, track.is_some());
    with_track(checker, checked, track)
}

/// The table, what the first pass found, and what serde made of the rest.
fn read_config(
    text: &str,
    path: &Path,
) -> Result<(toml::Table, Shape, ScenarioConfig), InputErrors> {
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        let loc = e
            .span()
            .map_or(Location::File, |s| Location::Line(line_of(text, s.start)));
        let message = format!("malformed TOML: {}", e.message().trim());
        InputError::new(path, loc, "", message)
    })?;
    let (kept, shape) = sift(&table);
    let config = kept.try_into().map_err(|e: toml::de::Error| {
        let message = format!("cannot read the scenario: {}", e.message().trim());
        InputError::new(path, Location::File, "", message)
    })?;
    Ok((table, shape, config))
}

/// Loads the track unless given, checks the rules that need it, and builds the scenario when
/// nothing was wrong.
fn with_track(
    mut checker: Checker,
    checked: ScenarioConfig,
    track: Option<TrackProfile>,
) -> Result<Scenario, InputErrors> {
    let source = checker.file;
    let track = match track {
        Some(t) => t,
        None if checked.scenario.track_file.is_empty() => {
            return Err(InputErrors(checker.errors));
        }
        None => {
            let name = &checked.scenario.track_file;
            match load_track_csv(&resolve(source, name)) {
                Ok(t) => t,
                Err(errs) => {
                    let message = format!(
                        "the track file could not be loaded:\n  {}",
                        errs.to_string().replace('\n', "\n  ")
                    );
                    let sec = checker.root().detached("scenario");
                    let shown = describe(&toml::Value::String(name.clone()));
                    checker.error(&sec, "track_file", shown, message);
                    return Err(InputErrors(checker.errors));
                }
            }
        }
    };
    check_geometry(&mut checker, &checked, &track);
    if !checker.errors.is_empty() {
        return Err(InputErrors(checker.errors));
    }
    Ok(build(checked, track, source))
}

/// Line (1-based) of a byte offset in a text.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A path relative to the scenario file's folder.
pub(super) fn resolve(scenario: &Path, name: &str) -> PathBuf {
    let p = Path::new(name);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        scenario.parent().unwrap_or(Path::new(".")).join(p)
    }
}
