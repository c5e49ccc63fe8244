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
    /// `[scenario]`: name, track file, seed, duration, rail condition.
    pub scenario: ScenarioSection,
    /// `[consist]`: the locomotive and its wagons (docs/method.md §3.1).
    pub consist: ConsistConfig,
    /// `[resistance]`: the Davis running resistance (docs/method.md §3.2).
    pub resistance: ResistanceConfig,
    /// `[traction]`: the locomotive's traction characteristic (docs/method.md §4.1).
    pub traction: TractionConfig,
    /// `[braking]`: the locomotive's electric-braking characteristic (docs/method.md §4.1).
    pub braking: BrakingConfig,
    /// Optional in files: absent, the trains have no air brake.
    pub air_brake: AirBrakeConfig,
    /// `[adhesion]`, its curves and zones (docs/method.md §4.2).
    pub adhesion: AdhesionConfig,
    /// Which design the followers use: one fixed, or switched from their adhesion estimates.
    pub adaptation: AdaptationConfig,
    /// `[platoon]`: the formation and its initial state (docs/method.md §5).
    pub platoon: PlatoonConfig,
    /// `[leader]`: the leader's speed loop, look-ahead and gap planning (docs/method.md §5, §12).
    pub leader: LeaderConfig,
    /// `[control]`: the followers' predictive controllers (docs/method.md §7.1).
    pub control: ControlConfig,
    /// `[pid]`: the PID follower's gains (docs/method.md §7.3).
    pub pid: PidGains,
    /// Optional: the `rpi-tube-mpc` follower's tube (defaults of [`RpiTubeSettings`]).
    pub rpi_tube: RpiTubeSettings,
    /// `[disturbance]`: what disturbs the trains and how hard (docs/method.md §8).
    pub disturbance: DisturbanceConfig,
    /// `[faults]`: injected failures (none by default).
    pub faults: FaultsConfig,
    /// `[plant]`: the simulated trains, rigid or multi-mass (docs/method.md §14).
    pub plant: PlantSettings,
    /// `[metrics]`: the statistics window (docs/method.md §9).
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

    /// The scenario's name (`scenario.name`).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.scenario.name = name.into();
        self
    }

    /// The seed of a run's random streams (`scenario.seed`).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.scenario.seed = seed;
        self
    }

    /// The length of a run, s (`scenario.duration_s`).
    pub fn with_duration_s(mut self, duration_s: f64) -> Self {
        self.scenario.duration_s = duration_s;
        self
    }

    /// The rail condition a run uses when none is given (`scenario.condition`).
    pub fn with_condition(mut self, condition: RailCondition) -> Self {
        self.scenario.condition = condition;
        self
    }

    /// N, leader included.
    pub fn with_trains(mut self, trains: usize) -> Self {
        self.platoon.trains = trains;
        self
    }

    /// The followers' solver backend (`control.solver`).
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
