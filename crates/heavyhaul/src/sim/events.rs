//! What the closed loop logs besides the rows: faults, fallbacks and mode changes, written as
//! `events.csv`. Kinds are an enum; their names are the strings of the file.

use serde::Serialize;
use std::fmt;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// No acceleration fits every train of the platoon (SPEC §5), from this step on.
    StringInfeasibleStart,
    StringInfeasibleEnd,
    /// The line limit overrides the string-feasibility rule: the formation gives way.
    LimitPriorityStart,
    LimitPriorityEnd,
    /// The safety filter overrides a train's controller (line limit or safety spacing).
    SafetyOverrideStart,
    SafetyOverrideEnd,
    /// A train stopped on the line although it applied traction (a climb beyond its means).
    StallStart,
    StallEnd,
    /// An air-brake application (or deepening), a release, an application refused before the
    /// reservoirs recharged.
    AirBrakeApply,
    AirBrakeRelease,
    AirBrakeRefused,
    /// The actual adhesion of some train left the design range [factor·μ0, μ0].
    AdhesionBelowDesignStart,
    AdhesionBelowDesignEnd,
    /// A follower without fresh messages brakes moderately to open the gap.
    SafeModeStart,
    SafeModeEnd,
    /// A solve failed (or a failure was injected) and the controller fell back.
    SolverFallback,
    /// The gap was below the safety spacing (25).
    SafetyViolation,
    /// A train changed the design it plans on (the adaptive design, issue 18).
    DesignSwitch,
}

impl EventKind {
    pub const ALL: [EventKind; 18] = [
        EventKind::StringInfeasibleStart,
        EventKind::StringInfeasibleEnd,
        EventKind::LimitPriorityStart,
        EventKind::LimitPriorityEnd,
        EventKind::SafetyOverrideStart,
        EventKind::SafetyOverrideEnd,
        EventKind::StallStart,
        EventKind::StallEnd,
        EventKind::AirBrakeApply,
        EventKind::AirBrakeRelease,
        EventKind::AirBrakeRefused,
        EventKind::AdhesionBelowDesignStart,
        EventKind::AdhesionBelowDesignEnd,
        EventKind::SafeModeStart,
        EventKind::SafeModeEnd,
        EventKind::SolverFallback,
        EventKind::SafetyViolation,
        EventKind::DesignSwitch,
    ];

    /// The name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::StringInfeasibleStart => "string_infeasible_start",
            EventKind::StringInfeasibleEnd => "string_infeasible_end",
            EventKind::LimitPriorityStart => "limit_priority_start",
            EventKind::LimitPriorityEnd => "limit_priority_end",
            EventKind::SafetyOverrideStart => "safety_override_start",
            EventKind::SafetyOverrideEnd => "safety_override_end",
            EventKind::StallStart => "stall_start",
            EventKind::StallEnd => "stall_end",
            EventKind::AirBrakeApply => "air_brake_apply",
            EventKind::AirBrakeRelease => "air_brake_release",
            EventKind::AirBrakeRefused => "air_brake_refused",
            EventKind::AdhesionBelowDesignStart => "adhesion_below_design_start",
            EventKind::AdhesionBelowDesignEnd => "adhesion_below_design_end",
            EventKind::SafeModeStart => "safe_mode_start",
            EventKind::SafeModeEnd => "safe_mode_end",
            EventKind::SolverFallback => "solver_fallback",
            EventKind::SafetyViolation => "safety_violation",
            EventKind::DesignSwitch => "design_switch",
        }
    }
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A logged event: what happened, when, to which train (1 = leader; 0 = the whole platoon).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub time_s: f64,
    pub step: usize,
    pub train: usize,
    pub kind: EventKind,
    pub detail: String,
}

/// A condition logged when it starts and when it ends, not at every step it holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeTrigger {
    start: EventKind,
    end: EventKind,
    active: bool,
}

impl EdgeTrigger {
    /// A trigger that is inactive until its first rising edge.
    pub const fn new(start: EventKind, end: EventKind) -> Self {
        EdgeTrigger {
            start,
            end,
            active: false,
        }
    }

    /// Takes this step's value of the condition; returns the start kind on a rising edge, the
    /// end kind on a falling one, nothing while it stays.
    pub fn update(&mut self, now: bool) -> Option<EventKind> {
        if now == self.active {
            return None;
        }
        self.active = now;
        Some(if now { self.start } else { self.end })
    }

    pub fn is_active(&self) -> bool {
        self.active
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edge_trigger_fires_once_per_edge() {
        let mut e = EdgeTrigger::new(EventKind::SafeModeStart, EventKind::SafeModeEnd);
        let signal = [
            false, true, true, true, false, false, true, false, true, true,
        ];
        let fired: Vec<(usize, EventKind)> = signal
            .iter()
            .enumerate()
            .filter_map(|(k, &x)| e.update(x).map(|kind| (k, kind)))
            .collect();
        use EventKind::{SafeModeEnd as End, SafeModeStart as Start};
        assert_eq!(
            fired,
            [(1, Start), (4, End), (6, Start), (7, End), (8, Start)]
        );
        assert!(e.is_active());
    }

    #[test]
    fn kinds_serialise_to_their_names() {
        for k in EventKind::ALL {
            assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{k}\""));
        }
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(Event {
            time_s: 1.5,
            step: 3,
            train: 2,
            kind: EventKind::SafetyViolation,
            detail: "x".into(),
        })
        .unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "time_s,step,train,kind,detail\n1.5,3,2,safety_violation,x\n"
        );
    }
}
