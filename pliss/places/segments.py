"""A finished run read by segments: every frame of a segment labeled from the whole segment.

Online, frame ``t`` carries the label distribution of its MAP segment so far (the frames
``t - r_t .. t``, ``r_t`` the MAP run length), so a segment's first frames are labeled from a
few frames only, and the frames the filter read before it noticed a change carry the previous
segment's label. Once the run is over, the filter's MAP segmentation (Fearnhead-Liu Viterbi,
:meth:`pliss.changepoint.filter.RunLengthFilter.changepoints`) places every change after the
fact. Reading the run by segments gives each frame of a segment ``[s, e]`` the distribution
recorded at the segment's latest frame whose online MAP segment started at ``s``: the
posterior given the segment's frames up to there, the whole segment when the online filter
agreed with the segmentation at its end. Where no frame of the segment had its start exactly
at ``s`` (the online filter saw a change the segmentation does not keep, or missed one), the
latest frame whose online start lies nearest ``s`` is taken.

Nothing is recomputed: the rows are chosen among the recorded ones, so the distributions are
over the labels known at the chosen frame, discovered places included.
"""

from __future__ import annotations

import itertools

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_array


def segment_rows(map_run_length, changepoints) -> np.ndarray:
    """Which recorded frame's labeling each frame takes when the run is read by segments.

    Parameters
    ----------
    map_run_length : (T,) int
        MAP run length per frame as recorded online (frame ``t``'s MAP segment starts at
        ``t - map_run_length[t]``).
    changepoints : (M,) int
        The run's MAP segmentation: the first frame of each segment after frame 0, strictly
        increasing, in ``(0, T)``.

    Returns
    -------
    rows : (T,) int
        For every frame, the frame whose recorded distribution it takes; constant over each
        segment and inside it.

    Raises
    ------
    PlissInputError
        If a run length is negative or reaches before frame 0, or the change points are not
        strictly increasing inside ``(0, T)``.

    Examples
    --------
    Online the MAP segment started at frame 4 at frames 4 and 6 (frame 5 went back to the
    long one) and a spurious segment opened at frame 7; the segmentation keeps frame 4 only:

    >>> segment_rows([0, 1, 2, 3, 0, 5, 2, 0, 1], [4]).tolist()
    [3, 3, 3, 3, 6, 6, 6, 6, 6]
    """
    run_lengths = check_array(map_run_length, "map_run_length", ndim=1, integral=True)
    run_lengths = run_lengths.astype(np.int64)
    n = len(run_lengths)
    cuts = check_array(changepoints, "changepoints", ndim=1, integral=True).astype(np.int64)
    frames = np.arange(n)
    starts = frames - run_lengths
    outside = (starts < 0) | (starts > frames)  # a segment starting before 0 or after t
    if outside.any():
        t = int(np.flatnonzero(outside)[0])
        raise PlissInputError(f"map_run_length: frame {t} holds {run_lengths[t]}, expected a "
                              f"run length in [0, {t}] (recorded online; -1 marks one never "
                              "recorded)")
    if len(cuts) and (cuts[0] <= 0 or cuts[-1] >= n or (np.diff(cuts) <= 0).any()):
        raise PlissInputError(f"changepoints: expected strictly increasing frames in (0, {n}), "
                              f"got {cuts.tolist()}")
    rows = np.empty(n, dtype=np.int64)
    bounds = np.concatenate([[0], cuts, [n]])
    for first, end in itertools.pairwise(bounds):
        distance = np.abs(starts[first:end] - first)
        # The latest frame among those whose online start is nearest the segment's start.
        nearest = np.flatnonzero(distance == distance.min())[-1]
        rows[first:end] = first + nearest
    return rows
