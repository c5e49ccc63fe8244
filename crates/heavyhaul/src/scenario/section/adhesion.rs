//! `[adhesion]` with `[adhesion.dry|wet|snow]`: the adhesion curves, the actual adhesion's range
//! and the speeds η is maximised over; its zones are in `zones.rs`. The file gives the band in
//! km/h, [`AdhesionSettings`] the speed range in m/s.

use super::zones::{self, ZoneConfig};
use crate::adhesion::{AdhesionCurve, AdhesionZone, EtaSpeedRange, RailCondition};
use crate::scenario::checker::{Checker, Choice, Sec};
use crate::scenario::spelling::kmh;
use crate::units::kmh_to_mps;
use serde::{Deserialize, Deserializer, Serialize};

/// `adhesion.eta_speed_range`: which speeds η is maximised over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EtaRange {
    /// [0, the track's highest speed limit]: the paper's η.
    Full,
    /// `operating_band_kmh` only.
    Band,
}

impl Choice for EtaRange {
    const NAMES: &'static [&'static str] = &["full", "band"];
}

/// `[adhesion]` with `[adhesion.dry|wet|snow]` (Table 3 curves; a partial curve section takes
/// the rest from its own condition's curve).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdhesionConfig {
    /// μ' ∈ [factor·μ0, μ0] (default 0.8, eq. 13): the range η bounds (18), the worst case the
    /// look-ahead's braking curves count on, and how deep the `adhesion` disturbance wanders at
    /// ρ = 1.
    pub actual_min_factor: f64,
    /// Speeds η is maximised over (default `full`: [0, the track's highest limit], the paper's
    /// η; `band`: `operating_band_kmh` only, a far smaller η).
    pub eta_speed_range: EtaRange,
    /// The operating band [low, high], km/h, low < high (default [60, 80]); read only with
    /// `eta_speed_range = "band"`.
    pub operating_band_kmh: [f64; 2],
    /// `[adhesion.dry]`: the dry curve (11) (default Table 3: a, b, c, d = 0.5, 3, 0.5, 0.5).
    #[serde(deserialize_with = "dry_curve")]
    pub dry: AdhesionCurve,
    /// `[adhesion.wet]`: the wet curve (default Table 3: 2, 5, 0.5, 0.5).
    #[serde(deserialize_with = "wet_curve")]
    pub wet: AdhesionCurve,
    /// `[adhesion.snow]`: the rain/snow curve (default Table 3: 1, 3, 0.25, 0.25).
    #[serde(deserialize_with = "snow_curve")]
    pub snow: AdhesionCurve,
    /// `[[adhesion.zones]]`: stretches where the rail differs from the run's condition.
    pub zones: Vec<ZoneConfig>,
}

impl Default for AdhesionConfig {
    fn default() -> Self {
        AdhesionConfig {
            actual_min_factor: 0.8,
            eta_speed_range: EtaRange::Full,
            operating_band_kmh: [60.0, 80.0],
            dry: RailCondition::Dry.default_curve(),
            wet: RailCondition::Wet.default_curve(),
            snow: RailCondition::Snow.default_curve(),
            zones: Vec::new(),
        }
    }
}

impl AdhesionConfig {
    /// The curves indexed like [`RailCondition::ALL`].
    pub fn curves(&self) -> [AdhesionCurve; 3] {
        [self.dry, self.wet, self.snow]
    }

    /// The curve of condition `c`, to change.
    pub fn curve_mut(&mut self, c: RailCondition) -> &mut AdhesionCurve {
        match c {
            RailCondition::Dry => &mut self.dry,
            RailCondition::Wet => &mut self.wet,
            RailCondition::Snow => &mut self.snow,
        }
    }
}

/// A curve section where each missing parameter keeps the condition's own value.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialCurve {
    a: Option<f64>,
    b: Option<f64>,
    c: Option<f64>,
    d: Option<f64>,
}

fn curve_over<'de, D: Deserializer<'de>>(
    d: D,
    cond: RailCondition,
) -> Result<AdhesionCurve, D::Error> {
    let p = PartialCurve::deserialize(d)?;
    let base = cond.default_curve();
    Ok(AdhesionCurve {
        a: p.a.unwrap_or(base.a),
        b: p.b.unwrap_or(base.b),
        c: p.c.unwrap_or(base.c),
        d: p.d.unwrap_or(base.d),
    })
}

fn dry_curve<'de, D: Deserializer<'de>>(d: D) -> Result<AdhesionCurve, D::Error> {
    curve_over(d, RailCondition::Dry)
}
fn wet_curve<'de, D: Deserializer<'de>>(d: D) -> Result<AdhesionCurve, D::Error> {
    curve_over(d, RailCondition::Wet)
}
fn snow_curve<'de, D: Deserializer<'de>>(d: D) -> Result<AdhesionCurve, D::Error> {
    curve_over(d, RailCondition::Snow)
}

