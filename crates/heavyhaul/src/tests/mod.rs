//! Tests that build the crate's internal pieces by hand (the per-train cone program from real
//! platoon states). They live inside the crate because those pieces are not public API.

mod initial_spacing;
mod rpi_gain_key;
mod socp;
