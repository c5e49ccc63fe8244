//! The recorded state history: one row per train per step (ALTRIOS-style), written as
//! `timeseries.csv`. Units are in the column names.

use crate::adhesion::RailCondition;
use crate::control::follower::Fallback;
use crate::solver::SolveStatus;
use serde::{Serialize, Serializer};

/// A value a row column spells by name; an absent one is an empty cell.
pub trait Label: Copy {
    fn label(self) -> &'static str;
}

impl Label for SolveStatus {
    fn label(self) -> &'static str {
        crate::sim::status_name(self)
    }
}

impl Label for Fallback {
    fn label(self) -> &'static str {
        self.name()
    }
}

impl Label for RailCondition {
    fn label(self) -> &'static str {
        self.name()
    }
}

fn label_or_empty<T: Label, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.map_or("", T::label))
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    pub time_s: f64,
    pub step: usize,
    pub train: usize,
    pub position_m: f64,
    pub speed_mps: f64,
    /// Leader-referenced errors Δs_i, Δv_i (0 for the leader).
    pub delta_s_m: f64,
    pub delta_v_mps: f64,
    /// Nominal Δs̄_i, Δv̄_i.
    pub nominal_delta_s_m: f64,
    pub nominal_delta_v_mps: f64,
    /// Tube errors s̃ = Δs − Δs̄, ṽ = Δv − Δv̄ and their bounds (0 without a tube).
    pub tube_error_s_m: f64,
    pub tube_error_v_mps: f64,
    pub tube_bound_s_m: f64,
    pub tube_bound_v_mps: f64,
    pub u_nominal_mps2: f64,
    pub u_commanded_mps2: f64,
    pub u_applied_mps2: f64,
    /// Applied locomotive force: traction > 0, braking < 0.
    pub force_kn: f64,
    pub traction_kn: f64,
    pub braking_kn: f64,
    /// Actual adhesion μ' and the adhesion force limit it gives.
    pub mu_actual: f64,
    pub adhesion_limit_kn: f64,
    /// Equivalent disturbance acting: additive w plus the adhesion mismatch w_μ (17).
    pub disturbance_mps2: f64,
    /// Tail of the predecessor to head of this train, and the safety spacing (25) (0 for leader).
    pub gap_m: f64,
    pub safety_spacing_m: f64,
    /// The desired gap to the predecessor, tail to head: t_d·v_1 + S_d + the planned opening.
    pub desired_spacing_m: f64,
    pub speed_limit_mps: f64,
    /// Wall-clock time of this train's solve; machine-dependent (0 with timing off).
    pub solve_time_s: f64,
    pub solve_iterations: u32,
    /// Solver status (`solved`, `max_iterations`, ...), empty where no solver runs.
    #[serde(serialize_with = "label_or_empty")]
    pub solver_status: Option<SolveStatus>,
    /// Fallback taken after a failed solve, empty when normal.
    #[serde(serialize_with = "label_or_empty")]
    pub fallback: Option<Fallback>,
    pub max_slack: f64,
    /// The RPI program's terminal set was centred on an artificial reference, not the formation.
    pub artificial_reference: bool,
    /// Steps since the last message from the predecessor was received.
    pub message_age_steps: usize,
    pub safe_mode: bool,
    pub safety_violation: bool,
    pub speed_limit_violation: bool,
    pub actuator_violation: bool,
    /// The wagons' air-brake retarding force at the step's start (0 without an air brake).
    pub air_brake_kn: f64,
    /// The brake-pipe reduction held after the step's command (0: released or no air brake).
    pub brake_pipe_reduction_kpa: f64,
    /// The train's adhesion estimate μ̂ after the step.
    pub mu_estimate: f64,
    /// The rail condition of the design the train planned on.
    #[serde(serialize_with = "label_or_empty")]
    pub design: Option<RailCondition>,
    /// The tube error's gauge in the polygonal tube Z (min λ with x − x̄ ∈ λZ; ≤ 1 inside):
    /// the RPI controller's; 0 for the others.
    pub tube_gauge: f64,
    /// The multi-mass plant's largest coupler tension over the step and the consist vehicle
    /// (1 = the locomotive) ahead of that coupler; empty with the rigid plant.
    pub coupler_force_max_tension_kn: Option<f64>,
    pub coupler_max_tension_index: Option<usize>,
    /// The largest compression (a positive magnitude) and where; empty with the rigid plant.
    pub coupler_force_max_compression_kn: Option<f64>,
    pub coupler_max_compression_index: Option<usize>,
}

/// Writes rows as CSV.
pub fn write_csv(rows: &[Row]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::with_capacity(rows.len() * 400));
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(w.into_inner().map_err(|e| e.into_error())?)
}
