"""Where recognition and categorization accuracy is lost (experiments 2 and 3, as the paper).

On the homes of ``benchmarks/experiments.py`` (same seeds, sizes and models), each trained
place model set labels the test frames in several ways, from a frame on its own to the true
room visits, beside PLISS online with and without its novelty test:

- each frame alone: the trained model of maximum DCM likelihood (with ``--views``, of its
  places' mixture of views, as the labeler scores them);
- each true visit, so far: a ground-truth room visit as one segment, each frame labeled by the
  product of the likelihoods of the visit's frames up to it (PLISS with a perfect, immediate
  segmentation);
- each true visit, whole: the same over the whole visit (offline);
- PLISS online: the labeler as the experiments run it;
- PLISS online, novelty test off: the same labeler, but no place is ever discovered;
- PLISS segments, read after the run: each segment of the filter's final MAP segmentation
  labeled by the product of its frames' likelihoods under the trained models;
- PLISS online, read by segments: the online run read by the same segmentation, every frame
  of a segment taking the labeling recorded at its end (:mod:`pliss.places.segments`, what
  ``pliss eval`` reports as ``by_segments``; discovered places included).

Accuracy is over the frames whose truth is a trained label (all frames in recognition, the
five categories' frames in categorization); untrained frames (corridors and doorways under
the paper's protocol) are correct only when PLISS labels them a new place, reported apart.
For PLISS online the errors on trained frames are split into frames labeled a new place and
frames labeled another trained place, and the new places created are counted with the share
whose segment, when created, spanned more than one room visit.

In categorization the trained frames are also split by how many of their room's two main
surfaces (wall, floor) were drawn from the category's signature family (``sequence.json``'s
``render`` block, :func:`simworld.render.materials.signature`): 2, 1 or 0, the rooms another
home's rooms can teach and those they cannot.

A third block, recognition with one room untrained, measures the other side of the novelty
test: in each home the room with the most frames gets no model, so its frames are correct only
when PLISS labels them a new place (matched one-to-one to rooms, as experiment 2 scores).

Usage: ``python benchmarks/losses.py --preset easy --workdir W [--homes 6] [--kind sift]
[--blocks recognition,categorization,untrained] [--shared-views] [--heldout-null]
[--model-choice --likelihood-power P]``
(the homes are generated into ``W`` unless already there; on one core about 15 minutes a
preset with CENTRIST 3x3, the default kind, and 20-35 with dense SIFT).
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from pathlib import Path

import numpy as np

from pliss.changepoint.polya import dcm_log_pmf_sparse
from pliss.cli.types import positive_int
from pliss.eval.runs import as_transition_unless
from pliss.features import KINDS
from pliss.io import Sequence
from pliss.places import PlaceLabeler
from pliss.places.frames import thin_histograms
from pliss.places.mixture import ViewMixture

# The experiments' own homes and models, loaded by path.
_spec = importlib.util.spec_from_file_location("experiments",
                                               Path(__file__).with_name("experiments.py"))
experiments = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(experiments)


class ClosedSetLabeler(PlaceLabeler):
    """The labeler with its novelty test switched off: only the trained places are labels."""

    def _all_rejected(self, index: int, length: int) -> bool:
        return False


def visits(truth: np.ndarray) -> np.ndarray:
    """Id of the unbroken run of one truth label each frame belongs to."""
    return np.concatenate([[0], np.cumsum(truth[1:] != truth[:-1])])


def segment_labels(log_likelihoods: np.ndarray, segment_ids: np.ndarray, *, causal: bool):
    """Index of the best label per frame from the summed log likelihoods of its segment."""
    out = np.empty(len(segment_ids), dtype=np.int64)
    for s in np.unique(segment_ids):
        rows = np.flatnonzero(segment_ids == s)
        sums = np.cumsum(log_likelihoods[rows], axis=0)
        out[rows] = sums.argmax(axis=1) if causal else sums[-1].argmax()
    return out


def signature_surfaces(path: Path) -> np.ndarray:
    """Per frame of the Sequence at ``path``, how many of its room's wall and floor were drawn
    from its category's signature family (0-2; -1 outside every room)."""
    from simworld.render.materials import signature  # the harness, imported when used

    sequence = Sequence(path)
    if "render" not in sequence.meta:
        raise SystemExit(f"{path}: sequence.json has no render block (rendered before it was "
                         "recorded; generate the homes again into another --workdir)")
    categories = {room["id"]: room["category"] for room in sequence.rooms}
    drawn = {m["room_id"]: m for m in sequence.meta["render"]["materials"]}
    if set(drawn) != set(categories):
        raise SystemExit(f"{path}: the render block's rooms {sorted(drawn)} are not those of "
                         f"rooms.geojson, {sorted(categories)}")
    count = {}
    for room, families in drawn.items():
        wanted = [signature(categories[room], s) for s in ("wall", "floor")]
        count[room] = sum(w is not None and families[s] == w
                          for s, w in zip(("wall", "floor"), wanted, strict=True))
    return np.array([count.get(int(r), -1) for r in sequence.room_ids])


