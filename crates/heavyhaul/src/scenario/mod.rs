//! The scenario: every parameter of the paper's Table 2 and SPEC's defaults.
//!
//! Two forms. [`ScenarioConfig`] (module [`config`]) is the TOML file as data: one struct per
//! section, units in the keys, defaults beside the fields. [`Scenario`] is what the rest of the
//! code uses: checked, SI units, the track loaded. A Scenario serializes as its file form, so it
//! can be built in code, written back with [`Scenario::to_toml`] and read again to an equal value.
//!
//! The track: a file names it by `scenario.track_file`, relative to the scenario file.
//! [`Scenario::new`] takes a [`TrackProfile`] in memory instead (the config's `track_file` may
//! then be empty); writing such a scenario back writes `track_file` as configured, so it reads
//! back equal once that file holds the profile (`track::load::write_track_csv`). A Scenario read
//! through serde alone (not [`load`]) resolves `track_file` against the working directory.
//!
//! Checks (module `check`) run on the configuration, whether read or built: ranges, cross-field
//! rules, then the rules that need the track; all problems are reported at once, with the file,
//! the key, the value and what is allowed. For a file, a first pass over its table (`shape`)
//! finds unknown keys ("did you mean") and values of the wrong type before serde reads the rest.

mod back;
mod build;
mod check;
mod checker;
pub mod config;
mod geometry;
mod load;
mod section;
mod shape;
mod spelling;

pub use config::{
    AdaptationConfig, AdhesionConfig, AirBrakeConfig, BrakingConfig, ConsistConfig, ControlConfig,
    DesignMode, DisturbanceConfig, DisturbanceModel, EtaRange, FaultsConfig, LeaderConfig,
    PlatoonConfig, ResistanceConfig, ScenarioConfig, ScenarioSection, TractionConfig, ZoneConfig,
};
pub use load::{line_of, load, parse};
pub use section::{
    AdaptationSettings, AdhesionSettings, ControlSettings, Discretisation, LeaderSettings,
    PidGains, PlatoonSettings, RpiTubeSettings, TerminalWeight,
};

use crate::adhesion::{Locomotive, RailCondition};
use crate::brake::AirBrakeSettings;
use crate::error::InputErrors;
use crate::track::TrackProfile;
use crate::train::Train;
use serde::{Deserialize, Serialize};
use spelling::Spelling;
use std::path::{Path, PathBuf};

