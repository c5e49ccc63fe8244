//! The closed loop as a value that is stepped: [`ClosedLoop::new`], then [`ClosedLoop::step`]
//! until [`ClosedLoop::is_done`], then [`ClosedLoop::finish`]. A step runs its phases in order,
//! each its own method: leader, broadcast, followers, apply, plant, monitor, nominal update.

use super::comms::{Link, Network};
use super::disturbance::DisturbanceSequence;
use super::events::{EdgeTrigger, Event, EventDetail, EventKind};
use super::record::Row;
use super::safety_filter::{self, Situation};
use super::streams::RandomStream;
use super::world::World;
use super::{safety, RunCounters, RunResult, RunSpec};
use crate::adhesion::mu0_at;
use crate::brake::{AirBrake, CommandOutcome};
use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::design::ControlDesign;
use crate::control::follower::{
    ControllerKind, Fallback, FollowerCommand, FollowerController, FollowerOptions, Realized,
    SolveRecord,
};
use crate::control::leader::broadcast::{LeaderPlan, NominalTrajectory};
use crate::control::leader::gap_plan::{GapPlan, LeaderAt};
use crate::control::leader::gap_planner::GapPlanner;
use crate::control::leader::leader_track::LeaderTrack;
use crate::control::leader::lookahead::{formation_envelope, formation_offsets, PlannedBraking};
use crate::control::leader::nominal_run::{nominal_run, NominalRun};
use crate::control::leader::LeaderController;
use crate::control::new_follower;
use crate::error::{Error, Result};
use crate::line::envelope::SpeedEnvelope;
use crate::line::momentum::momentum_envelope;
use crate::parallel::followers::{FollowerPool, Followers, Prepared};
use crate::plant::{Plant, TrainState};
use crate::scenario::{FaultSettings, Scenario};
use crate::solver::{Mat2, Vec2};
use crate::train::grade_map::GradeForceMap;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::time::Instant;

/// The largest spacing and speed errors a follower's controller is given, m and m/s: beyond
/// them it is in recovery (an assumption, far beyond the errors of the paper's study, < 2 m).
const RECOVERY_ERROR_M: f64 = 500.0;
const RECOVERY_ERROR_MPS: f64 = 5.0;

mod adapt;
mod air;
mod chain;
mod guard;
mod row;
mod setup;
mod slot;

use air::air_brakes;
use row::{row, Checks};
use setup::*;
use slot::TrainSlot;

/// Deceleration a follower applies in safe-distance mode (no fresh messages), as a fraction of
/// its braking authority.
const SAFE_MODE_BRAKE_FRACTION: f64 = 0.5;

/// What one step did, for all trains.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// The step k just run, 0-based.
    pub step: usize,
    /// Its start time k·δ, s.
    pub time_s: f64,
    /// One row per train, leader first (the rows [`RunResult::rows`] gets).
    pub rows: &'a [Row],
    /// The events logged during the step, in order.
    pub events: &'a [Event],
    /// The leader's plan of the step, as broadcast.
    pub leader_plan: &'a LeaderPlan,
    /// No acceleration fitted every train this step (docs/method.md §5).
    pub string_infeasible: bool,
}

/// One train's values of the current step, filled phase by phase.
#[derive(Debug, Clone, Copy, Default)]
struct TrainStep {
    /// The errors the controller was given (clipped in recovery) and its nominal errors
    /// (zero for the leader).
    x: Vec2,
    /// The true errors against the planned place, never clipped.
    x_true: Vec2,
    x_bar: Vec2,
    /// The RPI controller's tube gauge (0 for the others).
    tube_gauge: f64,
    u_nominal: f64,
    u_commanded: f64,
    solve: Option<SolveRecord>,
    fallback: Option<Fallback>,
    message_age: usize,
    safe_mode: bool,
    /// Tail-to-head gap to the predecessor and the safety spacing (25), at the step's start.
    gap_m: f64,
    safety_spacing_m: f64,
    /// The desired gap (tail to head) with the planned opening, m.
    desired_spacing_m: f64,
    /// The planned opening in that gap, m.
    gap_opening_m: f64,
    mu_actual: f64,
    u_applied: f64,
    w_mps2: f64,
    /// The adhesion mismatch w_μ of eq. (17).
    w_mu_mps2: f64,
    force_n: f64,
    /// The brake-pipe reduction the train holds after this step's command, Pa (0: released).
    brake_pipe_reduction_pa: f64,
    /// The air brake's retarding force at the step's start, N.
    air_brake_n: f64,
    /// The tube of the design an adaptive follower planned on (none: the run's design).
    tube: Option<Tube>,
    /// The adhesion estimate after the step and the design's condition.
    mu_estimate: f64,
    design: Option<crate::adhesion::RailCondition>,
    /// The step's coupler-force extremes (multi-mass plant only).
    coupler: Option<crate::plant::multi_mass::CouplerExtremes>,
    /// The adhesion test the locomotive's probing axle made this step, if any.
    probe: Option<crate::adhesion::ProbeOutcome>,
}

