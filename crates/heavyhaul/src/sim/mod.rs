//! The closed loop of N trains (docs/method.md §5–§8, Algorithm 1): each step the leader plans and
//! broadcasts, every follower observes its errors and the messages it has, commands an input,
//! the actual adhesion limits what is applied (15), disturbances act, the nonlinear plants move,
//! the safety monitor checks and records, and nominal models are propagated. [`ClosedLoop`] is
//! the loop stepped by hand; [`run`] steps it to the end.

pub mod adaptation;
mod closed_loop;
pub(crate) mod comms;
pub(crate) mod disturbance;
pub mod events;
mod overrides;
pub mod record;
pub(crate) mod safety;
pub(crate) mod safety_filter;
pub(crate) mod streams;
pub(crate) mod world;

pub use closed_loop::{ClosedLoop, StepRecord};
pub use events::{EdgeTrigger, Event, EventKind};
pub use overrides::Overrides;

use crate::adhesion::RailCondition;
use crate::control::design::ControlDesign;
use crate::control::follower::ControllerKind;
use crate::error::Result;
use crate::scenario::Scenario;
use crate::solver::Backend;
use disturbance::DisturbanceSequence;
use record::Row;

/// What to run, every value resolved (see [`Overrides`] for what may change of a scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// Controller of every follower (the leader's is always its own, docs/method.md §5).
    pub controller: ControllerKind,
    /// Rail condition the trains actually run on: actual adhesion, disturbance streams, design
    /// (unless `[adaptation]` fixes another design condition).
    pub condition: RailCondition,
    /// Actual-to-design disturbance ratio ρ.
    pub rho: f64,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Solver backend of the followers' programs (replaces the scenario's `control.solver`).
    pub solver: Backend,
    /// Control steps to run.
    pub steps: usize,
    /// Record wall-clock solve times (machine-dependent); off gives byte-identical output.
    pub record_timing: bool,
    /// Keep every k-th cone program built by the followers (benchmarks).
    pub capture_problems_every: Option<usize>,
    /// Let the followers of a step solve their programs in parallel. The output does not
    /// depend on it; off measures one core.
    pub parallel_followers: bool,
}

impl RunSpec {
    /// The scenario's own run (its ρ, seed, solver and duration) of `controller` on `condition`.
    pub fn new(scenario: &Scenario, controller: ControllerKind, condition: RailCondition) -> Self {
        Overrides {
            controller: Some(controller),
            condition: Some(condition),
            ..Overrides::default()
        }
        .resolve(scenario)
    }
}

/// Counters of a run kept outside the rows.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunCounters {
    /// Steps at which no acceleration fitted every train (docs/method.md §5 string feasibility).
    pub string_infeasible_steps: usize,
    /// Messages sent on every link: the leader's plans and the followers' trajectories.
    pub messages_sent: u64,
    /// Messages of those lost at random or in a blackout (`[faults]`).
    pub messages_lost: u64,
    /// Follower steps whose solve was made to fail (`[faults]`; not counted for PID).
    pub injected_solver_failures: u64,
    /// Follower steps in safe-distance mode (messages older than `safe_mode_after_s`).
    pub safe_mode_steps: u64,
    /// Train-steps with the actual adhesion below the design range [factor·μ0, μ0].
    pub adhesion_below_design_steps: u64,
    /// Steps at which the line limit overrode the string-feasibility rule (docs/method.md §12).
    pub limit_priority_steps: u64,
    /// Steps at which the gap plan held some gap opened (docs/method.md §12).
    pub opened_gap_steps: u64,
    /// Train-steps with the gap below eq. (25) with the electric brake alone (the safety spacing
    /// counts the air brake where the trains have one; this shows what it would be without).
    pub electric_spacing_violation_steps: u64,
    /// Train-steps at which the safety filter overrode a command (docs/method.md §12).
    pub safety_override_steps: u64,
    /// Train-steps at which the safety filter raised a command to keep the momentum a climb
    /// ahead needs (docs/method.md §12).
    pub momentum_floor_steps: u64,
    /// Train-steps at which a follower's errors went beyond what its controller is given
    /// (500 m, 5 m/s) and were saturated there: recovery, e.g. behind a stalled train.
    pub recovery_steps: u64,
    /// Train-steps standing still while applying traction: stalled on a climb.
    pub stalled_steps: u64,
    /// Air-brake applications, all trains (each cycle's apply).
    pub air_brake_applications: u64,
    /// Follower steps whose command the `input_rate_limit_mps3` slew clamp changed.
    pub rate_limited_steps: u64,
}

/// A finished run.
pub struct RunResult {
    /// What was run.
    pub spec: RunSpec,
    /// The spec's ρ.
    pub rho: f64,
    /// The spec's seed.
    pub seed: u64,
    /// The followers' design (η, tube, terminal set): the fixed one, or the run condition's
    /// with the adaptive design.
    pub design: ControlDesign,
    /// One row per train per step, in step order, leader first.
    pub rows: Vec<Row>,
    /// What the run counted outside the rows.
    pub counters: RunCounters,
    /// Faults, fallbacks and mode changes, in order.
    pub events: Vec<Event>,
    /// Trains in the platoon, N (leader included).
    pub trains: usize,
    /// The disturbances drawn for the run, per step and train (docs/method.md §8).
    pub disturbance: DisturbanceSequence,
    /// μ0·M_μ·g of the rail condition, kN.
    pub nominal_adhesion_force_kn: f64,
    /// Wall-clock time of each whole control step (all trains), s; empty with timing off.
    pub step_times_s: Vec<f64>,
    /// The cone programs kept with [`RunSpec::capture_problems_every`] (with their warm starts),
    /// grouped by follower in step order.
    pub captured_problems: Vec<crate::solver::CapturedSolve>,
    /// Per train, leader first: its estimates and designs.
    pub adaptation: Vec<adaptation::TrainAdaptation>,
    /// The coupler force limit of a multi-mass run, kN (`None`: the rigid plant).
    pub coupler_force_limit_kn: Option<f64>,
}

/// Runs one closed-loop simulation: [`ClosedLoop::step`] until it is done.
pub fn run(scenario: &Scenario, spec: RunSpec) -> Result<RunResult> {
    let mut sim = ClosedLoop::new(scenario, spec)?;
    while !sim.is_done() {
        sim.step()?;
    }
    Ok(sim.finish())
}

/// [`run`] with the disturbance from the innovations `xi` (see
/// [`ClosedLoop::use_innovations`]) instead of the seeded stream.
pub fn run_with_innovations(scenario: &Scenario, spec: RunSpec, xi: &[f64]) -> Result<RunResult> {
    let mut sim = ClosedLoop::new(scenario, spec)?;
    sim.use_innovations(xi)?;
    while !sim.is_done() {
        sim.step()?;
    }
    Ok(sim.finish())
}

/// The name of a solve status in the rows and events.
pub fn status_name(s: crate::solver::SolveStatus) -> &'static str {
    use crate::solver::SolveStatus::*;
    match s {
        Solved => "solved",
        AlmostSolved => "almost_solved",
        Infeasible => "infeasible",
        MaxIterations => "max_iterations",
        NumericalError => "numerical_error",
    }
}
