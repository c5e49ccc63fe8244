//! Rail-condition zones: stretches of line (optionally for a time window) where the rail is
//! not in the run's condition. A train's actual adhesion comes from the zone its locomotive
//! (the train's head) is in; outside every zone the run's condition holds.

use super::{AdhesionCurve, RailCondition};
use serde::Serialize;

/// One zone in SI: positions and times are half-open, [from, to).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AdhesionZone {
    /// Start of the zone along the line, m (included).
    pub from_m: f64,
    /// End of the zone along the line, m (excluded).
    pub to_m: f64,
    /// Start of the zone's time window, s (`None`: from the run's start).
    pub from_s: Option<f64>,
    /// End of the zone's time window, s (`None`: to the run's end).
    pub to_s: Option<f64>,
    /// The condition named in the file (`None`: a curve of its own).
    pub condition: Option<RailCondition>,
    /// The zone's adhesion curve, which gives its μ0.
    pub curve: AdhesionCurve,
}

impl AdhesionZone {
    /// Whether a locomotive at `position_m` at `time_s` is on this zone's rail.
    pub fn contains(&self, position_m: f64, time_s: f64) -> bool {
        let in_space = position_m >= self.from_m && position_m < self.to_m;
        let started = self.from_s.is_none_or(|t0| time_s >= t0);
        let not_ended = self.to_s.is_none_or(|t1| time_s < t1);
        in_space && started && not_ended
    }

    /// The zone's nominal adhesion μ0: its curve's peak.
    pub fn mu0(&self) -> f64 {
        self.curve.peak().1
    }

    /// The condition's name, or `custom` for a curve of its own.
    pub fn label(&self) -> &'static str {
        self.condition.map_or("custom", RailCondition::name)
    }
}

/// The zone a locomotive at `position_m` is in at `time_s`; where zones overlap, the one with
/// the poorest adhesion (the conservative reading of overlapping reports).
pub fn zone_at(zones: &[AdhesionZone], position_m: f64, time_s: f64) -> Option<&AdhesionZone> {
    zones
        .iter()
        .filter(|z| z.contains(position_m, time_s))
        .min_by(|a, b| a.mu0().total_cmp(&b.mu0()))
}

/// μ0 of the rail under a locomotive: its zone's, else `base_mu0` (the run's condition).
pub fn mu0_at(zones: &[AdhesionZone], position_m: f64, time_s: f64, base_mu0: f64) -> f64 {
    zone_at(zones, position_m, time_s).map_or(base_mu0, AdhesionZone::mu0)
}

/// `heavyhaul check`'s list of the zones (nothing without zones): stretch in km, time window,
/// condition and μ0, a note for a zone the line does not reach, and the line check's warnings
/// of a zone's condition that fall inside it (the stretches that zone makes hard).
pub fn describe(
    zones: &[AdhesionZone],
    track: &crate::track::TrackProfile,
    warnings: &[crate::line::LineWarning],
) -> String {
    use std::fmt::Write;
    if zones.is_empty() {
        return String::new();
    }
    let mut out = format!("rail-condition zones ({}):\n", zones.len());
    for (n, z) in zones.iter().enumerate() {
        let window = match (z.from_s, z.to_s) {
            (None, None) => "all run".to_string(),
            (t0, t1) => format!(
                "{} s to {} s",
                t0.map_or("start".into(), |t| format!("{t}")),
                t1.map_or("end".into(), |t| format!("{t}"))
            ),
        };
        let outside = z.to_m <= track.start_m() || z.from_m >= track.end_m();
        let _ = writeln!(
            out,
            "  zone {}: km {:.3}-{:.3}, {window}, {} (mu0 {:.4}){}",
            n + 1,
            z.from_m / 1000.0,
            z.to_m / 1000.0,
            z.label(),
            z.mu0(),
            if outside {
                "; off the line: no train meets it"
            } else {
                ""
            }
        );
        let inside = warnings.iter().filter(|w| {
            Some(w.condition) == z.condition
                && w.stretch.end_m > z.from_m
                && w.stretch.start_m < z.to_m
        });
        for w in inside {
            let (km, what) = (w.stretch.km(), w.kind.describe());
            let _ = writeln!(out, "    inside it, on {}: {km} {what}", w.condition);
        }
    }
    out
}
