"""A place as the mixture of the views its training frames show.

The paper models a place by one DCM (eq. 12): every frame of a room is a draw around the
room's mean proportions. A room shows one wall, then the next, and one DCM wide enough for
all of them tells rooms apart less well than their frames do (``benchmarks/RESULTS.md``). A
place trained with its frames kept (:class:`TrainingViews`; ``fit_place_models(
keep_views=True)``, ``pliss train --views``) gives a frame the likelihood of the mixture,
over its training frames ``v``, of ``DCM(c theta_v)``:

- ``theta_v = (h_v + alpha) / (n_v + |alpha|)``, the posterior mean of frame ``v``'s
  proportions under the place's own DCM ``alpha`` (a frame of few counts leans on the
  place);
- ``c``, the precision of one view of the place, ``(s + 1) r - 1`` for a place of precision
  ``s`` (:func:`pliss.places.views.view_concentration`), where ``r`` is the views' own ratio
  (:attr:`TrainingViews.ratio`): the one at which each place's mixture, each training frame
  left out of it in turn (with its recording, when the frames come from several), predicts
  that frame best (:func:`leave_one_out_view_ratio`, a kernel mixture's bandwidth by
  leave-one-out likelihood). Views kept before the ratio was
  stored take the models' ``view_ratio`` (frames of one view the ratio more alike than the
  place's frames at large), which measures a few seconds of a visit and, for dense SIFT,
  leaves the views about half as precise as the frames they predict bear.

The label distribution (eq. 7) multiplies the frames' likelihoods as before, now under these
mixtures; the novelty test, its calibration and the places a run discovers keep one DCM.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import gammaln, logsumexp

from pliss.changepoint.gamma_differences import ASYMPTOTIC_ABOVE, lgamma_difference
from pliss.changepoint.polya import dcm_log_pmf_sparse, log_multinomial_coefficient
from pliss.errors import PlissInputError
from pliss.places.views import view_concentration
from pliss.validation import as_generator, check_positive

MAX_VIEW_RATIO = 1000.0
"""Largest view ratio :func:`leave_one_out_view_ratio` searches (views this precise are
their frames' own proportions)."""
LEAVE_ONE_OUT_FRAMES = 200
"""Training frames of a place :func:`leave_one_out_view_ratio` leaves out in turn, at most
(drawn at random beyond; the cost grows as their number times the place's views)."""


@dataclass(frozen=True)
class TrainingViews:
    """The training frames a place model keeps as its views.

    Attributes
    ----------
    counts : (V, D) int
        The frames' histograms (thinned as the models' were).
    labels : (V,) int
        Each frame's label index into the models' ``names``, in increasing order.
    ratio : float, optional
        The views' ratio ``r`` (module docstring; :func:`leave_one_out_view_ratio`): a view
        of a place of precision ``s`` has precision ``(s + 1) r - 1``. None: the models'
        ``view_ratio`` (views kept before it was stored).
    """

    counts: np.ndarray
    labels: np.ndarray
    ratio: float | None = None

    @classmethod
    def of_labels(cls, histograms: np.ndarray, labels: np.ndarray, names, groups=None):
        """The frames of the labels ``names`` as views ``(TrainingViews, (V,) groups or None)``.

        ``histograms`` is ``(N, D)``, ``labels`` and ``groups`` (optional) ``(N,)``.
        """
        by_label = [np.flatnonzero(labels == name) for name in names]
        rows = np.concatenate(by_label)
        views = cls(counts=histograms[rows].astype(np.int32),
                    labels=np.repeat(np.arange(len(names)), [r.size for r in by_label]))
        return views, None if groups is None else np.asarray(groups)[rows]

    def fields(self) -> dict:
        """The arrays :meth:`pliss.places.PlaceModels.save` writes."""
        fields = {"view_counts": self.counts, "view_labels": self.labels}
        if self.ratio is not None:
            fields["view_mixture_ratio"] = np.array(self.ratio)
        return fields

    @classmethod
    def from_fields(cls, fields: dict, path: Path, n_labels: int, dim: int):
        """The views a models file holds, checked against its labels.

        Parameters
        ----------
        fields : dict
            The file's arrays (:func:`pliss.io.npz.load_npz`).
        path : Path
            The file, for messages.
        n_labels, dim : int
            The models' labels and words.

        Returns
        -------
        TrainingViews or None
            None when the file holds no views.

        Raises
        ------
        PlissInputError
            A field missing, of the wrong type or shape, or labels out of order or lacking
            a view.
        """
        if "view_counts" not in fields and "view_labels" not in fields:
            return None
        if "view_counts" not in fields or "view_labels" not in fields:
            raise PlissInputError("fields 'view_counts' and 'view_labels': expected both or "
                                  "neither", source=str(path))
        counts, labels = np.asarray(fields["view_counts"]), np.asarray(fields["view_labels"])
        if (counts.ndim != 2 or counts.shape[1] != dim or not np.issubdtype(counts.dtype,
                                                                            np.integer)):
            raise PlissInputError(f"field 'view_counts': expected integer counts of shape "
                                  f"(V, {dim}), got {counts.dtype} {counts.shape}",
                                  source=str(path))
        if labels.shape != (counts.shape[0],) or not np.issubdtype(labels.dtype, np.integer):
            raise PlissInputError(f"field 'view_labels': expected {counts.shape[0]} label "
                                  f"indices (one per view), got {labels.dtype} {labels.shape}",
                                  source=str(path))
        if np.any(counts < 0) or not _labels_cover(labels, n_labels):
            raise PlissInputError(f"fields 'view_counts'/'view_labels': expected counts >= 0 "
                                  f"and every label 0..{n_labels - 1} in increasing order",
                                  source=str(path))
        ratio = None
        if "view_mixture_ratio" in fields:
            stored = np.asarray(fields["view_mixture_ratio"])
            if stored.ndim or not np.issubdtype(stored.dtype, np.number):
                raise PlissInputError(f"field 'view_mixture_ratio': expected one number, got "
                                      f"{stored.dtype} of shape {stored.shape}",
                                      source=str(path))
            ratio = float(stored)
            if not 1.0 <= ratio <= MAX_VIEW_RATIO:
                raise PlissInputError(f"field 'view_mixture_ratio': expected a ratio in [1, "
                                      f"{MAX_VIEW_RATIO:g}], got {ratio}", source=str(path))
        return cls(counts=counts, labels=labels, ratio=ratio)


class ViewMixture:
    """Frame likelihoods under each trained place's mixture of views (module docstring).

    Parameters
    ----------
    views : TrainingViews
        The places' training frames; every label ``0..L-1`` has at least one.
    alphas : (L, D) float
        The places' DCM parameters.
    concentrations : (L,) float
        Precision of one view of each place.
    """

    def __init__(self, views: TrainingViews, alphas: np.ndarray, concentrations: np.ndarray):
        alphas = np.asarray(alphas, dtype=float)
        labels = np.asarray(views.labels)
        if not _labels_cover(labels, alphas.shape[0]):
            raise PlissInputError(f"views: expected every label 0..{alphas.shape[0] - 1} to "
                                  f"have a view, in increasing order; got {np.unique(labels)}")
        concentrations = np.asarray(concentrations, dtype=float)
        if concentrations.shape != (alphas.shape[0],) or not np.all(concentrations > 0):
            raise PlissInputError(f"concentrations (the views' ratio, or the models' "
                                  f"view_ratio): expected one "
                                  f"precision > 0 per place, got {concentrations}")
        theta = view_proportions(views.counts, alphas[labels])
        alphas_of_views = concentrations[labels][:, None] * theta
        self._sums = alphas_of_views.sum(axis=1)
        # Per frame only lgamma(alpha + x) of its words is new: lgamma(alpha) is kept, words
        # by rows. Where alpha is large that difference cancels; those few take the series.
        self._by_word = np.ascontiguousarray(alphas_of_views.T)
        self._lgamma_by_word = gammaln(self._by_word)
        self._large_by_word = self._by_word > ASYMPTOTIC_ABOVE
        self.n_labels = alphas.shape[0]
        sizes = np.bincount(labels, minlength=self.n_labels)
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self._sizes = sizes
        self._log_sizes = np.log(sizes)

    @property
    def alphas(self) -> np.ndarray:
        """``(V, D)`` the views' DCM parameters ``c theta_v``."""
        return self._by_word.T

    @classmethod
    def of(cls, places) -> ViewMixture | None:
        """The mixtures of trained :class:`pliss.places.PlaceModels` (None without views)."""
        if places is None or places.views is None:
            return None
        if places.views.ratio is not None:
            concentrations = view_concentration(places.alphas.sum(axis=1), places.views.ratio)
        else:
            concentrations = places.view_concentrations()
        if concentrations is None:
            raise PlissInputError("places: views need the models' view_ratio (how alike the "
                                  "frames of one view are), and these models have none")
        return cls(places.views, places.alphas, concentrations)

    def log_likelihood(self, counts: np.ndarray) -> np.ndarray:
        """``(L,)`` log mass of histogram ``counts`` ``(D,)`` under each place's mixture."""
        nonzero = np.flatnonzero(counts)
        x = counts[nonzero].astype(float)
        n = x.sum()
        # dcm_log_pmf_sparse over the views, with their lgamma(alpha) and precisions kept.
        alphas = self._by_word[nonzero]  # (K, V)
        words = gammaln(alphas + x[:, None]) - self._lgamma_by_word[nonzero]
        large = self._large_by_word[nonzero]
        if large.any():
            words[large] = lgamma_difference(alphas[large], np.broadcast_to(
                x[:, None], alphas.shape)[large])
        views = words.sum(axis=0) - lgamma_difference(self._sums, n)
        views += log_multinomial_coefficient(x)
        peak = np.maximum.reduceat(views, self._starts)
        spread = np.exp(views - np.repeat(peak, self._sizes))
        return peak + np.log(np.add.reduceat(spread, self._starts)) - self._log_sizes


def view_proportions(counts: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """``theta_v = (h_v + alpha) / (n_v + |alpha|)``: each view's proportions ``(V, D)``
    under its place's DCM, for counts ``(V, D)`` and ``alphas`` ``(V, D)`` or ``(D,)``."""
    counts = np.asarray(counts, dtype=float)
    return (counts + alphas) / (counts.sum(axis=1) + np.sum(alphas, axis=-1))[:, None]


def leave_one_out_view_ratio(views: TrainingViews, alphas: np.ndarray, groups=None, *,
                             max_frames: int = LEAVE_ONE_OUT_FRAMES, rng=0) -> float | None:
    """The view ratio at which each place's mixture of views best predicts its own training
    frames, each left out of the mixture in turn (with its whole group, given ``groups``).

    A place's mixture is a kernel density over its training frames, and the view ratio ``r``
    (a view of a place of precision ``s`` has precision ``(s + 1) r - 1``) its bandwidth:
    too small and every view is the place's whole spread, too large and a frame is likely
    only under a view of itself. As for a kernel density, ``r`` maximises the leave-one-out
    log likelihood, summed over the places: frame ``v`` of place ``l`` scored by the mean of
    ``DCM(c_l theta_u)`` over the place's other views ``u``. The frames left out stand for
    the frames the models will meet. Without groups they are left out one by one: trained on
    every third frame of a stream and tested on the rest (the PLISS paper's recognition), a
    test frame's neighbours are as near. With ``groups`` (the recordings the frames come
    from), a frame is scored by the views of the other groups only, as a frame of a new
    recording is (the paper's categorization of a new home); a place seen in one group
    then has nothing to score its frames by and is skipped.

    Parameters
    ----------
    views : TrainingViews
        The places' training frames (a place of one frame is skipped: it has no other view).
    alphas : (L, D) float
        The places' DCM parameters.
    groups : (V,), optional
        Each view's group, in the views' order. Left out by group when some place's views
        span two groups; otherwise one by one.
    max_frames : int
        A place's frames left out, at most (a random draw of ``rng`` beyond).
    rng : int or numpy.random.Generator
        Seed of that draw.

    Returns
    -------
    float or None
        The ratio in ``[1, MAX_VIEW_RATIO]`` (bounded search on its logarithm, to 1 %); None
        when no place has two views (of two groups, given groups spanning two).
    """
    max_frames = int(check_positive(max_frames, "max_frames", integer=True))
    rng = as_generator(rng)
    alphas = np.asarray(alphas, dtype=float)
    counts = np.asarray(views.counts)
    if groups is not None:
        groups = np.asarray(groups)
        if groups.shape != views.labels.shape:
            raise PlissInputError(f"groups: expected one per view ({views.labels.shape[0]}), "
                                  f"got {groups.shape[0] if groups.ndim else 0}")
        spans = [np.unique(groups[views.labels == label]).size > 1
                 for label in range(alphas.shape[0])]
        if not any(spans):
            groups = None
    places = []  # (place precision, its views' proportions and counts, rows left out, mask)
    for label in range(alphas.shape[0]):
        rows = np.flatnonzero(views.labels == label)
        if groups is None:
            same = np.eye(rows.size, dtype=bool)
        else:
            same = groups[rows][:, None] == groups[rows][None, :]
        if same.all():
            continue
        alpha = alphas[label]
        theta = view_proportions(counts[rows], alpha)
        left_out = np.arange(rows.size)
        if rows.size > max_frames:
            left_out = np.sort(rng.choice(rows.size, max_frames, replace=False))
        places.append((alpha.sum(), theta, counts[rows], left_out, same))
    if not places:
        return None

    def negative_log_likelihood(log_ratio: float) -> float:
        total = 0.0
        for precision, theta, frames, left_out, same in places:
            view_alphas = view_concentration(precision, np.exp(log_ratio)) * theta
            for v in left_out:
                others = ~same[v]
                scores = dcm_log_pmf_sparse(frames[v], view_alphas[others])
                total += logsumexp(scores) - np.log(others.sum())
        return -total

    best = minimize_scalar(negative_log_likelihood, bounds=(0.0, np.log(MAX_VIEW_RATIO)),
                           method="bounded", options={"xatol": 0.01})
    return float(np.exp(best.x))


def _labels_cover(labels: np.ndarray, n_labels: int) -> bool:
    """Whether view ``labels`` ``(V,)`` are in increasing order and give every label
    ``0..n_labels-1`` a view."""
    return bool(np.all(np.diff(labels) >= 0)) and np.array_equal(np.unique(labels),
                                                                  np.arange(n_labels))
