//! Controllers: offline design ([`design`]: model, tube, terminal ingredients), the leader's
//! planner, the per-step cone programs ([`horizon`], [`predictive`]) and the three follower
//! controllers behind one interface ([`follower::FollowerController`]).

pub mod dare;
pub mod design;
pub mod follower;
pub mod horizon;
pub mod leader;
pub mod model;
pub mod mpc;
pub mod physics;
pub mod pid;
pub mod plan;
pub mod predictive;
pub mod tube;
pub mod tube_mpc;

pub use follower::{ControllerKind, FollowerController};

use crate::scenario::Scenario;

/// A fresh follower controller of the given kind.
pub fn new_follower(
    kind: ControllerKind,
    scenario: &Scenario,
    design: &design::ControlDesign,
    options: follower::FollowerOptions,
) -> Box<dyn FollowerController> {
    let record_timing = options.record_timing;
    let backend = scenario.control.solver;
    let n = scenario.control.horizon_steps;
    match kind {
        ControllerKind::TubeMpc => {
            let mut c = tube_mpc::TubeMpc::new(backend, design.tube);
            c.set_record_timing(record_timing);
            c.set_capture(options.capture_every);
            Box::new(c)
        }
        ControllerKind::Mpc => {
            let mut c = mpc::StandardMpc::new(backend, n);
            c.set_record_timing(record_timing);
            c.set_capture(options.capture_every);
            Box::new(c)
        }
        ControllerKind::Pid => Box::new(pid::Pid::new(scenario.pid, n)),
    }
}
