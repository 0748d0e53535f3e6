#!/usr/bin/env bash
# The main job: the demo of what the project does today, from a fresh checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
cargo run --release --locked --quiet -- plan --level 0.6
