"""The per-frame label distributions a map is made of, besides a RUN's.

* :func:`oracle_distributions`: the Sequence's ground truth as distributions (what each frame
  shows, from ``viewed.npz``, or the robot's room), optionally corrupted: the map perfect
  labels make (``pliss map --oracle-labels``);
* :func:`drop_labels`: labels left out and the rest renormalised (``pliss map --drop-label``,
  names or shell patterns such as ``new-*``).
"""

from __future__ import annotations

from fnmatch import fnmatchcase

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.sequence import Sequence
from pliss.validation import SeedLike, as_generator, check_probability


def oracle_distributions(
    sequence: Sequence, *, noise: float = 0.0, rng: SeedLike = None
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], int]:
    """Ground-truth distributions ``(T, L)``, their frames, names and the frames left out.

    From ``viewed.npz`` and ``rooms.geojson`` (share of each frame's pixels per room
    category) when both exist, else from ``labels.csv`` (certainty in the robot's room
    category). Frames with no known category in view are left out and counted. With
    ``noise`` P, each frame's distribution is replaced, with probability P (draws of
    ``rng``), by certainty in a random wrong label.

    Parameters
    ----------
    sequence : Sequence
        With ground truth.
    noise : float
        Probability in ``[0, 1]`` of a frame's wrong label.
    rng : int or Generator, optional
        Chooses the noisy frames and their labels.

    Returns
    -------
    distributions : (T', L) float
        Rows summing to 1.
    frames : (T',) int
        Their Sequence frames.
    names : tuple of str
        The ``L`` categories.
    n_left_out : int
        Frames with no known category in view.
    """
    check_probability(noise, "noise", open_interval=False)
    rng = as_generator(rng)
    use_viewed = sequence.has("viewed.npz") and sequence.has("rooms.geojson")
    categories = (
        [room["category"] for room in sequence.rooms] if use_viewed else list(sequence.categories)
    )
    names = tuple(sequence.label_names) or tuple(sorted(set(categories) - {"transition"}))
    index = {name: k for k, name in enumerate(names)}
    distributions = np.zeros((sequence.n_frames, len(names)))
    if use_viewed:
        fractions, room_ids = sequence.viewed
        category_of = {int(room["id"]): room["category"] for room in sequence.rooms}
        for r, room_id in enumerate(room_ids):
            name = category_of.get(int(room_id))
            if name is None:
                raise PlissInputError(f"room id {room_id} of viewed.npz is not in rooms.geojson",
                                      source=str(sequence.path))
            if name in index:
                distributions[:, index[name]] += fractions[:, r]
    else:
        for t, name in enumerate(categories):
            if name in index:
                distributions[t, index[name]] = 1.0
    totals = distributions.sum(axis=1)
    frames = np.flatnonzero(totals > 0)
    distributions = distributions[frames] / totals[frames, None]
    if noise > 0:
        hit = np.flatnonzero(rng.random(len(frames)) < noise)
        truth = np.argmax(distributions[hit], axis=1)
        wrong = (truth + rng.integers(1, len(names), size=hit.size)) % len(names)
        distributions[hit] = 0.0
        distributions[hit, wrong] = 1.0
    return distributions, frames, names, sequence.n_frames - len(frames)


def drop_labels(distributions, frames, names, dropped):
    """Remove the ``dropped`` labels (names, or shell patterns such as ``new-*``),
    renormalise, leave out frames with no mass left.

    Parameters
    ----------
    distributions : (T, L) float
        Each frame's label distribution over ``names``.
    frames : (T,) int
        Their Sequence frames.
    names : sequence of str
        The ``L`` label names.
    dropped : list of str
        Names or shell patterns to remove (each name must be one of ``names``).

    Returns
    -------
    distributions : (T', L') float
        Renormalised over the labels kept, for the frames with mass left.
    frames : (T',) int
    names : tuple of str
        The ``L'`` labels kept.
    n_left_out : int
        Frames whose whole distribution lay on dropped labels.
    dropped : list of str
        The names removed (patterns expanded).
    """
    if isinstance(dropped, str):  # a name, not its letters
        raise PlissInputError(f"dropped (--drop-label): expected a list of label names or "
                              f"patterns, got the string {dropped!r} (give [{dropped!r}])")
    patterns = [d for d in dropped if any(c in d for c in "*?[")]
    unknown = [n for n in dropped if n not in patterns and n not in names]
    if unknown:
        raise PlissInputError(f"--drop-label: unknown label(s) {unknown}; labels are {list(names)}")
    gone = [n for n in names if n in dropped or any(fnmatchcase(n, p) for p in patterns)]
    keep = [k for k, n in enumerate(names) if n not in gone]
    if not keep:
        raise PlissInputError("--drop-label: no label would be left")
    kept = distributions[:, keep]
    totals = kept.sum(axis=1)
    rows = totals > 1e-12
    if not rows.any():
        raise PlissInputError(f"--drop-label: every frame's distribution lies on the dropped "
                              f"label(s) {gone}; no frame would be left to map")
    return (kept[rows] / totals[rows, None], frames[rows], tuple(names[k] for k in keep),
            int((~rows).sum()), gone)
