//! What a line asks of the platoon (docs/method.md §12): the acceleration each train can hold at its own
//! position ([`capability`]), whether the formation can share one acceleration along the line
//! ([`feasibility`], the formation feasibility map) and the stretches where a single train
//! cannot climb or hold the line limit ([`line_check`], the warnings of `heavyhaul check`).
//!
//! The pneumatic brake is not an electric input: it enters as [`ExtraBraking`], a deceleration
//! added to the braking side only, never to the input set U that the 0.1 m/s² bound applies to.

pub mod capability;
pub mod envelope;
pub mod feasibility;
pub mod interval;
pub mod line_check;
pub mod momentum;
pub mod stretch;

pub use capability::{Capability, ExtraBraking};
pub use feasibility::{FeasibilityMap, FeasibilityOptions, InfeasibleStretch, MapSample};
pub use interval::AccelInterval;
pub use line_check::{check_line, LineWarning, LineWarningKind, MIN_CLIMB_SPEED_KMH};
pub use stretch::Stretch;

#[cfg(test)]
mod tests;
