"""Where a campaign's results live: one Parquet file per finished walk.

``DIR/campaign.toml`` is the spec the directory belongs to;
``DIR/rows/<id>.parquet`` is one finished walk, written to a temporary name
and renamed, so a walk is either wholly there or not at all (a ``kill -9``
loses only the walks still running and never leaves half a row);
``DIR/table.parquet`` and ``DIR/table.csv`` are every row together,
rewritten at the end of each run. A rerun skips the ids already in
``rows/``.

A row's columns: ``id``; the factors (``strategy``, ``profile.level``...);
``status`` (``done``, ``error``: the walk raised, ``timeout``: it outlived
the campaign's ``timeout_s``, ``crashed``: its process died); ``error``;
``wall_s`` (the walk's wall time, s); the walk's own figures (``fell``,
``steps_completed``, ``fall_reason``, ``max_cop_excess_m``,
``max_landing_error_m``, ``max_end_state_error_m``, ``step_duration_min_s``,
``step_duration_max_s``, ``swing_drag_max_s``: the longest swing-sole drag
of a step, ``support_edge_longest_max_s``: the longest roll on a sole's
edge, ``ticks``, ``fallback_ticks``); ``summary`` (the
JSON summary of ``rehab walk --json``) and ``walk`` (the arguments, JSON).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Set

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import Campaign, Row

#: Statuses of a row.
STATUSES = ("done", "error", "timeout", "crashed")

#: The walk's own figures, their Arrow types.
FIGURES = {
    "fell": pa.bool_(),
    "steps_completed": pa.int64(),
    "steps_requested": pa.int64(),
    "fall_reason": pa.string(),
    "max_cop_excess_m": pa.float64(),
    "max_landing_error_m": pa.float64(),
    "max_end_state_error_m": pa.float64(),
    "step_duration_min_s": pa.float64(),
    "step_duration_max_s": pa.float64(),
    "swing_drag_max_s": pa.float64(),
    "support_edge_longest_max_s": pa.float64(),
    "ticks": pa.int64(),
    "fallback_ticks": pa.int64(),
}


class StoreError(RuntimeError):
    """A results directory that belongs to another campaign, or unreadable."""


def figures(summary: Optional[dict]) -> Dict[str, Any]:
    """The figures of a walk's summary (``None``: all missing)."""
    if summary is None:
        return {k: None for k in FIGURES}
    durations = summary.get("step_durations_s") or []
    landings = summary.get("landing_errors_m") or []
    ends = summary.get("end_state_errors_m") or []
    return {
        "fell": bool(summary["fell"]),
        "steps_completed": int(summary["steps_completed"]),
        "steps_requested": int(summary["steps_requested"]),
        "fall_reason": summary.get("fall_reason"),
        "max_cop_excess_m": float(summary["max_cop_excess_m"]),
        "max_landing_error_m": max((math.hypot(x, y) for x, y in landings), default=0.0),
        "max_end_state_error_m": max(ends, default=0.0),
        "step_duration_min_s": min(durations, default=math.nan),
        "step_duration_max_s": max(durations, default=math.nan),
        "swing_drag_max_s": max(summary.get("swing_drag_s") or [], default=0.0),
        "support_edge_longest_max_s": max(summary.get("support_edge_longest_s") or [], default=0.0),
        "ticks": int(summary["ticks"]),
        "fallback_ticks": int(summary["fallback_ticks"]),
    }


def record(row: Row, status: str, summary: Optional[dict], error: str, wall_s: float) -> dict:
    """The table row of a finished walk."""
    if status not in STATUSES:
        raise ValueError(f"status {status!r} not one of {STATUSES}")
    out: Dict[str, Any] = {"id": row.id}
    out.update({k: _cell(v) for k, v in row.factors.items()})
    out.update(status=status, error=error, wall_s=float(wall_s))
    out.update(figures(summary))
    out["summary"] = json.dumps(summary) if summary is not None else None
    out["walk"] = json.dumps(row.walk, sort_keys=True)
    return out


def _cell(v: Any) -> Any:
    """A factor value as a table cell: lists and tables as JSON text."""
    return json.dumps(v) if isinstance(v, (list, dict)) else v


class Store:
    """The results directory of one campaign."""

    def __init__(self, root: Path, campaign: Campaign):
        self.root = Path(root)
        self.rows_dir = self.root / "rows"
        self.campaign = campaign
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        spec = self.root / "campaign.toml"
        if spec.exists():
            if spec.read_text() != campaign.text:
                raise StoreError(
                    f"{self.root} holds another campaign (its campaign.toml differs): "
                    "use another --out, or delete it"
                )
        else:
            _atomic_write(spec, campaign.text.encode())

    def done(self) -> Set[str]:
        """The ids of the walks already finished."""
        return {p.stem for p in self.rows_dir.glob("*.parquet")}

    def write(self, rec: dict) -> None:
        """Writes one finished walk (atomically)."""
        table = pa.Table.from_pylist([rec])
        tmp = self.rows_dir / f".{rec['id']}.{os.getpid()}.tmp"
        pq.write_table(table, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, self.rows_dir / f"{rec['id']}.parquet")

    def table(self) -> pa.Table:
        """Every finished walk, ordered as the spec's rows."""
        return read_rows(self.rows_dir, [r.id for r in self.campaign.rows])

    def write_table(self) -> pa.Table:
        """``table.parquet`` and ``table.csv`` of every finished walk."""
        t = self.table()
        pq.write_table(t, self.root / "table.parquet")
        import pyarrow.csv as pcsv

        pcsv.write_csv(t, self.root / "table.csv")
        return t


def read_rows(rows_dir: Path, order: Optional[Iterable[str]] = None) -> pa.Table:
    """The rows of ``rows_dir`` as one table, in ``order`` of ids if given."""
    files = sorted(Path(rows_dir).glob("*.parquet"))
    if not files:
        return pa.table({})
    tables = [pq.read_table(f) for f in files]
    t = pa.concat_tables(tables, promote_options="permissive")
    if order is not None:
        rank = {i: k for k, i in enumerate(order)}
        ids = t.column("id").to_pylist()
        t = t.take(sorted(range(len(ids)), key=lambda k: rank.get(ids[k], len(rank))))
    return t


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def load_table(root: Path) -> pa.Table:
    """The table of a results directory (its rows, in file order)."""
    root = Path(root)
    if not (root / "rows").is_dir():
        raise StoreError(f"{root}: not a campaign's results (no rows/)")
    from .spec import parse

    campaign = parse((root / "campaign.toml").read_text(), str(root / "campaign.toml"))
    return read_rows(root / "rows", [r.id for r in campaign.rows])


def rows_to_dicts(t: pa.Table) -> List[dict]:
    """The table as a list of dicts."""
    return t.to_pylist()
