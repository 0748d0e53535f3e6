"""The campaign engine: rows from a spec, the same table locally and on Ray,
resume after ``kill -9``, failures recorded, the report's intervals."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from rehab import campaign
from rehab.campaign.spec import parse_profile, profile_text

SMALL = """
[campaign]
name = "small"
[walk]
plant = "lip"
steps = 2
profile = "square:start=0.2"
[factors]
strategy = ["op", "tr"]
"profile.level" = [0.5, 0.8]
"profile.length" = [0.3, 0.9]
loss = [0.0, 0.03]
"""

# Columns that depend on the machine, not on the walk.
TIMING = ("wall_s", "summary")


def comparable(table):
    rows = table.to_pylist()
    out = []
    for r in rows:
        s = __import__("json").loads(r["summary"]) if r["summary"] else None
        if s:
            for k in ("tick_max_ns", "tick_median_ns"):
                s.pop(k)
        out.append({**{k: v for k, v in r.items() if k not in TIMING}, "summary": s})
    return sorted(out, key=lambda r: r["id"])


def test_a_spec_expands_to_its_product_and_its_rows_times_the_factors_with_stable_ids():
    c = campaign.parse(SMALL)
    assert len(c.rows) == 2 * 2 * 2 * 2
    assert c.rows[0].walk["profile"] == "square:start=0.2,level=0.5,length=0.3"
    assert c.cell_factors == ["strategy", "profile.level", "profile.length", "loss"]
    assert [r.id for r in campaign.parse(SMALL).rows] == [r.id for r in c.rows]
    assert len({r.id for r in c.rows}) == len(c.rows)
    listed = campaign.parse(
        '[walk]\nplant = "rapier"\n[factors]\nnoise_seed = [1, 2]\n'
        '[[rows]]\nlabel = "C350"\nprofile = "torque:rates=0.65,1.0,gain=350"\n'
        '[[rows]]\nprofile = "nominal"\nstrategy = "tr"\n'
    )
    assert [(r.factors.get("label"), r.walk["noise_seed"]) for r in listed.rows] == [
        ("C350", 1), ("C350", 2), (None, 1), (None, 2)]
    assert listed.cell_factors == ["label", "profile", "strategy"]
    assert "label" not in listed.rows[0].walk
    only_rows = campaign.parse('[[rows]]\nplant = "lip"\n[[rows]]\nplant = "rapier"\n')
    assert [r.walk["plant"] for r in only_rows.rows] == ["lip", "rapier"]
    seeds = campaign.parse(SMALL.replace("loss = [0.0, 0.03]", "noise_seed = {first = 3, count = 4}"))
    assert sorted({r.walk["noise_seed"] for r in seeds.rows}) == [3, 4, 5, 6]
    assert "noise_seed" not in seeds.cell_factors
    assert parse_profile("torque:rates=0.6,1.3,0.9,gain=350") == (
        "torque", {"rates": [0.6, 1.3, 0.9], "gain": 350})
    assert profile_text(*parse_profile("torque:rates=0.6,1.3,gain=350")) == "torque:rates=0.6,1.3,gain=350"
    settings = campaign.parse('[walk]\nplant = "rapier"\n[factors]\n"settings.whole_body.toe_off_rad" = [0.03]\n')
    assert settings.rows[0].walk["settings"] == {"whole_body.toe_off_rad": 0.03}


@pytest.mark.parametrize(
    "text,message",
    [
        ("[factors]\nspeed = [1]\n", "not an argument of rehab.walk"),
        ("[walk]\nplant = 'lip'\n", "nothing to run"),
        ("[factors]\nstrategy = []\n", "empty list"),
        ("[factors]\nnoise_seed = {first = 1}\n", "first = N, count = M"),
        ("[factors]\nstrategy = ['op', 'op']\n", "the same walk"),
        ("[factors\n", "campaign"),
        ("[walk]\nspeed = 1\n[factors]\nstrategy = ['op']\n", "[walk]"),
        ("[campaign]\ntimeout_s = -1\n[factors]\nstrategy = ['op']\n", "timeout_s"),
        ("[extra]\n", "unknown tables"),
    ],
)
def test_bad_specs_are_refused_with_the_place(text, message):
    with pytest.raises(campaign.SpecError, match=message.replace("[", r"\[")):
        campaign.parse(text)


def test_wilson_intervals():
    lo, hi = campaign.wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = campaign.wilson(10, 10)
    assert lo == pytest.approx(0.7225, abs=1e-4) and hi == pytest.approx(1.0)
    lo, hi = campaign.wilson(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    assert campaign.wilson(0, 0) == (0.0, 1.0)


def test_the_same_spec_gives_the_same_table_locally_and_on_ray(tmp_path):
    local = campaign.run(SMALL, tmp_path / "local", workers=2, progress=False)
    assert local.ran["done"] == 16 and local.table.num_rows == 16
    ray = pytest.importorskip("ray")
    try:
        on_ray = campaign.run(SMALL, tmp_path / "ray", ray=True, workers=2, progress=False)
    finally:
        ray.shutdown()
    assert on_ray.ran["done"] == 16
    assert comparable(on_ray.table) == comparable(local.table)
    # Some walks fell and some stood: the table tells them apart.
    fell = local.table.column("fell").to_pylist()
    assert 0 < sum(fell) < len(fell)


def test_a_rerun_skips_what_is_done(tmp_path):
    first = campaign.run(SMALL, tmp_path, workers=2, progress=False)
    again = campaign.run(SMALL, tmp_path, workers=2, progress=False)
    assert first.ran["done"] == 16
    assert again.skipped == 16 and sum(again.ran.values()) == 0
    assert comparable(again.table) == comparable(first.table)
    with pytest.raises(campaign.StoreError, match="another campaign"):
        campaign.run(SMALL.replace("steps = 2", "steps = 3"), tmp_path, progress=False)


def test_resume_after_kill_9_loses_nothing_and_repeats_nothing(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SMALL.replace("steps = 2", "steps = 4"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "rehab.campaign", "run", str(spec), "--out", str(out),
           "--workers", "1", "--quiet", "--no-report"]
    p = subprocess.Popen(cmd, start_new_session=True, stderr=subprocess.DEVNULL)
    rows = out / "rows"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(rows.glob("*.parquet"))) < 3:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    before = {f.name: f.read_bytes() for f in rows.glob("*.parquet")}
    assert 3 <= len(before) < 16, "killed mid-campaign"
    assert not list(rows.glob(".*")) or all(f.suffix == ".tmp" for f in rows.glob(".*"))
    resumed = campaign.run(spec, out, workers=2, progress=False)
    assert resumed.skipped == len(before)
    assert resumed.ran["done"] == 16 - len(before)
    assert resumed.table.num_rows == 16
    ids = resumed.table.column("id").to_pylist()
    assert len(set(ids)) == 16
    for name, data in before.items():
        assert (rows / name).read_bytes() == data, "a finished walk was rewritten"


def test_a_walk_that_raises_or_hangs_is_recorded_and_the_others_run(tmp_path):
    spec = """