/// A fully checked scenario, SI units. Serializes as (and deserializes from) its file form,
/// [`ScenarioConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "ScenarioConfig", try_from = "ScenarioConfig")]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// The scenario file it came from.
    pub source: PathBuf,
    /// The track file, resolved relative to the scenario file.
    pub track_file: PathBuf,
    pub track: TrackProfile,
    pub seed: u64,
    pub duration_s: f64,
    /// The rail condition used when none is given on the command line.
    pub condition: RailCondition,
    pub train: Train,
    pub locomotive: Locomotive,
    /// The wagons' pneumatic brake (disabled unless the file enables it).
    pub air_brake: AirBrakeSettings,
    pub adhesion: AdhesionSettings,
    pub adaptation: AdaptationSettings,
    pub platoon: PlatoonSettings,
    pub leader: LeaderSettings,
    pub control: ControlSettings,
    pub pid: PidGains,
    pub rpi_tube: RpiTubeSettings,
    pub disturbance: DisturbanceSettings,
    pub faults: FaultSettings,
    pub plant: PlantSettings,
    pub metrics: MetricsSettings,
    /// The configuration it was built from: how to spell its values when written back.
    config: Spelling,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum DisturbanceKind {
    None,
    /// w i.i.d. uniform in [−ρη, ρη], held over δ.
    Uniform,
    /// The actual μ' wanders in [factor·μ0, μ0] (an Ornstein–Uhlenbeck process with this
    /// correlation time) and w arises through saturation (15)–(17).
    Adhesion {
        correlation_s: f64,
    },
    /// w per train and step from a CSV file (`step, train, w_mps2`).
    Replay {
        file: PathBuf,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisturbanceSettings {
    pub kind: DisturbanceKind,
    /// Actual-to-design bound ratio ρ.
    pub rho: f64,
    pub disturb_leader: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultSettings {
    /// Steps at which every follower's solver fails.
    pub solver_failure_steps: Vec<u64>,
    /// Probability that any one solve fails.
    pub solver_failure_rate: f64,
    /// Probability that a trajectory message is lost.
    pub message_loss_rate: f64,
    /// Every message arrives this many steps late.
    pub message_delay_steps: u64,
    /// Communication blackouts: (start, duration) in s.
    pub blackouts_s: Vec<(f64, f64)>,
    /// Time without a fresh message after which a follower falls back to safe-distance mode, s.
    pub safe_mode_after_s: f64,
    /// A sudden drop of the actual adhesion: (start s, duration s, μ'/μ0).
    pub adhesion_drop: Option<(f64, f64, f64)>,
}

/// `[plant]` in the file, as is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// RK4 sub-step of the rigid plant, s.
    pub substep_s: f64,
    /// `rigid` (one mass per train, eq. 4) or `multi_mass` (SPEC §14).
    pub model: PlantModel,
    /// Wagons lumped into one mass of the multi-mass plant (the locomotive is always its own).
    pub vehicles_per_mass: usize,
    /// Implicit sub-step of the multi-mass plant, s.
    pub multi_mass_substep_s: f64,
    /// Free slack of a coupler pair, m.
    pub coupler_slack_m: f64,
    /// Draft-gear preload, kN.
    pub draft_gear_preload_kn: f64,
    /// Loading stiffness of a coupling (two gears in series), MN/m.
    pub draft_gear_stiffness_mn_per_m: f64,
    /// Travel of a coupling (two gears) before it locks solid, m.
    pub draft_gear_stroke_m: f64,
    /// Unloading curve as a share of the loading curve (1 − absorptivity).
    pub draft_gear_unloading_ratio: f64,
    /// Stiffness of the locked stage, MN/m.
    pub locked_stiffness_mn_per_m: f64,
    /// Viscous damping of an engaged coupling, kN·s/m.
    pub draft_gear_damping_kn_s_per_m: f64,
    /// Deflection rate over which the force passes from unloading to loading, m/s.
    pub draft_gear_transition_speed_mps: f64,
    /// Coupler force beyond which a step is counted (`coupler_over_limit_steps`), kN.
    pub coupler_force_limit_kn: f64,
}

/// `plant.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// One rigid mass per train, as the paper.
    #[default]
    Rigid,
    /// A lumped mass per vehicle (or group) with draft-gear couplings.
    MultiMass,
}

impl PlantSettings {
    /// The coupling characteristic in SI.
    pub fn draft_gear(&self) -> crate::plant::multi_mass::DraftGear {
        crate::plant::multi_mass::DraftGear {
            slack_m: self.coupler_slack_m,
            preload_n: self.draft_gear_preload_kn * 1e3,
            stiffness_n_per_m: self.draft_gear_stiffness_mn_per_m * 1e6,
            stroke_m: self.draft_gear_stroke_m,
            unloading_ratio: self.draft_gear_unloading_ratio,
            locked_stiffness_n_per_m: self.locked_stiffness_mn_per_m * 1e6,
            damping_n_s_per_m: self.draft_gear_damping_kn_s_per_m * 1e3,
            transition_speed_mps: self.draft_gear_transition_speed_mps,
        }
    }
}

/// `[metrics]` in the file, as is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSettings {
    /// Statistics use t ≥ this (the initial transient is excluded), s.
    pub steady_state_start_s: f64,
}

impl Default for FaultSettings {
    /// No faults: the `[faults]` defaults.
    fn default() -> Self {
        (&FaultsConfig::default()).into()
    }
}

impl Scenario {
    /// Checks a configuration and builds its scenario on a track given in memory; `source`
    /// names the scenario in messages and anchors relative file names (`replay_file`).
    pub fn new(
        config: ScenarioConfig,
        track: TrackProfile,
        source: impl AsRef<Path>,
    ) -> Result<Scenario, InputErrors> {
        load::from_config(&config, Some(track), source.as_ref())
    }

    /// Checks a configuration and builds its scenario, loading `scenario.track_file` relative
    /// to `source` (where the scenario file is or would be).
    pub fn from_config(
        config: ScenarioConfig,
        source: impl AsRef<Path>,
    ) -> Result<Scenario, InputErrors> {
        load::from_config(&config, None, source.as_ref())
    }

    /// [`parse`]: scenario text, `path` naming it and anchoring its track file.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Scenario, InputErrors> {
        parse(text, path.as_ref())
    }

    /// The file form of this scenario (its values as they are now, in file units).
    pub fn to_config(&self) -> ScenarioConfig {
        back::file_form(self)
    }

    /// The scenario as TOML text; read back (same path) it gives an equal scenario.
    pub fn to_toml(&self) -> String {
        self.to_config().to_toml()
    }

    /// Number of control steps of a run.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.control.sampling_time_s).round() as usize
    }
}

impl From<Scenario> for ScenarioConfig {
    fn from(s: Scenario) -> Self {
        s.to_config()
    }
}

impl TryFrom<ScenarioConfig> for Scenario {
    type Error = InputErrors;
    /// Loads the track file relative to the working directory.
    fn try_from(config: ScenarioConfig) -> Result<Self, InputErrors> {
        Scenario::from_config(config, Path::new("scenario.toml"))
    }
}
