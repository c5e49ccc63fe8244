//! The wagons' pneumatic brake (docs/method.md §12): an empirical freight air-brake model of the kind
//! reviewed by Wu, Cole et al. (2021), "Freight train air brake models", Int. J. Rail Transp.
//! 11:1. The locomotive commands a brake-pipe reduction; each wagon's cylinder follows it after
//! its propagation delay, first-order; the shoe force is proportional to the cylinder pressure
//! and the retarding force is the shoe force times the composite shoe's friction φ(v).
//!
//! - `settings`: [`AirBrakeSettings`] (SI) and the steady force for planning;
//! - `shoe`: the friction coefficient φ(v);
//! - `wagon`: one cylinder, integrated exactly;
//! - `air`: [`AirBrake`], one train's brake state, with the release and recharge rules.
//!
//! The plant adds the force (`plant::Plant::advance_with_air_brake`); what to command and when
//! is the controllers' business.

pub(crate) mod air;
pub(crate) mod settings;
pub(crate) mod shoe;
mod wagon;

pub use air::{AirBrake, CommandOutcome};
pub use settings::{AirBrakeSettings, EarlyApplication, REDUCTION_STEP_PA};
pub use shoe::ShoeFriction;

#[cfg(test)]
mod tests;
