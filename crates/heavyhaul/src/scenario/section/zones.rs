//! `[[adhesion.zones]]`: stretches (and time windows) where the rail differs from the run's
//! condition. A zone is reported by its 1-based place in the list: `adhesion.zones[2].to_m`.

use super::adhesion::{AdhesionConfig, AdhesionSettings};
use crate::adhesion::{AdhesionCurve, AdhesionZone, RailCondition};
use crate::scenario::checker::{describe, Checker, Sec};
use serde::{Deserialize, Serialize};

/// One `[[adhesion.zones]]` entry: a stretch `[from_m, to_m)`, optionally only for the time
/// window `[from_s, to_s)`, with a `condition` (its curve from `[adhesion.<condition>]`, any of
/// `a`, `b`, `c`, `d` given here replacing that curve's) or, without one, all four parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneConfig {
    /// Start of the stretch along the line, m (included; required): a train's rail is the
    /// zone's while its locomotive (the head) is in [from_m, to_m).
    pub from_m: f64,
    /// End of the stretch, m (excluded; required), greater than `from_m`.
    pub to_m: f64,
    /// Start of the time window, s (included; absent: from the run's start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    /// End of the time window, s (excluded; absent: to the run's end), later than `from_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
    /// The zone's rail condition: its curve is `[adhesion.<condition>]`'s (absent: a, b, c
    /// and d must all be given). Where zones overlap, the one with the lowest μ0 counts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<RailCondition>,
    /// Curve parameter a of (11), s/m, replacing the condition's (absent: the condition's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    /// Curve parameter b of (11), s/m, replacing the condition's (absent: the condition's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    /// Curve parameter c of (11), replacing the condition's (absent: the condition's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<f64>,
    /// Curve parameter d of (11), replacing the condition's (absent: the condition's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<f64>,
}

impl ZoneConfig {
    /// The zone's curve given the scenario's curves; `None` without a condition and with a
    /// parameter missing.
    pub fn curve(&self, curves: &[AdhesionCurve; 3]) -> Option<AdhesionCurve> {
        let base = self.condition.map(|c| curves[c as usize]);
        Some(AdhesionCurve {
            a: self.a.or(base.map(|k| k.a))?,
            b: self.b.or(base.map(|k| k.b))?,
            c: self.c.or(base.map(|k| k.c))?,
            d: self.d.or(base.map(|k| k.d))?,
        })
    }
}

const ZONE_KEYS: &str = "from_m, to_m, from_s, to_s, condition, a, b, c, d";

/// Every zone: its keys (when serde refused the list, each entry's own message), its stretch
/// and time window, and a curve with a positive peak. Wrong zones are left out of `s`.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut AdhesionConfig) {
    let curves = s.curves();
    if let Some(toml::Value::Array(raw)) = c.refused(sec, "zones") {
        for (n, v) in raw.iter().enumerate() {
            let key = format!("zones[{}]", n + 1);
            match ZoneConfig::deserialize(v.clone()) {
                Ok(z) => {
                    zone(c, &sec.detached(&key), &z, &curves);
                }
                Err(e) => {
                    let message =
                        format!("is not a zone ({}); allowed keys: {ZONE_KEYS}", e.message());
                    c.error(sec, &key, describe(v), message);
                }
            }
        }
        s.zones.clear();
        return;
    } else if let Some(v) = c.refused(sec, "zones") {
        let message = "must be a list of zones ([[adhesion.zones]])";
        c.error(sec, "zones", describe(v), message);
    }
    let mut kept = Vec::with_capacity(s.zones.len());
    for (n, z) in s.zones.iter().enumerate() {
        let zs = sec.detached(&format!("zones[{}]", n + 1));
        if zone(c, &zs, z, &curves) {
            kept.push(z.clone());
        }
    }
    s.zones = kept;
}

/// One zone; `false` when it is wrong.
fn zone<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    z: &ZoneConfig,
    curves: &[AdhesionCurve; 3],
) -> bool {
    let before = c.errors.len();
    let position = |x: f64| x.is_finite() && (0.0..=1e8).contains(&x);
    for (key, x) in [("from_m", z.from_m), ("to_m", z.to_m)] {
        if !position(x) {
            c.error(sec, key, x, "must lie in [0, 1e8] m");
        }
    }
    if z.from_m >= z.to_m {
        let message = format!("must be greater than from_m = {} m", z.from_m);
        c.error(sec, "to_m", z.to_m, message);
    }
    for (key, t) in [("from_s", z.from_s), ("to_s", z.to_s)] {
        if let Some(t) = t.filter(|t| !(t.is_finite() && (0.0..=1e7).contains(t))) {
            c.error(sec, key, t, "must lie in [0, 1e7] s");
        }
    }
    if let (Some(t0), Some(t1)) = (z.from_s, z.to_s) {
        if t0 >= t1 {
            let message = format!("must be later than from_s = {t0} s");
            c.error(sec, "to_s", t1, message);
        }
    }
    match z.curve(curves) {
        None => {
            let message = "is missing: give a condition (dry, wet, snow) or all of a, b, c, d";
            c.error(sec, "condition", "", message);
        }
        Some(k) => {
            if let Err(msg) = k.check() {
                let message = format!("the zone's adhesion curve has no positive peak: {msg}");
                c.error(sec, "a", format!("{k:?}"), message);
            }
        }
    }
    c.errors.len() == before
}

/// The zones in SI (checked: every zone has a curve).
pub(in crate::scenario) fn to_si(a: &AdhesionConfig) -> Vec<AdhesionZone> {
    let curves = a.curves();
    a.zones
        .iter()
        .filter_map(|z| {
            Some(AdhesionZone {
                from_m: z.from_m,
                to_m: z.to_m,
                from_s: z.from_s,
                to_s: z.to_s,
                condition: z.condition,
                curve: z.curve(&curves)?,
            })
        })
        .collect()
}

pub(in crate::scenario) fn file_form(si: &AdhesionSettings) -> Vec<ZoneConfig> {
    si.zones.iter().map(|z| zone_form(z, &si.curves)).collect()
}

/// A zone as the file writes it: its condition, and the four parameters when its curve is not
/// that condition's (or it has none).
fn zone_form(z: &AdhesionZone, curves: &[AdhesionCurve; 3]) -> ZoneConfig {
    let own = z.condition.is_none_or(|c| curves[c as usize] != z.curve);
    let param = |x: f64| own.then_some(x);
    ZoneConfig {
        from_m: z.from_m,
        to_m: z.to_m,
        from_s: z.from_s,
        to_s: z.to_s,
        condition: z.condition,
        a: param(z.curve.a),
        b: param(z.curve.b),
        c: param(z.curve.c),
        d: param(z.curve.d),
    }
}
