//! The scenario file as data: one struct per TOML section, field names = file keys (units in the
//! names), each section's defaults in its one `Default` impl. Missing keys take those defaults,
//! unknown keys are refused. Nothing here is range-checked: [`ScenarioConfig::validate`] and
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

use super::checker::Choice;
pub use super::section::{
    AdaptationConfig, AdhesionConfig, AirBrakeConfig, BrakingConfig, ConsistConfig, ControlConfig,
    DesignMode, EtaRange, LeaderConfig, PlatoonConfig, ResistanceConfig, TractionConfig,
    ZoneConfig,
};
use super::{MetricsSettings, PidGains, PlantSettings, RpiTubeSettings};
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

/// `[scenario]`. A file must give `track_file` and `duration_s`; in code they default to none
/// (the track is then handed over as a profile) and 1000 s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioSection {
    pub name: String,
    pub description: String,
    /// The track CSV, relative to the scenario file.
    pub track_file: String,
    pub seed: u64,
    pub duration_s: f64,
    /// The rail condition used when none is given on the command line.
    pub condition: RailCondition,
}

impl Default for ScenarioSection {
    fn default() -> Self {
        ScenarioSection {
            name: "unnamed".into(),
            description: String::new(),
            track_file: String::new(),
            seed: 1,
            duration_s: 1000.0,
            condition: RailCondition::Dry,
        }
    }
}

/// `disturbance.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceModel {
    None,
    /// w i.i.d. uniform in [−ρη, ρη].
    Uniform,
    /// μ' wanders (Ornstein–Uhlenbeck, `adhesion_correlation_s`); w arises through saturation.
    Adhesion,
    /// w per train and step from `replay_file`.
    Replay,
}

/// `[disturbance]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    pub kind: DisturbanceModel,
    /// Actual-to-design bound ratio ρ.
    pub rho: f64,
    pub adhesion_correlation_s: f64,
    /// CSV of `step, train, w_mps2`, relative to the scenario file (needed by `kind = "replay"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay_file: Option<String>,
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

/// `[faults]`: injected failures (none by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsConfig {
    /// Steps at which every follower's solver fails.
    pub solver_failure_steps: Vec<u64>,
    pub solver_failure_rate: f64,
    pub message_loss_rate: f64,
    pub message_delay_steps: u64,
    /// Blackout starts, one duration each.
    pub blackout_start_s: Vec<f64>,
    pub blackout_duration_s: Vec<f64>,
    pub safe_mode_after_s: f64,
    /// A sudden drop of the actual adhesion; `None`: no drop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adhesion_drop_start_s: Option<f64>,
    pub adhesion_drop_duration_s: f64,
    /// μ'/μ0 during the drop.
    pub adhesion_drop_factor: f64,
}

impl Default for FaultsConfig {
    fn default() -> Self {
        FaultsConfig {
            solver_failure_steps: Vec::new(),
            solver_failure_rate: 0.0,
            message_loss_rate: 0.0,
            message_delay_steps: 0,
            blackout_start_s: Vec::new(),
            blackout_duration_s: Vec::new(),
            safe_mode_after_s: 5.0,
            adhesion_drop_start_s: None,
            adhesion_drop_duration_s: 10.0,
            adhesion_drop_factor: 0.5,
        }
    }
}

impl Default for PlantSettings {
    fn default() -> Self {
        // Sources and assumptions: data/README.md, "Draft gear and couplers".
        PlantSettings {
            substep_s: 0.1,
            model: super::PlantModel::Rigid,
            vehicles_per_mass: 1,
            multi_mass_substep_s: 0.05,
            coupler_slack_m: 0.0095,
            draft_gear_preload_kn: 150.0,
            draft_gear_stiffness_mn_per_m: 5.45,
            draft_gear_stroke_m: 0.166,
            draft_gear_unloading_ratio: 0.2,
            locked_stiffness_mn_per_m: 100.0,
            draft_gear_damping_kn_s_per_m: 50.0,
            draft_gear_transition_speed_mps: 0.02,
            coupler_force_limit_kn: 2250.0,
        }
    }
}

impl Default for MetricsSettings {
    fn default() -> Self {
        MetricsSettings {
            steady_state_start_s: 60.0,
        }
    }
}

impl ScenarioConfig {
    /// Every key a file may hold: the default with each optional key set, as a TOML table. The
    /// unknown-key check and the type check of a file are made against it.
    pub(crate) fn schema() -> toml::Table {
        let mut c = ScenarioConfig::default();
        c.consist = ConsistConfig::every_key();
        c.platoon = PlatoonConfig::every_key();
        c.disturbance.replay_file = Some(String::new());
        c.faults.adhesion_drop_start_s = Some(0.0);
        c.adaptation = AdaptationConfig::every_key();
        c.control = ControlConfig::every_key();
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

impl Choice for DisturbanceModel {
    const NAMES: &'static [&'static str] = &["none", "uniform", "adhesion", "replay"];
}
impl Choice for super::PlantModel {
    const NAMES: &'static [&'static str] = &["rigid", "multi_mass"];
}