/// `[adhesion]` in SI: the curves, the actual adhesion's range, the speeds η is maximised over
/// (the full range up to the track's highest speed limit) and the zones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdhesionSettings {
    /// Curves per condition, indexed like [`RailCondition::ALL`].
    pub curves: [AdhesionCurve; 3],
    /// μ' ∈ [factor·μ0, μ0] (0.8 in the paper).
    pub actual_min_factor: f64,
    /// Speeds over which η is maximised.
    pub eta_speed_range: EtaSpeedRange,
    /// Rail-condition zones along the line (empty: the run's condition everywhere).
    pub zones: Vec<AdhesionZone>,
}

impl AdhesionSettings {
    /// The adhesion curve (11) of condition `c`.
    pub fn curve(&self, c: RailCondition) -> AdhesionCurve {
        self.curves[c as usize]
    }
    /// Nominal μ0 (the curve's peak) for a condition.
    pub fn mu0(&self, c: RailCondition) -> f64 {
        self.curve(c).peak().1
    }
}

/// Ranges, each condition's curve, the zones; the band must be a band.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut AdhesionConfig) {
    let d = AdhesionConfig::default();
    let (x, dx) = (&mut s.actual_min_factor, d.actual_min_factor);
    c.number(
        sec,
        "actual_min_factor",
        x,
        dx,
        (0.05, 1.0),
        "(fraction of μ0)",
    );
    c.choice::<EtaRange>(sec, "eta_speed_range");
    let (band, default) = (&mut s.operating_band_kmh, d.operating_band_kmh);
    c.pair(
        sec,
        "operating_band_kmh",
        band,
        default,
        (0.0, 400.0),
        "km/h",
    );
    for cond in RailCondition::ALL {
        let cs = c.section(sec, cond.name());
        curve(c, &cs, s.curve_mut(cond), cond);
    }
    zones::check(c, sec, s);
    c.finish(sec);
    let band = s.operating_band_kmh;
    if band[0] >= band[1] {
        let message = "must be [low, high] with low < high";
        c.error(sec, "operating_band_kmh", format!("{band:?}"), message);
    }
}

/// `[adhesion.<condition>]`: a peaked curve.
fn curve<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, k: &mut AdhesionCurve, cond: RailCondition) {
    let d = cond.default_curve();
    c.number(sec, "a", &mut k.a, d.a, (-1e3, 1e3), "");
    c.number(sec, "b", &mut k.b, d.b, (-1e3, 1e3), "");
    c.number(sec, "c", &mut k.c, d.c, (-1e3, 1e3), "");
    c.number(sec, "d", &mut k.d, d.d, (-1e3, 1e3), "");
    c.finish(sec);
    if let Err(msg) = k.check() {
        let message = format!("adhesion curve for {cond} has no positive peak: {msg}");
        c.error(sec, "a", format!("{k:?}"), message);
    }
}

/// The SI form; `top_speed_mps` (the track's highest limit) bounds the full speed range.
pub(in crate::scenario) fn to_si(a: &AdhesionConfig, top_speed_mps: f64) -> AdhesionSettings {
    let [lo, hi] = a.operating_band_kmh;
    let eta_speed_range = match a.eta_speed_range {
        EtaRange::Full => EtaSpeedRange::Full {
            v_lim_mps: top_speed_mps,
        },
        EtaRange::Band => EtaSpeedRange::Band {
            lo_mps: kmh_to_mps(lo),
            hi_mps: kmh_to_mps(hi),
        },
    };
    AdhesionSettings {
        curves: a.curves(),
        actual_min_factor: a.actual_min_factor,
        eta_speed_range,
        zones: zones::to_si(a),
    }
}

/// The file form; a full speed range keeps the configured band.
pub(in crate::scenario) fn file_form(
    hint: &AdhesionConfig,
    si: &AdhesionSettings,
) -> AdhesionConfig {
    let [dry, wet, snow] = si.curves;
    let (eta_speed_range, operating_band_kmh) = match si.eta_speed_range {
        EtaSpeedRange::Full { .. } => (EtaRange::Full, hint.operating_band_kmh),
        EtaSpeedRange::Band { lo_mps, hi_mps } => {
            let [lo, hi] = hint.operating_band_kmh;
            (EtaRange::Band, [kmh(lo, lo_mps), kmh(hi, hi_mps)])
        }
    };
    AdhesionConfig {
        actual_min_factor: si.actual_min_factor,
        eta_speed_range,
        operating_band_kmh,
        dry,
        wet,
        snow,
        zones: zones::file_form(si),
    }
}
