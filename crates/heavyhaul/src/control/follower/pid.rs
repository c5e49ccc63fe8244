//! PID baseline (docs/method.md §7.3) on the leader-referenced errors: e = Δs_i, de/dt ≈ Δv_i, with the same
//! known feed-forward every controller gets through communication (the input that holds Δv
//! given the leader's planned acceleration and the follower's own gradient, d_2/δ of eq. 9),
//! output clamped to [−0.1, 0.1] m/s² and to the adhesion limits, with conditional integration
//! against wind-up.

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::{FollowerCommand, FollowerController, FollowerObservation};
use crate::control::leader::gap_plan::LeaderAt;
use crate::error::Result;
use crate::scenario::PidGains;

pub struct Pid {
    gains: PidGains,
    integral: f64,
    horizon: usize,
}

impl Pid {
    pub fn new(gains: PidGains, horizon: usize) -> Self {
        Pid {
            gains,
            integral: 0.0,
            horizon,
        }
    }
}

impl FollowerController for Pid {
    fn tube(&self) -> Tube {
        Tube::none(self.horizon)
    }

    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand> {
        let dt = ctx.delta_s();
        let m = &ctx.design.model;
        let air = obs.air_accel_mps2.first().copied().unwrap_or(0.0);
        let p_i = ctx.grade_accel(obs.position_m)? + air;
        let (s1, v1, a1) = (
            obs.leader.position_m[0],
            obs.leader.speed_mps[0],
            obs.leader.accel_mps2[0],
        );
        let at = LeaderAt {
            time_s: obs.leader.step as f64 * dt,
            position_m: s1,
            speed_mps: v1,
            accel_mps2: a1,
        };
        let offset = ctx.offset_terms(obs.index, at);
        let feed_forward =
            m.continuous_affine(obs.index, ctx.scenario.platoon.time_headway_s, a1, v1, p_i)[1]
                + m.offset_affine(&offset);
        let (e, de) = (obs.state[0], obs.state[1]);
        let g = self.gains;
        let raw = feed_forward + g.kp * e + g.ki * (self.integral + e * dt) + g.kd * de;
        let lim = ctx.nominal_limits(obs.speed_mps);
        let u = lim.saturate(raw);
        // Integrate unless saturated in the direction the error pushes.
        let saturated = (raw > lim.u_max && e > 0.0) || (raw < lim.u_min && e < 0.0);
        if !saturated {
            self.integral += e * dt;
        }
        Ok(FollowerCommand {
            u_commanded: u,
            u_nominal: u,
            nominal_state: obs.state,
            broadcast: None,
            solve: None,
            fallback: None,
            tube_gauge: None,
        })
    }
}
