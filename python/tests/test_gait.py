"""The nominal gait loader and its figure (``rehab.gait``, ``rehab.plots``).

Works without the compiled ``rehab._rehab``: if ``rehab/__init__.py`` cannot
import it, the submodules are loaded from a bare package stub.
"""

import importlib
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

PY = Path(__file__).resolve().parents[1]
ROOT = PY.parent
COMMITTED = ROOT / "assets" / "gait" / "nominal.csv"

try:
    import rehab  # noqa: F401

    FULL_PACKAGE = True
except ImportError:
    sys.modules.pop("rehab", None)
    stub = types.ModuleType("rehab")
    stub.__path__ = [str(PY / "rehab")]
    sys.modules["rehab"] = stub
    FULL_PACKAGE = False
gait = importlib.import_module("rehab.gait")
plots = importlib.import_module("rehab.plots")


def synthetic_csv(path: Path, n: int = 50) -> Path:
    """A small file in the format of ``rehab gait`` (hand-made numbers)."""
    cols = gait._columns()
    lines = ["# synthetic gait", "# rate_hz = 100.000000000", "# step_length_m = 0.160000000",
             "# foot_min_x_m = -0.073000000", "# foot_min_y_m = -0.035800000",
             "# foot_max_x_m = 0.227500000", "# foot_max_y_m = 0.035800000", ",".join(cols)]
    for k in range(n):
        t = k / 100.0
        row = [t, 0 if k < n // 4 else 1] + [0.01 * j * np.sin(t) for j in range(12)]
        row += [t * 0.2, 0.0, 1.0, t * 0.2 - 0.03, 0.02 * np.sin(3 * t), 0.9, 0.1, 0.0]
        row += [0.08, 0.075, 0.0, -0.08 + 0.3 * t, -0.075, 0.01]
        lines.append(",".join(f"{v:.9f}" if isinstance(v, float) else str(v) for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_load_shapes_and_figures(tmp_path):
    g = gait.load_gait(synthetic_csv(tmp_path / "g.csv"))
    assert g["t"].shape == (50,)
    assert g["q"].shape == (50, 12)
    assert g["com"].shape == (50, 3) and g["cop"].shape == (50, 2)
    assert g["left_foot"].shape == (50, 3) and g["right_foot"].shape == (50, 3)
    assert set(np.unique(g["phase"])) == {0, 1}
    assert float(g["step_length_m"]) == pytest.approx(0.16)
    assert g["joint_names"][3] == "left_knee"
    assert g["q"][10, 5] == pytest.approx(0.05 * np.sin(0.1), abs=1e-9)


def test_bad_header_is_refused(tmp_path):
    p = synthetic_csv(tmp_path / "g.csv")
    p.write_text(p.read_text().replace(",q11,", ",q12,"))
    with pytest.raises(ValueError):
        gait.load_gait(p)


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "fig" / "gait.png"
    assert plots.main(["gait", "--gait", str(synthetic_csv(tmp_path / "g.csv")), "--out", str(out)]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


@pytest.mark.skipif(not FULL_PACKAGE, reason="python -m needs the installed package")
def test_plot_command_line(tmp_path):
    out = tmp_path / "gait.png"
    subprocess.run([sys.executable, "-m", "rehab.plots", "gait", "--gait",
                    str(synthetic_csv(tmp_path / "g.csv")), "--out", str(out)], check=True)
    assert out.stat().st_size > 10_000


@pytest.mark.skipif(not COMMITTED.exists(), reason="no committed nominal gait yet")
def test_committed_gait_is_mirror_consistent_and_within_limits():
    g = gait.load_gait(COMMITTED)
    q = g["q"]
    # Touchdown = first sample mirrored (legs swapped, frontal/transverse signs flipped).
    flip = np.array([-1, -1, 1, 1, 1, -1])
    mirrored = np.concatenate([q[0, 6:] * flip, q[0, :6] * flip])
    assert np.max(np.abs(q[-1] - mirrored)) < 1e-6
    step = float(g["step_length_m"])
    assert g["com"][-1, 0] == pytest.approx(g["com"][0, 0] + step, abs=1e-6)
    assert g["com"][-1, 1] == pytest.approx(-g["com"][0, 1], abs=1e-6)
    # Knee never straight nor hyper-extended (lower limit 0).
    assert q[:, 3].min() > 0 and q[:, 9].min() > 0
    # The swing foot moves all along the single support.
    single = g["phase"] == 1
    speed = np.linalg.norm(np.diff(q[single, 6:], axis=0), axis=1)
    assert speed.min() > 0
