"""Figures of the seed's section IV from the logs of ``rehab walk --log``
and the map of ``rehab stability``, written as PNG (matplotlib, Agg).

``python -m rehab.figures LOG_OR_DIR --out DIR`` reads one log, or every
``*.mcap`` of a directory, and writes what the logs allow:

- ``fig3_5_cop_com_y.png`` (seed Figs. 3 and 5): reference CoP ``u_y``,
  reference CoM ``c_y`` and measured CoM ``c_y`` over one single support,
  with the support-foot limits, TR left and OP right (logs with the same
  injected profile for both strategies, a square wave or a rate per step;
  a square wave at level 0.6 preferred); a second
  row shows X, where the reduced plant's TR reference leaves the sole;
- ``fig7_rates.png`` (Fig. 7): planned and target rate over one single
  support with the feasible rate bounds (an OP log, torque profile
  preferred, step 6 when there is one);
- ``fig8_com_xy.png`` (Fig. 8): measured and reference CoM along X and Y,
  TR and OP, around one step, double supports shaded;
- ``fig9_planned_rate.png`` (Fig. 9): planned (and target) rate over the
  whole walk of an OP log, double supports shaded;
- ``feet_loads.png`` (full-body logs only, ours): each sole's normal force
  and the lateral desired, measured CoP with the DCM and its reference
  over the whole walk, the swing sole's drag mid-swing in red: the weight
  transfer that decides a full-body walk (``docs/controller.md``, "Where
  the falls come from").

``python -m rehab.figures stability DIR [--out FILE]`` draws
``DIR/stability.csv`` as ``DIR/stability.png`` in the layout of the seed's
Fig. 6 (TR left, OP right; green stable, orange helped, red fell, white
infeasible) and, when the CSV has the critical-loss columns,
``DIR/critical_cop_loss.png``.

Rates are normalised velocities (1 = nominal); positions in m (plotted in
cm); times in s.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .log import read_log, read_metadata

__all__ = ["load_walk", "plot_log_figures", "plot_stability", "main"]

Walk = Dict[str, object]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def load_walk(path: Path) -> Walk:
    """The ``/telemetry`` columns and the ``parameters`` of a walk log."""
    log = read_log(path)
    if "/telemetry" not in log:
        raise ValueError(f"{path}: no /telemetry channel (not a rehab walk log)")
    meta = read_metadata(path).get("parameters", {})
    return {"path": Path(path), "t": log["/telemetry"], "params": meta}


def _single_supports(t: Dict[str, np.ndarray]) -> List[Tuple[int, int, int]]:
    """(step, first, last+1) index ranges of each single support."""
    single = t["phase"] == "single"
    out = []
    i, n = 0, len(single)
    while i < n:
        if single[i]:
            j = i
            while j < n and single[j]:
                j += 1
            out.append((int(t["step"][i]), i, j))
            i = j
        else:
            i += 1
    return out


def _pick_step(w: Walk, wanted: int) -> Optional[Tuple[int, int, int]]:
    steps = _single_supports(w["t"])
    if not steps:
        return None
    for s in steps:
        if s[0] == wanted:
            return s
    return steps[len(steps) // 2]


def _shade_double(ax, t: Dict[str, np.ndarray], t0: float = 0.0, color: str = "0.85", label: str = "double support") -> None:
    time = t["time_s"] - t0
    double = t["phase"] != "single"
    ax.fill_between(time, 0, 1, where=double, transform=ax.get_xaxis_transform(),
                    color=color, alpha=0.6, lw=0, label=label)


def _title(w: Walk) -> str:
    p = w["params"]
    return f"{p.get('strategy', '?').upper()}, {p.get('profile', '?')}"


def fig_cop_com_y(walks: Dict[str, Walk], out: Path, step: int = 3) -> Path:
    """Seed Figs. 3 and 5: Y (top row, as in the seed) and X (bottom row) of
    the reference CoP, reference CoM and measured CoM over one single
    support, with the support foot's limits; TR left, OP right."""
    plt = _plt()
    keys = [k for k in ("tr", "op") if k in walks]
    fig, axes = plt.subplots(2, len(keys), figsize=(6.5 * len(keys), 8.5), squeeze=False)
    for col, k in enumerate(keys):
        w = walks[k]
        t = w["t"]
        s = _pick_step(w, step)
        if s is None:
            continue
        _, a, b = s
        time = t["time_s"][a:b] - t["time_s"][a]
        box = t["plant_support_box"][a]
        excess = float(np.max(t["reference_cop_excess_m"][a:b]))
        for row, (i, axis) in enumerate(((1, "Y"), (0, "X"))):
            ax = axes[row][col]
            ax.plot(time, 100 * t["reference_cop"][a:b, i], color="tab:green", label=f"reference CoP $u_{axis.lower()}$")
            ax.plot(time, 100 * t["reference_state"][a:b, i], color="tab:blue", label=f"reference CoM ${axis.lower()}^*$")
            ax.plot(time, 100 * t["plant_com"][a:b, i], color="tab:red", ls="--", label=f"measured CoM ${axis.lower()}$")
            for lim in (box[i], box[i + 2]):
                ax.axhline(100 * lim, color="k", lw=1.2)
            ax.plot([], [], color="k", lw=1.2, label="support foot limits")
            fig_name = "Fig. 3" if k == "tr" else "Fig. 5"
            head = f"{fig_name}: {_title(w)}, step {s[0]}\nmax reference CoP excess {100 * excess:.2f} cm" if row == 0 else f"the same along X"
            ax.set_title(head)
            ax.set_xlabel("time since the start of the single support (s)")
            ax.set_ylabel(f"{axis}, world (cm)")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = out / "fig3_5_cop_com_y.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def fig_rates_one_step(w: Walk, out: Path, step: int = 6) -> Path:
    """Seed Fig. 7: planned and target rate over one step, feasible bounds."""
    plt = _plt()
    t = w["t"]
    s = _pick_step(w, step)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    if s is not None:
        _, a, b = s
        time = t["time_s"][a:b] - t["time_s"][a]
        bounds = t["rate_bounds"][a:b]
        ok = bounds[:, 1] > 0
        ax.plot(time[ok], bounds[ok, 0], "k-", lw=1.2, label="feasible rate bounds")
        ax.plot(time[ok], np.minimum(bounds[ok, 1], 3.0), "k-", lw=1.2)
        ax.plot(time, t["target_rate"][a:b], color="tab:blue", lw=2.5, label="target rate $\\dot\\sigma^t$ (normalised)")
        ax.plot(time, t["planned_rate"][a:b], color="tab:green", lw=1.5, label="planned rate $\\dot\\sigma^{opt}$ (normalised)")
        ax.set_title(f"Fig. 7: {_title(w)}, step {s[0]}")
    ax.set_xlabel("time since the start of the single support (s)")
    ax.set_ylabel("normalised velocity (1 = nominal)")
    ax.set_ylim(0, 2.2)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = out / "fig7_rates.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_com_xy(walks: Dict[str, Walk], out: Path, step: int = 3) -> Path:
    """Seed Fig. 8: CoM X and Y, TR vs OP, double supports shaded."""
    plt = _plt()
    fig, (ax_x, ax_y) = plt.subplots(1, 2, figsize=(13, 4.8))
    colors = {"tr": "tab:orange", "op": "tab:blue"}
    shades = {"tr": "moccasin", "op": "0.85"}
    for k in ("tr", "op"):
        if k not in walks:
            continue
        w = walks[k]
        t = w["t"]
        s = _pick_step(w, step)
        if s is None:
            continue
        _, a, b = s
        # From the double support before the step to the one after it.
        a0 = a
        while a0 > 0 and t["phase"][a0 - 1] != "single":
            a0 -= 1
        b1 = b
        while b1 < len(t["phase"]) and t["phase"][b1] != "single":
            b1 += 1
        sl = slice(a0, b1)
        t0 = t["time_s"][a]
        sub = {key: t[key][sl] for key in ("time_s", "phase")}
        for ax, i in ((ax_x, 0), (ax_y, 1)):
            _shade_double(ax, sub, t0, shades[k], f"double support ({k.upper()})")
            ax.plot(t["time_s"][sl] - t0, 100 * t["plant_com"][sl, i], color=colors[k], label=f"measured CoM ({k.upper()})")
            ax.plot(t["time_s"][sl] - t0, 100 * t["reference_state"][sl, i], color=colors[k], ls=":", label=f"reference CoM ({k.upper()})")
    for ax, axis in ((ax_x, "X"), (ax_y, "Y")):
        ax.set_xlabel("time since the start of the single support (s)")
        ax.set_ylabel(f"CoM {axis}, world (cm)")
        ax.set_title(f"Fig. 8: CoM along {axis}, TR vs OP (step {step})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    path = out / "fig8_com_xy.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_planned_rate_walk(w: Walk, out: Path) -> Path:
    """Seed Fig. 9: planned rate over the whole walk, double supports shaded."""
    plt = _plt()
    t = w["t"]
    fig, ax = plt.subplots(figsize=(12, 4.5))
    _shade_double(ax, t)
    single = t["phase"] == "single"
    planned = np.where(single, t["planned_rate"], np.nan)
    target = np.where(single, t["target_rate"], np.nan)
    ax.plot(t["time_s"], target, color="tab:blue", lw=0.8, alpha=0.7, label="target rate $\\dot\\sigma^t$")
    ax.plot(t["time_s"], planned, color="tab:green", lw=1.5, label="planned rate $\\dot\\sigma^{opt}$")
    for step, a, b in _single_supports(t):
        ax.text(0.5 * (t["time_s"][a] + t["time_s"][b - 1]), 0.05, str(step), ha="center", fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("normalised velocity (1 = nominal)")
    ax.set_ylim(0, 2.2)
    ax.set_title(f"Fig. 9: {_title(w)} (numbers: steps; grey: double support)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path = out / "fig9_planned_rate.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def has_foot_forces(w: Walk) -> bool:
    """The log carries the soles' normal forces (the rapier plant's; the
    reduced plant logs none)."""
    f = w["t"].get("plant_foot_force")
    return f is not None and bool(np.isfinite(f).any())


def swing_drag_mask(t: Dict[str, np.ndarray], start: float = 0.3, end: float = 0.85) -> np.ndarray:
    """Ticks where the swinging sole carries load between ``start`` and
    ``end`` of its path: the report's ``swing_drag`` (``rehab_sim::lip::SwingDrag``)."""
    force = t["plant_foot_force"]
    swing = t["swing"]
    length = np.where(t["path_length"] > 0, t["path_length"], np.nan)
    fraction = t["sigma"] / length
    inside = (fraction >= start) & (fraction <= end) & (t["phase"] == "single")
    on_swing = np.where(swing == "left", force[:, 0], np.where(swing == "right", force[:, 1], 0.0))
    return inside & (np.nan_to_num(on_swing) > 0.0)


def fig_foot_loads(w: Walk, out: Path) -> Path:
    """The full body's weight transfer: each sole's normal force, and the
    lateral CoP the controller asks for (``u_d``) against the measured one,
    with the DCM against its reference; red: the swing sole on the ground
    mid-swing. Needs a log with the soles' forces (``has_foot_forces``)."""
    plt = _plt()
    t = w["t"]
    time = t["time_s"]
    force = t["plant_foot_force"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    for ax in (top, bottom):
        _shade_double(ax, t)
        ax.grid(True, alpha=0.3)
    top.plot(time, force[:, 0] / 1000, color="tab:blue", lw=0.9, label="left sole")
    top.plot(time, force[:, 1] / 1000, color="tab:orange", lw=0.9, label="right sole")
    drag = swing_drag_mask(t)
    if drag.any():
        swing_force = np.where(t["swing"] == "left", force[:, 0], force[:, 1])
        top.plot(time[drag], swing_force[drag] / 1000, "r.", ms=2, label="swing sole on the ground mid-swing")
    for step, a, b in _single_supports(t):
        top.text(0.5 * (time[a] + time[b - 1]), 0.95, str(step), ha="center", fontsize=8,
                 transform=top.get_xaxis_transform())
    # Impacts and a fall reach 10-17 kN: the axis shows the weight's range.
    finite = force[np.isfinite(force)]
    top.set_ylim(0, max(2.5, 1.3 * float(np.percentile(finite, 99)) / 1000) if finite.size else 2.5)
    top.set_ylabel("normal force (kN; peaks clipped)")
    top.legend(loc="upper right", fontsize=8)
    top.set_title(f"Feet loads and the lateral CoP: {_title(w)} (grey: double support)")
    bottom.plot(time, 100 * t["desired_cop"][:, 1], color="tab:green", lw=1.2, label="desired CoP $u_d$")
    bottom.plot(time, 100 * t["plant_cop"][:, 1], color="k", lw=0.8, alpha=0.8, label="measured CoP")
    bottom.plot(time, 100 * t["dcm"][:, 1], color="tab:purple", lw=1.0, label="DCM (estimated)")
    bottom.plot(time, 100 * t["reference_dcm"][:, 1], color="tab:purple", lw=1.0, ls="--", label="reference DCM")
    ud = 100 * t["desired_cop"][:, 1]
    ud = ud[np.isfinite(ud)]
    if ud.size:
        bottom.set_ylim(float(ud.min()) - 10, float(ud.max()) + 10)
    bottom.set_ylabel("y (cm)")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", fontsize=8, ncol=2)
    fig.tight_layout()
    path = out / "feet_loads.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _level(profile: str) -> float:
    for part in profile.split(":", 1)[-1].split(","):
        if part.startswith("level="):
            try:
                return float(part[6:])
            except ValueError:
                pass
    return 1.0


def tr_op_pair(walks: List[Walk]) -> Dict[str, Walk]:
    """The walks compared in Figs. 3, 5 and 8, by strategy: a TR/OP pair of
    the same injected profile (a square wave, level 0.6 preferred, or a rate
    per step), else the walks of the first profile."""
    by_profile: Dict[str, Dict[str, Walk]] = {}
    for w in walks:
        p = w["params"]
        by_profile.setdefault(p.get("profile", ""), {})[p.get("strategy", "")] = w
    injected = [k for k in by_profile if k.startswith(("square", "steps"))]
    injected.sort(key=lambda k: (len(by_profile[k]) < 2, abs(_level(k) - 0.6)))
    return by_profile[injected[0]] if injected else by_profile[next(iter(by_profile))]


def plot_log_figures(source: Path, out: Path) -> List[Path]:
    """Every figure the log(s) at ``source`` (a file or a directory) allow."""
    files = sorted(source.glob("*.mcap")) if source.is_dir() else [source]
    if not files:
        raise ValueError(f"{source}: no .mcap log")
    walks = [load_walk(f) for f in files]
    out.mkdir(parents=True, exist_ok=True)
    written = []
    pair = tr_op_pair(walks)
    written.append(fig_cop_com_y(pair, out))
    written.append(fig_com_xy(pair, out))
    ops = [w for w in walks if w["params"].get("strategy") == "op"]
    ops.sort(key=lambda w: not w["params"].get("profile", "").startswith("torque"))
    if ops:
        written.append(fig_rates_one_step(ops[0], out))
        written.append(fig_planned_rate_walk(ops[0], out))
    full_body = [w for w in ops or walks if has_foot_forces(w)]
    if full_body:
        written.append(fig_foot_loads(full_body[0], out))
    return written


OUTCOME_COLORS = {"stable": "#2ca02c", "helped": "#ff9f1c", "fell": "#d62728", "infeasible": "#ffffff"}


def _read_csv(path: Path) -> List[Dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _grid(rows: List[Dict[str, str]], strategy: str):
    rows = [r for r in rows if r["strategy"] == strategy]
    levels = sorted({float(r["level"]) for r in rows})
    lengths = sorted({float(r["length_s"]) for r in rows})
    return rows, levels, lengths


def _edges(v: List[float]) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.05, v[0] + 0.05])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


PLANT_NAMES = {"lip": "reduced plant", "rapier": "full-body plant"}


def plot_stability(directory: Path, out: Optional[Path] = None, plant: str = "lip") -> List[Path]:
    """``stability.png`` (and ``critical_cop_loss.png``) from ``stability.csv``;
    ``plant`` (``lip`` or ``rapier``) names the plant in the title."""
    if plant not in PLANT_NAMES:
        raise ValueError(f"plant must be one of {sorted(PLANT_NAMES)}, got {plant!r}")
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    plt = _plt()
    rows = _read_csv(directory / "stability.csv")
    if not rows:
        raise ValueError(f"{directory / 'stability.csv'} has no cell")
    strategies = [s for s in ("tr", "op") if any(r["strategy"] == s for r in rows)]
    names = list(OUTCOME_COLORS)
    cmap = ListedColormap([OUTCOME_COLORS[n] for n in names])
    fig, axes = plt.subplots(1, len(strategies), figsize=(6 * len(strategies), 5), squeeze=False)
    for ax, s in zip(axes[0], strategies):
        sub, levels, lengths = _grid(rows, s)
        z = np.full((len(levels), len(lengths)), np.nan)
        for r in sub:
            z[levels.index(float(r["level"])), lengths.index(float(r["length_s"]))] = names.index(r["outcome"])
        ax.pcolormesh(_edges(lengths), _edges(levels), z, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5,
                      edgecolors="0.6", linewidth=0.3)
        ax.set_xlabel("duration of the velocity drop (s)")
        ax.set_ylabel("target velocity during the drop (normalised, 1 = nominal)")
        ax.set_title(f"{'Time rescaling (TR)' if s == 'tr' else 'Online planning (OP)'}")
    handles = [Patch(facecolor=OUTCOME_COLORS[n], edgecolor="0.5", label=n) for n in names]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9)
    fig.suptitle("Stability of 10-step walks, square wave of the target velocity in each single support "
                 f"({PLANT_NAMES[plant]})")
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    path = out or directory / "stability.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written = [path]
    if "critical_cop_loss_unaware_m" in rows[0]:
        cols = [("critical_cop_loss_unaware_m", "planner unaware"), ("critical_cop_loss_aware_m", "planner aware")]
        fig, axes = plt.subplots(len(strategies), 2, figsize=(12, 4.6 * len(strategies)), squeeze=False)
        for i, s in enumerate(strategies):
            sub, levels, lengths = _grid(rows, s)
            for j, (col, label) in enumerate(cols):
                ax = axes[i][j]
                z = np.full((len(levels), len(lengths)), np.nan)
                for r in sub:
                    if r[col]:
                        z[levels.index(float(r["level"])), lengths.index(float(r["length_s"]))] = 1000 * float(r[col])
                m = ax.pcolormesh(_edges(lengths), _edges(levels), z, cmap="viridis", vmin=0, vmax=50, edgecolors="0.6", linewidth=0.3)
                for a, lv in enumerate(levels):
                    for b, ln in enumerate(lengths):
                        if np.isfinite(z[a, b]):
                            ax.text(ln, lv, f"{z[a, b]:.0f}", ha="center", va="center", fontsize=6,
                                    color="w" if z[a, b] < 30 else "k")
                fig.colorbar(m, ax=ax, label="critical loss of reachable CoP per side (mm)")
                ax.set_xlabel("duration of the velocity drop (s)")
                ax.set_ylabel("target velocity (normalised)")
                ax.set_title(f"{s.upper()}, {label}")
        fig.suptitle("Largest loss of reachable CoP per side without a fall (50 = at least 5 cm; blank: infeasible)")
        fig.tight_layout(rect=(0, 0, 1, 0.96))
        path = directory / "critical_cop_loss.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "stability":
        p = argparse.ArgumentParser(prog="python -m rehab.figures stability")
        p.add_argument("dir", type=Path, help="directory with stability.csv")
        p.add_argument("--out", type=Path, default=None, help="PNG (default DIR/stability.png)")
        p.add_argument("--plant", choices=sorted(PLANT_NAMES), default="lip", help="the plant of the map")
        a = p.parse_args(argv[1:])
        for path in plot_stability(a.dir, a.out, a.plant):
            print(path)
        return 0
    p = argparse.ArgumentParser(prog="python -m rehab.figures")
    p.add_argument("source", type=Path, help="a walk log (.mcap) or a directory of them")
    p.add_argument("--out", type=Path, default=Path("out/figures"))
    a = p.parse_args(argv)
    for path in plot_log_figures(a.source, a.out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
