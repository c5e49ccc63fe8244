//! Where the followers of a step decide: on the stepping thread, through rayon, or with lockstep
//! helper threads (see [`lockstep`](super::lockstep)). The path is chosen once per run; every
//! path returns the decisions in train order, so the run does not depend on it.

use super::lockstep::Helpers;
use crate::control::context::ControlContext;
use crate::control::follower::{FollowerCommand, FollowerController, FollowerObservation};
use crate::control::leader::broadcast::{LeaderPlan, NominalTrajectory};
use crate::control::leader::leader_track::LeaderTrack;
use crate::error::Result;
use crate::plant::TrainState;
use crate::sim::world::World;
use crate::solver::Vec2;
use rayon::prelude::*;
use std::sync::Arc;

pub(crate) type Followers = Vec<Box<dyn FollowerController>>;

/// What one follower observes at a step (owned, so that the followers can decide in parallel).
pub(crate) struct Prepared {
    pub index: usize,
    pub state: Vec2,
    pub train: TrainState,
    pub leader: LeaderPlan,
    pub predecessor: Option<NominalTrajectory>,
    pub predecessor_tube: (f64, f64),
    pub gap_m: f64,
    pub safety_spacing_m: f64,
    pub inject: bool,
    /// Its errors were clipped (recovery).
    pub recovering: bool,
    /// Its air brake's predicted acceleration along the horizon (empty: none).
    pub air_accel_mps2: Vec<f64>,
    /// Steps since the older of its two messages was sent.
    pub message_age: usize,
}

/// A helper's share of a step: the step, its followers (moved there and back) and what they
/// observed.
type HelperJob = (usize, Followers, Vec<Prepared>, Option<Arc<LeaderTrack>>);
type HelperDone = (Followers, Vec<Prepared>, Vec<Result<FollowerCommand>>);

/// The followers' decision path of one run.
pub(crate) enum FollowerPool {
    /// On the stepping thread, one after the other.
    Sequential,
    /// Through rayon's pool (the path inside a study's parallel runs).
    Rayon,
    /// A share on each helper thread, the first share on the stepping thread.
    Lockstep(Helpers<HelperJob, HelperDone>),
}

impl FollowerPool {
    /// Outside a rayon pool (a single run) the followers' share goes to lockstep helpers, one
    /// per spare core; inside one (the parallel runs of a study) through rayon, as waiting
    /// helpers would take the cores of the other runs.
    pub fn choose(parallel: bool, followers: usize, world: &Arc<World>) -> Self {
        if !parallel {
            return FollowerPool::Sequential;
        }
        if rayon::current_thread_index().is_some() {
            return FollowerPool::Rayon;
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let n_helpers = (cores - 1).min(followers.saturating_sub(1));
        if n_helpers == 0 {
            return FollowerPool::Rayon;
        }
        let world = Arc::clone(world);
        let helpers = Helpers::start(n_helpers, move |(k, mut fs, ps, track): HelperJob| {
            let ctx = match &track {
                Some(t) => world.ctx().with_leader_track(t),
                None => world.ctx(),
            };
            let r = fs
                .iter_mut()
                .zip(&ps)
                .map(|(f, p)| decide(&ctx, k, f, p))
                .collect();
            (fs, ps, r)
        });
        if helpers.is_empty() {
            FollowerPool::Rayon
        } else {
            FollowerPool::Lockstep(helpers)
        }
    }

    /// The decisions of step `k` into `out`, in train order; `track` is the leader's measured
    /// motion that `ctx` holds, for the helpers.
    #[allow(clippy::too_many_arguments)]
    pub fn decide_all(
        &self,
        ctx: &ControlContext,
        track: Option<&Arc<LeaderTrack>>,
        k: usize,
        followers: &mut Followers,
        prepared: &mut Vec<Prepared>,
        out: &mut Vec<Result<FollowerCommand>>,
    ) {
        out.clear();
        match self {
            FollowerPool::Sequential => out.extend(
                followers
                    .iter_mut()
                    .zip(prepared.iter())
                    .map(|(f, p)| decide(ctx, k, f, p)),
            ),
            FollowerPool::Rayon => out.par_extend(
                followers
                    .par_iter_mut()
                    .zip(prepared.par_iter())
                    .map(|(f, p)| decide(ctx, k, f, p)),
            ),
            FollowerPool::Lockstep(h) => {
                decide_with_helpers(h, ctx, track, k, followers, prepared, out)
            }
        }
    }
}

/// One follower's decision at step k from what it observed.
fn decide(
    ctx: &ControlContext,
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
        recovering: p.recovering,
        air_accel_mps2: &p.air_accel_mps2,
    };
    f.command(ctx, &obs)
}

/// The last followers go to the helpers in contiguous shares, the first ones are decided here;
/// the results come back in train order.
fn decide_with_helpers(
    helpers: &Helpers<HelperJob, HelperDone>,
    ctx: &ControlContext,
    track: Option<&Arc<LeaderTrack>>,
    k: usize,
    followers: &mut Followers,
    prepared: &mut Vec<Prepared>,
    out: &mut Vec<Result<FollowerCommand>>,
) {
    let n = followers.len();
    let share = n.div_ceil(helpers.len() + 1);
    let mut posted = 0;
    let mut end = n;
    for i in (0..helpers.len()).rev() {
        let start = end.saturating_sub(share);
        if start == end {
            break;
        }
        let fs: Vec<_> = followers.drain(start..).collect();
        let ps = prepared.split_off(start);
        helpers.post(i, (k, fs, ps, track.cloned()));
        posted += 1;
        end = start;
    }
    out.extend(
        followers
            .iter_mut()
            .zip(prepared.iter())
            .map(|(f, p)| decide(ctx, k, f, p)),
    );
    // Helpers were posted from the last share backwards: collect them forwards.
    let first_posted = helpers.len() - posted;
    for i in first_posted..helpers.len() {
        let (fs, ps, r) = helpers.wait(i);
        followers.extend(fs);
        prepared.extend(ps);
        out.extend(r);
    }
}
