"""rehab.figures on real logs of the `rehab` binary (short walks) and on a
small stability CSV: every figure is written, as a non-empty PNG.

The binary is the ``rehab_bin`` fixture (conftest.py).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from rehab import figures  # noqa: E402
from rehab.log import read_metadata  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _walk(exe: Path, out: Path, strategy: str, profile: str, steps: int) -> Path:
    subprocess.run(
        [str(exe), "walk", "--strategy", strategy, "--steps", str(steps), "--profile", profile, "--log", str(out)],
        check=True,
        capture_output=True,
    )
    return out


def _is_png(path: Path) -> bool:
    return path.is_file() and path.stat().st_size > 5000 and path.read_bytes()[:8] == PNG_MAGIC


@pytest.fixture(scope="module")
def logs(tmp_path_factory, rehab_bin: Path) -> Path:
    exe = rehab_bin
    d = tmp_path_factory.mktemp("logs")
    sixty = "square:level=0.6,start=0,length=10"
    _walk(exe, d / "tr_60.mcap", "tr", sixty, 3)
    _walk(exe, d / "op_60.mcap", "op", sixty, 3)
    _walk(exe, d / "op_patient.mcap", "op", "torque:rates=1.0,0.6,1.4", 3)
    return d


def test_walk_figures_from_a_directory(logs: Path, tmp_path: Path) -> None:
    assert read_metadata(logs / "tr_60.mcap")["parameters"]["strategy"] == "tr"
    written = figures.plot_log_figures(logs, tmp_path)
    names = sorted(p.name for p in written)
    assert names == ["fig3_5_cop_com_y.png", "fig7_rates.png", "fig8_com_xy.png", "fig9_planned_rate.png"]
    for p in written:
        assert _is_png(p), p


def test_a_schedule_per_step_is_compared_tr_against_op(tmp_path: Path, rehab_bin: Path) -> None:
    exe = rehab_bin
    steps = "steps:rates=1.0,0.6,1.0"
    _walk(exe, tmp_path / "tr.mcap", "tr", steps, 3)
    _walk(exe, tmp_path / "op.mcap", "op", steps, 3)
    _walk(exe, tmp_path / "patient.mcap", "op", "torque:rates=1.0,0.6,1.4", 3)
    walks = [figures.load_walk(p) for p in sorted(tmp_path.glob("*.mcap"))]
    pair = figures.tr_op_pair(walks)
    assert sorted(pair) == ["op", "tr"]
    assert all(w["params"]["profile"] == steps for w in pair.values())
    # The OP walk's second step is the slow one: 0.95 s / 0.6.
    op = pair["op"]["t"]
    single = op["phase"] == "single"
    step2 = single & (op["step"] == 2)
    assert abs(step2.sum() * 1e-3 - 0.95 / 0.6) < 0.02
    written = figures.plot_log_figures(tmp_path, tmp_path / "fig")
    assert all(_is_png(p) for p in written)


def test_walk_figures_from_one_log(logs: Path, tmp_path: Path) -> None:
    assert figures.main([str(logs / "op_patient.mcap"), "--out", str(tmp_path)]) == 0
    for name in ("fig7_rates.png", "fig9_planned_rate.png", "fig3_5_cop_com_y.png"):
        assert _is_png(tmp_path / name), name


def test_stability_map_and_critical_losses(tmp_path: Path) -> None:
    rows = ["strategy,level,length_s,outcome,critical_cop_loss_unaware_m,critical_cop_loss_aware_m"]
    outcomes = ["stable", "helped", "fell", "infeasible"]
    for s in ("tr", "op"):
        for i, level in enumerate((0.5, 1.0)):
            for j, length in enumerate((0.3, 1.0)):
                o = outcomes[2 * i + j]
                k = ",," if o == "infeasible" else f",{0.01 * (i + j):.4f},{0.02:.4f}"
                rows.append(f"{s},{level},{length},{o}{k}")
    (tmp_path / "stability.csv").write_text("\n".join(rows) + "\n")
    assert figures.main(["stability", str(tmp_path)]) == 0
    assert _is_png(tmp_path / "stability.png")
    assert _is_png(tmp_path / "critical_cop_loss.png")


def test_a_full_body_map_is_titled_for_its_plant(tmp_path: Path) -> None:
    rows = ["strategy,level,length_s,outcome", "op,1,0.1,stable", "op,0.5,0.1,fell"]
    (tmp_path / "stability.csv").write_text("\n".join(rows) + "\n")
    assert figures.main(["stability", str(tmp_path), "--plant", "rapier"]) == 0
    assert _is_png(tmp_path / "stability.png")
    with pytest.raises(ValueError, match="plant must be one of"):
        figures.plot_stability(tmp_path, plant="mujoco")


def test_not_a_walk_log_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        figures.plot_log_figures(tmp_path, tmp_path)


def test_figure_functions_are_exported_lazily() -> None:
    import rehab

    assert rehab.plot_log_figures is figures.plot_log_figures
    assert rehab.plot_stability is figures.plot_stability
    assert callable(rehab.plot_gait)
    with pytest.raises(AttributeError):
        rehab.no_such_figure  # noqa: B018


def test_the_executive_log_of_a_full_body_run_reads_as_arrays(tmp_path: Path, rehab_bin: Path) -> None:
    """`rehab exec --plant rapier` (executive + rapier plant in one process)
    logs /joint_state and /joint_command; they read back as (n, 12) arrays,
    one command per state, the robot standing on its feet through the task,
    then handed over to the plant's hoist."""
    import rehab

    exe = rehab_bin
    log = tmp_path / "exec.mcap"
    subprocess.run(
        [str(exe), "exec", "--plant", "rapier", "--duration-s", "0.5", "--log", str(log),
         "--urdf", str(ROOT / "assets" / "atalante.urdf")],
        check=True,
        capture_output=True,
    )
    channels = rehab.read_log(log)
    state, command = channels["/joint_state"], channels["/joint_command"]
    assert state["position_rad"].shape[1] == 12
    n = len(state["sequence"])
    assert n > 400
    np.testing.assert_array_equal(state["sequence"], command["state_sequence"])
    # Standing through the 0.5 s task: both feet carry the weight (about
    # 150 kg), the pelvis level.
    t = state["time_ns"] * 1e-9
    task = (t > 0.4) & (t <= 0.5)
    assert task.sum() >= 90
    total = state["foot_force_n"].sum(axis=1)[task]
    assert np.all(np.abs(total / (150.0 * 9.81) - 1.0) < 0.1)
    assert np.all(np.abs(state["imu_quaternion_wxyz"][:, 0]) > 0.99)
    # Then the hand-over: the run ends on the first state that reports the
    # hoist carrying the robot (status SUPPORTED, 256), answered with Hold
    # (mode 2); none before it.
    supported = (state["status"] & 256) != 0
    assert supported[-1] and not supported[:-1].any()
    assert command["mode"][-1] == 2 and np.all(command["mode"][:-1] == 0)


