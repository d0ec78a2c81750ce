"""The maps of experiment 4 (map labeling paper VI), scored: each held-out home's PLISS
distributions mapped by every viewed-area sensor with and without the CRF beside the
trajectory-only baseline, and the glass office's frame distributions made from the rendered
ground truth. Loaded by ``benchmarks/experiments.py``."""

from __future__ import annotations

import numpy as np

from pliss.eval.maps import room_mask
from pliss.io.sequence import Sequence
from pliss.maps.baseline import trajectory_baseline
from pliss.maps.label_map import grid_accuracy, label_map


def counted_wrong_if_unlabeled(labels, names, truth, mask) -> float:
    """Accuracy over ``mask`` where a cell left unlabeled counts as wrong (the baseline's)."""
    labels = np.where(mask & (labels < 0), len(names), labels)
    return 100 * grid_accuracy(labels, (*names, "\0none"), truth, mask=mask)


def map_scores(sequence: Sequence, distributions, names, sensor: str) -> dict:
    """One run's map by ``sensor``: accuracy over the viewed cells with the CRF, with
    accumulation alone and the trajectory baseline's, %. ``distributions`` ``(T, L)`` are the
    run's per-frame label distributions over ``names`` (rows summing to 0: frames labeled no
    trained category, left out)."""
    totals = distributions.sum(axis=1)
    rows = totals > 1e-9
    frames = np.flatnonzero(rows)
    distributions = distributions[rows] / totals[rows, None]
    result = label_map(sequence, distributions, names, frames=frames, sensor=sensor)
    truth = sequence.label_grid
    viewed = result.view_counts > 0
    baseline = trajectory_baseline(sequence.poses[frames], distributions,
                                   result.geometry).labels()
    return {
        "crf": 100 * grid_accuracy(result.labels, names, truth, mask=viewed),
        "no_crf": 100 * grid_accuracy(result.accumulated_labels, names, truth, mask=viewed),
        "baseline": counted_wrong_if_unlabeled(baseline, names, truth, viewed),
    }


def experiment_maps(homes, outputs) -> dict:
    """Per sensor, a table cell: :func:`map_scores` averaged over the homes whose run labeled
    a trained category. ``homes``: the Sequences' paths; ``outputs``: per home, the trained
    names ``(L,)`` and the run's distributions ``(T, L)`` over them."""
    scores = {}
    for sensor in ("laser", "vslam", "vslam-fan"):
        rows = [map_scores(Sequence(path), d, names, sensor)
                for path, (names, d) in zip(homes, outputs, strict=True) if d.sum() > 1e-9]
        cell = " / ".join(f"{np.mean([r[k] for r in rows]):.1f}" for k in rows[0]) if rows else ""
        scores[sensor] = ("none: no frame labeled a trained category" if not rows else cell + (
            "" if len(rows) == len(homes) else f" ({len(rows)} of {len(homes)} homes mapped)"))
    return scores


def viewed_distributions(sequence: Sequence, *, noise: float, seed: int):
    """Per-frame shares of the pixels showing each room category (every room's category,
    entered or not), with ``noise`` of the frames replaced by certainty in a wrong one."""
    rooms = sequence.rooms
    names = tuple(sorted({room["category"] for room in rooms}))
    category = {int(room["id"]): names.index(room["category"]) for room in rooms}
    fractions, room_ids = sequence.viewed
    distributions = np.zeros((sequence.n_frames, len(names)))
    for r, room_id in enumerate(room_ids):
        distributions[:, category[int(room_id)]] += fractions[:, r]
    frames = np.flatnonzero(distributions.sum(axis=1) > 0)
    distributions = distributions[frames] / distributions[frames].sum(axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    hit = np.flatnonzero(rng.random(len(frames)) < noise)
    wrong = (distributions[hit].argmax(axis=1) + rng.integers(1, len(names), hit.size)) \
        % len(names)
    distributions[hit] = 0.0
    distributions[hit, wrong] = 1.0
    return distributions, frames, names


def glass_scores(sequence: Sequence, *, noise: float, seed: int) -> dict:
    """The glass office's never-entered rooms mapped from :func:`viewed_distributions` with
    the laser viewed area: viewed cells, accuracy with the CRF and the baseline's, %."""
    distributions, frames, names = viewed_distributions(sequence, noise=noise, seed=seed)
    result = label_map(sequence, distributions, names, frames=frames, sensor="laser")
    truth = sequence.label_grid
    unentered = np.zeros(truth.labels.shape, bool)
    for room in sequence.rooms:
        if room.get("enterable", True) is False:
            unentered |= room_mask(room, result.geometry)
    mask = unentered & (result.view_counts > 0)
    baseline = trajectory_baseline(sequence.poses[frames], distributions,
                                   result.geometry).labels()
    return {"cells": int(mask.sum()),
            "crf": 100 * grid_accuracy(result.labels, names, truth, mask=mask),
            "baseline": counted_wrong_if_unlabeled(baseline, names, truth, mask)}
