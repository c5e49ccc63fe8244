//! heavyhaul: cooperative control of heavy-haul group trains.
//!
//! The modules mirror the domain: [`track`] (the line), [`train`] (consist and resistance),
//! [`adhesion`] (wheel–rail adhesion and input limits), [`plant`] (the simulated train),
//! [`scenario`] (the configuration file), [`solver`] (the cone programs). See ARCHITECTURE.md.

extern crate self as heavyhaul;

pub use heavyhaul_solver as solver;

pub mod adhesion;
pub mod check;
pub mod control;
pub mod error;
pub mod experiments;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod scenario;
pub mod sim;
pub mod text;
pub mod track;
pub mod train;
pub mod units;

pub use error::Error;
