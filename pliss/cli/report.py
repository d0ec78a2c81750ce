"""``pliss report``: a RUN (and its map) against ground truth, as ``report.md`` with figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from pliss.io.atomic import atomic_directory, check_replaceable

HELP = ("Write a report of a RUN (and its MAPDIR): the Figure-1-like strip, the map before "
        "and after the CRF, and pliss eval's tables, as report.md with PNG figures.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sequence", metavar="SEQUENCE", help="Sequence with ground truth")
    parser.add_argument("run", metavar="RUN", help="RUN folder (pliss run)")
    parser.add_argument("mapdir", metavar="MAPDIR", nargs="?", help="map folder (pliss map)")
    parser.add_argument("--title", default=None,
                        help="the report's title (default: PLISS on the Sequence's name)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="report folder (report.md, strip.png, map.png, metrics.json); "
                             "an earlier report there is replaced once this one is complete")


def run(args: argparse.Namespace) -> int:
    from pliss.eval.report import write_report
    from pliss.pipeline.run_report import run_section

    out = Path(args.out)
    check_replaceable(out, "report.md")  # before the work, not after
    title = args.title or f"PLISS on {Path(args.sequence).resolve().name}"
    with atomic_directory(out, marker="report.md") as tmp:
        body, _ = run_section(args.sequence, args.run, tmp, map_dir=args.mapdir)
        what = (f"Sequence `{Path(args.sequence).resolve()}`, RUN `{Path(args.run).resolve()}`"
                + (f", map `{Path(args.mapdir).resolve()}`" if args.mapdir else "") + ".")
        write_report(tmp, [("What was scored", what), ("Results", body)], title=title)
    print(f"report: {out / 'report.md'}")
    return 0
