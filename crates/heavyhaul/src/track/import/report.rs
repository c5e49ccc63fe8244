//! What an import did, for the user: length, grade range, curves, speed limits, and what was
//! smoothed, cut, rounded or assumed.

use super::assemble::Window;
use super::{RawLine, TrackFormat};
use crate::track::TrackProfile;
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// Grades steeper than this are reported as a warning, ‰: beyond the steepest main lines
/// (assumption: heavy-haul lines keep their ruling grade within about 4–13 ‰; 40 ‰ is
/// mountain-railway territory, more often a unit error than real).
pub const WARN_GRADIENT_PERMILLE: f64 = 40.0;

/// The summary printed by `heavyhaul import-track`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    /// The format read.
    pub format: TrackFormat,
    /// The file read, as given.
    pub source: PathBuf,
    /// Length of the converted profile, m.
    pub length_m: f64,
    /// Segments of the converted profile (after merging equal neighbours).
    pub segment_count: usize,
    /// The window in the source's positions, m, when one was cut.
    pub window_m: Option<(f64, f64)>,
    /// Steepest descent (lowest gradient) of the profile, ‰.
    pub gradient_min_permille: f64,
    /// Steepest climb (highest gradient) of the profile, ‰.
    pub gradient_max_permille: f64,
    /// Curves: maximal runs of curved segments.
    pub curve_count: usize,
    /// Smallest curve radius, m (`None`: no curves).
    pub min_curve_radius_m: Option<f64>,
    /// Sections of constant speed limit, and the lowest and highest limit, km/h.
    pub speed_limit_sections: usize,
    /// Lowest line speed limit, km/h.
    pub speed_limit_min_kmh: f64,
    /// Highest line speed limit, km/h.
    pub speed_limit_max_kmh: f64,
    /// Length over which grades were computed from elevations, m (elevation imports only).
    pub smoothing_m: Option<f64>,
    /// What was assumed, derived, ignored or rounded.
    pub notes: Vec<String>,
    /// Things the user should look at (the import still succeeded).
    pub warnings: Vec<String>,
}

impl ImportReport {
    /// The report of an import: the profile's figures, the source's notes and the window; the
    /// warnings (e.g. grades steeper than [`WARN_GRADIENT_PERMILLE`]) are added here.
    pub fn new(
        format: TrackFormat,
        source: &Path,
        raw: &RawLine,
        window: &Window,
        profile: &TrackProfile,
    ) -> Self {
        let segs = profile.segments();
        let grades = segs.iter().map(|s| s.gradient_permille);
        let limits = segs.iter().map(|s| s.speed_limit_kmh);
        let curve_count = segs
            .iter()
            .enumerate()
            .filter(|(k, s)| {
                s.curve_radius_m.is_some() && (*k == 0 || segs[k - 1].curve_radius_m.is_none())
            })
            .count();
        let limit_changes = segs
            .windows(2)
            .filter(|w| w[0].speed_limit_kmh != w[1].speed_limit_kmh);
        let mut report = ImportReport {
            format,
            source: source.to_path_buf(),
            length_m: profile.length_m(),
            segment_count: profile.segment_count(),
            window_m: window.cut.then_some((window.from_m, window.to_m)),
            gradient_min_permille: grades.clone().fold(f64::INFINITY, f64::min),
            gradient_max_permille: grades.fold(f64::NEG_INFINITY, f64::max),
            curve_count,
            min_curve_radius_m: segs
                .iter()
                .filter_map(|s| s.curve_radius_m)
                .reduce(f64::min),
            speed_limit_sections: 1 + limit_changes.count(),
            speed_limit_min_kmh: limits.clone().fold(f64::INFINITY, f64::min),
            speed_limit_max_kmh: limits.fold(f64::NEG_INFINITY, f64::max),
            smoothing_m: raw.smoothing_m,
            notes: raw.notes.clone(),
            warnings: Vec::new(),
        };
        report.add_window_and_rounding_notes(window);
        report.add_steep_warning(profile);
        report
    }

    fn add_window_and_rounding_notes(&mut self, w: &Window) {
        if w.cut {
            self.notes.push(format!(
                "cut to {:.3}–{:.3} km of the source; positions re-based: 0 m here is {:.3} km there",
                w.from_m / 1000.0,
                w.to_m / 1000.0,
                w.from_m / 1000.0
            ));
        } else if w.from_m != 0.0 {
            self.notes.push(format!(
                "positions re-based: 0 m here is {:.3} km in the source",
                w.from_m / 1000.0
            ));
        }
        self.notes.push(
            "rounded to the track CSV's precision: positions 0.1 m, gradients 0.0001 ‰, radii 1 m, \
             speed limits 0.1 km/h; equal neighbouring sections merged"
                .into(),
        );
    }

    fn add_steep_warning(&mut self, profile: &TrackProfile) {
        let steep: Vec<(f64, f64)> = profile
            .gradient_steps()
            .into_iter()
            .filter(|(_, g)| g.abs() > WARN_GRADIENT_PERMILLE)
            .collect();
        if let Some(&(at, g)) = steep.iter().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
            self.warnings.push(format!(
                "{} section(s) steeper than ±{WARN_GRADIENT_PERMILLE} ‰, the steepest {g:.2} ‰ at \
                 {:.3} km: check the units (per mille, positions in m)",
                steep.len(),
                at / 1000.0
            ));
        }
    }
}

impl fmt::Display for ImportReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "source       {} ({})",
            self.source.display(),
            self.format.name()
        )?;
        writeln!(
            f,
            "length       {:.3} km in {} sections",
            self.length_m / 1000.0,
            self.segment_count
        )?;
        writeln!(
            f,
            "gradient     {:.2} to {:.2} ‰",
            self.gradient_min_permille, self.gradient_max_permille
        )?;
        match self.min_curve_radius_m {
            Some(r) => writeln!(
                f,
                "curves       {} (smallest radius {r:.0} m)",
                self.curve_count
            )?,
            None => writeln!(f, "curves       none (straight track)")?,
        }
        writeln!(
            f,
            "speed limit  {:.1} to {:.1} km/h in {} section(s)",
            self.speed_limit_min_kmh, self.speed_limit_max_kmh, self.speed_limit_sections
        )?;
        if let Some(m) = self.smoothing_m {
            writeln!(f, "smoothing    grades over {m} m")?;
        }
        for n in &self.notes {
            writeln!(f, "note: {n}")?;
        }
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}
