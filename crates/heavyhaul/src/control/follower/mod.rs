//! The interface every follower controller implements: what it observes at a step, what it
//! commands, and what it learns after the plant has moved. A new controller is one file that
//! implements [`FollowerController`].

pub(crate) mod adaptive;
pub(crate) mod artificial;
pub(crate) mod engine;
pub(crate) mod mpc;
pub(crate) mod pid;
pub(crate) mod program;
pub(crate) mod rpi_program;
pub(crate) mod rpi_tube_mpc;
pub(crate) mod successor;
pub(crate) mod tube_mpc;

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::leader::broadcast::{LeaderPlan, NominalTrajectory};
use crate::error::Result;
use crate::solver::{SolveStatus, Vec2};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The controllers the tool compares. Tube-MPC, the headline controller, by default.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, PartialOrd, Ord,
)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// PID on the leader-referenced errors (docs/method.md §7.3), a baseline.
    Pid,
    /// Standard MPC, without a tube or tightening (docs/method.md §7.2), a baseline.
    Mpc,
    /// The paper's adhesion-dependent Tube-MPC (docs/method.md §7.1, Algorithm 1).
    #[default]
    TubeMpc,
    /// The full-state RPI tube of docs/method.md §13 (not in the paper).
    RpiTubeMpc,
}

impl ControllerKind {
    /// The paper's three controllers (the reproduction's Tables 4–7 and figures).
    pub const PAPER: [ControllerKind; 3] = [
        ControllerKind::Pid,
        ControllerKind::Mpc,
        ControllerKind::TubeMpc,
    ];
    /// Every controller: the paper's three and the RPI Tube-MPC.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::Pid,
        ControllerKind::Mpc,
        ControllerKind::TubeMpc,
        ControllerKind::RpiTubeMpc,
    ];
    /// Controllers that report an error tube (Tube-MPC's interval one, the RPI polygon).
    pub fn has_tube(self) -> bool {
        matches!(self, ControllerKind::TubeMpc | ControllerKind::RpiTubeMpc)
    }
    /// The name on the command line and in files: `pid`, `mpc`, `tube-mpc`, `rpi-tube-mpc`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pid => "pid",
            ControllerKind::Mpc => "mpc",
            ControllerKind::TubeMpc => "tube-mpc",
            ControllerKind::RpiTubeMpc => "rpi-tube-mpc",
        }
    }
    /// Human label for tables and plots: `PID`, `MPC`, `Tube-MPC`, `RPI Tube-MPC`.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Pid => "PID",
            ControllerKind::Mpc => "MPC",
            ControllerKind::TubeMpc => "Tube-MPC",
            ControllerKind::RpiTubeMpc => "RPI Tube-MPC",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "pid" => Ok(ControllerKind::Pid),
            "mpc" => Ok(ControllerKind::Mpc),
            "tube-mpc" | "tube_mpc" | "tubempc" => Ok(ControllerKind::TubeMpc),
            "rpi-tube-mpc" | "rpi_tube_mpc" => Ok(ControllerKind::RpiTubeMpc),
            other => Err(format!(
                "unknown controller `{other}`; allowed: tube-mpc, mpc, pid, rpi-tube-mpc"
            )),
        }
    }
}

/// What follower i sees at step k.
pub struct FollowerObservation<'a> {
    /// Control step k (0-based; time t_k = k·δ).
    pub step: usize,
    /// Train index i (1-based; followers are 2 ..= N).
    pub index: usize,
    /// Measured x_i = [Δs_i, Δv_i].
    pub state: Vec2,
    /// The follower's measured head position s_i, m.
    pub position_m: f64,
    /// The follower's measured speed v_i, m/s.
    pub speed_mps: f64,
    /// The leader's plan as this follower knows it, shifted to this step.
    pub leader: &'a LeaderPlan,
    /// The predecessor's estimated nominal trajectory for this step (eq. 37); `None` when the
    /// predecessor is the leader (its x is zero by definition).
    pub predecessor: Option<&'a NominalTrajectory>,
    /// Tube half-widths (spacing, speed) of the predecessor's trajectory (zero for the leader).
    pub predecessor_tube: (f64, f64),
    /// Actual gap to the predecessor (tail to head) and the safety spacing (25), m.
    pub gap_m: f64,
    /// The safety spacing S_safe of eq. (25) for the current speeds, m.
    pub safety_spacing_m: f64,
    /// Fault injection: this step's solve fails.
    pub inject_solver_failure: bool,
    /// `state` was clipped: the train is far from its planned place (stalled, held back) and
    /// plans towards a place within reach (docs/method.md §9).
    pub recovering: bool,
    /// The follower's own air brake, predicted along the horizon (m = 0 ..= n), m/s² (≤ 0;
    /// empty without an air brake).
    pub air_accel_mps2: &'a [f64],
}

/// How a controller recovered from a failed solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// The previous optimal plan, shifted one step.
    ShiftedPlan,
    /// The terminal controller ū = K_f x̄ + d_2/δ.
    TerminalController,
    /// Full service braking: the gap was short.
    Brake,
}

