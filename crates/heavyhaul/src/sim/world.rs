//! What a closed-loop run fixes before its first step, shared with the threads that decide
//! its followers.

use crate::control::context::ControlContext;
use crate::control::design::ControlDesign;
use crate::control::leader::air_schedule::AirSchedule;
use crate::control::leader::gap_plan::GapPlan;
use crate::control::leader::nominal_run::LeaderMotion;
use crate::line::envelope::SpeedEnvelope;
use crate::scenario::Scenario;
use crate::train::grade_map::GradeForceMap;

/// What does not change during a run; shared with the helper threads.
pub(crate) struct World {
    pub scenario: Scenario,
    pub design: ControlDesign,
    pub grade_map: GradeForceMap,
    /// The leader's look-ahead speed profile (when the scenario asks for one).
    pub envelope: Option<SpeedEnvelope>,
    /// The planned gap openings (when the scenario plans gaps).
    pub gap_plan: Option<GapPlan>,
    /// The platoon's air-brake cycles by position (when the trains have an air brake).
    pub air_schedule: Option<AirSchedule>,
    /// The leader's nominal motion the schedule was planned on (with the schedule).
    pub nominal_motion: Option<LeaderMotion>,
    /// One train's own braking curve along the line (with the look-ahead), for the safety filter.
    pub train_envelope: Option<SpeedEnvelope>,
    /// The least speed that clears the climbs ahead (with the look-ahead), for the safety filter.
    pub momentum: Option<SpeedEnvelope>,
}

impl World {
    pub fn ctx(&self) -> ControlContext<'_> {
        ControlContext::new(&self.scenario, &self.design)
            .with_grade_map(&self.grade_map)
            .with_gap_plan(self.gap_plan.as_ref())
    }
}
