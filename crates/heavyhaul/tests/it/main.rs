//! The library's integration tests, as one test binary: one module per area, the helpers they
//! share in [`common`]. One binary links the library once (not once per file) and lets the
//! harness spread every test over the cores.

mod common;

mod adaptive_design;
mod adhesion_zones;
mod air_brake;
mod backends;
mod closed_loop;
mod faults;
mod formation;
mod import_track;
mod input_fuzz;
mod loader_fuzz;
mod montecarlo;
mod multi_mass;
mod real_lines;
mod risk;
mod rpi_tube;
mod scenario_config;
mod stall;
