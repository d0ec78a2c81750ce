"""``pliss demo``: train, run, map and evaluate on small synthetic homes; write a report."""

from __future__ import annotations

import argparse

from pliss.cli._options import add_particles, add_seed, particle_count
from pliss.cli.types import positive_int


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="demo-out", metavar="DIR",
                        help="output folder (default demo-out)")
    parser.add_argument("--frames", type=positive_int, default=None,
                        help="frames per home (default: one whole tour, about 250-300)")
    parser.add_argument("--width", type=positive_int, default=160,
                        help="frame width in pixels (default 160)")
    parser.add_argument("--height", type=positive_int, default=120,
                        help="frame height in pixels (default 120)")
    add_particles(parser, default=50)
    add_seed(parser, "the homes, their rendering and the runs")


def run(args: argparse.Namespace) -> int:
    from pliss.pipeline.demo import demo

    path = demo(args.out, frames=args.frames, width=args.width, height=args.height,
                particles=particle_count(args), seed=args.seed)
    print(f"report: {path}")
    return 0