impl TrainStep {
    /// Traction the probing axle lost this step by slipping, N.
    fn probe_loss_n(&self) -> f64 {
        match self.probe {
            Some(crate::adhesion::ProbeOutcome::Slipped { lost_force_n, .. }) => lost_force_n,
            _ => 0.0,
        }
    }
}

/// The platoon's conditions logged on their edges (each train's are in its [`TrainSlot`]).
struct Edges {
    string_infeasible: EdgeTrigger,
    limit_priority: EdgeTrigger,
    low_adhesion: EdgeTrigger,
}

impl Edges {
    fn new() -> Self {
        use EventKind::*;
        Edges {
            string_infeasible: EdgeTrigger::new(StringInfeasibleStart, StringInfeasibleEnd),
            limit_priority: EdgeTrigger::new(LimitPriorityStart, LimitPriorityEnd),
            low_adhesion: EdgeTrigger::new(AdhesionBelowDesignStart, AdhesionBelowDesignEnd),
        }
    }
}

/// Buffers of one step, reused from step to step.
#[derive(Default)]
struct Scratch {
    others: Vec<(f64, f64)>,
    trains: Vec<TrainStep>,
    prepared: Vec<Prepared>,
    decided: Vec<Result<FollowerCommand>>,
    broadcasts: Vec<Option<NominalTrajectory>>,
    plan: Option<LeaderPlan>,
    string_infeasible: bool,
    /// Each train's predicted air-brake acceleration along the horizon (empty: none).
    air_accel: Vec<Vec<f64>>,
}

/// A closed-loop run in progress.
///
/// ```
/// use heavyhaul::sim::{ClosedLoop, Overrides};
/// use heavyhaul::control::ControllerKind;
///
/// let scenario = heavyhaul::scenario::load("../../scenarios/paper.toml".as_ref())?;
/// let spec = Overrides {
///     controller: Some(ControllerKind::Pid),
///     steps: Some(20),
///     ..Overrides::default()
/// }
/// .run_spec(&scenario)?;
/// let mut sim = ClosedLoop::new(&scenario, spec)?;
/// while !sim.is_done() {
///     let step = sim.step()?;
///     // One row per train, leader first.
///     assert_eq!(step.rows.len(), scenario.platoon.trains);
/// }
/// let result = sim.finish();
/// assert_eq!(result.rows.len(), 20 * scenario.platoon.trains);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// After an error a step is left half done: finish or drop the run.
pub struct ClosedLoop {
    world: Arc<World>,
    spec: RunSpec,
    step: usize,
    trains: usize,
    followers: Followers,
    pool: FollowerPool,
    /// The first follower's tube: what a follower assumes of its predecessor's errors.
    tube: Option<Tube>,
    /// A + B·K_f, to extend a predecessor's trajectory (eq. 37).
    a_f: Mat2,
    network: Network,
    fault_rng: ChaCha8Rng,
    disturbance: DisturbanceSequence,
    /// One per train, leader first.
    slots: Vec<TrainSlot>,
    edges: Edges,
    rows: Vec<Row>,
    events: Vec<Event>,
    counters: RunCounters,
    step_times_s: Vec<f64>,
    scratch: Scratch,
    adaptation: adapt::Adaptation,
    /// The multi-mass plant's chains (empty: the rigid plant).
    chains: chain::Chains,
    /// The leader's measured motion, the followers' reference with a measured gap plan.
    leader_track: Arc<LeaderTrack>,
}

impl ClosedLoop {
    /// A run of `spec` on `scenario` with the spec's controller on every follower.
    pub fn new(scenario: &Scenario, spec: RunSpec) -> Result<Self> {
        let kind = spec.controller;
        Self::with_followers(scenario, spec, |ctx, options| {
            new_follower(kind, ctx.scenario, ctx.design, options)
        })
    }

