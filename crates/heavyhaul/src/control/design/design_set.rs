//! The design of every rail condition of a run, computed once, and the rule that picks one
//! from an adhesion estimate (the adaptive design of docs/method.md §12).

use crate::adhesion::RailCondition;
use crate::control::design::ControlDesign;
use crate::error::Result;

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

    /// The design of rail condition `c`.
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
