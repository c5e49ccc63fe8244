//! The leader's controller: it tracks the desired cruise (capped below the line limit) with a
//! speed loop and gradient feed-forward, and — the string-feasibility rule of docs/method.md §5 — limits
//! its acceleration to what every train of the platoon can produce at its own position within
//! its tightened input set. It re-plans from its measured state every step and broadcasts the
//! plan; it is the same leader for every follower controller in a comparison.

pub(crate) mod air_policy;
pub mod air_schedule;
pub mod broadcast;
pub mod gap_plan;
pub(crate) mod gap_planner;
pub mod leader_track;
pub(crate) mod lookahead;
pub(crate) mod nominal_run;

use crate::control::context::ControlContext;
use crate::control::leader::broadcast::LeaderPlan;
use crate::error::Result;
use crate::line::envelope::SpeedEnvelope;
use crate::line::AccelInterval;
use crate::plant::TrainState;

/// Accelerations a with u = a − passive ∈ U(μ0, v) ⊖ margin for every (position, speed) given.
pub fn common_accel_interval(
    ctx: &ControlContext,
    trains: &[(f64, f64)],
    margin: f64,
) -> Result<AccelInterval> {
    let mut iv = AccelInterval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    for &(s, v) in trains {
        let lim = ctx.nominal_limits(v).tightened(margin);
        let passive = ctx.passive_accel(s, v)?;
        iv.lo = iv.lo.max(lim.u_min + passive);
        iv.hi = iv.hi.min(lim.u_max + passive);
    }
    Ok(iv)
}

/// Per-step facts about the leader's decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderStep {
    /// The common interval at m = 0 was empty: no acceleration fits every train.
    pub string_infeasible: bool,
    /// At m = 0 the string-feasibility rule asked for more acceleration than the line limit
    /// allows: the formation gave way (docs/method.md §12, safety before formation).
    pub limit_priority: bool,
}

/// The leader: its speed loop, with the look-ahead profile when the scenario asks for one.
pub struct LeaderController<'a> {
    pub envelope: Option<&'a SpeedEnvelope>,
}

/// The time over which the leader brings an excess over its profile back, s.
const LIMIT_RECOVERY_S: f64 = 2.0;

