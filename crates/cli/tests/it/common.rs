//! What the test modules share: the repository's paths and fixtures, scratch folders, and the
//! real `heavyhaul` binary.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `heavyhaul` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_heavyhaul");

/// `rel` under the repository's root (never relative to the working directory).
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// `scenarios/paper.toml`.
pub fn paper() -> PathBuf {
    repo("scenarios/paper.toml")
}

/// The text of `scenarios/paper.toml`.
pub fn paper_text() -> String {
    std::fs::read_to_string(paper()).unwrap()
}

/// The library's track fixture `crates/heavyhaul/tests/fixtures/tracks/<name>`.
pub fn fixture(name: &str) -> PathBuf {
    repo("crates/heavyhaul/tests/fixtures/tracks").join(name)
}

/// A scratch folder, removed when dropped.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a scratch folder")
}

/// Runs `heavyhaul` with `args` to its end.
pub fn heavyhaul<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    Command::new(BIN).args(args).output().unwrap()
}

/// What the run wrote to stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
