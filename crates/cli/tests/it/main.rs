//! The command's integration tests through the real binary, as one test binary: one module per
//! command, the helpers they share in [`common`].

mod common;

mod adhesion_study;
mod bad_input;
mod bounded_inputs;
mod feasibility;
mod import_track;
mod overrides;
mod reproduce;
mod resume;
mod risk;
mod shards;
