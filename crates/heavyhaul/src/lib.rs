//! heavyhaul: cooperative control of heavy-haul group trains.
//!
//! A platoon of virtually coupled freight trains runs over a gradient profile; each follower
//! is under its own controller (the adhesion-dependent Tube-MPC, standard MPC or PID, or one
//! of yours). The crate root holds what a study needs; the modules mirror the domain:
//! [`scenario`] (the configuration), [`track`], [`train`], [`adhesion`], [`control`],
//! [`sim`] (the closed loop), [`line`](mod@line) (what a line asks of the platoon),
//! [`metrics`], [`experiments`], [`parallel`] (where more than one core is used). The
//! cone-program solvers live in
//! their own crate, re-exported as [`solver`]. See ARCHITECTURE.md for the map.
//!
//! # Run a scenario and read its metrics
//!
//! ```
//! use heavyhaul::{ControllerKind, Overrides, RailCondition, Scenario};
//!
//! # fn main() -> Result<(), heavyhaul::Error> {
//! let scenario = heavyhaul::scenario::load("../../scenarios/paper.toml".as_ref())?;
//! let overrides = Overrides {
//!     controller: Some(ControllerKind::Mpc),
//!     condition: Some(RailCondition::Wet),
//!     steps: Some(240),
//!     ..Overrides::default()
//! };
//! let spec = overrides.run_spec(&scenario)?;
//! let run = heavyhaul::run(&scenario, spec)?;
//! let metrics = heavyhaul::compute_metrics(&run, scenario.metrics.steady_state_start_s);
//! assert_eq!(metrics.followers.len(), scenario.platoon.trains - 1);
//! assert!(metrics.adjacent.max_spacing_error_m < 5.0);
//! assert_eq!(metrics.safety_violations, 0);
//!
//! // The same scenario, written back to TOML and read again, is the same scenario.
//! let again = Scenario::from_toml_str(&scenario.to_toml(), &scenario.source)?;
//! assert_eq!(again, scenario);
//! # Ok(())
//! # }
//! ```
//!
//! # Plug in a follower controller of your own
//!
//! ```
//! use heavyhaul::control::{FollowerCommand, FollowerObservation, ControlContext, Tube};
//! use heavyhaul::{ClosedLoop, ControllerKind, FollowerController, RunSpec};
//!
//! /// A saturated PD law on the leader-referenced errors [Δs, Δv].
//! struct Pd;
//!
//! impl FollowerController for Pd {
//!     fn tube(&self) -> Tube {
//!         Tube::none(1)
//!     }
//!     fn command(
//!         &mut self,
//!         ctx: &ControlContext,
//!         obs: &FollowerObservation,
//!     ) -> heavyhaul::error::Result<FollowerCommand> {
//!         let raw = 0.01 * obs.state[0] + 0.4 * obs.state[1];
//!         let u = ctx.nominal_limits(obs.speed_mps).saturate(raw);
//!         Ok(FollowerCommand::direct(u, obs.state))
//!     }
//! }
//!
//! # fn main() -> Result<(), heavyhaul::Error> {
//! let scenario = heavyhaul::scenario::load("../../scenarios/paper.toml".as_ref())?;
//! let mut spec = RunSpec::new(&scenario, ControllerKind::Pid, scenario.condition);
//! spec.steps = 120;
//! let mut closed_loop = ClosedLoop::with_followers(&scenario, spec, |_, _| Box::new(Pd))?;
//! while !closed_loop.is_done() {
//!     let step = closed_loop.step()?;
//!     assert_eq!(step.rows.len(), scenario.platoon.trains);
//! }
//! let run = closed_loop.finish();
//! assert_eq!(run.rows.len(), 120 * scenario.platoon.trains);
//! assert!(run.rows.iter().all(|r| r.u_applied_mps2.abs() <= 0.1 + 1e-12));
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

extern crate self as heavyhaul;

pub use heavyhaul_solver as solver;

pub mod adhesion;
pub mod brake;
pub mod check;
pub mod control;
pub mod error;
pub mod experiments;
pub mod line;
pub mod metrics;
pub mod output;
pub mod parallel;
pub(crate) mod plant;
pub mod scenario;
pub mod sim;
pub(crate) mod text;
pub mod track;
pub mod train;
pub mod units;

pub use adhesion::summary::ConditionSummary;
pub use adhesion::RailCondition;
pub use check::{check, CheckReport, DesignSummary};
pub use control::{ControllerKind, FollowerController};
pub use error::{Error, Result};
pub use metrics::{compute as compute_metrics, Metrics};
pub use scenario::{Scenario, ScenarioConfig};
pub use sim::{run, ClosedLoop, Event, EventKind, Overrides, RunResult, RunSpec, StepRecord};

#[cfg(test)]
mod tests;

/// The README's Rust examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeExamples;
