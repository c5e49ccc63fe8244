//! The solver crate's integration tests, as one test binary (the layout of every crate of the
//! workspace: `tests/it/main.rs` and one module per area).

mod public_api;