    /// A run whose followers `make` builds, one per follower in train order (a controller of
    /// one's own). `spec.controller` still labels the run and its metrics. With
    /// `[adaptation] design = "adaptive"` the followers are `spec.controller`'s, one per design
    /// (a switch builds a new one), and `make` is not called.
    pub fn with_followers(
        scenario: &Scenario,
        spec: RunSpec,
        mut make: impl FnMut(&ControlContext, FollowerOptions) -> Box<dyn FollowerController>,
    ) -> Result<Self> {
        let mut scenario = scenario.clone();
        scenario.control.solver = spec.solver;
        let design_condition = scenario
            .adaptation
            .fixed_condition(spec.condition)
            .unwrap_or(spec.condition);
        let design = ControlDesign::new(&scenario, design_condition)?;
        let grade_map = GradeForceMap::new(&scenario.train, &scenario.track)?;
        let envelope = look_ahead_envelope(&scenario, &design, &grade_map, None)?;
        let train_envelope = look_ahead_envelope(&scenario, &design, &grade_map, Some(&[0.0]))?;
        let momentum = momentum_floor(&scenario, &design, &grade_map)?;
        let nominal = nominal_leader_run(&scenario, &design, &grade_map, &envelope, spec.steps)?;
        let designs = adapt::adaptive_designs(&scenario, nominal.as_ref())?;
        let design = with_air_brake_spread(&scenario, design, nominal.as_ref())?;
        let gap_plan = plan_gaps(&scenario, &design, &grade_map, nominal.as_ref())?;
        let (air_schedule, nominal_motion) = match nominal {
            Some(n) if scenario.air_brake.enabled => (Some(n.schedule), Some(n.motion)),
            _ => (None, None),
        };
        let world = Arc::new(World {
            scenario,
            design,
            grade_map,
            envelope,
            gap_plan,
            air_schedule,
            nominal_motion,
            train_envelope,
            momentum,
        });
        let sc = &world.scenario;
        let trains = sc.platoon.trains;
        let disturbance = DisturbanceSequence::draw(
            sc,
            world.design.eta_mps2,
            spec.rho,
            spec.seed,
            spec.condition,
            spec.steps,
            trains,
        )
        .map_err(Error::Input)?;
        let options = FollowerOptions {
            record_timing: spec.record_timing,
            capture_every: spec.capture_problems_every,
        };
        let ctx = world.ctx();
        let followers: Followers = match &designs {
            Some(set) => (1..trains)
                .map(|_| adapt::adaptive_follower(&spec, &ctx, set, options))
                .collect(),
            None => (1..trains).map(|_| make(&ctx, options)).collect(),
        };
        let bound = adapt::disturbance_bound(sc, world.design.eta_mps2, spec.rho);
        let adaptation = adapt::Adaptation::new(sc, designs, design_condition, trains, bound);
        let states = initial_states(&ctx);
        check_start_speeds(&ctx, &states)?;
        let leader_track = Arc::new(LeaderTrack::new(
            sc.control.sampling_time_s,
            states[0].position_m,
            states[0].speed_mps,
        ));
        let chains = chain::Chains::new(sc, &states);
        let air_brakes = air_brakes(sc, trains, spec.seed);
        // PID followers decide in microseconds: a thread hand-off would cost more than it saves.
        let parallel =
            spec.parallel_followers && trains > 2 && spec.controller != ControllerKind::Pid;
        let pool = FollowerPool::choose(parallel, followers.len(), &world);
        Ok(ClosedLoop {
            spec,
            step: 0,
            trains,
            tube: followers.first().map(|f| f.tube()),
            a_f: world.design.terminal_matrix(),
            network: Network::new(
                &sc.faults,
                sc.control.sampling_time_s,
                RandomStream::MessageLoss.seed(spec.seed),
            ),
            fault_rng: RandomStream::SolverFailure.rng(spec.seed),
            disturbance,
            slots: TrainSlot::all(&states, air_brakes),
            edges: Edges::new(),
            rows: Vec::with_capacity(spec.steps * trains),
            events: Vec::new(),
            counters: RunCounters::default(),
            step_times_s: Vec::with_capacity(if spec.record_timing { spec.steps } else { 0 }),
            scratch: Scratch {
                trains: vec![TrainStep::default(); trains],
                broadcasts: vec![None; trains],
                ..Scratch::default()
            },
            followers,
            pool,
            world,
            adaptation,
            chains,
            leader_track,
        })
    }

    /// What this run runs.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// The next step to run (0-based); equal to the spec's steps when done.
    pub fn current_step(&self) -> usize {
        self.step
    }

    /// Before the first step: the run's disturbance from the innovations `xi` instead of its
    /// seeded stream (one per step and train, step by step, leader first;
    /// [`DisturbanceSequence::innovations`] of them).
    pub fn use_innovations(&mut self, xi: &[f64]) -> Result<()> {
        let sc = &self.world.scenario;
        let want = DisturbanceSequence::innovations(sc, self.spec.steps, self.trains);
        if self.step > 0 || xi.len() != want {
            return Err(Error::Inconsistent(format!(
                "innovations: {} given at step {}, the run takes {want} before its first step",
                xi.len(),
                self.step
            )));
        }
        let mut it = xi.iter().map(|x| x.clamp(-1.0, 1.0));
        let mut next = || it.next().unwrap_or(0.0);
        let eta = self.world.design.eta_mps2;
        self.disturbance = DisturbanceSequence::from_innovations(
            sc,
            eta,
            self.spec.rho,
            self.spec.steps,
            self.trains,
            &mut next,
        )
        .map_err(Error::Input)?;
        Ok(())
    }

