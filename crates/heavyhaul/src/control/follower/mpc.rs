//! Standard distributed MPC (the baseline of docs/method.md §7.2): the same program, cost and weights as
//! Tube-MPC, but no tube and no tightening; it restarts from the measured state every step and
//! applies its first input directly.

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::engine::PredictiveEngine;
use crate::control::follower::{
    FollowerCommand, FollowerController, FollowerObservation, FollowerOptions,
};
use crate::error::Result;
use crate::solver::Backend;

pub struct StandardMpc {
    engine: PredictiveEngine,
    horizon: usize,
}

impl StandardMpc {
    pub fn new(backend: Backend, horizon: usize, options: FollowerOptions) -> Self {
        StandardMpc {
            engine: PredictiveEngine::new(backend, options),
            horizon,
        }
    }
}

impl FollowerController for StandardMpc {
    fn tube(&self) -> Tube {
        Tube::none(self.horizon)
    }

    fn take_captured(&mut self) -> Vec<crate::solver::CapturedSolve> {
        self.engine.take_captured()
    }

    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand> {
        let step = self
            .engine
            .step(ctx, obs, obs.state, &Tube::none(self.horizon))?;
        Ok(FollowerCommand {
            u_commanded: step.u_nominal,
            u_nominal: step.u_nominal,
            nominal_state: obs.state,
            broadcast: Some(step.trajectory),
            solve: Some(step.solve),
            fallback: step.fallback,
            tube_gauge: None,
        })
    }
}
