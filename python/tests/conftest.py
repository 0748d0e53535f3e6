"""Shared fixtures of the Python tests.

``rehab_bin``: the `rehab` binary, ``$REHAB_BIN``, else ``$CARGO_TARGET_DIR``
or ``./target`` ``/{debug,release}/rehab`` (the newer; ``cargo test`` builds
the debug one), else built with ``cargo build --bin rehab``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def rehab_bin() -> Path:
    if os.environ.get("REHAB_BIN"):
        return Path(os.environ["REHAB_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    built = [target / p / "rehab" for p in ("release", "debug") if (target / p / "rehab").is_file()]
    if built:
        return max(built, key=lambda p: p.stat().st_mtime)
    if shutil.which("cargo") is None:
        pytest.skip("no rehab binary and no cargo")
    subprocess.run(["cargo", "build", "-q", "--bin", "rehab"], cwd=ROOT, check=True)
    return target / "debug" / "rehab"
