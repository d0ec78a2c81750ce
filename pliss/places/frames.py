"""Training frames: histogram validation and thinning, the labels no model is trained for, runs.

A run is a stretch of consecutive frames of one label (and one group, e.g. the Sequence the
frames come from): one visit of a room, the frames of which share a view.
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import SeedLike, as_generator, check_array

TRANSITION = "transition"  # frames between places (doorways); no model is trained for it
NEW_PLACE_PREFIX = "new-"  # the labels a run gives the places it finds: new-1, new-2, ...
ROOM_LABEL_PREFIX = "room-"  # place recognition's labels, one a room: room-0, room-1, ...
EXCLUDED_LABELS = (TRANSITION, "")
DEFAULT_MAX_TOTAL = 2000  # counts a histogram is thinned to (multinomial subsampling)


MAX_FRAME_TOTAL = 10**9
"""Most counts one histogram may hold (NumPy's hypergeometric thinning draws from so many)."""


def check_histograms(
    histograms, name: str = "histograms", dim: int | None = None, source: str | None = None
) -> np.ndarray:
    """Validate ``(T, D)`` non-negative whole-number histograms, each totalling at most
    :data:`MAX_FRAME_TOTAL`; returns int64."""
    histograms = check_array(
        histograms, name, ndim=2, nonnegative=True, integral=True, source=source
    )
    totals = histograms.sum(axis=1, dtype=float)  # in floats: int64 sums can wrap
    if len(totals) and totals.max() > MAX_FRAME_TOTAL:
        row = int(np.argmax(totals))
        raise PlissInputError(
            f"{name}: histogram {row} totals {totals[row]:.4g} counts, expected at most "
            f"{MAX_FRAME_TOTAL:,} (an image's features; thinning draws from at most so many)",
            source=source)
    if dim is not None and histograms.shape[1] != dim:
        raise PlissInputError(
            f"{name}: expected histograms of {dim} bins (the place models' width), got "
            f"{histograms.shape[1]}",
            source=source,
        )
    return histograms.astype(np.int64)


def run_starts(labels: np.ndarray, groups=None) -> np.ndarray:
    """Where runs of consecutive frames of one label (and one group) start, and the end:
    ``(R + 1,)`` indices, run ``r`` is ``[starts[r], starts[r + 1])``."""
    change = labels[1:] != labels[:-1]
    if groups is not None:
        groups = np.asarray(groups)
        if groups.shape != labels.shape:
            raise PlissInputError(f"groups: expected {labels.shape[0]} values (one per "
                                  f"histogram), got {groups.shape[0] if groups.ndim else 0}")
        change |= groups[1:] != groups[:-1]
    return np.flatnonzero(np.r_[True, change, True])


def check_max_total(max_total, name: str = "max_total") -> int | None:
    """``max_total`` (argument ``name``) as a whole number of counts >= 1 a frame, or None
    (no thinning, or totals not fixed)."""
    if max_total is None:
        return None
    try:
        whole = int(max_total)
        ok = not isinstance(max_total, bool | str) and whole == max_total and whole >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise PlissInputError(f"{name}: expected a whole number of counts >= 1 a frame, or "
                              f"None, got {max_total!r}")
    return whole


def thin_histograms(histograms: np.ndarray, max_total: int | None, rng: SeedLike = 0
                    ) -> np.ndarray:
    """Subsample histograms ``(..., D)`` whose total exceeds ``max_total`` to that many counts.

    Each such histogram keeps a random ``max_total`` of its features, drawn without
    replacement (a multivariate hypergeometric draw), so it becomes exactly what the DCM
    assumes: multinomial draws from the frame's word proportions. Dense features such as census
    codes give tens of thousands of counts a frame that are far from independent draws; taken
    at face value they make every DCM absurdly confident and its sufficient statistics large.
    A deterministic proportional rounding would be *less* variable than multinomial draws, and
    the DCM fits of such data run off to the multinomial limit, where a word a place never
    showed in training costs tens of nats per occurrence. ``None`` keeps the counts as they
    are.

    Parameters
    ----------
    histograms : (..., D) int
    max_total : int or None
    rng : int or numpy.random.Generator
        Seed of the subsample (the same seed thins the same histograms the same way).

    Returns
    -------
    (..., D) int
    """
    histograms = np.asarray(histograms)
    if check_max_total(max_total) is None:
        return histograms
    totals = histograms.sum(axis=-1)
    over = totals > max_total
    if not over.any():
        return histograms
    if histograms.max() > MAX_FRAME_TOTAL or totals.max() > MAX_FRAME_TOTAL:
        raise PlissInputError(f"histograms: a histogram totals {float(totals.max()):.4g} counts, "
                              f"expected at most {MAX_FRAME_TOTAL:,} (thinning draws from at "
                              "most so many)")
    rng = as_generator(rng)
    out = histograms.copy()
    flat_in = histograms.reshape(-1, histograms.shape[-1])
    flat_out = out.reshape(-1, histograms.shape[-1])
    for row in np.flatnonzero(over.reshape(-1)):
        flat_out[row] = rng.multivariate_hypergeometric(flat_in[row].astype(np.int64), max_total)
    return out


def training_names(histograms: np.ndarray, labels: np.ndarray, include=None) -> list[str]:
    """The labels a place model is fitted to, sorted: every label of ``labels`` ``(T,)`` but
    :data:`EXCLUDED_LABELS`, unless ``include`` names it; refuses what cannot be fitted.

    Raises
    ------
    PlissInputError
        Labels not one per row of ``histograms`` ``(T, D)``, ``include`` naming a label no
        frame carries, no label to train on, a row of no counts, or fewer than 2 frames for
        the prior.
    """
    if labels.shape != (histograms.shape[0],):
        raise PlissInputError(f"labels: expected {histograms.shape[0]} labels (one per "
                              f"histogram, shape ({histograms.shape[0]},)), got shape "
                              f"{labels.shape}")
    if isinstance(include, str):  # a name, not its letters
        raise PlissInputError(f"include: expected a tuple of label names, got the string "
                              f"{include!r} (give ({include!r},))")
    keep_always = set(include or ())
    known = sorted(set(labels.tolist()))
    if keep_always - set(known):
        raise PlissInputError(f"include (--include): no frame is labeled "
                              f"{sorted(keep_always - set(known))}; the labels are {known}")
    names = [lab for lab in known if lab not in EXCLUDED_LABELS or lab in keep_always]
    if not names:
        raise PlissInputError("labels: no frame carries a label to train on")
    empty = np.flatnonzero(histograms.sum(axis=1) == 0)
    if empty.size:  # every image gives its grid cells some code: a damaged or foreign file
        raise PlissInputError(f"histograms: expected counts in every row, got none in "
                              f"{empty.size} row(s), first {empty[0]}")
    if histograms.shape[0] < 2:  # a label of one frame is fitted (sharply) as the paper's are
        raise PlissInputError(f"histograms: the prior is fitted to 2 frames or more, got "
                              f"{histograms.shape[0]}")
    return names
