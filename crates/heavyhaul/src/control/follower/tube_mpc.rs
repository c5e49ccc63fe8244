//! The adhesion-dependent Tube-MPC follower (Section 3, Algorithm 1): the nominal state is set
//! to the measured one once and then propagated by the nominal model (10); the cone program is
//! solved from it under the tightened sets (33)–(34); the applied input adds the ancillary
//! feedback u = ū + K_tube·(x − x̄) (31), K_tube = [0, k_tube].
//!
//! In recovery (the train far from its planned place, its errors clipped: stalled, held back)
//! the tube no longer describes the state: the nominal state is set to the measured one again
//! at every such step, as at the start (Algorithm 1, step 1), so that the nominal plan starts
//! from where the train is. Left to itself the nominal would run on in a frame the clipped
//! errors no longer share, and its ancillary correction could hold a stopped train at a stand.

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::engine::PredictiveEngine;
use crate::control::follower::{
    FollowerCommand, FollowerController, FollowerObservation, FollowerOptions, Realized,
};
use crate::error::Result;
use crate::solver::Backend;
use crate::solver::Vec2;

pub struct TubeMpc {
    engine: PredictiveEngine,
    tube: Tube,
    /// x̄_i(k); `None` until the first step (Algorithm 1, step 1).
    nominal: Option<Vec2>,
    /// ū_i(k) applied to the nominal model.
    last_nominal_input: f64,
}

impl TubeMpc {
    pub fn new(backend: Backend, tube: Tube, options: FollowerOptions) -> Self {
        TubeMpc {
            engine: PredictiveEngine::new(backend, options),
            tube,
            nominal: None,
            last_nominal_input: 0.0,
        }
    }
}

impl FollowerController for TubeMpc {
    fn tube(&self) -> Tube {
        self.tube
    }

    fn take_captured(&mut self) -> Vec<crate::solver::CapturedSolve> {
        self.engine.take_captured()
    }

    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand> {
        if obs.recovering {
            self.nominal = Some(obs.state);
        }
        let x_bar = *self.nominal.get_or_insert(obs.state);
        let step = self.engine.step(ctx, obs, x_bar, &self.tube)?;
        let v_err = obs.state[1] - x_bar[1];
        let u = step.u_nominal + self.tube.k_tube * v_err;
        self.last_nominal_input = step.u_nominal;
        Ok(FollowerCommand {
            u_commanded: u,
            u_nominal: step.u_nominal,
            nominal_state: x_bar,
            broadcast: Some(step.trajectory),
            solve: Some(step.solve),
            fallback: step.fallback,
            tube_gauge: None,
        })
    }

    /// x̄(k+1) = A x̄(k) + B ū(k) + D_i(k), with D_i from the leader's realised motion
    /// (communicated) and the follower's gradient at its own position (track map).
    fn observe(&mut self, ctx: &ControlContext, index: usize, r: &Realized) {
        if let Some(x) = self.nominal {
            let m = &ctx.design.model;
            let mut dc = m.continuous_affine(
                index,
                ctx.scenario.platoon.time_headway_s,
                r.leader_accel_mps2,
                r.leader_speed_mps,
                r.grade_accel_mps2,
            );
            dc[1] += r.offset_affine_mps2;
            self.nominal = Some(m.step(x, self.last_nominal_input, m.discrete_affine(dc)));
        }
    }
}
