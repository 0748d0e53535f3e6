"""``rehab.campaign.run``: every row of a campaign not yet done, written as
it ends, with a progress bar (rate and ETA) on stderr.

Ctrl-C stops the workers and keeps every walk already written; the rerun
takes up the rest. Rows recorded ``error``, ``timeout`` or ``crashed`` count
as done; ``retry=True`` runs them again.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

import pyarrow as pa

from .runners import LocalRunner, RayRunner
from .spec import Campaign, load, parse
from .store import Store, read_rows, record


@dataclass(frozen=True)
class RunSummary:
    """What one run did."""

    #: Rows of the campaign.
    rows: int
    #: Rows already done before this run (skipped).
    skipped: int
    #: Walks this run finished, by status.
    ran: dict
    #: Every finished row, the spec's order.
    table: pa.Table
    #: Whether Ctrl-C stopped it.
    interrupted: bool = False


def _campaign(spec: Union[str, Path, Campaign]) -> Campaign:
    if isinstance(spec, Campaign):
        return spec
    text = str(spec)
    if "\n" in text or "[" in text:
        return parse(text, "campaign")
    return load(Path(spec))


def run(
    spec: Union[str, Path, Campaign],
    out: Union[str, Path],
    *,
    ray: Union[None, bool, str] = None,
    workers: Optional[int] = None,
    timeout_s: Optional[float] = None,
    retry: bool = False,
    progress: bool = True,
) -> RunSummary:
    """Runs the campaign ``spec`` (a path, a TOML text or a parsed
    :class:`Campaign`) into the directory ``out``.

    ``ray``: ``None``/``False`` runs on this machine's cores (``workers``
    processes, every core by default); ``True`` on a local Ray instance;
    a string is a Ray cluster's address (``"ray://head:10001"`` or
    ``"auto"``), whose nodes must have the same ``rehab`` wheel installed.
    ``timeout_s`` overrides the campaign's per-walk timeout.
    """
    campaign = _campaign(spec)
    store = Store(Path(out), campaign)
    done = store.done()
    if retry:
        old = read_rows(store.rows_dir)
        if old.num_rows:
            failed = {
                i for i, s in zip(old.column("id").to_pylist(), old.column("status").to_pylist())
                if s != "done"
            }
            done -= failed
    todo = [r for r in campaign.rows if r.id not in done]
    skipped = len(campaign.rows) - len(todo)
    if ray:
        runner = RayRunner(None if ray is True else str(ray), num_cpus=workers)
    else:
        runner = LocalRunner(workers)
    limit = timeout_s if timeout_s is not None else campaign.timeout_s
    ran = {"done": 0, "error": 0, "timeout": 0, "crashed": 0}
    fell = 0
    bar = None
    if progress:
        from tqdm import tqdm

        print(
            f"campaign {campaign.name}: {len(campaign.rows)} walks, {skipped} already done, "
            f"{len(todo)} to run on {runner.describe()}",
            file=sys.stderr,
        )
        bar = tqdm(total=len(todo), unit="walk", file=sys.stderr, dynamic_ncols=True)
    interrupted = False
    try:
        for row, status, summary, error, wall_s in runner.run(todo, limit):
            store.write(record(row, status, summary, error, wall_s))
            ran[status] += 1
            fell += bool(summary and summary.get("fell"))
            if bar is not None:
                bar.update(1)
                bar.set_postfix(fell=fell, failed=ran["error"] + ran["timeout"] + ran["crashed"])
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    table = store.write_table()
    if progress and interrupted:
        print(
            f"interrupted: {table.num_rows} of {len(campaign.rows)} walks kept in {out}; "
            "run again to finish",
            file=sys.stderr,
        )
    return RunSummary(len(campaign.rows), skipped, ran, table, interrupted)
