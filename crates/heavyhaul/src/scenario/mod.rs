//! The scenario file (TOML): every parameter of the paper's Table 2 and SPEC's defaults, units in
//! the keys, unknown keys rejected, every value range-checked. [`load`] reads and checks a file
//! into a [`Scenario`], SI inside; `check` reports all problems at once.

mod load;
pub mod reader;

pub use load::{load, parse};

use crate::adhesion::{AdhesionCurve, EtaSpeedRange, Locomotive, RailCondition};
use crate::solver::Backend;
use crate::track::TrackProfile;
use crate::train::Train;
use serde::Serialize;
use std::path::PathBuf;

/// A fully checked scenario, SI units.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// The scenario file it came from.
    pub source: PathBuf,
    /// The track file, resolved relative to the scenario file.
    pub track_file: PathBuf,
    #[serde(skip)]
    pub track: TrackProfile,
    pub seed: u64,
    pub duration_s: f64,
    /// The rail condition used when none is given on the command line.
    pub condition: RailCondition,
    pub train: Train,
    pub locomotive: Locomotive,
    pub adhesion: AdhesionSettings,
    pub platoon: PlatoonSettings,
    pub leader: LeaderSettings,
    pub control: ControlSettings,
    pub pid: PidGains,
    pub disturbance: DisturbanceSettings,
    pub faults: FaultSettings,
    pub plant: PlantSettings,
    pub metrics: MetricsSettings,
}

#[derive(Debug, Clone, Serialize)]
pub struct AdhesionSettings {
    /// Curves per condition, indexed like [`RailCondition::ALL`].
    pub curves: [AdhesionCurve; 3],
    /// μ' ∈ [factor·μ0, μ0] (0.8 in the paper).
    pub actual_min_factor: f64,
    /// Speeds over which η is maximised.
    pub eta_speed_range: EtaSpeedRange,
}

impl AdhesionSettings {
    pub fn curve(&self, c: RailCondition) -> AdhesionCurve {
        self.curves[c as usize]
    }
    /// Nominal μ0 (the curve's peak) for a condition.
    pub fn mu0(&self, c: RailCondition) -> f64 {
        self.curve(c).peak().1
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct PlatoonSettings {
    /// N, leader included.
    pub trains: usize,
    pub initial_speed_mps: f64,
    /// Δv_i(0) of every follower, m/s (−0.5 in the paper: followers slower).
    pub initial_speed_error_mps: f64,
    /// Δs_i(0) of every follower, m.
    pub initial_spacing_error_m: f64,
    /// S_d, m.
    pub standstill_spacing_m: f64,
    /// S_m, m.
    pub safety_margin_m: f64,
    /// t_d, s.
    pub time_headway_s: f64,
    /// S_l used in the geometry (eq. 7), m: the consist length unless overridden.
    pub train_length_m: f64,
    /// Head position of the leader at t = 0, m.
    pub leader_start_m: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LeaderSettings {
    pub cruise_speed_mps: f64,
    /// Proportional gain of the leader's speed loop, 1/s.
    pub speed_gain_per_s: f64,
    /// The leader's desired speed stays this far below the line limit, m/s.
    pub speed_limit_margin_mps: f64,
    /// Limit the leader's acceleration to what every train can follow (SPEC §5).
    pub string_feasibility: bool,
    /// Input authority kept free for the followers' own corrections when the leader limits its
    /// acceleration (on top of the tube margin), m/s².
    pub follower_reserve_mps2: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalWeight {
    /// P from the discrete algebraic Riccati equation (default).
    Riccati,
    /// The paper's P = diag(p).
    Paper,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretisation {
    /// Forward Euler, the paper's model (9).
    Euler,
    /// Exact zero-order hold of the linear model: matches the continuous plant's spacing channel.
    Zoh,
}

#[derive(Debug, Clone, Serialize)]
pub struct ControlSettings {
    /// δ, s.
    pub sampling_time_s: f64,
    /// n_p = T_p/δ.
    pub horizon_steps: usize,
    pub q_diag: [f64; 2],
    pub f_diag: [f64; 2],
    pub p_diag: [f64; 2],
    pub r: f64,
    pub terminal_weight: TerminalWeight,
    pub k_tube: f64,
    /// Global |u| bound, m/s² (Table 2: 0.1).
    pub input_bound_mps2: f64,
    /// Exact-penalty weight on the soft state and terminal constraints.
    pub slack_weight: f64,
    pub solver: Backend,
    pub discretisation: Discretisation,
    /// v_r of the linearisation (eq. 5), m/s.
    pub linearisation_speed_mps: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum DisturbanceKind {
    None,
    /// w i.i.d. uniform in [−ρη, ρη], held over δ.
    Uniform,
    /// The actual μ' wanders in [factor·μ0, μ0] (an Ornstein–Uhlenbeck process with this
    /// correlation time) and w arises through saturation (15)–(17).
    Adhesion {
        correlation_s: f64,
    },
    /// w per train and step from a CSV file (`step, train, w_mps2`).
    Replay {
        file: PathBuf,
    },
}

#[derive(Debug, Clone, Serialize)]
pub struct DisturbanceSettings {
    pub kind: DisturbanceKind,
    /// Actual-to-design bound ratio ρ.
    pub rho: f64,
    pub disturb_leader: bool,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct FaultSettings {
    /// Steps at which every follower's solver fails.
    pub solver_failure_steps: Vec<u64>,
    /// Probability that any one solve fails.
    pub solver_failure_rate: f64,
    /// Probability that a trajectory message is lost.
    pub message_loss_rate: f64,
    /// Every message arrives this many steps late.
    pub message_delay_steps: u64,
    /// Communication blackouts: (start, duration) in s.
    pub blackouts_s: Vec<(f64, f64)>,
    /// Time without a fresh message after which a follower falls back to safe-distance mode, s.
    pub safe_mode_after_s: f64,
    /// A sudden drop of the actual adhesion: (start s, duration s, μ'/μ0).
    pub adhesion_drop: Option<(f64, f64, f64)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PlantSettings {
    /// RK4 sub-step, s.
    pub substep_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct MetricsSettings {
    /// Statistics use t ≥ this (the initial transient is excluded), s.
    pub steady_state_start_s: f64,
}

impl Scenario {
    /// Number of control steps of a run.
    pub fn steps(&self) -> usize {
        (self.duration_s / self.control.sampling_time_s).round() as usize
    }
}
