#!/usr/bin/env bash
# Install the package with its test tools (editable build of the Rust extension),
# then run every test: the Rust core's, then the Python suite. Used by .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check -e ".[test]"
cargo test --locked --release -p reentry_core
python3 -m pytest -q
