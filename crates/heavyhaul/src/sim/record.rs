//! The recorded state history: one row per train per step (ALTRIOS-style), written as
//! `timeseries.csv`. Units are in the column names.

use crate::adhesion::RailCondition;
use crate::control::follower::Fallback;
use crate::solver::SolveStatus;
use serde::{Serialize, Serializer};

/// A value a row column spells by name; an absent one is an empty cell.
pub trait Label: Copy {
    /// The text of the cell (`solved`, `shifted_plan`, `snow`, ...).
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

/// One train's control step as recorded: one line of `timeseries.csv`, whose columns are these
/// fields in this order (docs/formats.md). States are those at the step's start; the leader's
/// error, tube and spacing fields are 0.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Row {
    /// Time of the step's start, t_k = k·δ, s.
    pub time_s: f64,
    /// The control step k, 0-based.
    pub step: usize,
    /// The train, 1 = leader, 2 … N the followers.
    pub train: usize,
    /// Head position s_i along the track, m.
    pub position_m: f64,
    /// Speed v_i, m/s.
    pub speed_mps: f64,
    /// Leader-referenced spacing error Δs_i = s_1 − s_i − d_i (eq. (7)) less any planned gap
    /// opening: the true error against the planned place, m.
    pub delta_s_m: f64,
    /// Leader-referenced speed error Δv_i = v_1 − v_i less the planned opening's rate: the true
    /// error, m/s.
    pub delta_v_mps: f64,
    /// The spacing error the controller was given: `delta_s_m` clipped to ±500 m, the place
    /// within reach it plans towards in recovery, m.
    pub controller_delta_s_m: f64,
    /// The speed error the controller was given: `delta_v_mps` clipped to ±5 m/s, m/s.
    pub controller_delta_v_mps: f64,
    /// Nominal spacing error Δs̄_i of the tube controllers, m (the measured one for the others).
    pub nominal_delta_s_m: f64,
    /// Nominal speed error Δv̄_i of the tube controllers, m/s (the measured one for the others).
    pub nominal_delta_v_mps: f64,
    /// Spacing tube error s̃ = Δs − Δs̄ (of the controller's errors), m.
    pub tube_error_s_m: f64,
    /// Speed tube error ṽ = Δv − Δv̄, m/s.
    pub tube_error_v_mps: f64,
    /// Half-width of the spacing tube (32) of the design planned on, m; 0 without a tube.
    pub tube_bound_s_m: f64,
    /// Half-width of the speed tube (32) of the design planned on, m/s; 0 without a tube.
    pub tube_bound_v_mps: f64,
    /// Nominal input ū (the leader's: its planned input), m/s².
    pub u_nominal_mps2: f64,
    /// Commanded input (ū + K_tube·x̃ (31) for Tube-MPC) after safe mode, the rate limit and
    /// the safety filter, m/s².
    pub u_commanded_mps2: f64,
    /// Input the rail transmitted: the command saturated at the actual adhesion (15), m/s².
    pub u_applied_mps2: f64,
    /// Applied locomotive force M·u_applied: traction > 0, braking < 0, kN.
    pub force_kn: f64,
    /// Traction part of `force_kn` (≥ 0), kN.
    pub traction_kn: f64,
    /// Braking part of `force_kn` as a positive magnitude (the electric brake; the wagons' air
    /// brake is `air_brake_kn`), kN.
    pub braking_kn: f64,
    /// Actual adhesion coefficient μ' under the locomotive (eq. (13)).
    pub mu_actual: f64,
    /// Adhesion force limit μ'·M_μ·g (eq. (12)), kN.
    pub adhesion_limit_kn: f64,
    /// Equivalent disturbance acting: additive w plus the adhesion mismatch w_μ (17), m/s².
    pub disturbance_mps2: f64,
    /// Gap from the tail of the predecessor to the head of this train, m.
    pub gap_m: f64,
    /// Safety spacing (25) the gap must keep, with the electric brake's U_min on the rail under
    /// this train (the design's without zones) and its air brake where it has one, m.
    pub safety_spacing_m: f64,
    /// The desired gap to the predecessor, tail to head: t_d·v_1 + S_d + the planned opening, m.
    pub desired_spacing_m: f64,
    /// The planned opening in that gap (desired gap − t_d·v_1 − S_d), m.
    pub gap_opening_m: f64,
    /// Line speed limit at the head (24), m/s.
    pub speed_limit_mps: f64,
    /// Wall-clock time of this train's solve, s; machine-dependent (0 with timing off).
    pub solve_time_s: f64,
    /// Solver iterations of the step (0 without a solve or when it was skipped).
    pub solve_iterations: u32,
    /// Solver status (`solved`, `max_iterations`, ...), empty where no solver runs.
    #[serde(serialize_with = "label_or_empty")]
    pub solver_status: Option<SolveStatus>,
    /// Fallback taken after a failed solve, empty when normal.
    #[serde(serialize_with = "label_or_empty")]
    pub fallback: Option<Fallback>,
    /// Largest slack of the solve's softened state or terminal constraints (0: none softened,
    /// or no solve); above 1e-6 the step counts as softened.
    pub max_slack: f64,
    /// The RPI program's terminal set was centred on an artificial reference, not the formation.
    pub artificial_reference: bool,
    /// Age of the older of the follower's latest leader plan and predecessor trajectory, in
    /// steps since they were sent.
    pub message_age_steps: usize,
    /// The follower is in safe-distance mode: messages too old, it brakes moderately.
    pub safe_mode: bool,
    /// The gap was below the safety spacing (25).
    pub safety_violation: bool,
    /// The speed exceeded the line limit at the head (24).
    pub speed_limit_violation: bool,
    /// The command left U(μ0, v), or the applied force exceeded the traction or braking limit
    /// under the actual adhesion.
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
    /// The multi-mass plant's largest coupler tension over the step's sub-steps, kN; empty
    /// with the rigid plant.
    pub coupler_force_max_tension_kn: Option<f64>,
    /// The consist vehicle (1 = the locomotive) ahead of that coupler; empty with the rigid
    /// plant.
    pub coupler_max_tension_index: Option<usize>,
    /// The largest coupler compression over the step (a positive magnitude), kN; empty with the
    /// rigid plant.
    pub coupler_force_max_compression_kn: Option<f64>,
    /// The consist vehicle (1 = the locomotive) ahead of that coupler; empty with the rigid
    /// plant.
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
