"""Figures of the project, written as PNG.

``python -m rehab.plots gait [--gait assets/gait/nominal.csv] [--out out/gait.png]``:
joint angles over the step (single/double support shaded) and a top view
of the CoM, the CoP and the footprints. Imports nothing from ``rehab._rehab``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np


def _footprint(sole: np.ndarray, yaw: float, foot: tuple, mirror: bool) -> np.ndarray:
    """Corners (5, 2) of a foot rectangle ``(min_x, min_y, max_x, max_y)``."""
    x0, y0, x1, y1 = foot
    if mirror:
        y0, y1 = -y1, -y0
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return sole[:2] + local @ rot.T


def plot_gait(gait_path: Path, out_path: Path) -> Path:
    """Draw the gait of ``gait_path`` into the PNG ``out_path``; returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .gait import load_gait

    g = load_gait(gait_path)
    t, q, phase = g["t"], np.degrees(g["q"]), g["phase"]
    fig, (ax_l, ax_r, ax_top) = plt.subplots(
        3, 1, figsize=(10, 12), gridspec_kw={"height_ratios": [1, 1, 1.2]}
    )
    single = phase == 1
    for ax, side, first in ((ax_l, "left", 0), (ax_r, "right", 6)):
        for j in range(first, first + 6):
            ax.plot(t, q[:, j], label=str(g["joint_names"][j]).replace(side + "_", ""))
        ax.fill_between(t, 0, 1, where=single, transform=ax.get_xaxis_transform(),
                        color="0.9", label="single support")
        ax.set_ylabel(f"{side} leg angle (deg)")
        ax.set_xlabel("time (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8, ncol=4)
    ax_l.set_title("Nominal gait: joint angles (shaded: single support, left foot down)")
    foot = tuple(float(g.get(k, v)) for k, v in (("foot_min_x_m", -0.073), ("foot_min_y_m", -0.0358),
                                                  ("foot_max_x_m", 0.2275), ("foot_max_y_m", 0.0358)))
    yaw = np.radians(8.0)
    left, right = g["left_foot"], g["right_foot"]
    prints = [(left[0], yaw, False, "left foot"), (right[0], -yaw, True, "right foot (lift-off)"),
              (right[-1], -yaw, True, "right foot (touchdown)")]
    for sole, y, mirror, name in prints:
        c = _footprint(sole, y, foot, mirror)
        ax_top.plot(c[:, 0], c[:, 1], "k-" if "left" in name else "k--", lw=1, label=name)
    ax_top.plot(g["com"][:, 0], g["com"][:, 1], "b-", label="CoM")
    ax_top.plot(g["cop"][:, 0], g["cop"][:, 1], "r.", ms=2, label="CoP (LIP cycle)")
    ax_top.plot(right[:, 0], right[:, 1], "g:", label="swing foot (sole origin)")
    ax_top.set_aspect("equal")
    ax_top.set_xlabel("x forward (m)")
    ax_top.set_ylabel("y left (m)")
    ax_top.set_title("Top view: CoM, CoP and footprints")
    ax_top.grid(True, alpha=0.3)
    ax_top.legend(loc="upper left", fontsize=8, ncol=3)
    fig.tight_layout()
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path, dpi=100)
    plt.close(fig)
    return out_path


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rehab.plots")
    sub = parser.add_subparsers(dest="figure", required=True)
    p = sub.add_parser("gait", help="joint angles and top view of the nominal gait")
    p.add_argument("--gait", type=Path, default=Path("assets/gait/nominal.csv"))
    p.add_argument("--out", type=Path, default=Path("out/gait.png"))
    args = parser.parse_args(argv)
    if args.figure == "gait":
        print(plot_gait(args.gait, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
