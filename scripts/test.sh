#!/usr/bin/env bash
# Every test of the project: the Rust workspace, then the Python package, built by maturin into
# a virtual environment (.venv, made on first use) and tested with pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --locked --workspace
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r crates/python/requirements-dev.txt
export VIRTUAL_ENV="$PWD/.venv"
.venv/bin/maturin develop --release --locked --quiet -m crates/python/Cargo.toml
.venv/bin/python -m pytest crates/python/tests -q
