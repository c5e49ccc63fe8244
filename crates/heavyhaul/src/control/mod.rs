//! Controllers, by role:
//! - [`design`]: the offline design of a run (prediction model, DARE, the paper's tube, the
//!   RPI set, one design per rail condition);
//! - `leader`: the leader's speed loop and what it plans and broadcasts (its nominal run, the
//!   air-brake schedule and policy, the gap plan, the look-ahead profile);
//! - [`follower`]: the follower interface, the predictive engine and its cone programs, and the
//!   PID, MPC, Tube-MPC, RPI Tube-MPC and adaptive followers behind it.
//!
//! [`ControlContext`] is what all of them know of the world during a run.

pub(crate) mod context;
pub mod design;
pub mod follower;
pub(crate) mod leader;

pub use context::ControlContext;
pub use design::tube::Tube;
pub use design::ControlDesign;
pub use follower::{
    ControllerKind, Fallback, FollowerCommand, FollowerController, FollowerObservation,
    FollowerOptions, Realized, SolveRecord,
};
pub use leader::broadcast::{LeaderPlan, NominalTrajectory};

use crate::scenario::Scenario;

/// A fresh follower controller of the given kind.
pub fn new_follower(
    kind: ControllerKind,
    scenario: &Scenario,
    design: &design::ControlDesign,
    options: follower::FollowerOptions,
) -> Box<dyn FollowerController> {
    let backend = scenario.control.solver;
    let n = scenario.control.horizon_steps;
    match kind {
        ControllerKind::TubeMpc => Box::new(follower::tube_mpc::TubeMpc::new(
            backend,
            design.tube,
            options,
        )),
        ControllerKind::Mpc => Box::new(follower::mpc::StandardMpc::new(backend, n, options)),
        ControllerKind::RpiTubeMpc => {
            let tube = design.rpi.as_ref().map_or(Tube::none(n), |d| d.tube);
            Box::new(follower::rpi_tube_mpc::RpiTubeMpc::new(
                backend, tube, options,
            ))
        }
        ControllerKind::Pid => Box::new(follower::pid::Pid::new(scenario.pid, n)),
    }
}
