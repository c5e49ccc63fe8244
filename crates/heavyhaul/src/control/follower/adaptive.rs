//! The adaptive design: the offline design of every rail condition, computed once per
//! run, and a follower that switches between them. A switch restarts the Tube-MPC's nominal
//! state at the measured one (Algorithm 1's first step), so the new tube holds from the switch
//! on; the state constraints the restart cannot meet at once are softened (slacks, counted by
//! the closed loop for the horizon's steps after the switch).

use crate::adhesion::RailCondition;
use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::{
    ControllerKind, FollowerCommand, FollowerController, FollowerObservation, FollowerOptions,
    Realized,
};
use crate::control::new_follower;
use crate::error::Result;
use crate::solver::CapturedSolve;
use std::sync::Arc;

use crate::control::design::DesignSet;

/// A follower of `kind` on the design it is told to use.
pub struct AdaptiveFollower {
    kind: ControllerKind,
    options: FollowerOptions,
    designs: Arc<DesignSet>,
    current: RailCondition,
    inner: Box<dyn FollowerController>,
    captured: Vec<CapturedSolve>,
}

impl AdaptiveFollower {
    pub fn new(
        kind: ControllerKind,
        ctx: &ControlContext,
        designs: Arc<DesignSet>,
        initial: RailCondition,
        options: FollowerOptions,
    ) -> Self {
        let inner = new_follower(kind, ctx.scenario, designs.get(initial), options);
        AdaptiveFollower {
            kind,
            options,
            designs,
            current: initial,
            inner,
            captured: Vec::new(),
        }
    }
}

impl FollowerController for AdaptiveFollower {
    fn tube(&self) -> Tube {
        self.inner.tube()
    }

    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand> {
        let p = ControlContext {
            design: self.designs.get(self.current),
            ..*ctx
        };
        self.inner.command(&p, obs)
    }

    fn take_captured(&mut self) -> Vec<CapturedSolve> {
        let mut all = std::mem::take(&mut self.captured);
        all.extend(self.inner.take_captured());
        all
    }

    fn observe(&mut self, ctx: &ControlContext, index: usize, realized: &Realized) {
        let p = ControlContext {
            design: self.designs.get(self.current),
            ..*ctx
        };
        self.inner.observe(&p, index, realized);
    }

    /// A new controller on the condition's design: its nominal state restarts at the next
    /// measurement.
    fn select_design(&mut self, ctx: &ControlContext, condition: RailCondition) -> bool {
        if condition == self.current {
            return false;
        }
        self.captured.extend(self.inner.take_captured());
        let design = self.designs.get(condition);
        self.inner = new_follower(self.kind, ctx.scenario, design, self.options);
        self.current = condition;
        true
    }
}