impl Fallback {
    /// The name written in the rows' `fallback` column and in events.
    pub fn name(self) -> &'static str {
        match self {
            Fallback::ShiftedPlan => "shifted_plan",
            Fallback::TerminalController => "terminal_controller",
            Fallback::Brake => "brake",
        }
    }
}

/// A slack above this counts as a softened constraint (in the metrics, and where the RPI
/// follower re-poses its program).
pub const SOFTENED_SLACK: f64 = 1e-6;

/// One solve, as recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveRecord {
    /// How the solver ended.
    pub status: SolveStatus,
    /// Wall-clock solve time, s (0 when timing is not recorded).
    pub time_s: f64,
    /// Solver iterations (0 when the solve was skipped, as under an injected failure).
    pub iterations: u32,
    /// Largest slack of a softened state/terminal constraint (0 when all hold).
    pub max_slack: f64,
    /// The solve is of a program posed again after the first needed a slack (the RPI
    /// follower's terminal set about its artificial reference, `control::rpi::artificial`).
    pub reposed: bool,
}

/// What a follower commands at step k.
#[derive(Debug, Clone)]
pub struct FollowerCommand {
    /// Commanded input u^vc, m/s² (before the actual adhesion limits it).
    pub u_commanded: f64,
    /// The nominal input ū (equal to u for controllers without a tube).
    pub u_nominal: f64,
    /// The nominal state x̄_i(k) (equal to x_i for controllers without one).
    pub nominal_state: Vec2,
    /// The trajectory sent to the successor.
    pub broadcast: Option<NominalTrajectory>,
    /// The solve of this step (`None` for controllers without a solver).
    pub solve: Option<SolveRecord>,
    /// The fallback used because the solve failed (`None`: the solve's plan was applied).
    pub fallback: Option<Fallback>,
    /// The tube error's gauge in a polygonal tube (the RPI controller; `None` otherwise).
    pub tube_gauge: Option<f64>,
}

impl FollowerCommand {
    /// A command of a controller without a nominal model, a broadcast or a solver: it applies
    /// `u_mps2` and its nominal state is the measured one.
    pub fn direct(u_mps2: f64, state: Vec2) -> Self {
        FollowerCommand {
            u_commanded: u_mps2,
            u_nominal: u_mps2,
            nominal_state: state,
            broadcast: None,
            solve: None,
            fallback: None,
            tube_gauge: None,
        }
    }
}

/// What happened over the step, for controllers that propagate a nominal model.
#[derive(Debug, Clone, Copy)]
pub struct Realized {
    /// The leader's average acceleration over the step (communicated), m/s².
    pub leader_accel_mps2: f64,
    /// The leader's speed at the start of the step, m/s.
    pub leader_speed_mps: f64,
    /// The follower's own gradient acceleration at the start of the step, m/s².
    pub grade_accel_mps2: f64,
    /// The follower's measured head positions at the start and end of the step, m: the path
    /// along which a controller can integrate the gradient ([`ControlContext::grade_zoh`]).
    pub path_m: (f64, f64),
    /// The follower's air-brake deceleration over the step (included in `grade_accel_mps2`),
    /// m/s².
    pub air_brake_accel_mps2: f64,
    /// The speed channel's known term of the planned gap opening (h·Ė − Ë), m/s².
    pub offset_affine_mps2: f64,
    /// The leader's travel over the step, m (with its speed and mean acceleration it tells
    /// how its acceleration varied within the step).
    pub leader_travel_m: f64,
    /// The follower's command as the plant received it, after the safety filter and the rate
    /// limit (before the adhesion limit), m/s².
    pub u_commanded_mps2: f64,
}

/// A follower's controller: what [`ClosedLoop`](crate::sim::ClosedLoop) asks of each follower
/// every step. Implement it to plug a new controller into the closed loop
/// ([`ClosedLoop::with_followers`](crate::sim::ClosedLoop::with_followers)).
pub trait FollowerController: Send {
    /// The error tube this controller guarantees (zero for controllers without one).
    fn tube(&self) -> Tube;
    /// Decides follower i's command at step k from the observation. An error aborts the run;
    /// a failed solve is not an error but a fallback.
    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand>;
    /// The programs kept for benchmarking (see [`FollowerOptions::capture_every`]).
    fn take_captured(&mut self) -> Vec<crate::solver::CapturedSolve> {
        Vec::new()
    }
    /// Called after the plant step with what was realised.
    fn observe(&mut self, _ctx: &ControlContext, _index: usize, _realized: &Realized) {}
    /// Asked to plan on the design of `condition` from the next step on (the adaptive design
    /// of the adhesion zones); whether it switched. Controllers with one design ignore it.
    fn select_design(
        &mut self,
        _ctx: &ControlContext,
        _condition: crate::adhesion::RailCondition,
    ) -> bool {
        false
    }
}

/// How a follower controller is instrumented.
#[derive(Debug, Clone, Copy, Default)]
pub struct FollowerOptions {
    /// Record wall-clock solve times.
    pub record_timing: bool,
    /// Keep every k-th cone program built (benchmarks on real instances).
    pub capture_every: Option<usize>,
}
