"""The observation model of PLISS: DCM segments that also carry a label distribution.

Each run-length hypothesis keeps, beside its DCM statistic (:class:`pliss.changepoint.DCMModel`),
the log distribution over place labels of its segment (eq. 7 of the PLISS paper): uniform over
the labels known when the segment starts, multiplied at every frame by the frame's likelihood
under each place model and renormalised. Because the labels live in the state, they follow the
hypotheses through growth, change points and resampling with no bookkeeping of their own.

A frame's likelihood under each place model does not depend on the hypothesis, so it is
computed once per frame (:meth:`PlaceObservationModel.set_frame`) and only added per hypothesis.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.models.base import concat_take_fields, take_fields
from pliss.changepoint.polya import dcm_log_pmf_sparse
from pliss.errors import PlissInputError
from pliss.places.mixture import ViewMixture
from pliss.validation import check_positive

_PLACE_KEYS = ("labels", "own")  # the state's entries beside the segment's DCM statistics


class PlaceObservationModel:
    """DCM observation model with per-hypothesis label distributions.

    Parameters
    ----------
    segments : DCMModel
        The change-point observation model.
    label_alphas : (L, W) float
        One DCM parameter per known label (L may be 0).
    views : ViewMixture, optional
        Mixtures of views of the first ``views.n_labels`` labels (the trained places,
        :mod:`pliss.places.mixture`): their frame likelihoods, instead of their one DCM's.
    model_choice : bool
        Predict a segment's next frame by the mixture of the known places' models and the
        segment's own DCM, weighted by their posterior given the segment's frames (Fearnhead
        and Liu's choice among segment models), rather than by the segment's own DCM alone.
        A segment then lasts while the place it is labeled predicts its frames, whichever
        view of the place they show, and a new segment predicts a frame as well as the best
        place does.
    likelihood_power : float
        Power in (0, 1] on the frame likelihoods the mixture takes (a tempered likelihood:
        the places weigh by the label distribution raised to it): consecutive frames share a
        view, so a frame is far less evidence than an independent draw from its place would
        be. The label distribution itself stays eq. 7's.
    """

    def __init__(self, segments: DCMModel, label_alphas: np.ndarray, *,
                 views: ViewMixture | None = None, model_choice: bool = False,
                 likelihood_power: float = 1.0):
        self.segments = segments
        self.label_alphas = np.asarray(label_alphas, dtype=float).reshape(-1, segments.dim)
        if views is not None and views.n_labels > self.n_labels:
            raise PlissInputError(f"views: expected mixtures of at most the {self.n_labels} "
                                  f"labels, got {views.n_labels}")
        self.views = views
        self.model_choice = bool(model_choice)
        power = float(check_positive(likelihood_power, "likelihood_power"))
        if power > 1:
            raise PlissInputError(f"likelihood_power: expected a power in (0, 1], got {power}")
        if power != 1 and not model_choice:
            raise PlissInputError(f"likelihood_power: {power} tempers the segment models' "
                                  "mixture, which needs model_choice=True")
        self.likelihood_power = power
        self._frame_log_likelihood = np.zeros(self.n_labels)

    def __repr__(self) -> str:
        return (f"PlaceObservationModel({self.segments!r}, labels={self.n_labels}, "
                f"views={self.views is not None}, model_choice={self.model_choice})")

    @property
    def n_labels(self) -> int:
        """Place labels L (trained and found)."""
        return self.label_alphas.shape[0]

    @property
    def dim(self) -> int:
        return self.segments.dim

    def check_sample(self, x: Any) -> np.ndarray:
        return self.segments.check_sample(x)

    def set_frame(self, x: np.ndarray) -> np.ndarray:
        """Compute the frame's log likelihood under every label; returns it, ``(L,)``."""
        mixed = 0 if self.views is None else self.views.n_labels
        frame = np.empty(self.n_labels)
        if mixed:
            frame[:mixed] = self.views.log_likelihood(x)
        if self.n_labels > mixed:
            frame[mixed:] = dcm_log_pmf_sparse(x, self.label_alphas[mixed:])
        self._frame_log_likelihood = frame
        return frame

    def prior_state(self) -> dict:
        state = self.segments.prior_state()
        state["labels"] = np.full((1, self.n_labels), -np.log(max(self.n_labels, 1)))
        # The log odds of the segment's own DCM against the places: a priori it is as likely
        # as each place.
        state["own"] = np.full(1, -np.log(max(self.n_labels, 1)))
        return state

    def log_predictive(self, state: dict, x: np.ndarray) -> np.ndarray:
        own = self.segments.log_predictive(state, x)
        if not (self.model_choice and self.n_labels):
            return own
        places = self._places_predictive(state["labels"])
        odds = state["own"]
        return np.logaddexp(places - np.logaddexp(0.0, odds),
                            self.likelihood_power * own - np.logaddexp(0.0, -odds))

    def _places_predictive(self, labels: np.ndarray) -> np.ndarray:
        """``(N,)`` tempered predictive of the places, each weighed by the label distribution
        ``(N, L)`` raised to the likelihood power."""
        weights = self.likelihood_power * labels
        weights = weights - _logsumexp_rows(weights)[:, None]
        return _logsumexp_rows(weights + self.likelihood_power * self._frame_log_likelihood)

    def update(self, state: dict, x: np.ndarray) -> dict:
        return self._update(state, x, self.segments.update)

    def update_in_place(self, state: dict, x: np.ndarray) -> dict:
        """:meth:`update` free to overwrite ``state``'s segment statistics
        (:mod:`pliss.changepoint.models.base`)."""
        return self._update(state, x, self.segments.update_in_place)

    def _update(self, state: dict, x: np.ndarray, update_segments) -> dict:
        labels, odds = state["labels"], state["own"]
        segment_state = _segment_part(state)
        if self.model_choice and self.n_labels:
            own = self.likelihood_power * self.segments.log_predictive(segment_state, x)
            odds = odds + own - self._places_predictive(labels)
        new = update_segments(segment_state, x)
        if self.n_labels:
            labels = labels + self._frame_log_likelihood[None, :]
            labels = labels - _logsumexp_rows(labels)[:, None]
        new["labels"] = labels
        new["own"] = odds
        return new

    def concat(self, first: dict, second: dict) -> dict:
        out = self.segments.concat(_segment_part(first), _segment_part(second))
        for key in _PLACE_KEYS:
            out[key] = np.concatenate([first[key], second[key]])
        return out

    def take(self, state: dict, indices: np.ndarray) -> dict:
        return take_fields(state, indices)

    def concat_take(self, first: dict, second: dict, indices: np.ndarray | None) -> dict:
        """``take(concat(first, second), indices)`` in one copy."""
        out = self.segments.concat_take(_segment_part(first), _segment_part(second), indices)
        out.update(concat_take_fields({key: first[key] for key in _PLACE_KEYS},
                                      {key: second[key] for key in _PLACE_KEYS}, indices))
        return out

    def add_label(self, alpha: np.ndarray) -> None:
        """Append a label's DCM parameter (the caller extends the states' label columns)."""
        self.label_alphas = np.vstack([self.label_alphas, np.asarray(alpha)[None, :]])

    def set_label_alpha(self, index: int, alpha: np.ndarray) -> None:
        """Replace label ``index``'s parameter (online learning of a discovered place)."""
        if self.views is not None and index < self.views.n_labels:
            raise PlissInputError(f"index: label {index} is scored by its views, not its alpha")
        self.label_alphas[index] = alpha


def with_new_label(labels: np.ndarray, inside: np.ndarray, new_label_prior: float) -> np.ndarray:
    """Hypotheses' log label distributions ``(N, L)`` with a column for a label just made.

    Hypotheses whose segment lies inside the novel one (``inside`` ``(N,)`` bool) take the
    label prior: ``new_label_prior`` for the new label, the rest shared by the old ones;
    older, longer ones give it the probability of their least likely label. Rows sum to one.
    """
    n_old = labels.shape[1]
    column = labels.min(axis=1, keepdims=True) if n_old else np.zeros((labels.shape[0], 1))
    out = np.hstack([labels, column])
    if n_old:
        prior = np.full(n_old + 1, np.log((1.0 - new_label_prior) / n_old))
        prior[-1] = np.log(new_label_prior)
    else:
        prior = np.zeros(1)
    out[inside] = prior
    return out - np.logaddexp.reduce(out, axis=1, keepdims=True)


def without_label(labels: np.ndarray, label: int) -> np.ndarray:
    """Log label distributions ``(N, L)`` with column ``label`` dropped, rows renormalised."""
    out = np.delete(labels, label, axis=1)
    if out.shape[1]:
        out -= np.logaddexp.reduce(out, axis=1, keepdims=True)
    return out


def _segment_part(state: dict) -> dict:
    """The segment's DCM statistics of a state, without the places' entries."""
    return {key: value for key, value in state.items() if key not in _PLACE_KEYS}


def _logsumexp_rows(values: np.ndarray) -> np.ndarray:
    peak = values.max(axis=1)
    return peak + np.log(np.exp(values - peak[:, None]).sum(axis=1))
