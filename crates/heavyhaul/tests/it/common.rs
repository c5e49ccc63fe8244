//! What the test modules share: the repository's paths, the shipped scenarios and fixtures, and
//! the run specifications they build over and over.

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::{self, Scenario};
use heavyhaul::sim::{Overrides, RunSpec};
use std::path::{Path, PathBuf};

/// The repository's root (the tests run from the crate's folder, so every path is made from
/// this one, never relative to the working directory).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `scenarios/<name>` of the repository.
pub fn shipped(name: &str) -> PathBuf {
    repo().join("scenarios").join(name)
}

/// The shipped scenario `scenarios/<name>`, loaded.
pub fn load(name: &str) -> Scenario {
    scenario::load(&shipped(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `scenarios/paper.toml`, loaded.
pub fn paper() -> Scenario {
    load("paper.toml")
}

/// The text of `scenarios/paper.toml`.
pub fn paper_text() -> String {
    std::fs::read_to_string(shipped("paper.toml")).unwrap()
}

/// The track file `tests/fixtures/tracks/<name>` of this crate.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/tracks")
        .join(name)
}

/// The run of `c` on `cond` with the given ρ, seed and length, without wall-clock timing (so
/// that two runs give byte-identical rows).
pub fn spec(
    s: &Scenario,
    c: ControllerKind,
    cond: RailCondition,
    rho: f64,
    seed: u64,
    steps: usize,
) -> RunSpec {
    let o = Overrides {
        controller: Some(c),
        condition: Some(cond),
        rho: Some(rho),
        seed: Some(seed),
        steps: Some(steps),
        ..Overrides::default()
    };
    RunSpec {
        record_timing: false,
        ..o.resolve(s)
    }
}

/// The scenario's own run of `c` on `cond` (its ρ and seed), cut to `steps` steps, without
/// wall-clock timing.
pub fn steps_spec(s: &Scenario, c: ControllerKind, cond: RailCondition, steps: usize) -> RunSpec {
    RunSpec {
        steps,
        record_timing: false,
        ..RunSpec::new(s, c, cond)
    }
}