def test_a_full_body_log_draws_the_feet_loads(tmp_path: Path, rehab_bin: Path) -> None:
    """A rapier walk logs each sole's normal force (`plant_foot_force`); the
    figures then include the weight transfer. The reduced plant logs none
    (null), and draws no such figure (the directory test above)."""
    log = tmp_path / "rapier.mcap"
    subprocess.run(
        [str(rehab_bin), "walk", "--plant", "rapier", "--steps", "1", "--log", str(log)],
        check=True,
        capture_output=True,
    )
    w = figures.load_walk(log)
    force = w["t"]["plant_foot_force"]
    assert force.shape[1] == 2 and np.isfinite(force).all()
    # Standing at the start, the soles carry the robot's weight (about
    # 150 kg); in the single support the swinging sole leaves the ground.
    assert 1200 < force[:500].sum(axis=1).mean() < 1800
    single = w["t"]["phase"] == "single"
    assert (force[single].min(axis=1) == 0).mean() > 0.8
    # The nominal step swings clear of the ground mid-swing.
    assert not figures.swing_drag_mask(w["t"]).any()
    written = figures.plot_log_figures(log, tmp_path / "fig")
    assert "feet_loads.png" in [p.name for p in written]
    assert all(_is_png(p) for p in written)


def test_the_drag_mask_is_the_reports_window() -> None:
    n = 6
    t = {
        "plant_foot_force": np.array([[0.0, 900.0]] * 3 + [[50.0, 900.0]] * 3),
        "swing": np.array(["left"] * n),
        "phase": np.array(["single"] * 5 + ["double"]),
        "sigma": np.array([0.1, 0.5, 0.9, 0.2, 0.5, 0.5]),
        "path_length": np.ones(n),
    }
    # Loaded mid-swing only at the fifth tick: the fourth is the lift-off
    # (20 % of the path), the sixth a double support.
    assert figures.swing_drag_mask(t).tolist() == [False, False, False, False, True, False]
