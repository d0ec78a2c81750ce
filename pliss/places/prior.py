"""The prior ``alpha0`` every new segment starts from, and an unlabeled stream's view ratio.

The prior is a DCM fitted to unlabeled histograms (the PLISS paper: 500 random images); an
unsupervised run takes it, and the view ratio its null uses, from its own stream.
"""

from __future__ import annotations

import numpy as np

from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places.frames import DEFAULT_MAX_TOTAL, check_histograms, thin_histograms
from pliss.places.views import DEFAULT_VIEW_WINDOW, estimate_view_ratio
from pliss.validation import SeedLike, as_generator, check_positive

ALPHA_FLOOR = 1e-3  # words a label (or the prior's sample) never showed keep a little mass


def learn_prior(
    histograms,
    *,
    method: str = "newton",
    max_iter: int = 500,
    max_total: int | None = DEFAULT_MAX_TOTAL,
    rng=0,
) -> np.ndarray:
    """The prior ``alpha0``: a DCM fitted to a sample of (unlabeled) histograms (thinned to
    ``max_total`` counts with seed ``rng``, see :func:`thin_histograms`).

    Parameters
    ----------
    histograms : (N, D) int
        Two frames or more.
    method : {"newton", "fixed-point"}
        The fit (:func:`pliss.changepoint.polya.fit_alpha`).
    max_iter : int
        Its iterations at most.
    max_total : int or None
        Counts a frame is thinned to (None: kept).
    rng : int or numpy.random.Generator
        Seed of the thinning.

    Returns
    -------
    alpha0 : (D,) float
        At least ``ALPHA_FLOOR`` (1e-3) each.
    """
    histograms = thin_histograms(check_histograms(histograms), max_total, rng)
    if histograms.shape[0] < 2:  # one frame fits a point mass (entries of 1e8 beside 1e-3)
        raise PlissInputError(f"histograms: the prior is fitted to 2 frames or more, got "
                              f"{histograms.shape[0]}")
    fit = fit_alpha(
        PolyaStatistics.from_histograms(histograms), method=method, max_iter=max_iter, tol=1e-8
    )
    return np.maximum(fit.alpha, ALPHA_FLOOR)


def stream_view_ratio(histograms, groups=None, *, max_total: int | None = DEFAULT_MAX_TOTAL,
                      rng=0) -> float | None:
    """How much more alike an unlabeled stream's consecutive frames are than its frames at
    large: :func:`pliss.places.views.estimate_view_ratio` with the stream as one label, on
    frames thinned to ``max_total`` counts (seed ``rng``) as the labeler thins them.

    ``histograms`` ``(T, D)`` are in time order; with ``groups`` ``(T,)``, consecutive only
    within a group (windows of consecutive frames drawn from a longer stream). An unsupervised
    run's null takes it (``PlaceLabeler(view_ratio=...)``): a place it discovers has seen
    one view of its room.

    Parameters
    ----------
    histograms : (T, D) int
        The stream's frames, in time order.
    groups : (T,), optional
        Where each frame comes from; windows do not cross a group's end.
    max_total : int or None
        Counts a frame is thinned to (None: kept as they are).
    rng : int or Generator
        Seeds the thinning.

    Returns
    -------
    float or None
        The ratio (above 1 when consecutive frames are more alike); None when no group holds
        a window of frames.
    """
    histograms = thin_histograms(check_histograms(histograms), max_total, rng)
    return estimate_view_ratio(histograms, np.full(histograms.shape[0], "stream"), groups=groups)


def view_tiles(n_frames: int, sample: int, rng: np.random.Generator
               ) -> tuple[np.ndarray, np.ndarray]:
    """Tiles of ``DEFAULT_VIEW_WINDOW`` consecutive frames drawn at random from a stream of
    ``n_frames``, about ``sample`` frames in all (one draw of ``rng``), in time order.

    Returns
    -------
    rows : (S,) int
        The frames, tile by tile.
    groups : (S,) int
        Each frame's tile (consecutive only within one).
    """
    tiles = max(n_frames // DEFAULT_VIEW_WINDOW, 1)
    chosen = rng.choice(tiles, min(max(sample // DEFAULT_VIEW_WINDOW, 1), tiles), replace=False)
    parts = [np.arange(DEFAULT_VIEW_WINDOW * k, min(DEFAULT_VIEW_WINDOW * (k + 1), n_frames))
             for k in np.sort(chosen)]
    return np.concatenate(parts), np.repeat(np.arange(len(parts)), [len(p) for p in parts])


def unsupervised_prior(histograms, *, sample: int = 500, tiles: bool = False, rng: SeedLike = None
                       ) -> tuple[np.ndarray, float | None]:
    """An unsupervised run's prior and view ratio from its own stream, as the paper.

    Parameters
    ----------
    histograms : (T, D) int
        The stream's frames, in time order.
    sample : int
        Frames ``alpha0`` is fitted to, drawn at random (all when fewer; one draw of ``rng``).
    tiles : bool
        Measure the view ratio on about ``sample`` frames in tiles of consecutive ones
        (:func:`view_tiles`, a second draw; as ``pliss run`` takes it, its memory bounded on
        long streams) rather than on the whole stream in time order.
    rng : int or Generator, optional
        Seeds the draws. The frames are thinned with seed 0, as :func:`learn_prior` does by
        default.

    Returns
    -------
    alpha0 : (D,) float
        The prior DCM parameter (:func:`learn_prior`).
    view_ratio : float or None
        :func:`stream_view_ratio` of the stream (None: no window of frames).

    Give both to ``PlaceLabeler(alpha0=..., view_ratio=...)``.
    """
    histograms = check_histograms(histograms)
    sample = int(check_positive(sample, "sample", integer=True))
    rng = as_generator(rng)
    rows = rng.choice(histograms.shape[0], min(sample, histograms.shape[0]), replace=False)
    alpha0 = learn_prior(histograms[np.sort(rows)])
    if not tiles:
        return alpha0, stream_view_ratio(histograms)
    chosen, groups = view_tiles(histograms.shape[0], sample, rng)
    return alpha0, stream_view_ratio(histograms[chosen], groups)
