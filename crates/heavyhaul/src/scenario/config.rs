//! The scenario file as data: [`ScenarioConfig`], one struct per TOML section, field names = file
//! keys (units in the names). Each section's struct and its one `Default` are in the section's
//! file (`section/`), re-exported here. Missing keys take those defaults, unknown keys are
//! refused. Nothing here is range-checked: [`ScenarioConfig::validate`] and
//! [`Scenario::new`](super::Scenario::new) do that, all problems at once.
//!
//! Optional keys whose default depends on other values (`adhesive_mass_t`, `train_length_m`,
//! `leader_start_m`, ...) are `Option`s: `None` means "derive it", as when the key is absent.
//!
//! ```
//! use heavyhaul::scenario::{Scenario, ScenarioConfig};
//! # let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
//! // The paper's setup with three trains, placed where scenarios/*.toml are.
//! let config = ScenarioConfig::default()
//!     .with_track_file("../data/tracks/default.csv")
//!     .with_trains(3)
//!     .with_seed(7);
//! let scenario = Scenario::from_config(config, repo.join("scenarios/mine.toml"))?;
//! assert_eq!(scenario.platoon.trains, 3);
//! // Written back and read again: the same scenario.
//! let text = scenario.to_toml();
//! assert_eq!(Scenario::from_toml_str(&text, &scenario.source)?, scenario);
//! # Ok::<(), heavyhaul::error::InputErrors>(())
//! ```

pub use super::section::{
    AdaptationConfig, AdhesionConfig, AirBrakeConfig, BrakingConfig, ConsistConfig, ControlConfig,
    DesignMode, DisturbanceConfig, DisturbanceModel, EtaRange, FaultsConfig, LeaderConfig,
    PlatoonConfig, ResistanceConfig, ScenarioSection, TractionConfig, ZoneConfig,
};
use super::section::{MetricsSettings, PidGains, PlantSettings, RpiTubeSettings};
use crate::adhesion::RailCondition;
use crate::solver::Backend;
use serde::{Deserialize, Serialize};

/// The whole file. `ScenarioConfig::default()` is the paper's setup (Table 2) without a track file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioConfig {
    pub scenario: ScenarioSection,
    pub consist: ConsistConfig,
    pub resistance: ResistanceConfig,
    pub traction: TractionConfig,
    pub braking: BrakingConfig,
    /// Optional in files: absent, the trains have no air brake.
    pub air_brake: AirBrakeConfig,
    pub adhesion: AdhesionConfig,
    /// Which design the followers use: one fixed, or switched from their adhesion estimates.
    pub adaptation: AdaptationConfig,
    pub platoon: PlatoonConfig,
    pub leader: LeaderConfig,
    pub control: ControlConfig,
    pub pid: PidGains,
    /// Optional: the `rpi-tube-mpc` follower's tube (defaults of [`RpiTubeSettings`]).
    pub rpi_tube: RpiTubeSettings,
    pub disturbance: DisturbanceConfig,
    pub faults: FaultsConfig,
    pub plant: PlantSettings,
    pub metrics: MetricsSettings,
}

impl ScenarioConfig {
    /// Every key a file may hold: the default with each optional key set, as a TOML table. The
    /// unknown-key check and the type check of a file are made against it.
    pub(crate) fn schema() -> toml::Table {
        let c = ScenarioConfig {
            consist: ConsistConfig::every_key(),
            adaptation: AdaptationConfig::every_key(),
            platoon: PlatoonConfig::every_key(),
            control: ControlConfig::every_key(),
            disturbance: DisturbanceConfig::every_key(),
            faults: FaultsConfig::every_key(),
            rpi_tube: RpiTubeSettings::every_key(),
            ..ScenarioConfig::default()
        };
        toml::Table::try_from(&c).expect("the default configuration serializes")
    }

    /// The configuration as TOML text (every key, defaults included).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a configuration always serializes")
    }

    /// The track CSV, relative to where the scenario file is (or will be).
    pub fn with_track_file(mut self, path: impl Into<String>) -> Self {
        self.scenario.track_file = path.into();
        self
    }

    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.scenario.name = name.into();
        self
    }

    pub fn with_seed(mut self, seed: u64) -> Self {
        self.scenario.seed = seed;
        self
    }

    pub fn with_duration_s(mut self, duration_s: f64) -> Self {
        self.scenario.duration_s = duration_s;
        self
    }

    pub fn with_condition(mut self, condition: RailCondition) -> Self {
        self.scenario.condition = condition;
        self
    }

    /// N, leader included.
    pub fn with_trains(mut self, trains: usize) -> Self {
        self.platoon.trains = trains;
        self
    }

    pub fn with_solver(mut self, solver: Backend) -> Self {
        self.control.solver = solver;
        self
    }

    /// The disturbance model and its actual-to-design ratio ρ.
    pub fn with_disturbance(mut self, kind: DisturbanceModel, rho: f64) -> Self {
        self.disturbance.kind = kind;
        self.disturbance.rho = rho;
        self
    }
}
