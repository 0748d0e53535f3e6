#!/usr/bin/env python3
"""How many patients walk: a set of `rehab walk --profile ...` runs, each
ten steps (and standing, on the rapier plant), summarised as a table.

The sets are the ones docs/controller.md measures the patient-driven walk
with ("Reading the patient", "Online planner (Problem 1) and time rescaling"):

- ``stiff``: the 18 stiff torque patients (the alternating wish A
  at push gains 200-400, C, D, G at 250 and 350, one pace throughout at
  300, A bounded at 50 N m), unbounded stiff velocity servos;
- ``weak``: eight wishes (A, G, D, C, 0.6 then 1.0, 1.0, 0.8 and 0.6
  throughout) of a patient at ``--gain`` bounded at ``--limit`` N m;
- ``steps``: six schedules of one injected rate per step (``steps:``), no
  push: the planner alone.

Examples (the binary is ``target/debug/rehab`` unless ``--rehab`` says)::

    python3 scripts/patient_sweep.py stiff
    python3 scripts/patient_sweep.py weak --gain 300 --limit 25 -- --reading dynamic
    python3 scripts/patient_sweep.py steps -- --strategy tr
    python3 scripts/patient_sweep.py steps --seeds 3

Arguments after ``--`` go to every ``rehab walk``. ``--jobs`` walks run at
a time (2 by default: a rapier walk takes 2-4 s of one core in the dev
profile). ``--out FILE`` also writes one JSON line per walk (its name,
profile and the ``--json`` summary). The exit status is 0 when every walk
ran, whatever they did; 2 when a walk could not run.

``--seeds N`` walks every patient N times with the device's sensor noise
(``rehab walk --noise-seed 1`` to ``N``) and tables how many of the N
stood: on this chaotic plant a single noiseless walk says little.

The table's drag column is the step whose swing sole carried load longest
between 30 % and 85 % of its path (``swing_drag_s`` in the summary; always
zero on the reduced plant); its landing column the touchdown farthest from
its footstep (``landing_errors_m``; none on the reduced plant). On the rapier plant the walks that fall drag a
sole there for 0.13-0.25 s one or two steps before they fall. The edge
column is the step whose support sole rolled longest on its edge at once
(``support_edge_longest_s``): the nominal walk's at most 0.07 s, in the
lift-off's weight transfer; 0.6-1.4 s in the step before a sideways fall.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

ROOT = Path(__file__).resolve().parents[1]

A = "1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0"
G = "1.0,0.9,0.8,0.7,0.6,0.6,0.7,0.8,0.9,1.0"
D = "1.0,0.8,0.6,0.8,1.0"


def patients(name: str, gain: float, limit: float) -> List[Tuple[str, str]]:
    """The (name, profile) pairs of set ``name``."""
    if name == "stiff":
        out = [(f"A{g}", f"torque:rates={A},gain={g}") for g in (200, 250, 300, 325, 350, 375, 400)]
        for g in (250, 350):
            out += [
                (f"C{g}", f"torque:rates=0.65,1.0,gain={g}"),
                (f"D{g}", f"torque:rates={D},gain={g}"),
                (f"G{g}", f"torque:rates={G},gain={g}"),
            ]
        out += [(f"K{r}", f"torque:rates={r},gain=300") for r in ("1.0", "0.8", "0.7", "0.6")]
        out.append(("AL50", f"torque:rates={A},gain=300,limit=50"))
        return out
    if name == "weak":
        wishes = [("A", A), ("G", G), ("D", D), ("C", "0.65,1.0"), ("F", "0.6,1.0"),
                  ("K10", "1.0"), ("K08", "0.8"), ("K06", "0.6")]
        return [(n, f"torque:rates={r},gain={gain:g},limit={limit:g}") for n, r in wishes]
    if name == "steps":
        schedules = [("A", A), ("G", G), ("D", D), ("C", "0.65,1.0"),
                     ("F", "0.6,1.0,0.6,1.0,0.6,1.0"), ("E", "1.0,0.5,1.0,0.5,1.0")]
        return [(n, f"steps:rates={r}") for n, r in schedules]
    raise ValueError(f"unknown set '{name}' (stiff, weak, steps)")


def walk(rehab: Path, plant: str, profile: str, extra: Sequence[str]) -> Dict:
    """One ``rehab walk --json``; its summary, or ``{"error": ...}``."""
    cmd = [str(rehab), "walk", "--plant", plant, "--json", "--profile", profile, *extra]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return {"error": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"}
    return json.loads(p.stdout)


def stood(summary: Dict) -> bool:
    """Every step walked and no fall (the rapier walk stands 3 s after)."""
    return not summary.get("fell", True) and summary.get("steps_completed") == summary.get("steps_requested")


def _longest_step(summary: Dict, key: str) -> str:
    """The step with the largest per-step time ``summary[key]`` (s), as
    ``0.170 s (step 7)``; ``-`` when every step's is zero or the summary
    has none (the reduced plant, or an older binary)."""
    times = summary.get(key) or []
    if not times or max(times) <= 0.0:
        return "-"
    k = max(range(len(times)), key=lambda i: times[i])
    return f"{times[k]:.3f} s (step {k + 1})"


def longest_drag(summary: Dict) -> str:
    """The step whose swing sole was longest on the ground mid-swing (the
    summary's ``swing_drag_s``)."""
    return _longest_step(summary, "swing_drag_s")


def longest_edge(summary: Dict) -> str:
    """The step whose support sole rolled longest on its edge at once (the
    summary's ``support_edge_longest_s``)."""
    return _longest_step(summary, "support_edge_longest_s")


def farthest_landing(summary: Dict) -> str:
    """The touchdown farthest from its footstep (the summary's
    ``landing_errors_m``), as ``1.23 cm (landing 4)``; ``-`` when the walk
    reports none (the reduced plant, or an older binary)."""
    errors = summary.get("landing_errors_m") or []
    if not errors:
        return "-"
    dist = [(x * x + y * y) ** 0.5 for x, y in errors]
    k = max(range(len(dist)), key=lambda i: dist[i])
    return f"{100 * dist[k]:.2f} cm (landing {k + 1})"


def row(name: str, summary: Dict) -> str:
    if "error" in summary:
        return f"| {name} | - | - | - | - | - | {summary['error']} |"
    durations = ", ".join(f"{d:.2f}" for d in summary["step_durations_s"])
    return (f"| {name} | {summary['steps_completed']} | {outcome(summary)} | {longest_drag(summary)} "
            f"| {longest_edge(summary)} | {farthest_landing(summary)} | {durations} |")


def outcome(summary: Dict) -> str:
    """One walk in a few words: ``stands``, ``falls after 7`` or its error."""
    if "error" in summary:
        return summary["error"]
    if stood(summary):
        return "stands" if summary.get("plant") == "rapier" else "no fall"
    return f"falls after {summary['steps_completed']}"


def seeded_row(name: str, runs: List[Dict]) -> str:
    """A patient walked once per noise seed: how many stood, and each walk."""
    ok = sum(stood(s) for s in runs if "error" not in s)
    return f"| {name} | {ok} of {len(runs)} | {'; '.join(outcome(s) for s in runs)} |"


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: List[str] = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1:]
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("set", choices=["stiff", "weak", "steps"])
    p.add_argument("--plant", default="rapier", choices=["rapier", "lip"])
    p.add_argument("--gain", type=float, default=300.0, help="push gain of the weak set (N m s/rad)")
    p.add_argument("--limit", type=float, default=20.0, help="push bound of the weak set (N m)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--rehab", type=Path, default=ROOT / "target" / "debug" / "rehab")
    p.add_argument("--out", type=Path, help="one JSON line per walk")
    p.add_argument("--seeds", type=int, default=0,
                   help="walk each patient with the device's sensor noise, seeds 1..N (rehab walk --noise-seed)")
    a = p.parse_args(argv)
    if not a.rehab.is_file():
        print(f"{a.rehab}: no rehab binary (cargo build --bin rehab)", file=sys.stderr)
        return 2
    if a.seeds < 0:
        print("--seeds must be >= 0", file=sys.stderr)
        return 2
    if a.seeds:
        return seeded(a, extra)
    todo = patients(a.set, a.gain, a.limit)
    done: Dict[str, Dict] = {}

    def one(item: Tuple[str, str]) -> Tuple[str, Dict]:
        name, profile = item
        s = walk(a.rehab, a.plant, profile, extra)
        done[name] = s
        print(f"[{len(done)}/{len(todo)}] {name}: {row(name, s)}", file=sys.stderr, flush=True)
        return name, s

    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(one, todo))
    print(f"{a.set} on {a.plant} {' '.join(extra)}".rstrip())
    print("| patient | steps | outcome | longest mid-swing drag | longest support-sole edge | farthest landing "
          "| single-support durations (s) |")
    print("|---|---|---|---|---|---|---|")
    for name, s in results:
        print(row(name, s))
    standing = sum(stood(s) for _, s in results if "error" not in s)
    print(f"\n{'stand' if a.plant == 'rapier' else 'no fall'} {standing} of {len(results)}")
    if a.out:
        with a.out.open("w") as f:
            for (name, s), (_, profile) in zip(results, todo):
                f.write(json.dumps({"name": name, "profile": profile, "summary": s}) + "\n")
    return 2 if any("error" in s for _, s in results) else 0


