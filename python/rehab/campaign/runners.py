"""Running a campaign's walks: on this machine's cores, or on Ray.

Both runners take rows and hand back, for each, ``(row, status, summary,
error, wall_s)`` as the walks end, in whatever order they end:

- :class:`LocalRunner`: one process per worker (``workers``, every core by
  default), each running one walk at a time. A walk that outlives the
  timeout has its process killed and is recorded ``timeout``; a process
  that dies (a crash in native code, the OOM killer) is recorded
  ``crashed``; either way a fresh process takes the next walk.
- :class:`RayRunner`: one Ray task per walk (``ray.init()`` locally, or a
  cluster's address), at most as many in flight as the cluster has CPUs,
  so that a task's wait is its run. A task past the timeout is cancelled
  (``force=True``) and recorded ``timeout``; a lost worker is ``crashed``.

A walk that raises (a bad argument) is recorded ``error`` with its message
by the worker itself. Results never depend on the runner: a walk is a pure
function of its arguments.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from multiprocessing.connection import Connection, wait
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple

from .spec import Row

Outcome = Tuple[Row, str, Optional[dict], str, float]


def run_walk(walk: Dict[str, Any]) -> Tuple[str, Optional[dict], str, float]:
    """One walk: ``(status, summary, error, wall_s)``; never raises."""
    import rehab

    t0 = time.perf_counter()
    try:
        r = rehab.walk(**walk, ticks=False)
        return "done", r.summary, "", time.perf_counter() - t0
    except Exception as e:  # noqa: BLE001: recorded, the campaign goes on
        return "error", None, f"{type(e).__name__}: {e}", time.perf_counter() - t0


def _worker(conn: Connection) -> None:
    """A local worker: says it is ready once the wheel is imported, then
    walks from the pipe until it closes."""
    try:
        import rehab  # noqa: F401: the import is the start-up to wait for

        conn.send("ready")
        while True:
            try:
                walk = conn.recv()
            except EOFError:
                return
            if walk is None:
                return
            conn.send(run_walk(walk))
    except (BrokenPipeError, KeyboardInterrupt):
        return


class LocalRunner:
    """Walks on this machine's cores, one process each. A walk's timeout
    counts from when a started worker takes it, not from the process's
    start-up (importing the wheel, about a second)."""

    def __init__(self, workers: Optional[int] = None):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._ctx = mp.get_context("spawn")

    def describe(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers != 1 else ''}"

    def _start(self, starting: Dict[Connection, Any]) -> None:
        parent, child = self._ctx.Pipe()
        p = self._ctx.Process(target=_worker, args=(child,), daemon=True)
        p.start()
        child.close()
        starting[parent] = p

    def run(self, rows: Sequence[Row], timeout_s: float) -> Iterator[Outcome]:
        todo = list(rows)[::-1]
        starting: Dict[Connection, Any] = {}
        idle: List[Tuple[Any, Connection]] = []
        busy: Dict[Connection, Tuple[Any, Row, float]] = {}
        try:
            for _ in range(min(self.workers, len(todo))):
                self._start(starting)
            while todo or busy:
                while idle and todo:
                    proc, conn = idle.pop()
                    row = todo.pop()
                    conn.send(row.walk)
                    busy[conn] = (proc, row, time.monotonic())
                now = time.monotonic()
                nearest = min((start + timeout_s for _, _, start in busy.values()), default=now + 1.0)
                ready = wait(list(busy) + list(starting), timeout=max(0.0, nearest - now))
                for conn in ready:
                    if conn in starting:
                        proc = starting.pop(conn)
                        try:
                            conn.recv()
                        except (EOFError, OSError):
                            proc.join(5)
                            raise RuntimeError(
                                f"a worker process could not start (exit code {proc.exitcode}): "
                                "is the rehab wheel installed for this interpreter?"
                            ) from None
                        idle.append((proc, conn))
                        continue
                    proc, row, start = busy.pop(conn)
                    try:
                        status, summary, error, wall_s = conn.recv()
                        idle.append((proc, conn))
                        yield row, status, summary, error, wall_s
                    except (EOFError, OSError):
                        proc.join(5)
                        conn.close()
                        if todo:
                            self._start(starting)
                        yield (row, "crashed", None,
                               f"worker process died (exit code {proc.exitcode})",
                               time.monotonic() - start)
                now = time.monotonic()
                for conn in [c for c, (_, _, s) in busy.items() if now - s >= timeout_s]:
                    proc, row, start = busy.pop(conn)
                    proc.kill()
                    proc.join(5)
                    conn.close()
                    if todo:
                        self._start(starting)
                    yield row, "timeout", None, f"still running after {timeout_s:g} s: killed", now - start
        finally:
            self._close(starting, idle, busy)

    @staticmethod
    def _close(starting, idle, busy) -> None:
        for proc, conn in idle:
            try:
                conn.send(None)
            except OSError:
                pass
            conn.close()
        for conn, (proc, _, _) in busy.items():
            proc.kill()
            conn.close()
        for conn, proc in starting.items():
            proc.kill()
            conn.close()
        for proc in [p for p, _ in idle] + [p for p, _, _ in busy.values()] + list(starting.values()):
            proc.join(5)
            if proc.is_alive():
                proc.kill()


class RayRunner:
    """Walks as Ray tasks: ``address`` None starts a local Ray instance."""

    def __init__(self, address: Optional[str] = None, num_cpus: Optional[int] = None):
        import ray

        self.ray = ray
        if not ray.is_initialized():
            kwargs: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address:
                kwargs["address"] = address
            elif num_cpus:
                kwargs["num_cpus"] = num_cpus
            ray.init(**kwargs)
        self._task = ray.remote(num_cpus=1, max_retries=0)(run_walk)
        self.slots = max(1, int(ray.cluster_resources().get("CPU", 1)))

    def describe(self) -> str:
        return f"Ray, {self.slots} CPU{'s' if self.slots != 1 else ''}"

    def run(self, rows: Sequence[Row], timeout_s: float) -> Iterator[Outcome]:
        ray = self.ray
        todo = list(rows)[::-1]
        pending: Dict[Any, Tuple[Row, float]] = {}
        try:
            while todo or pending:
                while todo and len(pending) < self.slots:
                    row = todo.pop()
                    pending[self._task.remote(row.walk)] = (row, time.monotonic())
                now = time.monotonic()
                nearest = min(start + timeout_s for _, start in pending.values())
                done, _ = ray.wait(list(pending), num_returns=1, timeout=max(0.0, nearest - now))
                for ref in done:
                    row, start = pending.pop(ref)
                    try:
                        status, summary, error, wall_s = ray.get(ref)
                        yield row, status, summary, error, wall_s
                    except Exception as e:  # noqa: BLE001: a lost worker or node
                        yield row, "crashed", None, f"{type(e).__name__}: {e}".splitlines()[0], time.monotonic() - start
                now = time.monotonic()
                for ref in [r for r, (_, s) in pending.items() if now - s >= timeout_s]:
                    row, start = pending.pop(ref)
                    ray.cancel(ref, force=True)
                    yield row, "timeout", None, f"still running after {timeout_s:g} s: cancelled", now - start
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

