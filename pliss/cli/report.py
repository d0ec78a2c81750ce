"""``pliss report``: a RUN (and its map) against ground truth, as ``report.md`` with figures;
a Sequence without ground truth (a real recording) gets the figures and what the run found."""

from __future__ import annotations

import argparse
from pathlib import Path

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_directory, check_replaceable

REPORT_FILES = ("report.md", "strip.png", "map.png", "metrics.json")
"""What a report folder holds."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sequence", metavar="SEQUENCE",
                        help="Sequence (scored when it has labels.csv, its map when it "
                             "has label_grid.npz too)")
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
    # Replaced whole, so only an earlier report's own files may be there (a demo's folder
    # holds a report.md beside its homes, model and runs).
    others = sorted(p.name for p in out.iterdir() if p.name not in REPORT_FILES) \
        if out.is_dir() else []
    if others:
        raise PlissInputError(f"--out: the folder holds more than a report ({', '.join(others[:5])}"
                              f"{', ...' if len(others) > 5 else ''}), and a report replaces its "
                              "folder whole; give a new folder", source=str(out))
    title = args.title or f"PLISS on {Path(args.sequence).resolve().name}"
    with atomic_directory(out, marker="report.md") as tmp:
        body, report = run_section(args.sequence, args.run, tmp, map_dir=args.mapdir)
        what = (f"Sequence `{Path(args.sequence).resolve()}`, RUN `{Path(args.run).resolve()}`"
                + (f", map `{Path(args.mapdir).resolve()}`" if args.mapdir else "") + ".")
        scored = report["mode"] != "no ground truth"
        write_report(tmp, [("What was scored" if scored else "What was run (no ground truth)",
                            what), ("Results", body)], title=title)
    print(f"report: {out / 'report.md'}")
    return 0
