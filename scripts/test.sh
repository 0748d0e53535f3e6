#!/usr/bin/env bash
# Every test of the project, Rust and Python, from a fresh checkout.
# Installs what it needs: a virtual environment in .venv with maturin, numpy,
# pytest, mcap and matplotlib, and the rehab wheel built from this tree.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: cargo fmt --check"
cargo fmt --all -- --check

echo "== Rust: cargo test --workspace"
# Build first, then let the kernel write the build's gigabytes to disk: the
# multi-process tests hold real deadlines (2-5 ms), and a writeback storm
# right after a fresh build stalled them once (a 20 ms silence).
cargo test --workspace --locked --no-run
sync
cargo test --workspace --locked

echo "== Python: wheel and pytest"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
.venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps .
.venv/bin/python -m pytest -q python/tests