def one_test(train_h, train_t, test_h, test_t, test_rooms, args, groups=None,
             test_looks=None) -> dict:
    """Counts of correct frames per labeling for one trained model set and one test stream
    (``groups``: the home of each training frame; ``test_looks``: each test frame's
    :func:`signature_surfaces`, which adds counts keyed ``(labeling, surfaces)``)."""
    places = experiments.trained(train_h, train_t, replicates=args.replicates, seed=args.seed,
                                 significance=args.significance, groups=groups,
                                 **experiments.null_options(args))
    options = experiments.segment_options(args)
    names = np.array(places.names)
    known = np.isin(test_t, names)
    thinned = thin_histograms(test_h, places.max_total, args.seed)
    # The frames' likelihoods as the labeler scores them: by the places' views with --views.
    mixture = ViewMixture.of(places)
    frame_loglik = ((lambda row: dcm_log_pmf_sparse(row, places.alphas)) if mixture is None
                    else mixture.log_likelihood)
    loglik = np.array([frame_loglik(row) for row in thinned])
    counts = {"trained frames": int(known.sum()), "untrained frames": int((~known).sum())}

    def score(name, labels):
        right = labels[known] == test_t[known]
        counts[name] = int(right.sum())
        for surfaces in () if test_looks is None else range(3):
            counts[name, surfaces] = int(right[test_looks[known] == surfaces].sum())

    for surfaces in () if test_looks is None else range(3):
        counts["trained frames", surfaces] = int((test_looks[known] == surfaces).sum())

    score("each frame alone", names[loglik.argmax(axis=1)])
    score("each true visit, so far", names[segment_labels(loglik, visits(test_rooms),
                                                          causal=True)])
    score("each true visit, whole", names[segment_labels(loglik, visits(test_rooms),
                                                         causal=False)])
    labels, changepoints, results = experiments.label_stream(
        test_h, places=places, particles=args.particles, replicates=args.replicates,
        seed=args.seed, keep=True, significance=args.significance, shared_views=args.shared_views,
        heldout_null=args.heldout_null, **options)
    score("PLISS online", labels)
    new = np.char.startswith(labels.astype(str), "new-")
    counts["trained frames labeled new"] = int((known & new).sum())
    counts["trained frames labeled another trained place"] = int(
        (known & ~new & (labels != test_t)).sum())
    counts["untrained frames labeled new"] = int((~known & new).sum())
    created = [k for k, r in enumerate(results) if r.new_place]
    counts["new places created"] = len(created)
    counts["created spanning two visits"] = sum(
        len(set(test_rooms[k - results[k].map_run_length:k + 1])) > 1 for k in created)
    closed = ClosedSetLabeler(places=places, n_particles=args.particles,
                              significance=args.significance,
                              calibration_replicates=args.replicates, rng=args.seed, **options)
    score("PLISS online, novelty test off", np.array([closed.update(h).label for h in test_h]))
    edges = np.zeros(len(test_t), dtype=np.int64)
    edges[[int(c) for c in changepoints if 0 < c < len(test_t)]] = 1
    score("PLISS segments, read after the run",
          names[segment_labels(loglik, np.cumsum(edges), causal=False)])
    read = experiments.by_segments(labels, changepoints, results)
    score("PLISS online, read by segments", read)
    counts["untrained frames labeled new, read by segments"] = int(
        (~known & np.char.startswith(read.astype(str), "new-")).sum())
    return counts


def add(total: dict, counts: dict) -> None:
    for key, value in counts.items():
        total[key] = total.get(key, 0) + value


def recognition(data, args) -> dict:
    total: dict = {}
    for histograms, _, rooms in data:
        test = np.ones(len(histograms), dtype=bool)
        test[::3] = False
        add(total, one_test(histograms[::3], rooms[::3], histograms[test], rooms[test],
                            rooms[test], args))
    return total


