//! The closed loop of N trains (SPEC §5–§8, Algorithm 1): each step the leader plans and
//! broadcasts, every follower observes its errors and the messages it has, commands an input,
//! the actual adhesion limits what is applied (15), disturbances act, the nonlinear plants move,
//! nominal models are propagated, and everything is recorded and checked by the safety monitor.

pub mod comms;
pub mod disturbance;
mod lockstep;
pub mod record;
pub mod safety;

use crate::adhesion::RailCondition;
use crate::control::design::ControlDesign;
use crate::control::follower::{
    ControllerKind, FollowerCommand, FollowerController, FollowerObservation, Realized,
};
use crate::control::leader::LeaderController;
use crate::control::new_follower;
use crate::control::physics::Physics;
use crate::control::plan::{LeaderPlan, NominalTrajectory};
use crate::error::{Error, Result};
use crate::plant::{Plant, TrainState};
use crate::scenario::Scenario;
use comms::{Link, Network};
use disturbance::{stream_seed, DisturbanceSequence};
use rayon::prelude::*;
use record::Row;

/// What one follower observes at a step (owned, so that the followers can decide in parallel).
struct Prepared {
    index: usize,
    state: crate::solver::Vec2,
    train: TrainState,
    leader: LeaderPlan,
    predecessor: Option<NominalTrajectory>,
    predecessor_tube: (f64, f64),
    gap_m: f64,
    safety_spacing_m: f64,
    inject: bool,
}

/// What to run.
#[derive(Debug, Clone, Copy)]
pub struct RunSpec {
    pub controller: ControllerKind,
    pub condition: RailCondition,
    /// Actual-to-design disturbance ratio ρ (overrides the scenario's when set).
    pub rho: Option<f64>,
    /// Seed (overrides the scenario's when set).
    pub seed: Option<u64>,
    /// Record wall-clock solve times (machine-dependent); off gives byte-identical output.
    pub record_timing: bool,
    /// Stop after this many steps (defaults to the scenario's duration).
    pub steps: Option<usize>,
    /// Keep every k-th cone program built by the followers (benchmarks).
    pub capture_problems_every: Option<usize>,
    /// Let the followers of a step solve their programs in parallel (rayon). The output does not
    /// depend on it; off measures one core.
    pub parallel_followers: bool,
}

impl RunSpec {
    pub fn new(controller: ControllerKind, condition: RailCondition) -> Self {
        RunSpec {
            controller,
            condition,
            rho: None,
            seed: None,
            record_timing: true,
            steps: None,
            capture_problems_every: None,
            parallel_followers: true,
        }
    }
}

/// Counters of a run kept outside the rows.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunCounters {
    /// Steps at which no acceleration fitted every train (SPEC §5 string feasibility).
    pub string_infeasible_steps: usize,
    pub messages_sent: u64,
    pub messages_lost: u64,
    pub injected_solver_failures: u64,
    pub safe_mode_steps: u64,
    /// Train-steps with the actual adhesion below the design range [factor·μ0, μ0].
    pub adhesion_below_design_steps: u64,
}

/// A logged event: what happened, when, to which train.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Event {
    pub time_s: f64,
    pub step: usize,
    pub train: usize,
    pub kind: String,
    pub detail: String,
}

/// A finished run.
pub struct RunResult {
    pub spec: RunSpec,
    pub rho: f64,
    pub seed: u64,
    pub design: ControlDesign,
    pub rows: Vec<Row>,
    pub counters: RunCounters,
    /// Faults, fallbacks and mode changes, in order.
    pub events: Vec<Event>,
    pub trains: usize,
    pub disturbance: DisturbanceSequence,
    /// μ0·M_μ·g of the rail condition, kN.
    pub nominal_adhesion_force_kn: f64,
    /// Wall-clock time of each whole control step (all trains), s; empty with timing off.
    pub step_times_s: Vec<f64>,
    /// The cone programs kept with [`RunSpec::capture_problems_every`] (with their warm starts),
    /// grouped by follower in step order.
    pub captured_problems: Vec<crate::solver::CapturedSolve>,
}