def seeded(a: argparse.Namespace, extra: Sequence[str]) -> int:
    """Every patient of the set once per noise seed 1..``a.seeds``."""
    todo = [(name, profile, seed) for name, profile in patients(a.set, a.gain, a.limit)
            for seed in range(1, a.seeds + 1)]
    count = [0]

    def one(item: Tuple[str, str, int]) -> Tuple[str, str, int, Dict]:
        name, profile, seed = item
        s = walk(a.rehab, a.plant, profile, [*extra, "--noise-seed", str(seed)])
        count[0] += 1
        print(f"[{count[0]}/{len(todo)}] {name} seed {seed}: {outcome(s)}", file=sys.stderr, flush=True)
        return name, profile, seed, s

    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(one, todo))
    by_name: Dict[str, List[Dict]] = {}
    for name, _, _, s in results:
        by_name.setdefault(name, []).append(s)
    print(f"{a.set} on {a.plant}, sensor noise seeds 1-{a.seeds} {' '.join(extra)}".rstrip())
    print("| patient | stand | each seed |\n|---|---|---|")
    for name, runs in by_name.items():
        print(seeded_row(name, runs))
    walks = [s for _, _, _, s in results if "error" not in s]
    every = sum(all(stood(s) for s in runs) for runs in by_name.values())
    print(f"\nstand {sum(stood(s) for s in walks)} of {len(results)} walks; "
          f"{every} of {len(by_name)} patients in every seed")
    if a.out:
        with a.out.open("w") as f:
            for name, profile, seed, s in results:
                f.write(json.dumps({"name": name, "profile": profile, "seed": seed, "summary": s}) + "\n")
    return 2 if any("error" in s for _, _, _, s in results) else 0


if __name__ == "__main__":
    sys.exit(main())