impl LeaderController<'_> {
    /// The desired speed and acceleration at (s, v): the cruise capped by the line limit over
    /// the next kilometre, or by the look-ahead profile (with its slope as feed-forward).
    pub fn desired(&self, ctx: &ControlContext, s: f64, v: f64) -> Result<(f64, f64)> {
        let sc = ctx.scenario;
        let ls = &sc.leader;
        let v_ref = match self.envelope {
            Some(env) => {
                let ahead = s + v * ls.reaction_time_s;
                let e = env.speed_at(ahead);
                if e < ls.cruise_speed_mps {
                    let feed_forward = v * env.slope_at(ahead);
                    return Ok((e, ls.speed_gain_per_s * (e - v) + feed_forward));
                }
                ls.cruise_speed_mps
            }
            None => {
                let track_end = sc.track.end_m();
                let lookahead_end = (s + 1000.0).min(track_end);
                let v_lim = sc
                    .track
                    .min_speed_limit_mps(s.min(track_end), lookahead_end)?;
                ls.cruise_speed_mps.min(v_lim - ls.speed_limit_margin_mps)
            }
        };
        Ok((v_ref, ls.speed_gain_per_s * (v_ref - v)))
    }

    /// The most acceleration the line limit allows at (s, v): back to the profile, halfway to
    /// the limit, within [`LIMIT_RECOVERY_S`] (unbounded without a profile).
    fn limit_cap(&self, ctx: &ControlContext, s: f64, v: f64) -> f64 {
        match self.envelope {
            Some(env) => {
                let ceiling = env.speed_at(s) + 0.5 * ctx.scenario.leader.speed_limit_margin_mps;
                (ceiling - v) / LIMIT_RECOVERY_S + v * env.slope_at(s).min(0.0)
            }
            None => f64::INFINITY,
        }
    }

    /// Plans n steps from the leader's measured state; `others` are the followers' current
    /// (position, speed), which the leader knows through communication; `air_accel_mps2` is its
    /// own air brake's predicted acceleration per step (≤ 0; empty: none).
    pub fn plan(
        &self,
        ctx: &ControlContext,
        step: usize,
        leader: TrainState,
        others: &[(f64, f64)],
        air_accel_mps2: &[f64],
    ) -> Result<(LeaderPlan, LeaderStep)> {
        let n = ctx.horizon();
        let dt = ctx.delta_s();
        let mut plan = LeaderPlan {
            step,
            position_m: Vec::with_capacity(n + 1),
            speed_mps: Vec::with_capacity(n + 1),
            accel_mps2: Vec::with_capacity(n),
            input_mps2: Vec::with_capacity(n),
        };
        let (mut s, mut v) = (leader.position_m, leader.speed_mps);
        let mut info = LeaderStep {
            string_infeasible: false,
            limit_priority: false,
        };
        let mut trains = Vec::with_capacity(others.len() + 1);
        for m in 0..n {
            plan.position_m.push(s);
            plan.speed_mps.push(v);
            let air = air_accel_mps2.get(m).copied().unwrap_or(0.0);
            let at = Stage { s, v, air };
            let (a, u, flags) = self.stage(ctx, leader, at, others, &mut trains)?;
            if m == 0 {
                info = flags;
            }
            plan.accel_mps2.push(a);
            plan.input_mps2.push(u);
            s += v * dt + 0.5 * a * dt * dt;
            v = (v + a * dt).max(0.0);
        }
        plan.position_m.push(s);
        plan.speed_mps.push(v);
        Ok((plan, info))
    }

    /// The acceleration of the plan's first stage alone (what [`Self::plan`] would start with),
    /// for the nominal run, which needs no horizon.
    pub fn first_accel(
        &self,
        ctx: &ControlContext,
        leader: TrainState,
        others: &[(f64, f64)],
        air_accel_mps2: f64,
    ) -> Result<f64> {
        let at = Stage {
            s: leader.position_m,
            v: leader.speed_mps,
            air: air_accel_mps2,
        };
        let mut trains = Vec::with_capacity(others.len());
        Ok(self.stage(ctx, leader, at, others, &mut trains)?.0)
    }

    /// One stage of the plan: (acceleration, input, what decided it). The desired acceleration
    /// clamped to the leader's own tightened set and, with string feasibility, every other
    /// train's (the middle of the conflict when they exclude each other); then the line limit's
    /// cap; then the leader's own untightened set.
    fn stage(
        &self,
        ctx: &ControlContext,
        leader: TrainState,
        at: Stage,
        others: &[(f64, f64)],
        trains: &mut Vec<(f64, f64)>,
    ) -> Result<(f64, f64, LeaderStep)> {
        let ls = &ctx.scenario.leader;
        let margin = ctx.design.tube.input_margin_mps2 + ls.follower_reserve_mps2;
        let (s, v) = (at.s, at.v);
        let (_, a_des) = self.desired(ctx, s, v)?;
        let own_passive = ctx.passive_accel(s, v)? + at.air;
        let own = ctx.nominal_limits(v);
        let own_iv = AccelInterval {
            lo: own.u_min + own_passive,
            hi: own.u_max + own_passive,
        };
        // Its own tightened set (with its air brake), then every other train's.
        let own_tight = own.tightened(margin);
        let mut iv = AccelInterval {
            lo: own_tight.u_min + own_passive,
            hi: own_tight.u_max + own_passive,
        };
        if ls.string_feasibility && !others.is_empty() {
            trains.clear();
            let shift = s - leader.position_m;
            for &(sj, vj) in others {
                trains.push((sj + shift, vj + (v - leader.speed_mps)));
            }
            let all = common_accel_interval(ctx, trains, margin)?;
            iv.lo = iv.lo.max(all.lo);
            iv.hi = iv.hi.min(all.hi);
        }
        let mut flags = LeaderStep {
            string_infeasible: iv.is_empty(),
            limit_priority: false,
        };
        let a = if iv.is_empty() {
            // No acceleration fits every train: take the middle of the conflict, the least
            // worst for the two trains that disagree.
            0.5 * (iv.lo + iv.hi)
        } else {
            a_des.clamp(iv.lo, iv.hi)
        };
        let cap = self.limit_cap(ctx, s, v).max(a_des);
        flags.limit_priority = a > cap;
        let a = a.min(cap).clamp(own_iv.lo, own_iv.hi);
        Ok((a, a - own_passive, flags))
    }
}

/// Where a stage of the plan stands: the leader's predicted position and speed, and its air
/// brake's acceleration there (≤ 0).
#[derive(Clone, Copy)]
struct Stage {
    s: f64,
    v: f64,
    air: f64,
}
