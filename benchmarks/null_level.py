"""How often the novelty test rejects true visits of trained rooms: its real false-alarm rate.

The novelty thresholds are calibrated so that a segment drawn from a place's own model exceeds
them with probability ``significance`` at each test length (:mod:`pliss.places.novelty`). On a
real stream the test meets visits of the trained rooms themselves, whose frames are not draws
of the model: they show one part of the room, and their features are not the model's
independent counts. On the homes of ``benchmarks/experiments.py`` (same seeds, sizes and
models), this script tests every ground-truth visit of a trained room as the labeler tests a
segment (the segment's online estimate, the calibrated thresholds at each test length from 6
frames on), and reports the share of visits rejected by their own room's model, and by every
model (which makes a new place), at each length and at two test lengths in a row (the
labeler's rule), for the null of independent frames, the null whose frames share a view
(``--shared-views``) and the level of held-out training visits (``--heldout-null``).

Protocols: recognition (train on every third frame of a home, test on the others) and
categorization as the paper (leave one home out, the paper's five categories).

Usage: ``python benchmarks/null_level.py --preset easy --workdir W [--homes 6] [--kind sift]``
(about 5 minutes a preset with CENTRIST 3x3, the default kind, on one core; 15 with dense SIFT).
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from itertools import pairwise
from pathlib import Path

import numpy as np

from pliss.changepoint import DCMModel
from pliss.eval.runs import as_transition_unless
from pliss.features import KINDS
from pliss.places.bootstrap import DEFAULT_LENGTHS
from pliss.places.frames import thin_histograms
from pliss.places.labeler import DEFAULT_MIN_SEGMENT
from pliss.places.models import DEFAULT_PRIOR_STRENGTH
from pliss.places.novelty import statistic

_spec = importlib.util.spec_from_file_location("experiments",
                                               Path(__file__).with_name("experiments.py"))
experiments = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(experiments)

TEST_LENGTHS = tuple(m for m in DEFAULT_LENGTHS if m >= DEFAULT_MIN_SEGMENT)
IN_A_ROW = "two test lengths in a row"


def visit_rejections(places, histograms, truth, *, seed=0) -> dict:
    """Visits of trained labels rejected by their own label's calibrated test.

    Parameters
    ----------
    places : PlaceModels
        With thresholds (:func:`pliss.places.novelty.calibrate_places`).
    histograms : (T, D) int
        The test stream.
    truth : (T,) str
        Its true labels; runs of one trained label are the visits tested.

    Returns
    -------
    dict
        ``{length: [rejected, rejected by every model, tested]}`` for each test length reached
        by a visit, and ``IN_A_ROW`` the same over all visits of at least two test lengths:
        rejected by the room's own model, and by every model (the labeler's decision).
    """
    segments = DCMModel(alpha0=places.alpha0, prior_strength=DEFAULT_PRIOR_STRENGTH)
    thinned = thin_histograms(histograms, places.max_total, seed)
    truth = np.asarray(truth).astype(str)
    counts = {m: [0, 0, 0] for m in (*TEST_LENGTHS, IN_A_ROW)}
    thresholds = {m: np.array([np.interp(m, places.threshold_lengths, row)
                               for row in places.thresholds]) for m in TEST_LENGTHS}
    starts = np.flatnonzero(np.r_[True, truth[1:] != truth[:-1], True])
    for start, end in pairwise(starts):
        if truth[start] not in places.names:
            continue
        label = places.names.index(truth[start])
        state, outcomes = segments.prior_state(), []
        for length, row in enumerate(thinned[start:min(end, start + TEST_LENGTHS[-1])], 1):
            state = segments.update(state, row[None, :])
            if length in TEST_LENGTHS:
                rejected = statistic(segments, state, 0, places.alphas) > thresholds[length]
                outcomes.append((bool(rejected[label]), bool(rejected.all())))
                for rule, outcome in enumerate(outcomes[-1]):
                    counts[length][rule] += outcome
                counts[length][2] += 1
        if len(outcomes) >= 2:
            for rule in (0, 1):
                counts[IN_A_ROW][rule] += any(a[rule] and b[rule] for a, b in pairwise(outcomes))
            counts[IN_A_ROW][2] += 1
    return {key: value for key, value in counts.items() if value[2]}


def add(total: dict, counts: dict) -> None:
    for key, value in counts.items():
        total[key] = [a + b for a, b in zip(total.get(key, [0, 0, 0]), value, strict=True)]


NULLS = {"independent frames": {}, "shared views": {"shared_views": True},
         "held-out level": {"heldout_null": True}}
"""The nulls compared: ``experiments.trained``'s options for each."""


def calibrated(train_h, train_t, args, null, groups=None):
    return experiments.trained(train_h, train_t, replicates=args.replicates, seed=args.seed,
                               significance=args.significance, groups=groups, **NULLS[null])


def recognition(data, args, null) -> dict:
    total: dict = {}
    for histograms, _, rooms in data:
        test = np.ones(len(histograms), dtype=bool)
        test[::3] = False
        places = calibrated(histograms[::3], rooms[::3], args, null)
        add(total, visit_rejections(places, histograms[test], rooms[test], seed=args.seed))
    return total


def categorization(data, args, null) -> dict:
    total: dict = {}
    paper = experiments.PAPER_CATEGORIES
    for k, (histograms, categories, _) in enumerate(data):
        train_h, train_c, homes = experiments.other_homes(data, k)
        places = calibrated(train_h, as_transition_unless(train_c, paper), args, null,
                            groups=homes)
        add(total, visit_rejections(places, histograms, as_transition_unless(categories, paper),
                                    seed=args.seed))
    return total


def print_table(results: dict, significance: float) -> None:
    print("| visits rejected: by their own room's test / by every room's (a new place) | "
          + " | ".join(results) + " |")
    print("|---|" + "---|" * len(results))
    for key in (*TEST_LENGTHS, IN_A_ROW):
        cells = [f"{100 * r[key][0] / r[key][2]:.0f} / {100 * r[key][1] / r[key][2]:.0f} % "
                 f"of {r[key][2]}" if key in r else "-" for r in results.values()]
        name = f"at {key} frames" if isinstance(key, int) else f"at {key}"
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"\n(calibrated for {100 * significance:g} % at each length)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    experiments.add_home_options(parser)
    parser.add_argument("--nulls", default=",".join(NULLS),
                        help=f"comma-separated, of {', '.join(NULLS)} (default: all)")
    args = parser.parse_args()
    unknown = set(args.nulls.split(",")) - set(NULLS)
    if unknown:
        parser.error(f"--nulls: unknown {', '.join(sorted(unknown))}; expected of "
                     f"{', '.join(NULLS)}")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        data = experiments.studied_homes(Path(args.workdir or tmp), args)
        results = {}
        for name, protocol in (("recognition", recognition),
                               ("categorization as the paper", categorization)):
            for null in args.nulls.split(","):
                results[f"{name}, {null}"] = protocol(data, args, null)
    print(f"## preset {args.preset}: {len(data)} homes, {KINDS[args.kind].summary}\n")
    print_table(results, args.significance)
    print(f"\n({time.perf_counter() - start:.0f} s; {vars(args)})")


if __name__ == "__main__":
    main()
