"""``rehab.walk``: the same walk as ``rehab walk``, in-process.

Same inputs, same numbers: the summary equals the CLI's ``--json`` but for
the wall-clock tick times, the MCAP log is the same bytes, and the per-tick
arrays are the log's ``/telemetry`` records.
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import rehab

WALL_CLOCK = ("tick_max_ns", "tick_median_ns")


def cli_walk(rehab_bin, args, log=None):
    cmd = [str(rehab_bin), "walk", "--json", *args]
    if log is not None:
        cmd += ["--log", str(log)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def without_wall_clock(summary):
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


CASES = [
    (
        ["--plant", "lip", "--strategy", "tr", "--steps", "3",
         "--profile", "square:level=0.6,start=0.3,length=0.5"],
        dict(plant="lip", strategy="tr", steps=3, profile="square:level=0.6,start=0.3,length=0.5"),
    ),
    (
        ["--plant", "lip", "--strategy", "op", "--steps", "3", "--loss", "0.03",
         "--profile", "square:level=0.5,start=0.1,length=0.9"],
        dict(plant="lip", strategy="op", steps=3, loss=0.03,
             profile="square:level=0.5,start=0.1,length=0.9"),
    ),
    (
        ["--plant", "rapier", "--steps", "1", "--noise-seed", "3",
         "--set", "whole_body.toe_off_rad=0.03"],
        dict(plant="rapier", steps=1, noise_seed=3, settings={"whole_body": {"toe_off_rad": 0.03}}),
    ),
]


@pytest.mark.parametrize("args,kwargs", CASES, ids=["lip-tr", "lip-op-loss", "rapier-noise-set"])
def test_same_inputs_same_summary_and_log_bytes(rehab_bin, tmp_path, args, kwargs):
    cli_log, py_log = tmp_path / "cli.mcap", tmp_path / "py.mcap"
    cli = cli_walk(rehab_bin, args, cli_log)
    r = rehab.walk(**kwargs, log=py_log)
    assert without_wall_clock(r.summary) == without_wall_clock(cli)
    assert cli_log.read_bytes() == py_log.read_bytes()
    assert r.fell == cli["fell"] and r.steps_completed == cli["steps_completed"]


def test_a_fall_is_a_result_not_an_exception():
    r = rehab.walk(plant="lip", strategy="tr", steps=3, loss=0.03,
                   profile="square:level=0.5,start=0.1,length=0.9")
    assert r.fell
    assert r.fall_reason.startswith("touchdown_capture")
    assert r.steps_completed < 3
    assert "fell" in repr(r)


def test_the_tick_arrays_are_the_logged_records(tmp_path):
    log = tmp_path / "walk.mcap"
    r = rehab.walk(plant="lip", strategy="op", steps=2,
                   profile="square:level=0.7,start=0.2,length=0.3", log=log)
    tel = rehab.read_log(log)["/telemetry"]
    t = r.ticks
    n = r.summary["ticks"]
    assert len(tel["time_s"]) == n
    assert set(t) == set(rehab.TICK_COLUMNS)
    for name, a in t.items():
        assert len(a) == n, name
    # The log keeps what the arrays keep, to the bit.
    np.testing.assert_array_equal(t["time_s"], tel["time_s"])
    assert [rehab.PHASES[c] for c in t["phase"]] == list(tel["phase"])
    np.testing.assert_array_equal(t["cop"], tel["plant_cop"])
    np.testing.assert_array_equal(t["reference_cop"], tel["reference_cop"])
    np.testing.assert_array_equal(t["com"], tel["plant_com"])
    np.testing.assert_array_equal(t["dcm"], tel["dcm"])
    np.testing.assert_array_equal(t["planned_rate"], tel["planned_rate"])
    # Physics: a walk that stands keeps its measured CoP in the feet's box.
    inside = (t["cop"][:, 0] >= t["support_box"][:, 0] - 1e-9) & (
        t["cop"][:, 0] <= t["support_box"][:, 2] + 1e-9
    )
    assert inside.all()
    assert (r.phase_names == "single").sum() > 0


def test_settings_as_text_nested_or_dotted_are_the_same():
    kw = dict(plant="rapier", steps=1, ticks=False)
    a = rehab.walk(**kw, settings={"whole_body.toe_off_rad": 0.03})
    b = rehab.walk(**kw, settings="[whole_body]\ntoe_off_rad = 0.03\n")
    assert without_wall_clock(a.summary) == without_wall_clock(b.summary)
    assert a.settings == {"whole_body.toe_off_rad": "0.03"}
    assert a.ticks == {}


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(plant="mujoco"), "plant"),
        (dict(strategy="fast"), "strategy"),
        (dict(reading="clean"), "reading"),
        (dict(steps=0), "steps"),
        (dict(steps=1001), "steps"),
        (dict(noise_seed=-1), "noise_seed"),
        (dict(plant="rapier", settings={"whole_body.toe_of": 1}), "settings"),
        (dict(plant="rapier", settings={"whole_body.toe_off_rad": "high"}), "settings"),
        (dict(plant="rapier", settings="[whole_body\n"), "settings"),
        (dict(plant="rapier", settings=3), "settings"),
        (dict(plant="rapier", patient=("tall", 50)), "patient"),
        (dict(plant="rapier", patient=(3.0, 50)), "patient"),
        (dict(profile="square:level=0"), "profile"),
        (dict(plant="lip", noise_seed=1), "noise-seed"),
    ],
)
def test_bad_input_raises_value_error_naming_it(kwargs, name):
    with pytest.raises(ValueError, match=name):
        rehab.walk(**kwargs)


def test_a_push_moves_the_robot_and_a_large_one_is_a_fall_not_an_exception():
    kw = dict(plant="rapier", steps=1, ticks=True)
    calm = rehab.walk(**kw)
    pushed = rehab.walk(**kw, pushes=["60,90,1.0,0.2"])
    assert pushed.pushes == [{"force_n": 60.0, "direction_deg": 90.0, "at_s": 1.0, "duration_s": 0.2}]
    # Pushed to the left (+y), the CoM moves left of where it went unpushed.
    k = int(np.searchsorted(calm.ticks["time_s"], 1.4))
    assert pushed.ticks["com"][k, 1] - calm.ticks["com"][k, 1] > 1e-3
    floored = rehab.walk(**kw, pushes=[(1500.0, 0.0, 1.0, 0.3)])
    assert floored.fell and floored.fall_reason.startswith("body")
    with pytest.raises(ValueError, match="pushes"):
        rehab.walk(plant="rapier", pushes=["50,0"])
    with pytest.raises(ValueError, match="needs --plant rapier"):
        rehab.walk(plant="lip", pushes=["50,0,1"])
