//! What a line asks of the platoon (docs/method.md §12): the acceleration each train can hold at its own
//! position (`capability`), whether the formation can share one acceleration along the line
//! (`feasibility`, the formation feasibility map) and the stretches where a single train
//! cannot climb or hold the line limit (`line_check`, the warnings of `heavyhaul check`), and
//! whether one train can carry the line at all (`trip`, climbs it stops on).
//!
//! The pneumatic brake is not an electric input: it enters as [`ExtraBraking`], a deceleration
//! added to the braking side only, never to the input set U that the 0.1 m/s² bound applies to.

pub(crate) mod capability;
pub(crate) mod envelope;
pub(crate) mod feasibility;
pub(crate) mod interval;
pub(crate) mod line_check;
pub(crate) mod momentum;
pub(crate) mod stretch;
pub mod trip;

pub use capability::{Capability, ExtraBraking};
pub use envelope::SpeedEnvelope;
pub use feasibility::{
    FeasibilityMap, FeasibilityOptions, InfeasibleStretch, MapSample, TrainSample, DEFAULT_STEP_M,
    MAX_MAP_SAMPLES,
};
pub use interval::AccelInterval;
pub use line_check::{
    check_line, LineWarning, LineWarningKind, LINE_CHECK_STEP_M, MIN_CLIMB_SPEED_KMH,
};
pub use stretch::Stretch;
pub use trip::{trip_feasibility, TripFeasibility, TripStop};

#[cfg(test)]
mod tests;
