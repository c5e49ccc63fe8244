//! What the loop keeps of one train from step to step, in one place: its state, its air brake
//! and valve, its last command, the links it receives on and the conditions it logs on their
//! edges.

use super::*;

/// One train of the run; [`ClosedLoop`] holds one per train, leader first.
pub(super) struct TrainSlot {
    /// The train's position and speed at the step's start.
    pub state: TrainState,
    /// Where the plant moved it to; becomes `state` at the step's end.
    pub next_state: TrainState,
    /// Its air brake (none without `[air_brake]`).
    pub air: Option<AirUnit>,
    /// Its last command after the safety filter (for the input rate limit).
    pub previous_command: Option<f64>,
    /// The leader's plans to this train (the leader's own is unused).
    pub leader_link: Link<LeaderPlan>,
    /// The predecessor's trajectories to this train (used from the third train on).
    pub traj_link: Link<NominalTrajectory>,
    pub edges: TrainEdges,
}

/// A train's air brake and the valve command the loop holds for it.
pub(super) struct AirUnit {
    pub brake: AirBrake,
    /// The reduction the brake valve is set to, Pa (0: release), held until changed.
    pub command_pa: f64,
    /// Set by hand: the schedule leaves the valve alone.
    pub manual: bool,
    /// Until when the train puts off a release that the safety filter would answer with a new
    /// application, s.
    pub hold_until_s: f64,
}

/// A train's conditions logged on their edges.
pub(super) struct TrainEdges {
    /// Unused for the leader.
    pub safe_mode: EdgeTrigger,
    pub safety_override: EdgeTrigger,
    pub stall: EdgeTrigger,
}

impl TrainSlot {
    /// One slot per initial state, leader first; `air_brakes` has one per train or none.
    pub(super) fn all(states: &[TrainState], air_brakes: Vec<AirBrake>) -> Vec<TrainSlot> {
        let mut brakes = air_brakes.into_iter();
        states
            .iter()
            .map(|&state| TrainSlot {
                state,
                next_state: state,
                air: brakes.next().map(AirUnit::released),
                previous_command: None,
                leader_link: Link::default(),
                traj_link: Link::default(),
                edges: TrainEdges::new(),
            })
            .collect()
    }
}

impl AirUnit {
    /// Every valve starts at release, set by the schedule.
    fn released(brake: AirBrake) -> Self {
        AirUnit {
            brake,
            command_pa: 0.0,
            manual: false,
            hold_until_s: f64::NEG_INFINITY,
        }
    }
}

impl TrainEdges {
    fn new() -> Self {
        use EventKind::*;
        TrainEdges {
            safe_mode: EdgeTrigger::new(SafeModeStart, SafeModeEnd),
            safety_override: EdgeTrigger::new(SafetyOverrideStart, SafetyOverrideEnd),
            stall: EdgeTrigger::new(StallStart, StallEnd),
        }
    }
}
