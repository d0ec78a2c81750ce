"""Training place models: one DCM ``alpha`` per label and the prior ``alpha0``.

Training fits one ``alpha`` per label by maximum likelihood
(:func:`pliss.changepoint.polya.fit_alpha`, Newton or fixed point) and the prior ``alpha0`` that
every new segment starts from on a sample of unlabeled histograms (the paper: 500 random
images), into a :class:`pliss.places.models.PlaceModels`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places.frames import (
    DEFAULT_MAX_TOTAL,
    check_histograms,
    run_starts,
    thin_histograms,
    training_names,
)
from pliss.places.mixture import TrainingViews, leave_one_out_view_ratio
from pliss.places.models import PlaceModels
from pliss.places.prior import ALPHA_FLOOR, learn_prior
from pliss.places.views import estimate_view_ratio
from pliss.validation import SeedLike, as_generator, check_label_names, check_positive


def fit_place_models(
    histograms,
    labels,
    *,
    groups=None,
    prior_sample: int = 500,
    include: tuple[str, ...] | None = None,
    method: str = "newton",
    max_iter: int = 500,
    max_total: int | None = DEFAULT_MAX_TOTAL,
    keep_views: bool = False,
    rng: SeedLike = None,
) -> PlaceModels:
    """Fit one DCM per label and the prior ``alpha0`` from labeled histograms.

    Parameters
    ----------
    histograms : (T, D) int
    labels : (T,) str
        Frames labeled ``transition`` or empty are left out unless ``include`` names them.
    groups : (T,), optional
        Where the frames come from (e.g. one id per Sequence): runs of consecutive frames of
        one label, which give the models' ``view_ratio`` and ``train_visits``, do not cross
        a change of group. The histograms are taken in time order.
    prior_sample : int
        The prior is fitted to this many frames drawn at random (all when fewer).
    include : tuple of str, optional
        Labels to keep even though they are excluded by default.
    method : {"newton", "fixed-point"}
        The DCM fits' method (:func:`pliss.changepoint.polya.fit_alpha`).
    max_iter : int
        Their iterations at most.
    max_total : int or None
        Frames thinned to at most this many counts (2,000, as the labeler thins; None: kept).
    keep_views : bool
        Keep the labels' (thinned) frames as the places' views (:mod:`pliss.places.mixture`),
        with the views' ratio by leave-one-out likelihood (a frame left out with its whole
        group when ``groups`` are given and a label spans two;
        :func:`pliss.places.mixture.leave_one_out_view_ratio`); refused (PlissInputError)
        when no view ratio can be measured.
    rng : int or numpy.random.Generator, optional
        Seed of the prior's sample, of the thinning and (with ``keep_views``) of the frames
        the views' ratio leaves out.

    Returns
    -------
    PlaceModels
    """
    rng = as_generator(rng)
    histograms = thin_histograms(check_histograms(histograms), max_total, rng)
    labels = np.asarray(labels).astype(str)
    names = check_label_names(training_names(histograms, labels, include), "labels")
    prior_sample = int(check_positive(prior_sample, "prior_sample", integer=True))
    if prior_sample < 2:
        raise PlissInputError(f"prior_sample: the prior is fitted to 2 frames or more, got "
                              f"{prior_sample}")
    sample = rng.choice(histograms.shape[0], min(prior_sample, histograms.shape[0]), replace=False)
    alpha0 = learn_prior(
        histograms[np.sort(sample)], method=method, max_iter=max_iter, max_total=None
    )
    alphas, counts = [], []
    for name in names:
        rows = histograms[labels == name]
        counts.append(rows.shape[0])
        fit = fit_alpha(
            PolyaStatistics.from_histograms(rows),
            method=method,
            max_iter=max_iter,
            tol=1e-8,
            alpha_init=alpha0 * 1.0,
        )
        alphas.append(np.maximum(fit.alpha, ALPHA_FLOOR))
    starts = run_starts(labels, groups)[:-1]
    view_ratio = estimate_view_ratio(histograms, labels, groups=groups)
    if keep_views and view_ratio is None:
        raise PlissInputError("keep_views (--views): no label but transition or unlabeled "
                              "frames has a run of 8 consecutive frames of more than one "
                              "count, to measure how alike the frames of one view are")
    alphas = np.array(alphas)
    views = None
    if keep_views:
        views, view_groups = TrainingViews.of_labels(histograms, labels, names, groups)
        views = replace(views, ratio=leave_one_out_view_ratio(views, alphas, view_groups,
                                                              rng=rng))
    return PlaceModels(
        names=tuple(names),
        alphas=alphas,
        alpha0=alpha0,
        frame_total=float(np.median(histograms.sum(axis=1))),
        train_counts=np.array(counts, dtype=np.int64),
        train_visits=np.array([np.sum(labels[starts] == name) for name in names],
                              dtype=np.int64),
        view_ratio=view_ratio,
        max_total=max_total,
        views=views,
    )

