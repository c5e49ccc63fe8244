//! What the closed loop logs besides the rows: faults, fallbacks and mode changes, written as
//! `events.csv`. Kinds are an enum; their names are the strings of the file.

use crate::adhesion::RailCondition;
use crate::control::follower::Fallback;
use crate::solver::SolveStatus;
use serde::{Serialize, Serializer};
use std::fmt;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// No acceleration fits every train of the platoon (docs/method.md §5), from this step on.
    StringInfeasibleStart,
    /// Some acceleration fits every train again: the formation can be held.
    StringInfeasibleEnd,
    /// The line limit overrides the string-feasibility rule: the formation gives way.
    LimitPriorityStart,
    /// The leader's acceleration fits every train within the line limit again.
    LimitPriorityEnd,
    /// The safety filter overrides a train's controller (line limit or safety spacing).
    SafetyOverrideStart,
    /// The safety filter leaves the train's command to its controller again.
    SafetyOverrideEnd,
    /// A train is below 0.5 m/s while it applies traction: stalled (a climb beyond its means).
    StallStart,
    /// The stall is over: the train runs at 0.5 m/s or more, or no longer applies traction.
    StallEnd,
    /// An air-brake application from release, or a deeper reduction while applied.
    AirBrakeApply,
    /// An air-brake release (a reduction of 0, or a lighter one, which releases fully).
    AirBrakeRelease,
    /// An application refused because the reservoirs had not recharged since the last
    /// release (`[air_brake] early_application = "refuse"`); the brake stays released.
    AirBrakeRefused,
    /// The actual adhesion of some train left the design range [factor·μ0, μ0].
    AdhesionBelowDesignStart,
    /// Every train's actual adhesion is back within the design range.
    AdhesionBelowDesignEnd,
    /// A follower without fresh messages brakes moderately to open the gap.
    SafeModeStart,
    /// The follower's messages are fresh again: its controller takes over.
    SafeModeEnd,
    /// A solve failed (or a failure was injected) and the controller fell back.
    SolverFallback,
    /// The gap was below the safety spacing (25).
    SafetyViolation,
    /// A train changed the design it plans on (the adaptive design of the adhesion zones).
    DesignSwitch,
}

impl EventKind {
    /// Every kind, in the order declared.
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
    /// Time of the step the event was logged in, k·δ, s.
    pub time_s: f64,
    /// The step k, 0-based.
    pub step: usize,
    /// The train it concerns: 1 = leader; 0 = the whole platoon.
    pub train: usize,
    /// What happened; [`EventKind::name`] is the `kind` column of `events.csv`.
    pub kind: EventKind,
    /// What the event carries; `events.csv` writes its sentence.
    pub detail: EventDetail,
}

/// The data of an event. Its `Display` (and its serialisation) is the sentence of `events.csv`.
#[derive(Debug, Clone, PartialEq)]
pub enum EventDetail {
    /// No acceleration fits every train of the platoon.
    StringInfeasible,
    /// The line limit overrides the string-feasibility rule.
    LimitPriority,
    /// Some train's actual adhesion is below `min_factor`·μ0.
    LowAdhesion {
        /// The design range's lower edge as a fraction of μ0 (`[adhesion] actual_min_factor`).
        min_factor: f64,
    },
    /// The safety filter overrides the controller, for `cause`, with or without the air brake.
    SafetyOverride {
        /// What made the filter act (set on the start event; the end event's is not meaningful).
        cause: OverrideCause,
        /// The filter also called on the train's air brake for braking the electric brake
        /// cannot give.
        with_air_brake: bool,
    },
    /// A train stopped on the line, and why.
    Stall(Stall),
    /// A stalled train moves again.
    MovingAgain,
    /// An air-brake application of `reduction_kpa`, reduced to `recharge_fraction` of it when
    /// the reservoirs had not recharged (1: not reduced).
    AirBrakeApplied {
        /// The brake-pipe reduction commanded, kPa.
        reduction_kpa: f64,
        /// Share of the full cylinder pressure the application got, in [0, 1].
        recharge_fraction: f64,
    },
    /// A deeper reduction while applied (graduated application).
    AirBrakeDeepened {
        /// The new brake-pipe reduction, kPa.
        reduction_kpa: f64,
    },
    /// The air brake released.
    AirBrakeReleased,
    /// An application of `reduction_kpa` refused: the reservoirs recharge in `recharged_in_s`.
    AirBrakeRefused {
        /// The brake-pipe reduction asked for, kPa.
        reduction_kpa: f64,
        /// Time until the reservoirs have recharged, s.
        recharged_in_s: f64,
    },
    /// The follower's messages are `age_steps` old (safe mode after `limit_steps`): logged
    /// when safe mode starts and when it ends.
    MessageAge {
        /// Age of the older of its latest leader plan and predecessor trajectory, steps since
        /// sent.
        age_steps: usize,
        /// The age beyond which safe mode holds: `[faults] safe_mode_after_s` / δ, rounded up.
        limit_steps: usize,
    },
    /// A solve ended with `status` (none: skipped) and the follower used `fallback`.
    SolverFallback {
        /// How the solve ended (an injected failure reads `numerical_error`); `None`: no solve.
        status: Option<SolveStatus>,
        /// The failure was injected by `[faults]`, not the solver's own.
        injected: bool,
        /// The replacement input the follower used (docs/method.md §7.4).
        fallback: Fallback,
    },
    /// The gap fell below the safety spacing.
    SafetyViolation {
        /// Gap from the predecessor's tail to this train's head, m.
        gap_m: f64,
        /// The safety spacing of eq. (25) it fell below, m.
        safety_spacing_m: f64,
    },
    /// The follower now plans on the design of `condition`.
    DesignSwitch {
        /// The rail condition of the design now planned on.
        condition: RailCondition,
    },
}