/// Deceleration a follower applies in safe-distance mode (no fresh messages), m/s² of its
/// braking authority fraction.
const SAFE_MODE_BRAKE_FRACTION: f64 = 0.5;

/// Runs one closed-loop simulation.
pub fn run(scenario: &Scenario, spec: RunSpec) -> Result<RunResult> {
    let design = ControlDesign::new(scenario, spec.condition)?;
    let grade_map = crate::train::grade_map::GradeForceMap::new(&scenario.train, &scenario.track)?;
    let phys = Physics::new(scenario, &design).with_grade_map(&grade_map);
    let sc = scenario;
    let n_trains = sc.platoon.trains;
    let steps = spec.steps.unwrap_or_else(|| sc.steps());
    let dt = sc.control.sampling_time_s;
    let rho = spec.rho.unwrap_or(sc.disturbance.rho);
    let seed = spec.seed.unwrap_or(sc.seed);
    let disturbance = DisturbanceSequence::draw(
        sc,
        design.eta_mps2,
        rho,
        seed,
        spec.condition as u64,
        steps,
        n_trains,
    )
    .map_err(Error::Input)?;
    let mut network = Network::new(&sc.faults, dt, stream_seed(seed, 3));
    let mut fault_rng_state = stream_seed(seed, 4);

    // Initial states: Δv_i = v_1 − v_i, Δs_i = s_1 − s_i − d_i.
    let pl = &sc.platoon;
    let v1 = pl.initial_speed_mps;
    let mut states: Vec<TrainState> = (0..n_trains)
        .map(|j| {
            if j == 0 {
                TrainState {
                    position_m: pl.leader_start_m,
                    speed_mps: v1,
                }
            } else {
                TrainState {
                    position_m: pl.leader_start_m
                        - j as f64 * phys.desired_gap(v1)
                        - pl.initial_spacing_error_m,
                    speed_mps: v1 - pl.initial_speed_error_mps,
                }
            }
        })
        .collect();
    let mut followers: Vec<_> = (1..n_trains)
        .map(|_| {
            new_follower(
                spec.controller,
                sc,
                &design,
                crate::control::follower::FollowerOptions {
                    record_timing: spec.record_timing,
                    capture_every: spec.capture_problems_every,
                },
            )
        })
        .collect();
    let tube = followers.first().map(|f| f.tube());
    let leader = LeaderController;
    let plant = Plant {
        train: &sc.train,
        track: &sc.track,
        substep_s: sc.plant.substep_s,
        grade_map: Some(&grade_map),
    };
    let mut leader_links: Vec<Link<LeaderPlan>> = (0..n_trains).map(|_| Link::default()).collect();
    let mut traj_links: Vec<Link<NominalTrajectory>> =
        (0..n_trains).map(|_| Link::default()).collect();
    let mut rows = Vec::with_capacity(steps * n_trains);
    let mut counters = RunCounters::default();
    let mut events: Vec<Event> = Vec::new();
    let mut was_safe = vec![false; n_trains];
    let mut was_infeasible = false;
    let mut was_low_adhesion = false;
    let design_min_factor = sc.adhesion.actual_min_factor;
    let safe_after_steps = (sc.faults.safe_mode_after_s / dt).ceil() as usize;
    let a_f = design.terminal_matrix();
    let mu0 = design.mu0;
    let mass = sc.train.mass_kg();

    // PID followers decide in microseconds: a thread hand-off would cost more than it saves.
    let parallel =
        spec.parallel_followers && n_trains > 2 && spec.controller != ControllerKind::Pid;
    let mut step_times_s = Vec::with_capacity(if spec.record_timing { steps } else { 0 });
    // Outside a rayon pool (a single run) the followers' share goes to lockstep helpers; inside
    // one (the parallel runs of a study) through rayon (see `lockstep`).
    let n_helpers = if parallel && rayon::current_thread_index().is_none() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        (cores - 1).min(n_trains - 2)
    } else {
        0
    };
    let work = |(k, mut fs, ps): HelperJob| -> HelperDone {
        let r = fs
            .iter_mut()
            .zip(&ps)
            .map(|(f, p)| decide(&phys, k, f, p))
            .collect();
        (fs, ps, r)
    };
    lockstep::with_helpers(n_helpers, work, |helpers| -> Result<()> {
        for k in 0..steps {
            let step_start = std::time::Instant::now();
            let t = k as f64 * dt;
            let others: Vec<(f64, f64)> = states[1..]
                .iter()
                .map(|s| (s.position_m, s.speed_mps))
                .collect();
            let (plan, info) = leader.plan(&phys, k, states[0], &others)?;
            counters.string_infeasible_steps += usize::from(info.string_infeasible);
            if info.string_infeasible != was_infeasible {
                events.push(Event {
                    time_s: t,
                    step: k,
                    train: 1,
                    kind: if info.string_infeasible {
                        "string_infeasible_start"
                    } else {
                        "string_infeasible_end"
                    }
                    .into(),
                    detail: "no acceleration fits every train of the platoon".into(),
                });
                was_infeasible = info.string_infeasible;
            }
            let low = disturbance.mu_factor[k]
                .iter()
                .any(|&f| f < design_min_factor - 1e-12);
            if low != was_low_adhesion {
                events.push(Event {
                    time_s: t,
                    step: k,
                    train: 0,
                    kind: if low {
                        "adhesion_below_design_start"
                    } else {
                        "adhesion_below_design_end"
                    }
                    .into(),
                    detail: format!("actual adhesion below {design_min_factor}·mu0"),
                });
                was_low_adhesion = low;
            }
            for link in leader_links.iter_mut().skip(1) {
                network.send(link, k, 0, plan.clone());
            }
            let v1 = states[0].speed_mps;
            let s1 = states[0].position_m;

            // Followers decide.
            let mut commands = Vec::with_capacity(n_trains);
            commands.push(None);
            let mut broadcasts: Vec<Option<NominalTrajectory>> = vec![None; n_trains];
            let mut ages = vec![0usize; n_trains];
            let mut safe_modes = vec![false; n_trains];
            // Phase 1, in train order (links and the fault stream are sequential state): what every
            // follower observes.
            let mut prepared: Vec<Prepared> = Vec::with_capacity(n_trains.saturating_sub(1));
            for i in 2..=n_trains {
                let j = i - 1;
                let st = states[j];
                let d_i = (i - 1) as f64 * phys.desired_gap(v1);
                let x = [s1 - st.position_m - d_i, v1 - st.speed_mps];
                let (leader_known, leader_age) = match leader_links[j].receive(k) {
                    Some(m) => (m.payload.shifted(k - m.sent_step, dt), k - m.sent_step),
                    None => (plan.shifted(0, dt), k),
                };
                let (pred, pred_age) = if i == 2 {
                    (None, leader_age)
                } else {
                    match traj_links[j].receive(k) {
                        Some(m) => (
                            Some(m.payload.shifted(k - m.payload.step, &a_f, design.k_f)),
                            k - m.sent_step,
                        ),
                        None => (None, k),
                    }
                };
                let age = pred_age.max(leader_age);
                ages[j] = age;
                let prev = states[j - 1];
                let (gap, safe) = safety::spacing(
                    &phys,
                    (prev.position_m, prev.speed_mps),
                    (st.position_m, st.speed_mps),
                );
                let inject = sc.faults.solver_failure_steps.contains(&(k as u64)) || {
                    fault_rng_state = stream_seed(fault_rng_state, 5);
                    sc.faults.solver_failure_rate > 0.0
                        && (fault_rng_state >> 11) as f64 / (1u64 << 53) as f64
                            <= sc.faults.solver_failure_rate
                };
                counters.injected_solver_failures +=
                    u64::from(inject && spec.controller != ControllerKind::Pid);
                let pred_tube = match (&pred, tube) {
                    (Some(_), Some(t)) => (t.spacing_bound_m, t.speed_bound_mps),
                    _ => (0.0, 0.0),
                };
                prepared.push(Prepared {
                    index: i,
                    state: x,
                    train: st,
                    leader: leader_known,
                    predecessor: pred,
                    predecessor_tube: pred_tube,
                    gap_m: gap,
                    safety_spacing_m: safe,
                    inject,
                });
            }
            // Phase 2: the followers decide, each on its own (the distributed scheme: every train
            // solves its own program from last step's messages), in parallel. The results are
            // collected in train order, so the run is the same whatever the thread count.
            let decided: Vec<Result<FollowerCommand>> = if !helpers.is_empty() {
                decide_with_helpers(helpers, &phys, k, &mut followers, &mut prepared)
            } else if parallel {
                followers
                    .par_iter_mut()
                    .zip(prepared.par_iter())
                    .map(|(f, p)| decide(&phys, k, f, p))
                    .collect()
            } else {
                followers
                    .iter_mut()
                    .zip(&prepared)
                    .map(|(f, p)| decide(&phys, k, f, p))
                    .collect()
            };
            // Phase 3, in train order: safe mode, events, messages.
            for (p, cmd) in prepared.iter().zip(decided) {
                let (i, x, st, inject) = (p.index, p.state, p.train, p.inject);
                let j = i - 1;
                let age = ages[j];
                let mut cmd = cmd?;
                if k >= safe_after_steps.max(1) && age > safe_after_steps {
                    // Safe-distance mode: no fresh information; brake moderately to open the gap.
                    safe_modes[j] = true;
                    counters.safe_mode_steps += 1;
                    let lim = phys.nominal_limits(st.speed_mps);
                    let passive = phys.passive_accel(st.position_m, st.speed_mps)?;
                    let target = SAFE_MODE_BRAKE_FRACTION * (lim.u_min + passive).min(0.0);
                    cmd.u_commanded = lim.saturate(target - passive);
                }
                // Every follower reports to its successor; controllers without a plan send their
                // current state as a constant trajectory.
                let n_h = sc.control.horizon_steps;
                if safe_modes[j] != was_safe[j] {
                    events.push(Event {
                        time_s: t,
                        step: k,
                        train: i,
                        kind: if safe_modes[j] {
                            "safe_mode_start"
                        } else {
                            "safe_mode_end"
                        }
                        .into(),
                        detail: format!("last message {age} steps old (limit {safe_after_steps})"),
                    });
                    was_safe[j] = safe_modes[j];
                }
                if let Some(f) = cmd.fallback {
                    events.push(Event {
                        time_s: t,
                        step: k,
                        train: i,
                        kind: "solver_fallback".into(),
                        detail: format!(
                            "solve {} ({}), used {}",
                            cmd.solve.map_or("skipped", |s| status_name(s.status)),
                            if inject { "injected fault" } else { "solver" },
                            f.name()
                        ),
                    });
                }
                broadcasts[j] = cmd.broadcast.take().or_else(|| {
                    Some(NominalTrajectory {
                        step: k,
                        states: vec![x; n_h + 1],
                        inputs: vec![cmd.u_commanded; n_h],
                    })
                });
                commands.push(Some((cmd, x)));
            }

            // Plants move.
            let mut next = states.clone();
            for j in 0..n_trains {
                let st = states[j];
                let (u_cmd, u_nom, x, x_bar, solve, fallback) = match &commands[j] {
                    None => (
                        plan.input_mps2[0],
                        plan.input_mps2[0],
                        [0.0, 0.0],
                        [0.0, 0.0],
                        None,
                        None,
                    ),
                    Some((c, x)) => (
                        c.u_commanded,
                        c.u_nominal,
                        *x,
                        c.nominal_state,
                        c.solve,
                        c.fallback,
                    ),
                };
                let mu_act = mu0 * disturbance.mu_factor[k][j];
                counters.adhesion_below_design_steps +=
                    u64::from(disturbance.mu_factor[k][j] < design_min_factor - 1e-12);
                let act = phys.limits(mu_act, st.speed_mps);
                let nominal = phys.nominal_limits(st.speed_mps);
                let u_app = act.saturate(u_cmd);
                let w = disturbance.w_mps2[k][j];
                let w_mu = u_app - nominal.saturate(u_cmd);
                let force = u_app * mass;
                next[j] = plant
                    .advance(st, force, w, dt)
                    .map_err(|e| Error::Other(format!("train {} at step {k}: {e}", j + 1)))?;
                let (speed_v, act_v) =
                    safety::check_train(&phys, st.position_m, st.speed_mps, u_cmd, force, mu_act);
                let (gap, safe) = if j == 0 {
                    (0.0, 0.0)
                } else {
                    safety::spacing(
                        &phys,
                        (states[j - 1].position_m, states[j - 1].speed_mps),
                        (st.position_m, st.speed_mps),
                    )
                };
                let tb = design.tube;
                let has_tube = j > 0 && spec.controller == ControllerKind::TubeMpc;
                if j > 0 && gap < safe {
                    events.push(Event {
                        time_s: t,
                        step: k,
                        train: j + 1,
                        kind: "safety_violation".into(),
                        detail: format!("gap {gap:.1} m below the safety spacing {safe:.1} m"),
                    });
                }
                rows.push(Row {
                    time_s: t,
                    step: k,
                    train: j + 1,
                    position_m: st.position_m,
                    speed_mps: st.speed_mps,
                    delta_s_m: x[0],
                    delta_v_mps: x[1],
                    nominal_delta_s_m: x_bar[0],
                    nominal_delta_v_mps: x_bar[1],
                    tube_error_s_m: x[0] - x_bar[0],
                    tube_error_v_mps: x[1] - x_bar[1],
                    tube_bound_s_m: if has_tube { tb.spacing_bound_m } else { 0.0 },
                    tube_bound_v_mps: if has_tube { tb.speed_bound_mps } else { 0.0 },
                    u_nominal_mps2: u_nom,
                    u_commanded_mps2: u_cmd,
                    u_applied_mps2: u_app,
                    force_kn: force / 1000.0,
                    traction_kn: force.max(0.0) / 1000.0,
                    braking_kn: (-force).max(0.0) / 1000.0,
                    mu_actual: mu_act,
                    adhesion_limit_kn: sc.locomotive.adhesion_force_n(mu_act) / 1000.0,
                    disturbance_mps2: w + w_mu,
                    gap_m: gap,
                    safety_spacing_m: safe,
                    speed_limit_mps: phys.speed_limit(st.position_m),
                    solve_time_s: solve.map_or(0.0, |s| s.time_s),
                    solve_iterations: solve.map_or(0, |s| s.iterations),
                    solver_status: solve
                        .map_or(String::new(), |s| status_name(s.status).to_string()),
                    fallback: fallback.map_or(String::new(), |f| f.name().to_string()),
                    max_slack: solve.map_or(0.0, |s| s.max_slack),
                    message_age_steps: ages[j],
                    safe_mode: safe_modes[j],
                    safety_violation: j > 0 && gap < safe,
                    speed_limit_violation: speed_v,
                    actuator_violation: act_v,
                });
            }
            // Nominal models learn what happened; trajectories go out for the next step.
            let a1 = (next[0].speed_mps - states[0].speed_mps) / dt;
            for j in 1..n_trains {
                let realized = Realized {
                    leader_accel_mps2: a1,
                    leader_speed_mps: states[0].speed_mps,
                    grade_accel_mps2: phys.grade_accel(states[j].position_m)?,
                };
                followers[j - 1].observe(&phys, j + 1, &realized);
                if let Some(b) = broadcasts[j].take() {
                    if j + 1 < n_trains {
                        network.send(&mut traj_links[j + 1], k, 1, b);
                    }
                }
            }
            states = next;
            if spec.record_timing {
                step_times_s.push(step_start.elapsed().as_secs_f64());
            }
        }
        Ok(())
    })?;
    let captured_problems = followers
        .iter_mut()
        .flat_map(|f| f.take_captured())
        .collect();
    let link_counts = leader_links.iter().map(|l| (l.sent, l.lost));
    for (sent, lost) in link_counts.chain(traj_links.iter().map(|l| (l.sent, l.lost))) {
        counters.messages_sent += sent;
        counters.messages_lost += lost;
    }
    Ok(RunResult {
        spec,
        rho,
        seed,
        design,
        rows,
        counters,
        events,
        trains: n_trains,
        disturbance,
        nominal_adhesion_force_kn: sc.locomotive.adhesion_force_n(mu0) / 1000.0,
        step_times_s,
        captured_problems,
    })
}

