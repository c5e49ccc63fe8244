//! Wheel–rail adhesion and what it allows the locomotive to do (docs/method.md §4): the adhesion curves
//! (eq. 11), the locomotive's traction and braking characteristics, the resulting input limits
//! U_min/U_max(μ, v) (eqs. 20–22), the saturation mismatch (eqs. 14–17) and the design
//! disturbance bound η (eq. 18).

pub(crate) mod characteristics;
pub(crate) mod curve;
pub(crate) mod disturbance_bound;
pub(crate) mod estimator;
pub(crate) mod limits;
pub(crate) mod preview;
pub(crate) mod probe;
pub mod summary;
pub(crate) mod zones;

pub use characteristics::Characteristic;
pub use curve::AdhesionCurve;
pub use disturbance_bound::{eta, EtaSpeedRange};
pub use estimator::{AdhesionEstimator, EstimatorSettings, Evidence, Observation};
pub use limits::{InputLimits, Locomotive};
pub use preview::{PreviewBoard, Report as PreviewReport, CELL_M as PREVIEW_CELL_M};
pub use probe::{Probe, ProbeOutcome, ProbeSettings, PROBE_MARGIN};
pub use zones::{describe as describe_zones, mu0_at, zone_at, AdhesionZone};

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Rail-surface condition (Table 3). Dry by default, as the paper's scenario.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, PartialOrd, Ord,
)]
#[serde(rename_all = "snake_case")]
pub enum RailCondition {
    /// Dry rail: the highest adhesion, μ0 ≈ 0.291 with Table 3's curve.
    #[default]
    Dry,
    /// Wet rail: μ0 ≈ 0.163 with Table 3's curve.
    Wet,
    /// Rain or snow.
    Snow,
}

impl RailCondition {
    /// The three conditions in the order dry, wet, snow (richest first with Table 3's curves);
    /// this order also indexes per-condition arrays such as the scenario's adhesion curves.
    pub const ALL: [RailCondition; 3] =
        [RailCondition::Dry, RailCondition::Wet, RailCondition::Snow];

    /// The lower-case name used in scenario files, CSV columns and on the command line:
    /// `dry`, `wet` or `snow`.
    pub fn name(self) -> &'static str {
        match self {
            RailCondition::Dry => "dry",
            RailCondition::Wet => "wet",
            RailCondition::Snow => "snow",
        }
    }

    /// Human label for tables and plots.
    pub fn label(self) -> &'static str {
        match self {
            RailCondition::Dry => "Dry",
            RailCondition::Wet => "Wet",
            RailCondition::Snow => "Rainy or snowy",
        }
    }

    /// Table 3 curve parameters.
    pub fn default_curve(self) -> AdhesionCurve {
        let (a, b, c, d) = match self {
            RailCondition::Dry => (0.5, 3.0, 0.5, 0.5),
            RailCondition::Wet => (2.0, 5.0, 0.5, 0.5),
            RailCondition::Snow => (1.0, 3.0, 0.25, 0.25),
        };
        AdhesionCurve { a, b, c, d }
    }
}

impl fmt::Display for RailCondition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RailCondition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dry" => Ok(RailCondition::Dry),
            "wet" => Ok(RailCondition::Wet),
            "snow" | "rain" | "rain_snow" => Ok(RailCondition::Snow),
            other => Err(format!(
                "unknown rail condition `{other}`; allowed: dry, wet, snow"
            )),
        }
    }
}

#[cfg(test)]
mod estimator_tests;
