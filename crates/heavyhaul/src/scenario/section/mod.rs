//! One file per TOML section: its file form and defaults, its checks, and its conversions to
//! and from the SI form (with the SI struct, where the section has one of its own).

pub(super) mod control;
pub(super) mod leader;
pub(super) mod pid;
pub(super) mod rpi_tube;

pub use control::{ControlConfig, ControlSettings, Discretisation, TerminalWeight};
pub use leader::{LeaderConfig, LeaderSettings};
pub use pid::PidGains;
pub use rpi_tube::RpiTubeSettings;