/// One follower's decision at step k from what it observed.
fn decide(
    phys: &Physics,
    k: usize,
    f: &mut Box<dyn FollowerController>,
    p: &Prepared,
) -> Result<FollowerCommand> {
    // Without a predecessor's trajectory for i > 2 the follower references zero error.
    let obs = FollowerObservation {
        step: k,
        index: p.index,
        state: p.state,
        position_m: p.train.position_m,
        speed_mps: p.train.speed_mps,
        leader: &p.leader,
        predecessor: p.predecessor.as_ref(),
        predecessor_tube: p.predecessor_tube,
        gap_m: p.gap_m,
        safety_spacing_m: p.safety_spacing_m,
        inject_solver_failure: p.inject,
    };
    f.command(phys, &obs)
}

/// A helper's share of a step: the step, its followers (moved there and back) and what they
/// observed.
type HelperJob = (usize, Vec<Box<dyn FollowerController>>, Vec<Prepared>);
type HelperDone = (
    Vec<Box<dyn FollowerController>>,
    Vec<Prepared>,
    Vec<Result<FollowerCommand>>,
);

/// Phase 2 with lockstep helpers: the last followers go to the helpers in contiguous shares,
/// the first ones are decided here; the results come back in train order.
fn decide_with_helpers(
    helpers: &lockstep::Helpers<'_, HelperJob, HelperDone>,
    phys: &Physics,
    k: usize,
    followers: &mut Vec<Box<dyn FollowerController>>,
    prepared: &mut Vec<Prepared>,
) -> Vec<Result<FollowerCommand>> {
    let n = followers.len();
    let share = n.div_ceil(helpers.len() + 1);
    let mut posted = Vec::with_capacity(helpers.len());
    let mut end = n;
    for i in (0..helpers.len()).rev() {
        let start = end.saturating_sub(share);
        if start == end {
            break;
        }
        let fs: Vec<_> = followers.drain(start..).collect();
        let ps = prepared.split_off(start);
        helpers.post(i, (k, fs, ps));
        posted.push(i);
        end = start;
    }
    let mut decided: Vec<Result<FollowerCommand>> = followers
        .iter_mut()
        .zip(prepared.iter())
        .map(|(f, p)| decide(phys, k, f, p))
        .collect();
    // Helpers were posted from the last share backwards: collect them forwards.
    for &i in posted.iter().rev() {
        let (fs, ps, r) = helpers.wait(i);
        followers.extend(fs);
        prepared.extend(ps);
        decided.extend(r);
    }
    decided
}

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
