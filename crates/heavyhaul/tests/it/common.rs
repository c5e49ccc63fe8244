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
/// that two runs give byte-identical rows) and with its followers deciding one after the other
/// (see [`one_core`]).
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
    one_core(RunSpec {
        record_timing: false,
        ..o.resolve(s)
    })
}

/// The scenario's own run of `c` on `cond` (its ρ and seed), cut to `steps` steps, without
/// wall-clock timing and with its followers deciding one after the other (see [`one_core`]).
pub fn steps_spec(s: &Scenario, c: ControllerKind, cond: RailCondition, steps: usize) -> RunSpec {
    one_core(RunSpec {
        steps,
        record_timing: false,
        ..RunSpec::new(s, c, cond)
    })
}

/// `spec` with the followers of a step deciding one after the other on the run's thread.
///
/// A run's rows, events and counters do not depend on this: the test
/// `closed_loop::parallel_followers_give_the_same_run_as_one_core` checks the helper threads and
/// rayon against one thread, and the tests about those paths ask for them explicitly. In the
/// other tests the parallel followers only cost: the harness already runs two tests at a time on
/// the two cores and the long tests run their cases in parallel, so a run's lockstep helper
/// waits, yielding, for a core that is busy. Three heavy-haul-line runs of 4400 steps, one
/// after the other on a 2-core machine, took 29.2 CPU-s with the helpers and 17.8 CPU-s
/// without.
pub fn one_core(spec: RunSpec) -> RunSpec {
    RunSpec {
        parallel_followers: false,
        ..spec
    }
}

/// Cases of an input property test: `n` times `HEAVYHAUL_FUZZ_SCALE` (default 1; the test
/// command's fuzz step, under an address-space limit, runs more).
pub fn fuzz_cases(n: u32) -> u32 {
    let scale = std::env::var("HEAVYHAUL_FUZZ_SCALE")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or(1)
        .clamp(1, 1000);
    n.saturating_mul(scale)
}