[campaign]
timeout_s = 1.0
[walk]
steps = 1
[[rows]]
plant = "lip"
[[rows]]
plant = "lip"
profile = "square:level=0"
[[rows]]
plant = "rapier"
steps = 10
"""
    s = campaign.run(spec, tmp_path, workers=2, progress=False)
    status = dict(zip(s.table.column("profile").to_pylist(), s.table.column("status").to_pylist()))
    errors = s.table.column("error").to_pylist()
    assert s.ran == {"done": 1, "error": 1, "timeout": 1, "crashed": 0}
    assert status["square:level=0"] == "error"
    assert any("level must be > 0" in e for e in errors)
    assert any("still running after 1 s" in e for e in errors)
    # Retried, the failures fail again and the walk that ran is kept.
    again = campaign.run(spec, tmp_path, workers=2, progress=False, retry=True)
    assert again.skipped == 1 and again.ran["error"] == 1 and again.ran["timeout"] == 1


def test_the_report_counts_per_cell_and_draws_the_heat_map(tmp_path):
    text = SMALL.replace("loss = [0.0, 0.03]", "loss = [0.0, 0.03]\n")
    campaign.run(text, tmp_path, workers=2, progress=False)
    cells = campaign.report(tmp_path)
    assert len(cells) == 16
    for c in cells:
        assert c.walks == 1 and c.stood in (0, 1)
        assert c.low <= c.probability <= c.high
    assert (tmp_path / "report" / "cells.csv").read_text().count("\n") == 17
    pngs = sorted((tmp_path / "report").glob("fig6_stand_probability*.png"))
    assert len(pngs) == 2, "one heat map per loss"
    assert all(p.stat().st_size > 10_000 for p in pngs)
    t = pq.read_table(tmp_path / "table.parquet")
    assert t.num_rows == 16 and not math.isnan(t.column("step_duration_max_s")[0].as_py())


def test_rehab_stability_with_seeds_is_a_campaign(rehab_bin, tmp_path):
    env = {**os.environ, "REHAB_PYTHON": sys.executable}
    args = [str(rehab_bin), "stability", "--plant", "rapier", "--strategy", "both",
            "--levels", "0.6:0.6:0.1", "--lengths", "0.3:0.3:0.1", "--steps", "1",
            "--seeds", "2", "--out", str(tmp_path)]
    p = subprocess.run(args, capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    t = campaign.load_table(tmp_path / "campaign")
    assert t.num_rows == 4
    assert sorted(zip(t.column("strategy").to_pylist(), t.column("noise_seed").to_pylist())) == [
        ("op", 1), ("op", 2), ("tr", 1), ("tr", 2)]
    assert all('"profile": "square:start=0.0,level=0.6,length=0.3"' in w for w in t.column("walk").to_pylist())
    cells = (tmp_path / "campaign" / "report" / "cells.csv").read_text().splitlines()
    assert len(cells) == 3, cells
    lip = subprocess.run(args[:3] + ["lip"] + args[4:], capture_output=True, text=True, env=env)
    assert lip.returncode == 2 and "needs --plant rapier" in lip.stderr


def test_labelled_rows_on_the_map_share_one_heat_map_per_other_factor(tmp_path):
    from rehab.campaign.report import Cell, heat_maps

    def cell(label, level, length, margin):
        key = {"label": label, "profile.level": level, "profile.length": length,
               "settings.planner.replan_lateral_margin_m": margin, "strategy": "op"}
        return Cell(key=key, walks=4, stood=2, failed=0, low=0.15, high=0.85,
                    landing_median_m=0.0, landing_max_m=0.0, cop_excess_median_m=0.0,
                    cop_excess_max_m=0.0, duration_min_s=1.0, duration_max_s=1.0)

    factors = ["label", "profile.level", "profile.length",
               "settings.planner.replan_lateral_margin_m", "strategy"]
    cs = [cell(f"cell {k}", level, length, m)
          for m in (0.0, 0.02)
          for k, (level, length) in enumerate([(0.8, 0.3), (0.6, 0.5), (0.9, 0.5)])]
    written = heat_maps(cs, factors, tmp_path, "labelled")
    # One figure per margin, each with the three labelled cells.
    assert len(written) == 2
    assert all(p.is_file() and p.stat().st_size > 0 for p in written)
