//! One file per TOML section: its file form and defaults, its checks, and its conversions to
//! and from the SI form (with the SI struct, where the section has one of its own). Sections
//! whose file units are SI already (`[pid]`, `[rpi_tube]`, `[plant]`, `[metrics]`) have one
//! struct for both forms.

pub(super) mod adaptation;
pub(super) mod adhesion;
pub(super) mod air_brake;
pub(super) mod characteristic;
pub(super) mod consist;
pub(super) mod control;
pub(super) mod disturbance;
pub(super) mod faults;
pub(super) mod leader;
pub(super) mod metrics;
pub(super) mod pid;
pub(super) mod plant;
pub(super) mod platoon;
pub(super) mod resistance;
pub(super) mod rpi_tube;
pub(super) mod scenario;
pub(super) mod zones;

pub use adaptation::{AdaptationConfig, AdaptationSettings, DesignMode};
pub use adhesion::{AdhesionConfig, AdhesionSettings, EtaRange};
pub use air_brake::AirBrakeConfig;
pub use characteristic::{BrakingConfig, TractionConfig};
pub use consist::ConsistConfig;
pub use control::{ControlConfig, ControlSettings, Discretisation, TerminalWeight};
pub use disturbance::{DisturbanceConfig, DisturbanceKind, DisturbanceModel, DisturbanceSettings};
pub use faults::{FaultSettings, FaultsConfig};
pub use leader::{LeaderConfig, LeaderSettings};
pub use metrics::MetricsSettings;
pub use pid::PidGains;
pub use plant::{PlantModel, PlantSettings};
pub use platoon::{PlatoonConfig, PlatoonSettings};
pub use resistance::ResistanceConfig;
pub use rpi_tube::RpiTubeSettings;
pub use scenario::ScenarioSection;
pub use zones::ZoneConfig;
