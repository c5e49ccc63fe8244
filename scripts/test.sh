#!/usr/bin/env bash
# Every test of the project: the Rust workspace (its input property tests under a memory limit),
# then the Python package, built by maturin into
# a virtual environment (.venv, made on first use) and tested with pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --locked --workspace -- --skip _fuzz::
# The input property tests (every file kind, mutated at random) apart: under a 4 GiB
# address-space limit, where an allocation in proportion to a number in a file aborts the test
# binary, and with 4x their cases (about 15 s on 2 cores). `--workspace` as above, so that
# the features are the same and nothing is rebuilt.
(
    ulimit -v 4194304
    HEAVYHAUL_FUZZ_SCALE=4 cargo test --release --locked --workspace --test it -- _fuzz::
)
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r crates/python/requirements-dev.txt
export VIRTUAL_ENV="$PWD/.venv"
.venv/bin/maturin develop --release --locked --quiet -m crates/python/Cargo.toml
.venv/bin/python -m pytest crates/python/tests -q
