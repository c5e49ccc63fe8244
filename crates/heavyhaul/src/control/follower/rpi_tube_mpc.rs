//! The RPI Tube-MPC follower (docs/method.md §13; Mayne, Seron and Raković 2005): every step the program
//! chooses the nominal x̄(0) within Z of the measured state together with the nominal inputs,
//! under constraints tightened by Z and K·Z and the Gilbert–Tan terminal set about the formation
//! (about an artificial reference when the formation's cannot be met: [`crate::control::follower::artificial`]);
//! the applied input is u = ū(0) + K·(x − x̄(0)) with the full-state gain K.
//!
//! The tube's promise: x(k+1) − x̄(1) ∈ Z, x̄(1) the nominal successor of the chosen x̄(0) under
//! what was realised ([`successor`]; Z holds W_η ⊕ W_m). That one-step error is what the
//! follower reports as its tube error ([`FollowerCommand::tube_gauge`] = its gauge in Z).

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::engine::{EngineStep, PredictiveEngine};
use crate::control::follower::program::TerminalCentre;
use crate::control::follower::successor::{self, Chosen};
use crate::control::follower::{program, rpi_program, FollowerOptions};
use crate::control::follower::{
    FollowerCommand, FollowerController, FollowerObservation, Realized,
};
use crate::error::Result;
use crate::solver::algebra::{dot, sub};
use crate::solver::{Backend, Vec2};

pub struct RpiTubeMpc {
    engine: PredictiveEngine,
    tube: Tube,
    /// What was chosen at the last step.
    chosen: Option<Chosen>,
    /// x̄(1): the chosen nominal moved on by what was realised.
    predicted: Option<Vec2>,
}

impl RpiTubeMpc {
    /// `tube` is the box hull of Z the successor tightens with (the design's).
    pub fn new(backend: Backend, tube: Tube, options: FollowerOptions) -> Self {
        RpiTubeMpc {
            engine: PredictiveEngine::new(backend, options),
            tube,
            chosen: None,
            predicted: None,
        }
    }
}

impl FollowerController for RpiTubeMpc {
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
        let rpi = ctx.design.rpi()?;
        self.tube = rpi.tube;
        let x = obs.state;
        let pose = |centre| -> Result<program::HorizonBuild> {
            let built = program::build_with(ctx, obs, x, &rpi.tube, Some((rpi, centre)))?;
            Ok(rpi_program::lift(built, x, rpi))
        };
        // The formation's terminal set; posed again about the artificial reference from the
        // terminal state the exact penalty reached when it could not be met (the leader asking
        // more than the tightened inputs allow, see `rpi::artificial`).
        let first = pose(TerminalCentre::Formation)?;
        let second = |one: &EngineStep| {
            let states = &one.trajectory.states;
            pose(TerminalCentre::Artificial(states[states.len() - 1]))
        };
        let step = self.engine.solve_or_repose(ctx, obs, &first, x, second)?;
        let x_bar = step.trajectory.states[0];
        let u = step.u_nominal + dot(rpi.gain, sub(x, x_bar));
        // The tube error: the measured state against last step's one-step nominal.
        let reference = self.predicted.take().unwrap_or(x_bar);
        let gauge = rpi.z().gauge(sub(x, reference));
        self.chosen = Some(Chosen {
            x_bar,
            u_nominal: step.u_nominal,
            u_law: u,
            error: sub(x, x_bar),
            speed_mps: obs.speed_mps,
        });
        Ok(FollowerCommand {
            u_commanded: u,
            u_nominal: step.u_nominal,
            nominal_state: reference,
            broadcast: Some(step.trajectory),
            solve: Some(step.solve),
            fallback: step.fallback,
            tube_gauge: Some(gauge),
        })
    }

    /// x̄(1|k): the chosen nominal moved on by what was realised ([`successor`]).
    fn observe(&mut self, ctx: &ControlContext, index: usize, r: &Realized) {
        if let Some(c) = self.chosen {
            self.predicted = Some(successor::realised_successor(ctx, index, &c, r));
        }
    }
}
