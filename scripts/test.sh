#!/usr/bin/env bash
# Every test of the project, Rust and Python, from a fresh checkout.
# Installs what it needs: a virtual environment in .venv with the packages of
# python/requirements-test.txt (maturin, numpy, pytest, mcap, matplotlib,
# pyarrow, ray, tqdm), and the rehab wheel built from this tree.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: cargo fmt --check"
cargo fmt --all -- --check

echo "== Rust: cargo test --workspace"
# The multi-process tests (tests/ipc_faults.rs) hold real deadlines (5-50
# ms). Run straight after a fresh build they failed twice (a plant 18 ms
# late, an executive 20 ms silent), later about once in ten runs. So: build,
# let the kernel write the build to disk, run every other test, then those.
cargo test --workspace --locked --no-run
sync
cargo test --workspace --locked -- --skip multi_process::

echo "== Rust: the multi-process tests (iceoryx2, real deadlines)"
cargo test --workspace --locked -- multi_process::

echo "== Python: wheel and pytest"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
# The wheel in the test profile's build (the one `cargo test` just made):
# one build profile for the whole run. `pip install .` alone builds release.
MATURIN_PEP517_ARGS="--profile dev" \
  .venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps .
.venv/bin/python -m pytest -q python/tests
