//! The adaptive design (issue 18): the offline design of every rail condition, computed once per
//! run, and a follower that switches between them. A switch restarts the Tube-MPC's nominal
//! state at the measured one (Algorithm 1's first step), so the new tube holds from the switch
//! on; the state constraints the restart cannot meet at once are softened (slacks, counted by
//! the closed loop for the horizon's steps after the switch).

use super::design::ControlDesign;
use super::follower::{
    ControllerKind, FollowerCommand, FollowerController, FollowerObservation, FollowerOptions,
    Realized,
};
use super::new_follower;
use super::physics::Physics;
use super::tube::Tube;
use crate::adhesion::RailCondition;
use crate::error::Result;
use crate::solver::CapturedSolve;
use std::sync::Arc;

/// One design per rail condition, indexed like [`RailCondition::ALL`].
#[derive(Debug, Clone)]
pub struct DesignSet {
    designs: Vec<ControlDesign>,
}

impl DesignSet {
    /// `design(c)` for every condition.
    pub fn new(mut design: impl FnMut(RailCondition) -> Result<ControlDesign>) -> Result<Self> {
        let designs = RailCondition::ALL
            .iter()
            .map(|&c| design(c))
            .collect::<Result<_>>()?;
        Ok(DesignSet { designs })
    }

    pub fn get(&self, c: RailCondition) -> &ControlDesign {
        &self.designs[c as usize]
    }

    /// The least conservative design whose adhesion range, μ′ ≥ `min_factor`·μ0 (where its η
    /// and limits hold), contains `mu`; the poorest design when none does.
    pub fn condition_for(&self, mu: f64, min_factor: f64) -> RailCondition {
        let mut by_mu0: Vec<&ControlDesign> = self.designs.iter().collect();
        by_mu0.sort_by(|a, b| b.mu0.total_cmp(&a.mu0));
        by_mu0
            .iter()
            .find(|d| min_factor * d.mu0 <= mu)
            .unwrap_or(by_mu0.last().expect("three designs"))
            .condition
    }

    /// The poorer of two conditions (the smaller μ0).
    pub fn poorer(&self, a: RailCondition, b: RailCondition) -> RailCondition {
        if self.get(b).mu0 < self.get(a).mu0 {
            b
        } else {
            a
        }
    }
}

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
        phys: &Physics,
        designs: Arc<DesignSet>,
        initial: RailCondition,
        options: FollowerOptions,
    ) -> Self {
        let inner = new_follower(kind, phys.scenario, designs.get(initial), options);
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

    fn command(&mut self, phys: &Physics, obs: &FollowerObservation) -> Result<FollowerCommand> {
        let p = Physics {
            design: self.designs.get(self.current),
            ..*phys
        };
        self.inner.command(&p, obs)
    }

    fn take_captured(&mut self) -> Vec<CapturedSolve> {
        let mut all = std::mem::take(&mut self.captured);
        all.extend(self.inner.take_captured());
        all
    }

    fn observe(&mut self, phys: &Physics, index: usize, realized: &Realized) {
        let p = Physics {
            design: self.designs.get(self.current),
            ..*phys
        };
        self.inner.observe(&p, index, realized);
    }

    /// A new controller on the condition's design: its nominal state restarts at the next
    /// measurement.
    fn select_design(&mut self, phys: &Physics, condition: RailCondition) -> bool {
        if condition == self.current {
            return false;
        }
        self.captured.extend(self.inner.take_captured());
        let design = self.designs.get(condition);
        self.inner = new_follower(self.kind, phys.scenario, design, self.options);
        self.current = condition;
        true
    }
}
