#!/usr/bin/env bash
# The project's whole test suite, as README's test command.
#
#   tests/run_all.sh     format check, clippy, every Rust test (release), then the
#                        pymavlink and MAVProxy acceptance tests against the release binaries
#
# Release mode because the end-to-end tests run closed-loop simulations (the paper
# reproduction runs 21 of them); the debug build is ~20x slower. The Python tests need
# the packages of tests/acceptance/requirements.txt, pinned; this script installs them.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Python packages of the acceptance tests (pinned)"
python3 -m pip install --quiet --disable-pip-version-check -r tests/acceptance/requirements.txt

echo "== layout: files under 500 lines, no import circle, no plotters in the daemon"
python3 tests/layout_check.py

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy (release, all targets, warnings are errors)"
cargo clippy --workspace --all-targets --release --locked -- -D warnings

echo "== cargo test (release)"
cargo test --workspace --release --locked

echo "== pymavlink and MAVProxy acceptance tests"
cargo build --workspace --release --locked --bins
python3 -m pytest -q tests/acceptance

echo "== all tests passed"
