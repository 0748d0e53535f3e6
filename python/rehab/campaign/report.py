"""``rehab campaign report DIR``: per cell, the probability of standing with
its 95 % Wilson interval, and the landing, CoP and duration figures; as
tables (``report/cells.csv``, ``report/cells.md``) and, when the campaign
varies ``profile.level`` and ``profile.length`` (the seed's Fig. 6
protocol), heat maps of the probability of standing, one panel per
strategy, each cell marked with its count and interval.

A cell is one combination of the factors other than the repeats
(``noise_seed``). A walk stands when it ran (``status = done``) and did not
fall; walks that raised, hung or crashed are counted apart and are not in
the probability's denominator.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from statistics import median
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from .spec import parse
from .store import load_table

#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson(stood: int, n: int, z: float = Z95) -> Tuple[float, float]:
    """The Wilson score interval of ``stood`` successes in ``n`` (0, 1 if n = 0)."""
    if n == 0:
        return 0.0, 1.0
    p = stood / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Cell:
    """One cell's figures."""

    key: Dict[str, Any]
    walks: int
    stood: int
    failed: int
    low: float
    high: float
    landing_median_m: float
    landing_max_m: float
    cop_excess_median_m: float
    cop_excess_max_m: float
    duration_min_s: float
    duration_max_s: float

    @property
    def probability(self) -> float:
        """Walks that stood over walks that ran (NaN if none ran)."""
        return self.stood / self.walks if self.walks else math.nan


def _stat(f, values: Sequence[float]) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return f(values) if values else math.nan


def cells(rows: List[dict], factors: Sequence[str]) -> List[Cell]:
    """The cells of the rows, grouped by ``factors``, in first-seen order."""
    groups: Dict[Tuple, List[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(f) for f in factors), []).append(r)
    out = []
    for key, members in groups.items():
        ran = [r for r in members if r["status"] == "done"]
        stood = sum(1 for r in ran if not r["fell"])
        lo, hi = wilson(stood, len(ran))
        out.append(
            Cell(
                key=dict(zip(factors, key)),
                walks=len(ran),
                stood=stood,
                failed=len(members) - len(ran),
                low=lo,
                high=hi,
                landing_median_m=_stat(median, [r["max_landing_error_m"] for r in ran]),
                landing_max_m=_stat(max, [r["max_landing_error_m"] for r in ran]),
                cop_excess_median_m=_stat(median, [r["max_cop_excess_m"] for r in ran]),
                cop_excess_max_m=_stat(max, [r["max_cop_excess_m"] for r in ran]),
                duration_min_s=_stat(min, [r["step_duration_min_s"] for r in ran]),
                duration_max_s=_stat(max, [r["step_duration_max_s"] for r in ran]),
            )
        )
    return out


COLUMNS = (
    ("walks", "walks"),
    ("stood", "stood"),
    ("probability", "P(stand)"),
    ("low", "95 % low"),
    ("high", "95 % high"),
    ("failed", "not run"),
    ("landing_median_m", "landing median (m)"),
    ("landing_max_m", "landing worst (m)"),
    ("cop_excess_median_m", "CoP excess median (m)"),
    ("cop_excess_max_m", "CoP excess worst (m)"),
    ("duration_min_s", "shortest step (s)"),
    ("duration_max_s", "longest step (s)"),
)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1e-3 and v else f"{v:.3f}"
    return str(v)


def write_tables(cs: List[Cell], factors: Sequence[str], out: Path) -> None:
    with open(out / "cells.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(factors) + [c for c, _ in COLUMNS])
        for c in cs:
            w.writerow([c.key[k] for k in factors] + [getattr(c, a) for a, _ in COLUMNS])
    head = list(factors) + [t for _, t in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in cs:
        vals = [c.key[k] for k in factors] + [getattr(c, a) for a, _ in COLUMNS]
        lines.append("| " + " | ".join(_fmt(v) for v in vals) + " |")
    (out / "cells.md").write_text("\n".join(lines) + "\n")


def heat_maps(cs: List[Cell], factors: Sequence[str], out: Path, title: str) -> List[Path]:
    """The Fig. 6 heat maps (probability of standing over level and length),
    one figure per combination of the other factors (row labels aside), a
    panel per strategy; the cells not run are left white."""
    if "profile.level" not in factors or "profile.length" not in factors:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    # A row's label only names it: rows that place one cell each on the map
    # share a figure.
    others = [f for f in factors
              if f not in ("profile.level", "profile.length", "strategy", "label")]
    figures: Dict[Tuple, List[Cell]] = {}
    for c in cs:
        figures.setdefault(tuple(c.key[f] for f in others), []).append(c)
    written = []
    for n, (fkey, members) in enumerate(figures.items()):
        strategies = sorted({c.key.get("strategy", "") for c in members})
        levels = sorted({c.key["profile.level"] for c in members})
        lengths = sorted({c.key["profile.length"] for c in members})
        fig, axes = plt.subplots(
            1, len(strategies), figsize=(4.2 * len(strategies) + 1.0, 4.0), squeeze=False,
            layout="constrained",
        )
        image = None
        for ax, strategy in zip(axes[0], strategies):
            grid = np.full((len(levels), len(lengths)), np.nan)
            for c in members:
                if c.key.get("strategy", "") != strategy:
                    continue
                i, j = levels.index(c.key["profile.level"]), lengths.index(c.key["profile.length"])
                grid[i, j] = c.probability
                text = f"{c.stood}/{c.walks}\n{100 * c.low:.0f}-{100 * c.high:.0f} %"
                if c.failed:
                    text += f"\n{c.failed} not run"
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="black" if (c.probability if c.walks else 0) > 0.45 else "white")
            image = ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
            ax.set_xticks(range(len(lengths)), [f"{x:g}" for x in lengths])
            ax.set_yticks(range(len(levels)), [f"{x:g}" for x in levels])
            ax.set_xlabel("length of the change (s)")
            if ax is axes[0][0]:
                ax.set_ylabel("level (fraction of the nominal rate)")
            ax.set_title(strategy.upper() if strategy else "")
        label = ", ".join(f"{k}={v}" for k, v in zip(others, fkey))
        fig.suptitle(f"{title}: P(stand), count and 95 % Wilson interval" + (f"\n{label}" if label else ""),
                     fontsize=9)
        fig.colorbar(image, ax=axes[0].tolist(), label="P(stand)")
        path = out / (f"fig6_stand_probability{'' if len(figures) == 1 else f'_{n + 1}'}.png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def report(root: Union[str, Path], out: Optional[Union[str, Path]] = None) -> List[Cell]:
    """Writes the report of the results directory ``root`` (into
    ``root/report`` unless ``out``) and returns its cells."""
    root = Path(root)
    campaign = parse((root / "campaign.toml").read_text(), str(root / "campaign.toml"))
    rows = load_table(root).to_pylist()
    dest = Path(out) if out else root / "report"
    dest.mkdir(parents=True, exist_ok=True)
    factors = campaign.cell_factors
    cs = cells(rows, factors)
    write_tables(cs, factors, dest)
    heat_maps(cs, factors, dest, campaign.name)
    return cs
