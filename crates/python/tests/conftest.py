"""Shared fixtures: the repository's scenarios and the command-line binary to cross-check against."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def paper_toml() -> pathlib.Path:
    return ROOT / "scenarios" / "paper.toml"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `heavyhaul` binary of the same checkout (built by `cargo build --release`)."""
    path = pathlib.Path(os.environ.get("HEAVYHAUL_BIN", ROOT / "target" / "release" / "heavyhaul"))
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "--locked", "-p", "heavyhaul-cli"], cwd=ROOT, check=True
        )
    return path
