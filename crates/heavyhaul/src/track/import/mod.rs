//! Real lines in: a line's data from another format, converted to our track profile (docs/method.md §12).
//!
//! Each format ([`elevation`], [`ttobench`], [`railml`]) reads its file into a [`RawLine`]: the
//! gradient, curve radius and speed limit as step functions of the source's own positions, plus
//! what it had to assume. [`assemble`] then cuts the km window, re-bases it to 0 m, rounds to the
//! track CSV's precision (so that the written file loads back as exactly this profile) and merges
//! equal neighbours; [`report`] says what was done.
//!
//! Decisions: the window `--from-km A --to-km B` is in the source's positions and the result is
//! re-based so that A is 0 m (the report gives the offset); `--smooth-m` applies to elevation
//! profiles only and is an error for the formats that already give constant-grade sections.

pub mod assemble;
pub mod elevation;
pub mod railml;
pub mod report;
pub mod ttobench;

pub use report::ImportReport;

use super::load::{parse_track_csv, write_track_csv};
use super::TrackProfile;
use crate::error::{Error, InputError, Location, Result};
use serde::Serialize;
use std::path::Path;

/// The formats `heavyhaul import-track --from` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackFormat {
    /// CSV of position and elevation (m); grades computed over a smoothing length.
    Elevation,
    /// JSON track file of the TTOBench train-trajectory-optimisation benchmark (v1.1 to v1.6).
    Ttobench,
    /// railML 2.x `<gradientChange>`, `<speedChange>` and `<radiusChange>` elements.
    Railml,
}

impl TrackFormat {
    /// The format's name as `--from` takes it: `elevation`, `ttobench` or `railml`.
    pub fn name(self) -> &'static str {
        match self {
            TrackFormat::Elevation => "elevation",
            TrackFormat::Ttobench => "ttobench",
            TrackFormat::Railml => "railml",
        }
    }
}

/// What the user may choose; every field optional.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ImportOptions {
    /// Length over which grades are computed from elevations, m (elevation only).
    pub smooth_m: Option<f64>,
    /// Start of the window, km in the source's positions (default: the line's start).
    pub from_km: Option<f64>,
    /// End of the window, km in the source's positions (default: the line's end).
    pub to_km: Option<f64>,
}

/// A property that changes at points: `(start_m, value)` in increasing order, the first at the
/// line's start; each value holds up to the next start.
pub type Steps<T> = Vec<(f64, T)>;

/// A line as one format gives it, in the source's positions (m) and our units.
#[derive(Debug, Clone, PartialEq)]
pub struct RawLine {
    /// Start of the line in the source's positions, m.
    pub start_m: f64,
    /// End of the line in the source's positions, m.
    pub end_m: f64,
    /// Gradient, ‰ (positive uphill), as a step function of position.
    pub gradient_permille: Steps<f64>,
    /// Curve radius, m (`None`: straight), as a step function of position.
    pub curve_radius_m: Steps<Option<f64>>,
    /// Line speed limit, km/h, as a step function of position.
    pub speed_limit_kmh: Steps<f64>,
    /// What the importer assumed, ignored or derived, one sentence each.
    pub notes: Vec<String>,
    /// Grade smoothing length used, m (elevation only).
    pub smoothing_m: Option<f64>,
}

/// A converted line: the profile (what the track CSV holds) and what was done to get it.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedTrack {
    /// The track profile, re-based so that the window starts at 0 m.
    pub profile: TrackProfile,
    /// What the import did: window, ranges, rounding, notes and warnings.
    pub report: ImportReport,
}

impl ImportedTrack {
    /// The profile as our track CSV, checked to load back as the same profile.
    pub fn to_csv(&self) -> Result<Vec<u8>> {
        let mut buf = Vec::new();
        write_track_csv(&self.profile, &mut buf).map_err(Error::io(Path::new("track CSV")))?;
        let back = parse_track_csv(&buf, Path::new("converted track"))?;
        if back != self.profile {
            return Err(Error::Other(
                "the converted profile does not survive the track CSV's rounding".into(),
            ));
        }
        Ok(buf)
    }
}

/// Reads `path` in `format` and converts it.
pub fn import_track(
    format: TrackFormat,
    path: &Path,
    options: &ImportOptions,
) -> Result<ImportedTrack> {
    let bytes = std::fs::read(path).map_err(|e| {
        InputError::new(
            path,
            Location::File,
            "",
            format!("cannot read the file: {e}"),
        )
    })?;
    import_bytes(format, &bytes, path, options)
}

/// Converts a file's bytes; `origin` names it in messages.
pub fn import_bytes(
    format: TrackFormat,
    bytes: &[u8],
    origin: &Path,
    options: &ImportOptions,
) -> Result<ImportedTrack> {
    check_options(format, options)?;
    let raw = match format {
        TrackFormat::Elevation => elevation::read(bytes, origin, options.smooth_m)?,
        TrackFormat::Ttobench => ttobench::read(bytes, origin)?,
        TrackFormat::Railml => railml::read(bytes, origin)?,
    };
    let window = assemble::Window::of(&raw, options)?;
    let profile = assemble::profile(&raw, &window)?;
    let report = ImportReport::new(format, origin, &raw, &window, &profile);
    Ok(ImportedTrack { profile, report })
}

/// An error about a command-line option (named as the command line spells it).
pub(crate) fn option_error(flag: &str, value: f64, message: impl Into<String>) -> Error {
    InputError::new(
        "command line",
        Location::Key(flag.to_string()),
        value.to_string(),
        message,
    )
    .into()
}

fn check_options(format: TrackFormat, o: &ImportOptions) -> Result<()> {
    if let Some(m) = o.smooth_m {
        if format != TrackFormat::Elevation {
            let message = format!(
                "applies to elevation profiles only: a {} file already gives constant-grade sections",
                format.name()
            );
            return Err(option_error("--smooth-m", m, message));
        }
    }
    for (flag, v) in [("--from-km", o.from_km), ("--to-km", o.to_km)] {
        if let Some(v) = v.filter(|v| !v.is_finite()) {
            return Err(option_error(flag, v, "must be a finite number of km"));
        }
    }
    Ok(())
}
