//! Experiments: the paper's study ([`study`]: every rail condition × disturbance level ×
//! controller, with identical disturbance draws) and Monte Carlo campaigns ([`montecarlo`]).

pub mod adhesion_study;
pub mod journal;
pub mod montecarlo;
pub mod risk;
pub mod shard;
pub mod study;
pub mod tables;
