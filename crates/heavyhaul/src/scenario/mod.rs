//! The scenario: every parameter of the paper's Table 2 and the defaults of docs/method.md.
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
//! Checks run on the configuration, whether read or built: ranges, cross-field rules, then the
//! rules that need the track; all problems are reported at once, with the file, the key, the
//! value and what is allowed. For a file, a first pass over its table finds unknown keys ("did
//! you mean") and values of the wrong type before serde reads the rest.
//!
//! Layout: everything about a section's keys is in its one file under `section/` (`leader.rs`
//! for `[leader]`, ...): the file-form struct and its `Default`, its checks, its SI struct where
//! it has one, and the conversions both ways; a key is added there (and in the docs and a
//! test). Around the sections, files named for what they do:
//! - `config`: the whole file, [`ScenarioConfig`], and the schema the first pass judges against;
//! - `shape`: that first pass over a file's table (unknown keys, values serde refuses);
//! - `checker`: the checks' tool, one key at a time, problems collected in check order;
//! - `check`: the validation pass, each section's checks in file order;
//! - `geometry`: the rules across sections that need the track (placement, the run's reach);
//! - `assemble`: the whole [`Scenario`] from the sections' conversions, and back;
//! - `spelling`: how a value written back keeps the spelling it was configured with;
//! - `load`: text → table → first pass → serde → checks → track → [`Scenario`].

mod assemble;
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
    AdaptationSettings, AdhesionSettings, ControlSettings, Discretisation, DisturbanceKind,
    DisturbanceSettings, FaultSettings, LeaderSettings, MetricsSettings, PidGains, PlantModel,
    PlantSettings, PlatoonSettings, RpiTubeSettings, TerminalWeight,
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
    /// `scenario.name`: shown in the report.
    pub name: String,
    /// `scenario.description`: free text, kept and written back; the model does not read it.
    pub description: String,
    /// The scenario file it came from.
    pub source: PathBuf,
    /// The track file, resolved relative to the scenario file.
    pub track_file: PathBuf,
    /// The track: gradients, curves and speed limits along the line (docs/method.md §3.4).
    pub track: TrackProfile,
    /// Seed of every random stream of a run (disturbances, message loss, solver failures,
    /// air-brake spread); `--seed` overrides it.
    pub seed: u64,
    /// Length of a run, s: [`Scenario::steps`] control steps.
    pub duration_s: f64,
    /// The rail condition used when none is given on the command line.
    pub condition: RailCondition,
    /// Each train of the platoon: the `[consist]` vehicles and the `[resistance]` Davis law.
    pub train: Train,
    /// The locomotive's traction and electric-braking characteristics (`[traction]`,
    /// `[braking]`) and its adhesive mass M_μ (`consist.adhesive_mass_t`), SI.
    pub locomotive: Locomotive,
    /// The wagons' pneumatic brake (disabled unless the file enables it).
    pub air_brake: AirBrakeSettings,
    /// `[adhesion]`: the curves, the actual adhesion's range, η's speed range, the zones.
    pub adhesion: AdhesionSettings,
    /// `[adaptation]`: fixed or adaptive design, and the adhesion estimator's constants.
    pub adaptation: AdaptationSettings,
    /// `[platoon]`: the formation and its initial state, the derived values filled in.
    pub platoon: PlatoonSettings,
    /// `[leader]`: the leader's speed loop, look-ahead and gap planning, m/s.
    pub leader: LeaderSettings,
    /// `[control]`: the followers' predictive controllers, the horizon in steps.
    pub control: ControlSettings,
    /// `[pid]`: the PID follower's gains.
    pub pid: PidGains,
    /// `[rpi_tube]`: the full-state tube of the `rpi-tube-mpc` follower.
    pub rpi_tube: RpiTubeSettings,
    /// `[disturbance]`: the disturbance model, ρ, and whether the leader is disturbed.
    pub disturbance: DisturbanceSettings,
    /// `[faults]`: injected failures (none by default).
    pub faults: FaultSettings,
    /// `[plant]`: the simulated trains, rigid or multi-mass.
    pub plant: PlantSettings,
    /// `[metrics]`: the statistics window.
    pub metrics: MetricsSettings,
    /// The configuration it was built from: how to spell its values when written back.
    config: Spelling,
}

impl Scenario {
    /// Checks a configuration and builds its scenario on a track given in memory; `source`
    /// names the scenario in messages and anchors relative file names (a replay file's).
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
        assemble::file_form(self)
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
