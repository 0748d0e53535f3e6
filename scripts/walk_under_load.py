#!/usr/bin/env python3
"""The nominal ten-step walk over iceoryx2 (`rehab-sim` + `rehab-exec
--law walk`) on a loaded machine: for each number of busy processes (each
one a core-bound loop) and each setting of real-time priority, N walks;
per walk the plant's deadline misses and damping episodes, the landings'
error and whether the robot fell. Prints a Markdown table (one row per
case: counts over the N walks) and writes every walk as a JSON line.

    python3 scripts/walk_under_load.py --bin target/release --runs 3 \
        --busy 0 1 2 --clock realtime --out out/load

Each walk uses its own namespace; the busy processes are stopped on every
exit path.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def busy_loops(n):
    """n processes that keep a core busy each."""
    code = "while True: pass"
    return [subprocess.Popen([sys.executable, "-c", code]) for _ in range(n)]


def json_lines(text):
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("{"):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass
    return out


def one_walk(bin_dir, namespace, clock, priority, deadline_ms):
    rt = ["--realtime-priority", "50"] if priority else []
    plant = subprocess.Popen(
        [str(bin_dir / "rehab-sim"), "--namespace", namespace, "--stance", "staggered",
         "--clock", clock, "--deadline-ms", str(deadline_ms)] + rt,
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        # The plant prints `ready` once it serves.
        first = plant.stdout.readline()
        if "ready" not in first:
            raise RuntimeError(f"plant did not start: {first!r}")
        started = time.monotonic()
        exec_run = subprocess.run(
            [str(bin_dir / "rehab-exec"), "--namespace", namespace, "--law", "walk",
             "--steps", "10", "--duration-s", "3", "--late-limit-ms", "50"] + rt,
            capture_output=True, text=True, timeout=600)
        wall_s = time.monotonic() - started
        # Left alone 2 s: the robot must still be up on its hoist.
        time.sleep(2.0)
    finally:
        plant.send_signal(signal.SIGINT)
        try:
            out, _ = plant.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            plant.kill()
            out, _ = plant.communicate()
    lines = json_lines(exec_run.stdout)
    summary = lines[-1] if lines else {}
    plant_summary = next((v for v in json_lines(out) if v.get("event") == "summary"), {})
    errors = []
    for t in (v for v in lines if v.get("event") == "touchdown"):
        dx = t["landed_m"][0] - t["footstep_m"][0]
        dy = t["landed_m"][1] - t["footstep_m"][1]
        errors.append((dx * dx + dy * dy) ** 0.5)
    return {
        "exec_outcome": summary.get("outcome"),
        "exec_exit": exec_run.returncode,
        "touchdowns": len(errors),
        "max_landing_error_m": max(errors) if errors else None,
        "missed_deadlines": plant_summary.get("missed_deadlines"),
        "damping_episodes": plant_summary.get("damping_episodes"),
        "rejected_late": plant_summary.get("rejected_late"),
        "fallen": plant_summary.get("fallen"),
        "supported": plant_summary.get("supported"),
        "wall_s": wall_s,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bin", default="target/release", type=Path)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--busy", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--clock", choices=["lockstep", "realtime"], default="realtime")
    p.add_argument("--deadline-ms", type=float, default=2.0)
    p.add_argument("--priority", choices=["off", "on", "both"], default="both")
    p.add_argument("--out", type=Path, default=Path("out/load"))
    a = p.parse_args()
    for name in ("rehab-sim", "rehab-exec"):
        if not (a.bin / name).is_file():
            p.error(f"{a.bin / name} not found: build with cargo build --release")
    if a.runs < 1:
        p.error("--runs must be at least 1")
    a.out.mkdir(parents=True, exist_ok=True)
    priorities = {"off": [False], "on": [True], "both": [False, True]}[a.priority]
    rows = []
    log = open(a.out / "walks.jsonl", "w")
    for busy in a.busy:
        loops = busy_loops(busy)
        try:
            time.sleep(0.5)
            for priority in priorities:
                walks = []
                for k in range(a.runs):
                    ns = f"load-{os.getpid()}-{busy}-{int(priority)}-{k}"
                    w = one_walk(a.bin, ns, a.clock, priority, a.deadline_ms)
                    w.update(busy=busy, priority=priority, clock=a.clock, run=k)
                    log.write(json.dumps(w) + "\n")
                    log.flush()
                    print(json.dumps(w), file=sys.stderr)
                    walks.append(w)
                rows.append((busy, priority, walks))
        finally:
            for l in loops:
                l.kill()
                l.wait()
    log.close()
    print(f"| busy processes | real-time priority | walks | finished, supported | fell "
          f"| deadline misses per s (median, max) | damping episodes (median, max) "
          f"| worst landing error (cm) |")
    print("|---|---|---|---|---|---|---|---|")
    for busy, priority, walks in rows:
        n = len(walks)
        ok = sum(1 for w in walks if w["exec_outcome"] == "finished" and w["supported"])
        fell = sum(1 for w in walks if w["fallen"])
        per_s = sorted((w["missed_deadlines"] or 0) / max(w["wall_s"], 1e-9) for w in walks)
        damp = sorted(w["damping_episodes"] or 0 for w in walks)
        land = [w["max_landing_error_m"] for w in walks if w["max_landing_error_m"] is not None]
        worst = f"{100 * max(land):.1f}" if land else "-"
        print(f"| {busy} | {'on' if priority else 'off'} | {n} | {ok} | {fell} "
              f"| {per_s[n // 2]:.1f}, {per_s[-1]:.1f} | {damp[n // 2]}, {damp[-1]} | {worst} |")


if __name__ == "__main__":
    main()
