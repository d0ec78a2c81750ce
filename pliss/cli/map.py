"""``pliss map``: label a Sequence's map from per-frame label distributions."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from pliss.cli.types import (
    finite_number,
    non_negative_int,
    number_in,
    positive_number,
)
from pliss.errors import PlissInputError
from pliss.io.atomic import check_replaceable
from pliss.io.run import read_run
from pliss.io.sequence import Sequence
from pliss.maps.accumulate import MAX_RANGE_POWER
from pliss.maps.alpha_expansion import BACKENDS
from pliss.maps.crf import MAX_PAIRWISE_COST, UNVIEWED, read_adjacency
from pliss.maps.distributions import drop_labels, oracle_distributions
from pliss.maps.label_map import SENSORS, grid_accuracy, label_map
from pliss.maps.outputs import occupied_cells, report_categories, write_outputs
from pliss.maps.regions import DEFAULT_DOOR_WIDTH
from pliss.maps.viewed_laser import SMOOTHING
from pliss.validation import as_generator


def add_range_power(parser: argparse.ArgumentParser) -> None:
    """``--range-power P`` (``label_map(range_power=)``; also ``benchmarks/experiments.py``'s)."""
    parser.add_argument("--range-power", default=0.0, metavar="P",
                        type=number_in(0.0, MAX_RANGE_POWER, closed_low=True, closed_high=True),
                        help="weigh a viewed cell r m from the camera by min(1, r^-P): a frame "
                             "says less about what it sees far off (2: as its image share "
                             "falls; default 0, the paper's: every viewed cell alike)")


def add_by_region(parser: argparse.ArgumentParser) -> None:
    """``--by-region`` and ``--door-width M`` (``label_map(by_region=, door_width=)``; also
    ``benchmarks/experiments.py``'s)."""
    parser.add_argument("--by-region", action="store_true",
                        help="read the labeled map by the map's regions (its free space split "
                             "at door-wide openings): the cells of each take the label most of "
                             "its viewed cells have (an extension; needs map.yaml)")
    parser.add_argument("--door-width", type=positive_number, default=None, metavar="M",
                        help="with --by-region, an opening at most M m wide separates two "
                             f"regions (default {DEFAULT_DOOR_WIDTH:g})")


def door_width_of(args: argparse.Namespace) -> float:
    """The door width :func:`add_by_region`'s options ask for, refused without
    ``--by-region``."""
    if args.door_width is not None and not args.by_region:
        raise PlissInputError("--door-width: only with --by-region")
    return DEFAULT_DOOR_WIDTH if args.door_width is None else args.door_width


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sequence", metavar="SEQUENCE", help="Sequence folder")
    parser.add_argument("run", metavar="RUN", nargs="?",
                        help="RUN folder of per-frame label distributions (pliss run)")
    parser.add_argument("--oracle-labels", action="store_true",
                        help="use the Sequence's ground truth instead of a RUN")
    parser.add_argument("--noise", type=number_in(0.0, 1.0, closed_low=True, closed_high=True),
                        default=0.0, metavar="P",
                        help="with --oracle-labels: replace each frame's distribution, with "
                             "probability P, by certainty in a random wrong label")
    parser.add_argument("--seed", type=non_negative_int, default=None,
                        help="with --oracle-labels: seed of the corruption (default 0)")
    parser.add_argument("--sensor", choices=SENSORS, default="laser",
                        help="viewed-area model: laser ray tracing (default), vslam (the paper's "
                             "trapezium from the visible features) or vslam-fan (wedges "
                             "reaching the visible features, which follow the walls)")
    parser.add_argument("--smoothing", choices=SMOOTHING, default="median",
                        help="laser scan smoothing over the 5° window (default median)")
    parser.add_argument("--by-segments", action="store_true",
                        help="read the finished RUN by segments: every frame takes the labels "
                             "its whole segment of the MAP segmentation was given, not its "
                             "online ones")
    parser.add_argument("--drop-label", action="append", default=[], metavar="NAME",
                        help="leave a label out of the map (e.g. transition; a shell pattern "
                             "such as 'new-*' drops the places a run found, if any); each "
                             "frame's distribution is renormalised over the rest, frames with "
                             "nothing left are left out and counted (repeatable)")
    parser.add_argument("--no-crf", action="store_true", help="accumulate only, no CRF")
    add_by_region(parser)
    parser.add_argument("--smoothness", default=1.0, metavar="W",
                        type=number_in(0.0, MAX_PAIRWISE_COST, closed_low=True, closed_high=True),
                        help="weight of the CRF's pairwise term (default 1)")
    parser.add_argument("--adjacency", metavar="FILE",
                        help="CSV label-adjacency cost matrix with label names as header and "
                             "first column (default Potts)")
    parser.add_argument("--unviewed", choices=UNVIEWED, default="exclude",
                        help="unviewed cells: left out (default) or joined with a uniform term")
    parser.add_argument("--backend", choices=BACKENDS, default="auto",
                        help="max-flow backend (auto: PyMaxflow if installed, else SciPy)")
    parser.add_argument("--time-offset", type=finite_number, default=0.0, metavar="S",
                        help="laser-camera time offset in seconds (default 0)")
    parser.add_argument("--max-range", type=positive_number, default=6.0, metavar="M",
                        help="viewed-area range / trapezium distance threshold (default 6 m)")
    parser.add_argument("--max-height", type=positive_number, default=2.5, metavar="M",
                        help="trapezium height threshold (default 2.5 m)")
    add_range_power(parser)
    parser.add_argument("--resolution", type=positive_number, default=None, metavar="M",
                        help="label-grid cell side, a whole multiple of the map's "
                             "(default the map's; the paper uses 0.2 m)")
    parser.add_argument("--out", required=True, metavar="MAPDIR", help="output folder")


def _check_time_offset(offset: float, sequence: Sequence) -> None:
    """An offset longer than the recording takes every frame past its poses (each would
    take an end pose); a one-instant recording holds its pose whatever the offset."""
    times = sequence.times
    duration = float(times[-1] - times[0]) if len(times) else 0.0
    if duration > 0 and abs(offset) > duration:
        raise PlissInputError(f"--time-offset: {offset:g} s shifts every frame outside the "
                              f"recording's poses ({duration:g} s long); expected an offset "
                              f"shorter than that (a laser-camera lag is a fraction of a second)")


def run(args: argparse.Namespace) -> int:
    check_replaceable(Path(args.out), "report.json")  # before the map's work, not after
    sequence = Sequence(args.sequence)
    report: dict = {"sequence": str(sequence.path.resolve()), "sequence_digest": sequence.digest}
    if args.oracle_labels == (args.run is not None):
        raise PlissInputError("give either RUN or --oracle-labels (exactly one)")
    door_width = door_width_of(args)
    if args.by_region and not sequence.has("map.yaml"):
        raise PlissInputError("--by-region: the map's regions come from its occupancy map, "
                              "and the Sequence has no map.yaml", source=str(sequence.path))
    if args.oracle_labels and args.by_segments:
        raise PlissInputError("--by-segments: only with a RUN, not with --oracle-labels")
    if args.oracle_labels:
        noise, seed = args.noise, 0 if args.seed is None else args.seed
        distributions, frames, names, left_out = oracle_distributions(
            sequence, noise=noise, rng=as_generator(seed)
        )
        report.update({"source": "oracle", "noise": noise, "seed": seed,
                       "frames_left_out": left_out})
    else:
        for option, given in (("--noise", args.noise), ("--seed", args.seed is not None)):
            if given:  # a RUN's map draws nothing at random
                raise PlissInputError(f"{option}: only with --oracle-labels")
        if args.by_segments:
            from pliss.pipeline.online import read_run_by_segments

            recorded = read_run_by_segments(args.run)
        else:
            recorded = read_run(args.run)
        recorded.check_sequence(sequence)
        distributions, frames = recorded.probabilities, recorded.frames
        names = recorded.label_names
        report.update({"source": str(Path(args.run).resolve()), "by_segments": args.by_segments,
                       "run_digest": recorded.digest, "run_complete": recorded.complete,
                       "torn_lines": recorded.torn_lines})
    if args.drop_label:
        distributions, frames, names, emptied, gone = drop_labels(
            distributions, frames, names, args.drop_label)
        report.update({"dropped_labels": gone,
                       "frames_left_out_by_drop": emptied})
    adjacency = read_adjacency(args.adjacency, names) if args.adjacency else None
    _check_time_offset(args.time_offset, sequence)
    result = label_map(
        sequence, distributions, names, frames=frames, sensor=args.sensor, crf=not args.no_crf,
        smoothness=args.smoothness, adjacency=adjacency, unviewed=args.unviewed,
        backend=args.backend, time_offset=args.time_offset, max_range=args.max_range,
        range_power=args.range_power, by_region=args.by_region, door_width=door_width,
        max_height=args.max_height, resolution=args.resolution, smoothing=args.smoothing,
    )
    report["range_power"] = args.range_power
    report["by_region"] = args.by_region
    if args.by_region:
        # How many rooms the map was read by: 0 (nothing read) when no space is wider than
        # the door width, 1 when no opening is narrower.
        viewed_regions = result.regions[(result.view_counts > 0) & (result.regions > 0)]
        report["door_width"] = door_width
        report["n_regions"] = int(np.unique(viewed_regions).size)
    truth = sequence.label_grid if sequence.has("label_grid.npz") else None
    if truth is not None and not set(names) & set(truth.names):
        # Discovered labels (new-1, ...) name no ground-truth category: a direct comparison
        # would read 0 %; `pliss eval` matches them to the rooms first.
        report["accuracy_note"] = "labels are not ground-truth categories; see pliss eval"
        truth = None
    if truth is not None:
        viewed = result.view_counts > 0
        report["accuracy_accumulated"] = grid_accuracy(
            result.accumulated_labels, names, truth, mask=viewed, geometry=result.geometry)
        report["accuracy"] = grid_accuracy(result.labels, names, truth, mask=viewed,
                                           geometry=result.geometry)
    report = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in report.items()}
    write_outputs(result, args.out, report=report,
                  occupied=occupied_cells(sequence, result.geometry),
                  categories=report_categories(sequence))
    line = f"{args.out}: {int((result.view_counts > 0).sum())} cells viewed"
    if result.energy_after is not None:
        line += f", CRF energy {result.energy_before:.1f} -> {result.energy_after:.1f}"
    if "accuracy" in report and report["accuracy"] is not None:
        line += f", accuracy {report['accuracy_accumulated']:.3f} -> {report['accuracy']:.3f}"
    if "accuracy_note" in report:
        line += f" ({report['accuracy_note']})"
    if args.by_region:
        line += f", read by {report['n_regions']} regions"
    if report.get("run_complete") is False:
        line += f" (run incomplete: {len(frames)} of {sequence.n_frames} frames mapped)"
    if result.n_frames_without_pose:
        line += (f" ({result.n_frames_without_pose} of {result.n_frames} frames left out: no "
                 f"pose)")
    print(line)
    return 0