def recognition_one_untrained(data, args) -> dict:
    """Recognition with the room of the most frames of each home left untrained."""
    total: dict = {}
    for histograms, _, rooms in data:
        names, counts = np.unique(rooms, return_counts=True)
        train = np.zeros(len(histograms), dtype=bool)
        train[::3] = True
        fitted = train & (rooms != names[np.argmax(counts)])
        add(total, one_test(histograms[fitted], rooms[fitted], histograms[~train], rooms[~train],
                            rooms[~train], args))
    return total


def categorization(data, args, looks) -> dict:
    """Leave-one-home-out categorization as the paper (``looks``: per home, its frames'
    :func:`signature_surfaces`)."""
    total: dict = {}
    paper = experiments.PAPER_CATEGORIES
    for k, (histograms, categories, rooms) in enumerate(data):
        train_h, train_c, homes = experiments.other_homes(data, k)
        train_t = as_transition_unless(train_c, paper)
        add(total, one_test(train_h, train_t, histograms,
                            as_transition_unless(categories, paper), rooms, args, groups=homes,
                            test_looks=looks[k]))
    return total


BLOCK_NAMES = {"recognition": "recognition", "categorization": "categorization as the paper",
               "untrained": "recognition, one room untrained"}
ROWS = ("each frame alone", "each true visit, so far", "each true visit, whole", "PLISS online",
        "PLISS online, novelty test off", "PLISS segments, read after the run",
        "PLISS online, read by segments")


def print_tables(results: dict) -> None:
    print("| labeling | " + " | ".join(results) + " |")
    print("|---|" + "---|" * len(results))
    for row in ROWS:
        cells = [f"{100 * r[row] / r['trained frames']:.1f} %" for r in results.values()]
        print(f"| {row} | " + " | ".join(cells) + " |")
    print()
    for name, r in results.items():
        if ("trained frames", 2) in r:
            print_by_signature(name, r)
        untrained = (f"; untrained frames labeled new {r['untrained frames labeled new']} of "
                     f"{r['untrained frames']} (read by segments "
                     f"{r['untrained frames labeled new, read by segments']})"
                     if r["untrained frames"] else "")
        print(f"{name}, PLISS online: of {r['trained frames']} trained frames "
              f"{r['trained frames labeled new']} labeled new and "
              f"{r['trained frames labeled another trained place']} another trained place"
              f"{untrained}; {r['new places created']} new places created, "
              f"{r['created spanning two visits']} of them from a segment spanning two visits")


def print_by_signature(name: str, r: dict) -> None:
    """The rows of ``name`` split by :func:`signature_surfaces` of the frames' rooms."""
    frames = {s: r["trained frames", s] for s in (2, 1, 0)}
    print(f"| {name}: rooms with ... of wall and floor their category's signature | "
          + " | ".join(f"{s} of 2 ({n} frames)" for s, n in frames.items()) + " |")
    print("|---|---|---|---|")
    for row in ROWS:
        cells = [f"{100 * r[row, s] / n:.1f} %" if n else "-" for s, n in frames.items()]
        print(f"| {row} | " + " | ".join(cells) + " |")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    experiments.add_home_options(parser)
    parser.add_argument("--particles", type=positive_int, default=100)
    parser.add_argument("--shared-views", action="store_true",
                        help="novelty test calibrated for segments whose frames share a view")
    parser.add_argument("--heldout-null", action="store_true",
                        help="novelty test at the level of held-out training visits")
    experiments.add_segment_options(parser)
    parser.add_argument("--blocks", type=lambda text: text.split(","),
                        default=list(BLOCK_NAMES), metavar="LIST",
                        help="comma-separated blocks: " + ", ".join(BLOCK_NAMES))
    args = parser.parse_args()
    unknown = sorted(set(args.blocks) - set(BLOCK_NAMES))
    if unknown:
        parser.error(f"--blocks: unknown {unknown}; expected some of {list(BLOCK_NAMES)}")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        paths = experiments.studied_paths(Path(args.workdir or tmp), args)
        # Read before any block runs, so a Sequence without a render block stops it at once.
        looks = ([signature_surfaces(p) for p in paths] if "categorization" in args.blocks
                 else None)
        data = experiments.home_data(paths, args.kind, args.seed)
        blocks = {"recognition": recognition, "untrained": recognition_one_untrained,
                  "categorization": lambda data, args: categorization(data, args, looks)}
        results = {BLOCK_NAMES[name]: blocks[name](data, args) for name in args.blocks}
    print(f"## preset {args.preset}: {len(data)} homes, {KINDS[args.kind].summary}\n")
    print_tables(results)
    print(f"\n({time.perf_counter() - start:.0f} s; {vars(args)})")


if __name__ == "__main__":
    main()
