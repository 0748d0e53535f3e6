"""scripts/patient_sweep.py on the reduced plant (short walks of the real
`rehab` binary): every walk of a set is run and tabled, the JSON lines hold
each summary, and a walk the binary refuses is reported with exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "patient_sweep.py"


def _sweep(rehab_bin: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args[:1], "--plant", "lip", "--rehab", str(rehab_bin), *args[1:]],
        capture_output=True,
        text=True,
    )


def test_a_set_of_schedules_is_walked_and_tabled(tmp_path: Path, rehab_bin: Path) -> None:
    out = tmp_path / "steps.jsonl"
    p = _sweep(rehab_bin, "steps", "--out", str(out), "--", "--steps", "2")
    assert p.returncode == 0, p.stderr
    rows = [line for line in p.stdout.splitlines() if line.startswith("| ") and not line.startswith("| patient")]
    assert len(rows) == 6, p.stdout
    assert "no fall 6 of 6" in p.stdout
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert [line["name"] for line in lines] == ["A", "G", "D", "C", "F", "E"]
    for line in lines:
        assert line["profile"].startswith("steps:rates=")
        assert line["summary"]["steps_completed"] == 2
    # Schedule A's second step is the slow one: 0.95 s / 0.6.
    a = lines[0]["summary"]["step_durations_s"]
    assert abs(a[1] - 0.95 / 0.6) < 0.02, a
    # Progress on stderr, one line per walk.
    assert p.stderr.count("[") >= 6


def test_the_weak_set_carries_its_gain_and_bound(tmp_path: Path, rehab_bin: Path) -> None:
    out = tmp_path / "weak.jsonl"
    p = _sweep(rehab_bin, "weak", "--gain", "150", "--limit", "30", "--out", str(out), "--", "--steps", "1")
    assert p.returncode == 0, p.stderr
    profiles = [json.loads(line)["profile"] for line in out.read_text().splitlines()]
    assert len(profiles) == 8
    assert all(pr.startswith("torque:rates=") and pr.endswith(",gain=150,limit=30") for pr in profiles)


def test_a_refused_walk_is_reported_and_fails_the_sweep(rehab_bin: Path) -> None:
    # The dynamic reading is refused on the reduced plant.
    p = _sweep(rehab_bin, "steps", "--", "--steps", "1", "--reading", "dynamic")
    assert p.returncode == 2
    assert "dynamic" in p.stdout


def test_no_binary_is_an_error(tmp_path: Path) -> None:
    p = subprocess.run(
        [sys.executable, str(SCRIPT), "steps", "--rehab", str(tmp_path / "none")],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and "no rehab binary" in p.stderr


def test_the_longest_drag_names_its_step() -> None:
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import patient_sweep
    finally:
        sys.path.pop(0)
    assert patient_sweep.longest_drag({"swing_drag_s": [0.0, 0.17, 0.03]}) == "0.170 s (step 2)"
    assert patient_sweep.longest_drag({"swing_drag_s": [0.0, 0.0]}) == "-"
    # A summary of an older binary, without the field.
    assert patient_sweep.longest_drag({}) == "-"
    row = patient_sweep.row("X", {"plant": "rapier", "fell": True, "steps_completed": 2,
                                  "steps_requested": 10, "step_durations_s": [0.9, 1.0],
                                  "swing_drag_s": [0.0, 0.2]})
    assert row == "| X | 2 | falls after 2 | 0.200 s (step 2) | - | - | 0.90, 1.00 |"
    # The support sole's longest roll on its edge, by its step.
    edged = {"support_edge_longest_s": [0.05, 0.0, 0.61]}
    assert patient_sweep.longest_edge(edged) == "0.610 s (step 3)"
    assert patient_sweep.longest_edge({}) == "-"
    # The farthest landing, by its distance from the footstep.
    landed = {"landing_errors_m": [[0.003, 0.0], [-0.006, 0.008], [0.009, 0.0]]}
    assert patient_sweep.farthest_landing(landed) == "1.00 cm (landing 2)"
    assert patient_sweep.farthest_landing({"landing_errors_m": []}) == "-"
    # A touch of one tick is not rounded away.
    assert patient_sweep.longest_drag({"swing_drag_s": [0.001]}) == "0.001 s (step 1)"


def test_seeds_walk_each_patient_with_noise_and_a_refusal_fails(rehab_bin: Path) -> None:
    # The reduced plant refuses sensor noise: every seeded walk is reported
    # and the sweep exits 2 (the flag reached `rehab walk`).
    p = _sweep(rehab_bin, "steps", "--seeds", "2", "--", "--steps", "1")
    assert p.returncode == 2, p.stdout + p.stderr
    assert "seeds 1-2" in p.stdout
    assert p.stdout.count("needs --plant rapier") == 12, p.stdout  # 6 patients x 2 seeds
    assert "0 of 2" in p.stdout
    assert p.stderr.count(" seed ") == 12


def test_a_seeded_row_counts_the_walks_that_stood() -> None:
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import patient_sweep
    finally:
        sys.path.pop(0)
    stood = {"plant": "rapier", "fell": False, "steps_completed": 10, "steps_requested": 10}
    fell = {"plant": "rapier", "fell": True, "steps_completed": 6, "steps_requested": 10}
    assert patient_sweep.seeded_row("A", [stood, fell, stood]) == "| A | 2 of 3 | stands; falls after 6; stands |"
