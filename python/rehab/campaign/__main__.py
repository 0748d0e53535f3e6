"""``python -m rehab.campaign run SPEC --out DIR [--ray [ADDRESS]]`` and
``python -m rehab.campaign report DIR`` (also ``rehab campaign ...``).

Exit status: 0 when every walk ran (whatever the walks did), 1 when some
raised, hung or crashed (they are in the table), 2 for a bad spec or
directory, 130 after Ctrl-C (what finished is kept).
"""

from __future__ import annotations

import argparse
import sys

from .engine import run
from .report import report
from .spec import SpecError
from .store import StoreError


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="rehab campaign", description="Campaigns of walks: run a spec into a results directory, or report one.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a campaign's walks not yet done")
    r.add_argument("spec", help="the campaign's TOML file")
    r.add_argument("--out", required=True, help="results directory (created; reruns resume)")
    r.add_argument("--ray", nargs="?", const=True, default=None, metavar="ADDRESS",
                   help="run on Ray: a local instance, or the cluster at ADDRESS")
    r.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: every core); with --ray and no "
                        "address, the local instance's CPUs")
    r.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="per-walk timeout (s), over the spec's campaign.timeout_s")
    r.add_argument("--retry", action="store_true", help="run again the walks that failed")
    r.add_argument("--no-report", action="store_true", help="skip the report at the end")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    rep = sub.add_parser("report", help="tables and heat maps of a results directory")
    rep.add_argument("dir")
    rep.add_argument("--out", default=None, help="where (default DIR/report)")
    a = p.parse_args(argv)
    try:
        if a.command == "run":
            s = run(a.spec, a.out, ray=a.ray, workers=a.workers, timeout_s=a.timeout,
                    retry=a.retry, progress=not a.quiet)
            failed = s.ran["error"] + s.ran["timeout"] + s.ran["crashed"]
            print(f"{a.out}: {s.table.num_rows} of {s.rows} walks done; this run: "
                  + ", ".join(f"{v} {k}" for k, v in s.ran.items()), file=sys.stderr)
            if not a.no_report and s.table.num_rows:
                report(a.out)
                print(f"report in {a.out}/report", file=sys.stderr)
            if s.interrupted:
                return 130
            return 1 if failed else 0
        cs = report(a.dir, a.out)
        print(f"{len(cs)} cells; report in {a.out or a.dir + '/report'}", file=sys.stderr)
        return 0
    except (SpecError, StoreError, FileNotFoundError) as e:
        print(f"rehab campaign: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
