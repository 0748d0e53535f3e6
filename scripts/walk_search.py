#!/usr/bin/env python3
"""Random search over the whole-body walk's options on the rapier plant.

Each trial draws the walk harness's `WALK_*` knobs at random (see the module
docs of crates/rehab-sim/tests/full_body_walk.rs), runs the nominal walk to
ten touchdowns or its fall, and appends one JSON line to the output:
the knobs, the fall time (s, or null) and each landing's miss (cm).
At the end it prints how many trials reached each number of landings and
the five that got furthest.

Build the test binary first (`cargo test -p rehab-sim --test full_body_walk
--no-run` prints its path), then:

    python3 scripts/walk_search.py target/debug/deps/full_body_walk-<hash> \
        141 7 /tmp/search.jsonl

A walk takes 2-5 s in the debug profile; two run at a time (--jobs).
"""

import argparse
import collections
import json
import os
import random
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

# Knob -> the values it is drawn from (None: left at its default).
KNOBS = {
    "WALK_FFDC": [0, 1e-4, 2e-4, 5e-4, 1e-3],
    "WALK_FDC": [0, 10, 30, 60],
    "WALK_SWING_BLEND": [0, 0.15, 0.3, 0.5],
    "WALK_LAND": [0, 0.1, 0.3],
    "WALK_TD": [0, 0, 100, 300],
    "WALK_TD_FRACTION": [0.7, 0.85],
    "WALK_EST_N": [0, 0, 150],
    "WALK_A": [30, 50, 70],
    "WALK_B": [10, 20, 30],
    "WALK_UDF": [0.02, 0.05, 0.1],
    "WALK_TOE": [0, 0.05, 0.1, 0.15],
    "WALK_LIMIT": [0.03, 0.015, 0.01],
    "WALK_FFDC_LAND": [0, 5e-5, 1e-4],
    "WALK_YAW": ["never", "single", "always"],
}
# Landing compliance, drawn together, in 60 % of the trials.
SOFT = {
    "WALK_SOFT": [0.1, 0.2, 0.4, 0.7],
    "WALK_SOFT_FROM": [0.6, 0.8, 0.9],
    "WALK_SOFT_RECOVER": [0.05, 0.1, 0.2],
}
LANDING = re.compile(
    r"landed_m:\[([-0-9.e]+),([-0-9.e]+),\],footstep_m:\[([-0-9.e]+),([-0-9.e]+),"
)
FALL = re.compile(r"fell at Some\(([0-9.]+)\)")


def draw(rng):
    knobs = {k: rng.choice(v) for k, v in KNOBS.items()}
    if rng.random() < 0.6:
        knobs.update({k: rng.choice(v) for k, v in SOFT.items()})
    return knobs


def trial(binary, knobs):
    env = dict(os.environ)
    env.update({k: str(v) for k, v in knobs.items()})
    env["WALK_LANDINGS"] = "10"
    run = subprocess.run(
        [binary, "the_first_nominal", "--nocapture"],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    text = run.stdout + run.stderr
    fell = FALL.findall(text)
    flat = re.sub(r"\s+", "", text)
    misses = [
        round(100 * ((float(a) - float(c)) ** 2 + (float(b) - float(d)) ** 2) ** 0.5, 1)
        for a, b, c, d in LANDING.findall(flat)
    ]
    return {"knobs": knobs, "fell_s": float(fell[0]) if fell else None, "miss_cm": misses}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("binary", help="the full_body_walk test binary")
    p.add_argument("trials", type=int)
    p.add_argument("seed", type=int)
    p.add_argument("out", help="JSON lines, appended")
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    if not os.access(a.binary, os.X_OK):
        sys.exit(f"{a.binary}: not an executable test binary")
    rng = random.Random(a.seed)
    draws = [draw(rng) for _ in range(a.trials)]
    results = []
    with ThreadPoolExecutor(a.jobs) as pool, open(a.out, "a", encoding="utf-8") as out:
        for k, r in enumerate(pool.map(lambda d: trial(a.binary, d), draws), 1):
            out.write(json.dumps(r) + "\n")
            out.flush()
            results.append(r)
            print(f"\r{k}/{a.trials}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    counts = collections.Counter(len(r["miss_cm"]) for r in results)
    print("landings before the fall:", dict(sorted(counts.items())))
    best = sorted(results, key=lambda r: (-len(r["miss_cm"]), -(r["fell_s"] or 1e9)))
    for r in best[:5]:
        print(len(r["miss_cm"]), r["fell_s"], r["miss_cm"], r["knobs"])


if __name__ == "__main__":
    main()