    /// All of the spec's steps have run: [`ClosedLoop::step`] would fail.
    pub fn is_done(&self) -> bool {
        self.step >= self.spec.steps
    }

    /// The trains' positions and speeds now, leader first (a copy: each train's state is kept
    /// with the rest of that train's).
    pub fn states(&self) -> Vec<TrainState> {
        self.slots.iter().map(|t| t.state).collect()
    }

    /// Train `j`'s (0 = leader) coupler forces at the end of the last step, N (tension +), front
    /// to back; `None` on the rigid plant.
    pub fn coupler_forces_n(&self, j: usize) -> Option<&[f64]> {
        self.chains.tensions_n(j)
    }

    /// The design the followers use (η, tube, terminal set).
    pub fn design(&self) -> &ControlDesign {
        &self.world.design
    }

    /// Runs one control step of every train.
    pub fn step(&mut self) -> Result<StepRecord<'_>> {
        if self.is_done() {
            return Err(Error::Other(format!(
                "the run is over: all {} steps are done",
                self.spec.steps
            )));
        }
        let started = Instant::now();
        let (rows_before, events_before) = (self.rows.len(), self.events.len());
        let leader = self.slots[0].state;
        // No follower holds the track between steps: recorded in place.
        Arc::make_mut(&mut self.leader_track).record(
            self.step,
            leader.position_m,
            leader.speed_mps,
        );
        self.schedule_air_brakes()?;
        self.select_designs();
        let plan = self.plan_leader()?;
        self.watch_adhesion();
        self.broadcast_leader(&plan);
        self.decide_followers(&plan)?;
        self.enforce_safety()?;
        self.apply_inputs();
        self.command_air_brakes()?;
        self.move_plants()?;
        self.estimate_adhesion()?;
        self.watch_stalls()?;
        self.monitor();
        self.update_nominal()?;
        self.scratch.plan = Some(plan);
        for t in &mut self.slots {
            std::mem::swap(&mut t.state, &mut t.next_state);
        }
        if self.spec.record_timing {
            self.step_times_s.push(started.elapsed().as_secs_f64());
        }
        let k = self.step;
        self.step += 1;
        Ok(StepRecord {
            step: k,
            time_s: self.time_s(k),
            rows: &self.rows[rows_before..],
            events: &self.events[events_before..],
            leader_plan: self.scratch.plan.as_ref().expect("set above"),
            string_infeasible: self.scratch.string_infeasible,
        })
    }

    fn time_s(&self, k: usize) -> f64 {
        k as f64 * self.world.scenario.control.sampling_time_s
    }

    fn log(&mut self, train: usize, kind: EventKind, detail: EventDetail) {
        self.events.push(Event {
            time_s: self.time_s(self.step),
            step: self.step,
            train,
            kind,
            detail,
        });
    }

    /// Leader: plans its speed with the string-feasibility rule (docs/method.md §5).
    fn plan_leader(&mut self) -> Result<LeaderPlan> {
        let world = self.world.clone();
        let ctx = ControlContext {
            design: self.adaptation.leader_design(&world.design),
            ..world.ctx()
        };
        let others = &mut self.scratch.others;
        others.clear();
        // With planned gaps every follower repeats the leader's motion at the same places: the
        // leader's own (tightened) set is the string-feasibility rule then.
        if self.world.gap_plan.is_none() {
            let states = self.slots[1..].iter().map(|t| t.state);
            others.extend(states.map(|s| (s.position_m, s.speed_mps)));
        }
        let leader = LeaderController {
            envelope: self.world.envelope.as_ref(),
        };
        let air = self.scratch.air_accel.first().map_or(&[][..], |a| &a[..]);
        let (plan, info) = leader.plan(&ctx, self.step, self.slots[0].state, others, air)?;
        self.counters.string_infeasible_steps += usize::from(info.string_infeasible);
        self.counters.limit_priority_steps += u64::from(info.limit_priority);
        self.scratch.string_infeasible = info.string_infeasible;
        if let Some(kind) = self.edges.string_infeasible.update(info.string_infeasible) {
            self.log(1, kind, EventDetail::StringInfeasible);
        }
        if let Some(kind) = self.edges.limit_priority.update(info.limit_priority) {
            self.log(1, kind, EventDetail::LimitPriority);
        }
        Ok(plan)
    }

    /// Logs the actual adhesion leaving (or re-entering) the design range; logged before the
    /// followers' events of the step.
    fn watch_adhesion(&mut self) {
        let min_factor = self.world.scenario.adhesion.actual_min_factor;
        let low = self.disturbance.mu_factor[self.step]
            .iter()
            .any(|&f| f < min_factor - 1e-12);
        if let Some(kind) = self.edges.low_adhesion.update(low) {
            self.log(0, kind, EventDetail::LowAdhesion { min_factor });
        }
    }

    /// Broadcast: the leader's plan goes to every follower.
    fn broadcast_leader(&mut self, plan: &LeaderPlan) {
        for t in self.slots.iter_mut().skip(1) {
            self.network
                .send(&mut t.leader_link, self.step, 0, plan.clone());
        }
    }

    /// Followers: what each observes (in train order: the links and the fault stream are
    /// sequential state), their decisions (in parallel, see [`FollowerPool`]), then safe mode,
    /// events and messages in train order.
    fn decide_followers(&mut self, plan: &LeaderPlan) -> Result<()> {
        self.measure_spacing();
        self.observe_followers(plan);
        let ctx = self.world.ctx().with_leader_track(&self.leader_track);
        let s = &mut self.scratch;
        self.pool.decide_all(
            &ctx,
            Some(&self.leader_track),
            self.step,
            &mut self.followers,
            &mut s.prepared,
            &mut s.decided,
        );
        let leader = &mut s.trains[0];
        *leader = TrainStep {
            u_nominal: plan.input_mps2[0],
            u_commanded: plan.input_mps2[0],
            ..TrainStep::default()
        };
        // Drained by value (the commands carry their trajectories), the buffer kept.
        let mut decided = std::mem::take(&mut s.decided);
        let result = decided
            .drain(..)
            .enumerate()
            .try_for_each(|(n, cmd)| self.take_command(n, cmd?));
        self.scratch.decided = decided;
        result
    }

    /// The spacing of every follower to its predecessor, once per step (the followers see it,
    /// the monitor checks it).
    fn measure_spacing(&mut self) {
        let ctx = self.world.ctx().with_leader_track(&self.leader_track);
        let time_s = self.time_s(self.step);
        for j in 1..self.trains {
            let (prev, own) = (self.slots[j - 1].state, self.slots[j].state);
            let mut gap = safety::gap_m(&ctx, prev.position_m, own.position_m);
            if !self.chains.is_empty() {
                // The predecessor's real tail: its chain is longer or shorter than rigid.
                gap -= self.chains.stretch_m(j - 1, ctx.scenario.train.length_m());
            }
            let u_min = self.rail_u_min(&ctx, j);
            let electric = ctx.safety_spacing_for(prev.speed_mps, own.speed_mps, u_min);
            let (air, build_up) = self.counted_air_brake(j);
            let safe =
                ctx.safety_spacing_braked(prev.speed_mps, own.speed_mps, u_min, air, build_up);
            self.counters.electric_spacing_violation_steps += u64::from(gap < electric);
            let (s1, v1) = (
                self.slots[0].state.position_m,
                self.slots[0].state.speed_mps,
            );
            let pl = &ctx.scenario.platoon;
            let at = LeaderAt {
                time_s,
                position_m: s1,
                speed_mps: v1,
                // The opening is a place: it does not need the acceleration.
                accel_mps2: 0.0,
            };
            let opened = ctx.pair_opening_m(j + 1, at);
            let t = &mut self.scratch.trains[j];
            t.gap_m = gap;
            t.safety_spacing_m = safe;
            t.desired_spacing_m = pl.time_headway_s * v1 + pl.standstill_spacing_m + opened;
            t.gap_opening_m = opened;
            self.counters.opened_gap_steps += u64::from(j == 1 && opened_any(&ctx, at));
        }
        self.scratch.trains[0].gap_m = 0.0;
        self.scratch.trains[0].safety_spacing_m = 0.0;
    }

    /// What every follower observes: its errors, the messages it has, an injected fault.
    fn observe_followers(&mut self, plan: &LeaderPlan) {
        let ctx = self.world.ctx().with_leader_track(&self.leader_track);
        let (k, dt) = (self.step, ctx.delta_s());
        let (s1, v1) = (
            self.slots[0].state.position_m,
            self.slots[0].state.speed_mps,
        );
        self.scratch.prepared.clear();
        let a1 = plan.accel_mps2[0];
        for i in 2..=self.trains {
            let j = i - 1;
            let st = self.slots[j].state;
            let d_i = (i - 1) as f64 * ctx.desired_gap(v1);
            let at = LeaderAt {
                time_s: self.time_s(k),
                position_m: s1,
                speed_mps: v1,
                accel_mps2: a1,
            };
            let e = ctx.offset_terms(i, at);
            let x = [
                s1 - st.position_m - d_i - e.offset_m,
                v1 - st.speed_mps - e.rate_mps,
            ];
            // Far from its planned place (stalled on a climb, say) a follower plans towards a
            // place within reach: its program stays well scaled, and the step is counted.
            let clipped = [
                x[0].clamp(-RECOVERY_ERROR_M, RECOVERY_ERROR_M),
                x[1].clamp(-RECOVERY_ERROR_MPS, RECOVERY_ERROR_MPS),
            ];
            let recovering = clipped != x;
            self.counters.recovery_steps += u64::from(recovering);
            self.scratch.trains[j].x_true = x;
            let x = clipped;
            let (leader_known, leader_age) = match self.slots[j].leader_link.receive(k) {
                Some(m) => (m.payload.shifted(k - m.sent_step, dt), k - m.sent_step),
                None => (plan.shifted(0, dt), k),
            };
            let (pred, pred_age) = if i == 2 {
                (None, leader_age)
            } else {
                match self.slots[j].traj_link.receive(k) {
                    Some(m) => (
                        Some(
                            m.payload
                                .shifted(k - m.payload.step, &self.a_f, ctx.design.k_f),
                        ),
                        k - m.sent_step,
                    ),
                    None => (None, k),
                }
            };
            let inject = draw_solver_failure(&mut self.fault_rng, &ctx.scenario.faults, k);
            self.counters.injected_solver_failures +=
                u64::from(inject && self.spec.controller != ControllerKind::Pid);
            let predecessor_tube = match (&pred, self.tube) {
                (Some(_), Some(t)) => (t.spacing_bound_m, t.speed_bound_mps),
                _ => (0.0, 0.0),
            };
            let t = &self.scratch.trains[j];
            self.scratch.prepared.push(Prepared {
                index: i,
                state: x,
                train: st,
                leader: leader_known,
                predecessor: pred,
                predecessor_tube,
                gap_m: t.gap_m,
                safety_spacing_m: t.safety_spacing_m,
                inject,
                recovering,
                message_age: pred_age.max(leader_age),
                air_accel_mps2: self.scratch.air_accel.get(j).cloned().unwrap_or_default(),
            });
        }
    }

    /// One follower's command: safe mode when its messages are too old, its events, and the
    /// trajectory it sends to its successor.
    fn take_command(&mut self, n: usize, mut cmd: FollowerCommand) -> Result<()> {
        let ctx = self.world.ctx();
        let p = &self.scratch.prepared[n];
        let (i, x, st, age, inject) = (p.index, p.state, p.train, p.message_age, p.inject);
        let j = i - 1;
        let faults = &self.world.scenario.faults;
        let safe_after = (faults.safe_mode_after_s / ctx.delta_s()).ceil() as usize;
        let safe_mode = self.step >= safe_after.max(1) && age > safe_after;
        if safe_mode {
            // Safe-distance mode: no fresh information; brake moderately to open the gap.
            self.counters.safe_mode_steps += 1;
            let lim = ctx.nominal_limits(st.speed_mps);
            let passive = ctx.passive_accel(st.position_m, st.speed_mps)?;
            let target = SAFE_MODE_BRAKE_FRACTION * (lim.u_min + passive).min(0.0);
            cmd.u_commanded = lim.saturate(target - passive);
        }
        if !safe_mode {
            self.limit_rate(j, &mut cmd);
        }
        if let Some(kind) = self.slots[j].edges.safe_mode.update(safe_mode) {
            let detail = EventDetail::MessageAge {
                age_steps: age,
                limit_steps: safe_after,
            };
            self.log(i, kind, detail);
        }
        if let Some(f) = cmd.fallback {
            let detail = EventDetail::SolverFallback {
                status: cmd.solve.map(|s| s.status),
                injected: inject,
                fallback: f,
            };
            self.log(i, EventKind::SolverFallback, detail);
        }
        // Every follower reports to its successor; controllers without a plan send their
        // current state as a constant trajectory.
        let n_h = self.world.scenario.control.horizon_steps;
        self.scratch.broadcasts[j] = cmd.broadcast.take().or_else(|| {
            Some(NominalTrajectory {
                step: self.step,
                states: vec![x; n_h + 1],
                inputs: vec![cmd.u_commanded; n_h],
            })
        });
        let t = &mut self.scratch.trains[j];
        t.x = x;
        t.x_bar = cmd.nominal_state;
        t.tube_gauge = cmd.tube_gauge.unwrap_or(0.0);
        t.u_nominal = cmd.u_nominal;
        t.u_commanded = cmd.u_commanded;
        t.solve = cmd.solve;
        t.fallback = cmd.fallback;
        t.message_age = age;
        t.safe_mode = safe_mode;
        Ok(())
    }

    /// `[control] input_rate_limit_mps3`: the command moves at most r·δ from the last one
    /// (after the safety filter, which still outranks this clamp: it acts on the result).
    fn limit_rate(&mut self, j: usize, cmd: &mut FollowerCommand) {
        let Some(rate) = self.world.scenario.control.input_rate_limit_mps3 else {
            return;
        };
        let Some(previous) = self.slots[j].previous_command else {
            return;
        };
        let reach = rate * self.world.scenario.control.sampling_time_s;
        let clamped = cmd.u_commanded.clamp(previous - reach, previous + reach);
        self.counters.rate_limited_steps += u64::from(clamped != cmd.u_commanded);
        cmd.u_commanded = clamped;
    }

    /// Apply: the actual adhesion limits the commanded input (15); the mismatch is the
    /// disturbance w_μ (17).
    fn apply_inputs(&mut self) {
        let ctx = self.world.ctx();
        let ad = &ctx.scenario.adhesion;
        let base_mu0 = ad.mu0(self.spec.condition);
        let mass = ctx.scenario.train.mass_kg();
        let min_factor = ad.actual_min_factor;
        let (k, time_s) = (self.step, self.time_s(self.step));
        for (j, t) in self.scratch.trains.iter_mut().enumerate() {
            let factor = self.disturbance.mu_factor[k][j];
            self.counters.adhesion_below_design_steps += u64::from(factor < min_factor - 1e-12);
            let slot = &mut self.slots[j];
            let (position, speed) = (slot.state.position_m, slot.state.speed_mps);
            t.mu_actual = mu0_at(&ad.zones, position, time_s, base_mu0) * factor;
            let actual = ctx.limits(t.mu_actual, speed);
            let nominal = ctx.nominal_limits(speed);
            t.u_applied = actual.saturate(t.u_commanded);
            let train = (j, &ctx.scenario.locomotive);
            let rail = (speed, t.mu_actual);
            t.probe = self.adaptation.probe(train, position, rail, ctx.delta_s());
            t.u_applied -= t.probe_loss_n() / mass;
            t.w_mps2 = self.disturbance.w_mps2[k][j];
            t.w_mu_mps2 = t.u_applied - nominal.saturate(t.u_commanded);
            t.force_n = t.u_applied * mass;
            slot.previous_command = Some(t.u_commanded);
        }
    }

    /// Plant: every train moves under its applied force, the additive disturbance and its air
    /// brake.
    fn move_plants(&mut self) -> Result<()> {
        let sc = &self.world.scenario;
        let plant = Plant {
            train: &sc.train,
            track: &sc.track,
            substep_s: sc.plant.substep_s,
            grade_map: Some(&self.world.grade_map),
        };
        let dt = sc.control.sampling_time_s;
        if !self.chains.is_empty() {
            return self.move_chains(dt);
        }
        let trains = self.scratch.trains.iter().zip(self.slots.iter_mut());
        for (j, (t, slot)) in trains.enumerate() {
            let moved = match slot.air.as_mut() {
                Some(a) => {
                    plant.advance_with_air_brake(slot.state, t.force_n, t.w_mps2, dt, &mut a.brake)
                }
                None => plant.advance(slot.state, t.force_n, t.w_mps2, dt),
            };
            slot.next_state = moved
                .map_err(|e| Error::Other(format!("train {} at step {}: {e}", j + 1, self.step)))?;
        }
        Ok(())
    }

    /// [`Self::move_plants`] on the multi-mass plant: the loop goes on with each chain's head
    /// position and centre-of-mass speed.
    fn move_chains(&mut self, dt: f64) -> Result<()> {
        let track = &self.world.scenario.track;
        let loads: Vec<(f64, f64)> = self
            .scratch
            .trains
            .iter()
            .map(|t| (t.force_n, t.w_mps2))
            .collect();
        let mut moved: Vec<Result<_>> = (0..self.trains)
            .map(|_| Err(Error::Other(String::new())))
            .collect();
        let brakes = self
            .slots
            .iter_mut()
            .map(|t| t.air.as_mut().map(|a| &mut a.brake));
        let mut brakes: Vec<Option<&mut AirBrake>> = brakes.collect();
        self.chains
            .advance_all(track, &loads, dt, &mut brakes, &mut moved);
        for (j, m) in moved.into_iter().enumerate() {
            let (state, extremes) =
                m.map_err(|e| Error::Other(format!("train {} at step {}: {e}", j + 1, self.step)))?;
            self.slots[j].next_state = state;
            self.scratch.trains[j].coupler = Some(extremes);
        }
        Ok(())
    }

    /// Monitor: speed, actuator and spacing checks; one row per train.
    fn monitor(&mut self) {
        let ctx = self.world.ctx();
        for j in 0..self.trains {
            let t = self.scratch.trains[j];
            let st = self.slots[j].state;
            let (speed_violation, actuator_violation) = safety::check_train(
                &ctx,
                st.position_m,
                st.speed_mps,
                t.u_commanded,
                t.force_n,
                t.mu_actual,
            );
            let spacing_violation = j > 0 && t.gap_m < t.safety_spacing_m;
            if spacing_violation {
                self.events.push(Event {
                    time_s: self.time_s(self.step),
                    step: self.step,
                    train: j + 1,
                    kind: EventKind::SafetyViolation,
                    detail: EventDetail::SafetyViolation {
                        gap_m: t.gap_m,
                        safety_spacing_m: t.safety_spacing_m,
                    },
                });
            }
            let has_tube = j > 0 && self.spec.controller.has_tube();
            let checks = Checks {
                speed_violation,
                actuator_violation,
                spacing_violation,
                has_tube,
            };
            let row = row(&ctx, self.time_s(self.step), self.step, j, st, &t, checks);
            self.rows.push(row);
        }
    }

    /// Nominal update: the followers' models learn what happened; their trajectories go out
    /// for the next step.
    fn update_nominal(&mut self) -> Result<()> {
        let ctx = self.world.ctx().with_leader_track(&self.leader_track);
        let dt = ctx.delta_s();
        let leader = &self.slots[0];
        let leader_accel = (leader.next_state.speed_mps - leader.state.speed_mps) / dt;
        let leader_next_m = leader.next_state.position_m;
        let (s1, v1) = (
            self.slots[0].state.position_m,
            self.slots[0].state.speed_mps,
        );
        for j in 1..self.trains {
            let at = LeaderAt {
                time_s: self.time_s(self.step),
                position_m: s1,
                speed_mps: v1,
                accel_mps2: leader_accel,
            };
            let offset = ctx.offset_terms(j + 1, at);
            let air = self.scratch.trains[j].air_brake_n / ctx.scenario.train.mass_kg();
            let path_m = (
                self.slots[j].state.position_m,
                self.slots[j].next_state.position_m,
            );
            let realized = Realized {
                leader_accel_mps2: leader_accel,
                leader_speed_mps: v1,
                grade_accel_mps2: ctx.grade_accel(path_m.0)? - air,
                path_m,
                air_brake_accel_mps2: air,
                offset_affine_mps2: ctx.design.model.offset_affine(&offset),
                leader_travel_m: leader_next_m - s1,
                u_commanded_mps2: self.scratch.trains[j].u_commanded,
            };
            self.followers[j - 1].observe(&ctx, j + 1, &realized);
            if let Some(b) = self.scratch.broadcasts[j].take() {
                if j + 1 < self.trains {
                    self.network
                        .send(&mut self.slots[j + 1].traj_link, self.step, 1, b);
                }
            }
        }
        Ok(())
    }

    /// The finished (or stopped) run: rows, events and counters so far.
    pub fn finish(self) -> RunResult {
        let ClosedLoop {
            world,
            spec,
            trains,
            mut followers,
            pool,
            slots,
            disturbance,
            rows,
            events,
            mut counters,
            step_times_s,
            mut adaptation,
            ..
        } = self;
        for a in adaptation.stats.iter_mut() {
            a.count_near_zone_changes(&rows);
        }
        // Stops the helpers, which hold the world.
        drop(pool);
        let captured_problems = followers
            .iter_mut()
            .flat_map(|f| f.take_captured())
            .collect();
        let leader_links = slots
            .iter()
            .map(|t| (t.leader_link.sent, t.leader_link.lost));
        let traj_links = slots.iter().map(|t| (t.traj_link.sent, t.traj_link.lost));
        for (sent, lost) in leader_links.chain(traj_links) {
            counters.messages_sent += sent;
            counters.messages_lost += lost;
        }
        let mu0 = world.design.mu0;
        let plant = &world.scenario.plant;
        let coupler_force_limit_kn = (plant.model == crate::scenario::PlantModel::MultiMass)
            .then_some(plant.coupler_force_limit_kn);
        let nominal_adhesion_force_kn = world.scenario.locomotive.adhesion_force_n(mu0) / 1000.0;
        let design = Arc::try_unwrap(world).map_or_else(|w| w.design.clone(), |w| w.design);
        RunResult {
            spec,
            rho: spec.rho,
            seed: spec.seed,
            design,
            rows,
            counters,
            events,
            trains,
            disturbance,
            nominal_adhesion_force_kn,
            step_times_s,
            captured_problems,
            adaptation: adaptation.stats,
            coupler_force_limit_kn,
        }
    }
}

/// Fault injection: a failure at the listed steps, and at random at the configured rate (one
/// draw per follower and step from the seeded fault stream, listed steps included, so that the
/// random pattern does not depend on the list).
fn draw_solver_failure(rng: &mut ChaCha8Rng, faults: &FaultSettings, step: usize) -> bool {
    let random =
        faults.solver_failure_rate > 0.0 && rng.random::<f64>() < faults.solver_failure_rate;
    random || faults.solver_failure_steps.contains(&(step as u64))
}

/// Some gap of the platoon is opened at the leader's position.
fn opened_any(ctx: &ControlContext, at: LeaderAt) -> bool {
    let trains = ctx.scenario.platoon.trains;
    ctx.gap_plan.is_some() && (2..=trains).any(|i| ctx.pair_opening_m(i, at) > OPENED_GAP_M)
}

/// An opening counts once it exceeds this, m.
const OPENED_GAP_M: f64 = 1.0;
