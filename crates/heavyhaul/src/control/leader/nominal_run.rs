//! The leader's nominal run (docs/method.md §12): the leader alone, as it will plan, along the line from
//! its start, without disturbances. It gives the motion the gap planner replicates and, with an
//! air brake, the air-brake cycles its policy chooses, as the platoon's position schedule.

use crate::brake::AirBrake;
use crate::control::context::ControlContext;
use crate::control::leader::air_policy::{AirPolicy, AirSituation};
use crate::control::leader::air_schedule::AirSchedule;
use crate::control::leader::LeaderController;
use crate::error::{Error, Result};
use crate::line::envelope::SpeedEnvelope;
use crate::plant::TrainState;

/// The leader's nominal motion, sampled every control step from t = 0.
pub struct LeaderMotion {
    pub dt: f64,
    pub position_m: Vec<f64>,
    pub speed_mps: Vec<f64>,
}

impl LeaderMotion {
    /// (position, speed) at time t; before t = 0 at the initial speed.
    pub fn at(&self, t: f64) -> (f64, f64) {
        if t <= 0.0 {
            return (
                self.position_m[0] + self.speed_mps[0] * t,
                self.speed_mps[0],
            );
        }
        let x = t / self.dt;
        let k = (x.floor() as usize).min(self.position_m.len() - 2);
        let f = (x - k as f64).min(1.0);
        let lerp = |v: &[f64]| v[k] + f * (v[k + 1] - v[k]);
        (lerp(&self.position_m), lerp(&self.speed_mps))
    }

    /// The speed the leader has at position s.
    pub fn speed_at_position(&self, s: f64) -> f64 {
        self.at(self.time_at(s)).1
    }

    /// The time the leader passes position s (the motion is monotone).
    pub fn time_at(&self, s: f64) -> f64 {
        let p = &self.position_m;
        let k = p.partition_point(|&x| x <= s).clamp(1, p.len() - 1);
        let span = (p[k] - p[k - 1]).max(1e-9);
        self.dt * ((k - 1) as f64 + ((s - p[k - 1]) / span).clamp(0.0, 1.0))
    }
}

/// The nominal run's result.
pub struct NominalRun {
    pub motion: LeaderMotion,
    /// The air-brake cycles (empty without an air brake).
    pub schedule: AirSchedule,
}

/// The leader from `start` for `steps` (or to the line's end), with its air brake if it has one.
pub fn nominal_run(
    ctx: &ControlContext,
    envelope: Option<&SpeedEnvelope>,
    start: TrainState,
    steps: usize,
) -> Result<NominalRun> {
    let sc = ctx.scenario;
    let dt = ctx.delta_s();
    let controller = LeaderController { envelope };
    let end = sc.track.end_m() - 1.0;
    let mass = sc.train.mass_kg();
    let mut brake = sc
        .air_brake
        .enabled
        .then(|| AirBrake::new(&sc.air_brake, &sc.train.consist));
    let mut policy = AirPolicy::default();
    let mut schedule = AirSchedule::default();
    let mut st = start;
    let mut motion = LeaderMotion {
        dt,
        position_m: vec![st.position_m],
        speed_mps: vec![st.speed_mps],
    };
    for k in 0..steps {
        let time_s = k as f64 * dt;
        let air = match brake.as_mut() {
            Some(b) => {
                let r = decide(ctx, &controller, &mut policy, b, st, time_s)?;
                b.command(time_s, r)?;
                schedule.push(st.position_m, b.reduction_pa());
                -b.retarding_force_n(st.speed_mps) / mass
            }
            None => 0.0,
        };
        let a = controller.first_accel(ctx, st, &[], air)?;
        let v = (st.speed_mps + a * dt).max(0.0);
        if v < 0.5 || st.position_m >= end {
            break;
        }
        if let Some(b) = brake.as_mut() {
            b.advance(dt);
        }
        st.position_m = (st.position_m + 0.5 * (st.speed_mps + v) * dt).min(end);
        st.speed_mps = v;
        motion.position_m.push(st.position_m);
        motion.speed_mps.push(v);
    }
    if motion.position_m.len() < 2 {
        return Err(Error::Other(
            "the leader's nominal run does not move: the line or the consist stops it at once"
                .into(),
        ));
    }
    Ok(NominalRun { motion, schedule })
}

/// The policy's reduction at a step of the nominal run.
fn decide(
    ctx: &ControlContext,
    controller: &LeaderController,
    policy: &mut AirPolicy,
    brake: &AirBrake,
    st: TrainState,
    time_s: f64,
) -> Result<f64> {
    let (s, v) = (st.position_m, st.speed_mps);
    let ahead_m = (s + v * ctx.scenario.leader.reaction_time_s).min(ctx.scenario.track.end_m());
    let (reference_mps, desired_now_mps2) = controller.desired(ctx, s, v)?;
    let (_, desired_ahead_mps2) = controller.desired(ctx, ahead_m, v)?;
    let at = AirSituation {
        time_s,
        position_m: s,
        speed_mps: v,
        reference_mps,
        desired_now_mps2,
        desired_ahead_mps2,
        ahead_m,
    };
    policy.decide(ctx, brake, &at)
}
