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
- ``c``, the precision of one view of the place
  (:meth:`pliss.places.PlaceModels.view_concentrations`: frames of one view are the view
  ratio more alike than the place's frames at large).

The label distribution (eq. 7) multiplies the frames' likelihoods as before, now under these
mixtures; the novelty test, its calibration and the places a run discovers keep one DCM.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import gammaln

from pliss.changepoint.gamma_differences import ASYMPTOTIC_ABOVE, lgamma_difference
from pliss.changepoint.polya import log_multinomial_coefficient
from pliss.errors import PlissInputError


@dataclass(frozen=True)
class TrainingViews:
    """The training frames a place model keeps as its views.

    Attributes
    ----------
    counts : (V, D) int
        The frames' histograms (thinned as the models' were).
    labels : (V,) int
        Each frame's label index into the models' ``names``, in increasing order.
    """

    counts: np.ndarray
    labels: np.ndarray

    def fields(self) -> dict:
        """The arrays :meth:`pliss.places.PlaceModels.save` writes."""
        return {"view_counts": self.counts, "view_labels": self.labels}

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
        return cls(counts=counts, labels=labels)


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
            raise PlissInputError(f"concentrations (the models' view_ratio): expected one "
                                  f"precision > 0 per place, got {concentrations}")
        counts = np.asarray(views.counts, dtype=float)
        precision = alphas.sum(axis=1)
        theta = (counts + alphas[labels]) / (counts.sum(axis=1) + precision[labels])[:, None]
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


def _labels_cover(labels: np.ndarray, n_labels: int) -> bool:
    """Whether view ``labels`` ``(V,)`` are in increasing order and give every label
    ``0..n_labels-1`` a view."""
    return bool(np.all(np.diff(labels) >= 0)) and np.array_equal(np.unique(labels),
                                                                  np.arange(n_labels))
