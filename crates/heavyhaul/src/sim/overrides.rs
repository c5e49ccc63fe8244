//! What a run changes of its scenario: rail condition, ρ, seed, solver, controller, length. The
//! command line's `run`, `reproduce` and `montecarlo`, the study, the campaigns and library
//! users all resolve a [`RunSpec`] through [`Overrides`], so a value means the same everywhere.

use super::RunSpec;
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::error::{InputError, InputErrors, Location};
use crate::scenario::Scenario;
use crate::solver::Backend;

/// Values that replace the scenario's for one run; `None` keeps the scenario's.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Rail condition (default: `scenario.condition`).
    pub condition: Option<RailCondition>,
    /// Actual-to-design disturbance ratio ρ, in [0, 100] (default: `disturbance.rho`).
    pub rho: Option<f64>,
    /// Seed of every random stream (default: `scenario.seed`).
    pub seed: Option<u64>,
    /// Solver backend (default: `control.solver`).
    pub solver: Option<Backend>,
    /// Follower controller (default: [`Overrides::DEFAULT_CONTROLLER`]).
    pub controller: Option<ControllerKind>,
    /// Number of steps, in 1 ..= the scenario's (default: `scenario.duration_s` / δ).
    pub steps: Option<usize>,
}

impl Overrides {
    /// The controller the scenario file does not name: the paper's.
    pub const DEFAULT_CONTROLLER: ControllerKind = ControllerKind::TubeMpc;
    /// ρ beyond this is a typo, not an experiment.
    pub const MAX_RHO: f64 = 100.0;

    /// Checks the values against the scenario; problems name the field (`rho`, `steps`).
    pub fn validate(&self, scenario: &Scenario) -> Result<(), InputErrors> {
        self.validate_as(scenario, "overrides", |field| field.to_string())
    }

    /// Checks the values, every problem reported as in `origin` under the key `key(field)`
    /// (the command line names them `--rho`, `--steps`).
    pub fn validate_as(
        &self,
        scenario: &Scenario,
        origin: &str,
        key: impl Fn(&str) -> String,
    ) -> Result<(), InputErrors> {
        let mut errors = Vec::new();
        let mut problem = |field: &str, message: String| {
            errors.push(InputError::new(
                origin,
                Location::Key(key(field)),
                "",
                message,
            ));
        };
        if let Some(r) = self.rho {
            if !(r.is_finite() && (0.0..=Self::MAX_RHO).contains(&r)) {
                problem("rho", format!("value `{r}` must lie in [0, 100]"));
            }
        }
        match self.steps {
            Some(0) => problem("steps", "value `0` must be at least 1".into()),
            Some(n) if n > scenario.steps() => problem(
                "steps",
                format!(
                    "value `{n}` exceeds the scenario's {} steps (scenario.duration_s)",
                    scenario.steps()
                ),
            ),
            _ => {}
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(InputErrors(errors))
        }
    }

    /// The run these overrides make of `scenario`, unchecked (see [`Overrides::run_spec`]).
    pub fn resolve(&self, scenario: &Scenario) -> RunSpec {
        RunSpec {
            controller: self.controller.unwrap_or(Self::DEFAULT_CONTROLLER),
            condition: self.condition.unwrap_or(scenario.condition),
            rho: self.rho.unwrap_or(scenario.disturbance.rho),
            seed: self.seed.unwrap_or(scenario.seed),
            solver: self.solver.unwrap_or(scenario.control.solver),
            steps: self.steps.unwrap_or_else(|| scenario.steps()),
            record_timing: true,
            capture_problems_every: None,
            parallel_followers: true,
        }
    }

    /// Checks the values, then resolves them against the scenario.
    pub fn run_spec(&self, scenario: &Scenario) -> Result<RunSpec, InputErrors> {
        self.validate(scenario)?;
        Ok(self.resolve(scenario))
    }
}