/// What made the safety filter override a controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverrideCause {
    /// The gap to the predecessor nears the safety spacing (25), within the filter's 100 m
    /// margin: the filter brakes.
    SafetySpacing,
    /// The line limit within the next 10 s, or the train's braking curve to a lower limit
    /// ahead, caps the command.
    LineLimit,
    /// Neither cap bound the command, but the air brake was called on in advance: for the
    /// spacing the closing speed would leave after the air brake's build-up time, or for a
    /// limit ahead.
    SafetySpacingAhead,
}

/// Where a train stopped and the forces that stopped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall {
    /// Head position where the train stalled, m.
    pub position_m: f64,
    /// Gradient under its head there, ‰ (positive uphill).
    pub gradient_permille: f64,
    /// The most traction the locomotive had, min(characteristic, μ'·M_μ·g) (eq. (20)), N.
    pub traction_n: f64,
    /// Adhesion, not the traction characteristic, set that most.
    pub adhesion_bound: bool,
    /// The actual adhesion coefficient μ' under the locomotive.
    pub mu: f64,
    /// The gradient and curve force against the train, summed over its length (eq. (3)), N.
    pub grade_n: f64,
    /// Its running resistance r(v) at the stall speed (eq. (2)), N.
    pub resistance_n: f64,
}

impl Stall {
    /// Its traction would have moved it: it was braked to a stop.
    pub fn braked_to_stop(&self) -> bool {
        self.traction_n > self.grade_n + self.resistance_n
    }
}

impl fmt::Display for OverrideCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            OverrideCause::SafetySpacing => "the safety spacing",
            OverrideCause::LineLimit => "the line limit",
            OverrideCause::SafetySpacingAhead => "the safety spacing ahead",
        })
    }
}

impl fmt::Display for Stall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (km, grade) = (self.position_m / 1000.0, self.gradient_permille);
        let traction_kn = self.traction_n / 1000.0;
        if self.braked_to_stop() {
            return write!(
                f,
                "stopped at km {km:.2} on {grade:.1} ‰, braked to a stop (its traction, {traction_kn:.0} kN, would move it against {:.0} kN of gradient and resistance)",
                (self.grade_n + self.resistance_n) / 1000.0
            );
        }
        let binding = if self.adhesion_bound {
            "adhesion"
        } else {
            "the traction characteristic"
        };
        write!(
            f,
            "stopped at km {km:.2} on {grade:.1} ‰: the most traction, {traction_kn:.0} kN (limited by {binding}, μ {:.3}), is below the gradient force {:.0} kN plus the resistance {:.0} kN",
            self.mu,
            self.grade_n / 1000.0,
            self.resistance_n / 1000.0
        )
    }
}

impl fmt::Display for EventDetail {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use EventDetail::*;
        match self {
            StringInfeasible => f.write_str("no acceleration fits every train of the platoon"),
            LimitPriority => f.write_str("the line limit overrides the string-feasibility rule"),
            LowAdhesion { min_factor } => write!(f, "actual adhesion below {min_factor}·mu0"),
            SafetyOverride {
                cause,
                with_air_brake,
            } => {
                let with_air = if *with_air_brake {
                    ", with the air brake"
                } else {
                    ""
                };
                write!(f, "{cause} overrides the controller{with_air}")
            }
            Stall(s) => s.fmt(f),
            MovingAgain => f.write_str("moving again"),
            AirBrakeApplied {
                reduction_kpa: kpa,
                recharge_fraction,
            } if *recharge_fraction < 1.0 => write!(
                f,
                "{kpa:.0} kPa, reduced to {:.0} % (reservoirs not recharged)",
                100.0 * recharge_fraction
            ),
            AirBrakeApplied { reduction_kpa, .. } => write!(f, "{reduction_kpa:.0} kPa"),
            AirBrakeDeepened { reduction_kpa } => write!(f, "deepened to {reduction_kpa:.0} kPa"),
            AirBrakeReleased => f.write_str("release"),
            AirBrakeRefused {
                reduction_kpa: kpa,
                recharged_in_s,
            } => write!(
                f,
                "{kpa:.0} kPa refused: reservoirs recharged in {recharged_in_s:.0} s"
            ),
            MessageAge {
                age_steps,
                limit_steps,
            } => write!(
                f,
                "last message {age_steps} steps old (limit {limit_steps})"
            ),
            SolverFallback {
                status,
                injected,
                fallback,
            } => write!(
                f,
                "solve {} ({}), used {}",
                status.map_or("skipped", crate::sim::status_name),
                if *injected {
                    "injected fault"
                } else {
                    "solver"
                },
                fallback.name()
            ),
            SafetyViolation {
                gap_m,
                safety_spacing_m,
            } => write!(
                f,
                "gap {gap_m:.1} m below the safety spacing {safety_spacing_m:.1} m"
            ),
            DesignSwitch { condition } => write!(f, "design switched to {condition}"),
        }
    }
}

impl Serialize for EventDetail {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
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

    /// The condition held at the last update: a start was logged and its end not yet.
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
            detail: EventDetail::SafetyViolation {
                gap_m: 101.26,
                safety_spacing_m: 150.0,
            },
        })
        .unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text,
            "time_s,step,train,kind,detail\n1.5,3,2,safety_violation,gap 101.3 m below the safety spacing 150.0 m\n"
        );
    }
}
