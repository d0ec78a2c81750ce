"""Scoring a RUN against its Sequence's ground truth: change points and frame labels.

Three kinds of run, told apart by their label names:

* **categorization** (trained on room categories, some of which the Sequence's
  ``label_names`` name; a trained category the recording never shows is simply never right):
  a discovered label (``new-*``) counts as
  ``transition``, as the paper labels "any frame not belonging to one of the known labels";
  so does the truth of a frame whose category the model was not trained on (the paper trains
  five categories and scores everything else as ``transition``; ``pliss train --untrained``);
* **place recognition** (trained on rooms, labels ``room-<id>``): the truth is the room;
  discovered labels are matched one-to-one to rooms (Hungarian);
* **unsupervised** (only discovered labels): the truth is the room, so a revisit must get the
  label of the first visit and two rooms of one category different labels (the paper's
  "distinct places"); labels are matched to rooms one-to-one (Hungarian).

Change points are scored twice: the filter's MAP segmentation of the whole run (kept in the
RUN's ``posterior.npz``), and as they fire online: frame ``t`` fires when its MAP segment
start ``t - r_t`` moves past the previous frame's, and the detection is that start. Truth:
frames where the category changes (``transition`` included), within ``margin`` frames
(the paper: 20).
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.eval.changepoints import match_changepoints
from pliss.eval.labels import clustering, frame_accuracy, hungarian_matching
from pliss.io.run import Run
from pliss.io.sequence import Sequence
from pliss.places.frames import NEW_PLACE_PREFIX, ROOM_LABEL_PREFIX, TRANSITION

MODES = ("categorization", "recognition", "unsupervised")


def run_mode(run: Run, sequence: Sequence) -> str:
    """Which kind of run ``run`` is (module docstring)."""
    trained = [n for n in run.label_names if not n.startswith(NEW_PLACE_PREFIX)]
    if not trained:
        return "unsupervised"
    if all(n.startswith(ROOM_LABEL_PREFIX) for n in trained):
        return "recognition"
    # A model may know categories this recording never shows (its frames labeled so count
    # wrong); one that shares none with it is of another vocabulary.
    # label_names is optional in sequence.json: then the categories labels.csv gives.
    known = set(sequence.label_names) or set(sequence.categories.astype(str).tolist())
    if not set(trained) & known:
        raise PlissInputError(
            f"none of the run's labels {sorted(trained)} is a category of the Sequence "
            f"{sorted(known)}; the model does not match this Sequence",
            source=str(sequence.path / "sequence.json"))
    return "categorization"


def as_transition_unless(categories: np.ndarray, known) -> np.ndarray:
    """``categories`` ``(T,)`` with every category outside ``known`` made ``transition``: what
    a model trained on ``known`` is scored against (the paper: "any frame not belonging to one
    of 5 known labels")."""
    return np.where(np.isin(categories, list(known)), categories, TRANSITION)


def online_changepoints(map_run_length: np.ndarray) -> np.ndarray:
    """Detected change points: the new segment starts of the online MAP run length."""
    map_run_length = np.asarray(map_run_length, dtype=np.int64)
    starts = np.arange(len(map_run_length)) - map_run_length
    detected, latest = [], 0
    for start in starts:
        if start > latest:
            detected.append(int(start))
            latest = start
    return np.array(detected, dtype=np.int64)


def check_run_frames(run: Run, sequence: Sequence) -> np.ndarray:
    """``run``'s frames, refused unless the RUN was made from ``sequence`` (its digest) and
    holds no more frames than it."""
    run.check_sequence(sequence)
    frames = run.frames  # 0, 1, 2, ... in order (read_run checks)
    if len(frames) > sequence.n_frames:
        raise PlissInputError(
            f"the run holds {len(frames)} frames, the Sequence {sequence.n_frames}; the run "
            f"was not made from this Sequence", source=str(sequence.path))
    return frames


def evaluate_labels(run: Run, sequence: Sequence, *, margin: int = 20,
                    segmentation=None, scored_frames: np.ndarray | None = None) -> dict:
    """Change-point counts, labeling accuracy and per-category accuracy of a run.

    ``segmentation`` (the filter's MAP change points of the whole run, ``posterior.npz``),
    when given, is what ``changepoints`` scores; the online detections are always scored
    too, as ``changepoints_online``. ``scored_frames`` ``(T,)`` bool, when given, restricts
    the frame labels' scores (accuracy, per category, discovered groups) to those frames
    (the frames a model was not trained on); change points are the whole stream's.

    Returns
    -------
    dict
        ``mode``, ``frames`` (scored; ``sequence_frames`` the Sequence's), ``complete``,
        ``changepoints`` (correct, false_positive, false_negative,
        percent, matched one-to-one, or None each with the reason in ``source`` when the
        run's lines carry no ``map_run_length``; ``as_the_paper``, the same counted as the
        PLISS paper words it, :func:`pliss.eval.changepoints.match_changepoints`; and the
        ``truth``/``detected`` frames), ``labeling_accuracy``,
        ``per_category`` (category -> accuracy over its frames), ``category_average`` (their
        mean, the paper's categorization figure: ``transition`` counts as one), ``mapping``
        (discovered
        label -> what it was matched to), ``untrained_as_transition`` (the Sequence's
        categories the model lacks, scored as ``transition``; categorization only) and, for
        unsupervised runs, ``discovered``: how the labels group the rooms
        (:func:`pliss.eval.labels.clustering`: labels, rooms, purity, inverse purity, the
        largest label's share of the frames).
    """
    sequence.require("labels.csv")
    frames = check_run_frames(run, sequence)
    n = len(frames)
    missing = int((run.map_run_length[:n] < 0).sum())  # read as -1: a change every frame
    chosen = np.ones(n, bool) if scored_frames is None else np.asarray(scored_frames, bool)[:n]
    mode = run_mode(run, sequence)
    categories = sequence.categories[:n].astype(str)
    rooms = np.array([f"{ROOM_LABEL_PREFIX}{int(r)}" for r in sequence.room_ids[:n]])
    predicted = run.labels.astype(str)
    mapping: dict = {}
    untrained: list[str] = []
    scored_categories = categories  # the categories the per-category table is over
    if mode == "categorization":
        scored = np.array([TRANSITION if p.startswith(NEW_PLACE_PREFIX) else p for p in predicted])
        untrained = sorted(set(categories) - set(run.label_names) - {TRANSITION})
        scored_categories = as_transition_unless(categories, run.label_names)
        truth = scored_categories
    else:
        truth = rooms
        keep = tuple(n for n in run.label_names if not n.startswith(NEW_PLACE_PREFIX))
        matching = hungarian_matching(rooms, predicted, keep=keep)
        mapping = {k: v for k, v in matching.mapping.items() if k not in keep}
        scored = np.array([matching.mapping.get(p, "\0unmatched") for p in predicted])
    correct = scored == truth
    # Over the categories the frames carry (label_names is optional in sequence.json).
    names = list(sequence.label_names) or sorted(set(scored_categories.tolist()))
    names += sorted(set(scored_categories.tolist()) - set(names))
    per_category = {name: float(correct[chosen & (scored_categories == name)].mean())
                    for name in names if (chosen & (scored_categories == name)).any()}
    true_cps = np.flatnonzero(categories[1:] != categories[:-1]) + 1
    online = online_changepoints(run.map_run_length)

    def scored_changepoints(detected, source: str) -> dict:
        if source == "online" and missing:
            return {"correct": None, "false_positive": None, "false_negative": None,
                    "percent": float("nan"), "margin": margin,
                    "source": f"online, not scored: {missing} of the run's {n} lines carry no "
                              "map_run_length", "truth": true_cps.tolist(), "detected": []}
        match = match_changepoints(true_cps, detected, margin=margin)
        paper = match_changepoints(true_cps, detected, margin=margin, one_to_one=False)
        return {**match.to_dict(), "margin": margin, "source": source,
                "as_the_paper": paper.to_dict(),
                "truth": true_cps.tolist(), "detected": [int(d) for d in detected]}

    report = {
        "mode": mode, "frames": n, "sequence_frames": sequence.n_frames,
        "complete": run.complete,
        "changepoints": (scored_changepoints(online, "online") if segmentation is None
                         else scored_changepoints(segmentation, "segmentation")),
        "changepoints_online": scored_changepoints(online, "online"),
        "labeling_accuracy": frame_accuracy(truth[chosen], scored[chosen]),
        "per_category": per_category,
        "category_average": (float(np.mean(list(per_category.values()))) if per_category
                             else float("nan")),
        "frames_scored": int(chosen.sum()),
        "mapping": mapping,
        "untrained_as_transition": untrained,
    }
    if mode == "unsupervised" and chosen.any():
        grouping = clustering(rooms[chosen], predicted[chosen])
        report["discovered"] = {
            "labels": grouping.n_labels, "rooms": grouping.n_truths, "purity": grouping.purity,
            "inverse_purity": grouping.inverse_purity, "largest_share": grouping.largest_share}
    return report
