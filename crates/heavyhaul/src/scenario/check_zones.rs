//! The checks of `[[adhesion.zones]]` and `[adaptation]` (issue 18). A zone is reported by its
//! 1-based place in the list: `adhesion.zones[2].to_m`.

use super::checker::{describe, Checker, Sec};
use super::config::{AdhesionConfig, ZoneConfig};
use serde::Deserialize;

const ZONE_KEYS: &str = "from_m, to_m, from_s, to_s, condition, a, b, c, d";

/// Every zone: its keys (when serde refused the list, each entry's own message), its stretch
/// and time window, and a curve with a positive peak.
pub(super) fn zones<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut AdhesionConfig) {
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

/// One zone; `false` when it is wrong (it is then left out of the checked configuration).
fn zone<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    z: &ZoneConfig,
    curves: &[crate::adhesion::AdhesionCurve; 3],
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
