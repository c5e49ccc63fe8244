//! `[disturbance]`: what disturbs the trains and how hard. The file names the model by a word
//! and the replay CSV relative to itself; [`DisturbanceSettings`] holds the model with its own
//! parameter and the CSV's resolved path.

use crate::scenario::checker::{Checker, Choice, Sec};
use crate::scenario::load::resolve;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `disturbance.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceModel {
    /// No disturbance: w = 0, and μ' = μ0 of the rail.
    None,
    /// w i.i.d. uniform in [−ρη, ρη].
    Uniform,
    /// μ' wanders (Ornstein–Uhlenbeck, `adhesion_correlation_s`); w arises through saturation.
    Adhesion,
    /// w per train and step from `replay_file`.
    Replay,
}

impl Choice for DisturbanceModel {
    const NAMES: &'static [&'static str] = &["none", "uniform", "adhesion", "replay"];
}

/// `[disturbance]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// The disturbance model (default `uniform`; docs/method.md §8).
    pub kind: DisturbanceModel,
    /// Actual-to-design bound ratio ρ, in [0, 100] (default 1; 1.5 is the mismatched case):
    /// `uniform` draws w in [−ρη, ρη], `adhesion` wanders μ'/μ0 down to 1 − ρ·(1 − factor);
    /// a replay is used as recorded. `--rho` overrides it.
    pub rho: f64,
    /// Correlation time of the `adhesion` model's wander of μ', s (default 20).
    pub adhesion_correlation_s: f64,
    /// CSV of `step, train, w_mps2`, relative to the scenario file (needed by `kind = "replay"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_file: Option<String>,
    /// Whether the leader is disturbed too (default true); false: w = 0 and no wander for it.
    pub disturb_leader: bool,
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        DisturbanceConfig {
            kind: DisturbanceModel::Uniform,
            rho: 1.0,
            adhesion_correlation_s: 20.0,
            replay_file: None,
            disturb_leader: true,
        }
    }
}

impl DisturbanceConfig {
    /// The defaults with every optional key given: the schema's `[disturbance]`.
    pub(in crate::scenario) fn every_key() -> Self {
        DisturbanceConfig {
            replay_file: Some(String::new()),
            ..DisturbanceConfig::default()
        }
    }
}

/// The disturbance model in SI, with its own parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum DisturbanceKind {
    /// No disturbance.
    None,
    /// w i.i.d. uniform in [−ρη, ρη], held over δ.
    Uniform,
    /// The actual μ' wanders in [factor·μ0, μ0] (an Ornstein–Uhlenbeck process with this
    /// correlation time) and w arises through saturation (15)–(17).
    Adhesion {
        /// Correlation time of the wander, s.
        correlation_s: f64,
    },
    /// w per train and step from a CSV file (`step, train, w_mps2`).
    Replay {
        /// The CSV, resolved against the scenario file.
        file: PathBuf,
    },
}

/// `[disturbance]` in SI: the model with its parameter, ρ, and whether the leader is disturbed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisturbanceSettings {
    /// The disturbance model.
    pub kind: DisturbanceKind,
    /// Actual-to-design bound ratio ρ.
    pub rho: f64,
    /// Whether the leader (train 1) is disturbed too.
    pub disturb_leader: bool,
}

pub(in crate::scenario) fn check<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut DisturbanceConfig,
) {
    let d = DisturbanceConfig::default();
    c.choice::<DisturbanceModel>(sec, "kind");
    let unit = "(actual/design bound)";
    c.number(sec, "rho", &mut s.rho, d.rho, (0.0, 100.0), unit);
    let (x, dx) = (&mut s.adhesion_correlation_s, d.adhesion_correlation_s);
    c.number(sec, "adhesion_correlation_s", x, dx, (0.01, 1.0e5), "s");
    c.text(sec, "replay_file");
    if c.raw(sec, "replay_file").is_some() && s.replay_file.is_none() {
        s.replay_file = Some(String::new());
    }
    c.flag(sec, "disturb_leader");
    if s.kind == DisturbanceModel::Replay {
        replay(c, sec, s);
    }
    c.finish(sec);
}

/// A replay needs its file, and the file must be there; without one the kind falls back to none.
fn replay<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut DisturbanceConfig) {
    match &s.replay_file {
        Some(f) => {
            let file = resolve(c.file, f);
            if !file.is_file() {
                let message = format!("no such file ({})", file.display());
                c.error(sec, "replay_file", format!("\"{f}\""), message);
            }
        }
        None => {
            let message = "is missing: kind = \"replay\" needs a CSV file of w per step and train";
            c.error(sec, "replay_file", "", message);
            s.kind = DisturbanceModel::None;
        }
    }
}

/// The SI form, the replay file resolved against `source` (the scenario file).
pub(in crate::scenario) fn to_si(d: &DisturbanceConfig, source: &Path) -> DisturbanceSettings {
    let kind = match d.kind {
        DisturbanceModel::None => DisturbanceKind::None,
        DisturbanceModel::Uniform => DisturbanceKind::Uniform,
        DisturbanceModel::Adhesion => DisturbanceKind::Adhesion {
            correlation_s: d.adhesion_correlation_s,
        },
        DisturbanceModel::Replay => DisturbanceKind::Replay {
            file: resolve(source, d.replay_file.as_deref().unwrap_or_default()),
        },
    };
    DisturbanceSettings {
        kind,
        rho: d.rho,
        disturb_leader: d.disturb_leader,
    }
}

/// The file form; the parameters of the models not chosen, and the replay file while it still
/// names the same file, stay as configured.
pub(in crate::scenario) fn file_form(
    hint: &DisturbanceConfig,
    si: &DisturbanceSettings,
    source: &Path,
) -> DisturbanceConfig {
    let mut d = DisturbanceConfig {
        kind: DisturbanceModel::None,
        rho: si.rho,
        adhesion_correlation_s: hint.adhesion_correlation_s,
        replay_file: hint.replay_file.clone(),
        disturb_leader: si.disturb_leader,
    };
    match &si.kind {
        DisturbanceKind::None => {}
        DisturbanceKind::Uniform => d.kind = DisturbanceModel::Uniform,
        DisturbanceKind::Adhesion { correlation_s } => {
            d.kind = DisturbanceModel::Adhesion;
            d.adhesion_correlation_s = *correlation_s;
        }
        DisturbanceKind::Replay { file } => {
            d.kind = DisturbanceModel::Replay;
            let same =
                hint.replay_file.as_deref().map(|f| resolve(source, f)) == Some(file.clone());
            if !same {
                d.replay_file = Some(file.display().to_string());
            }
        }
    }
    d
}
