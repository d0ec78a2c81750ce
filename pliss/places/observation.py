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
from pliss.changepoint.polya import dcm_log_pmf_sparse


class PlaceObservationModel:
    """DCM observation model with per-hypothesis label distributions.

    Parameters
    ----------
    segments : DCMModel
        The change-point observation model.
    label_alphas : (L, W) float
        One DCM parameter per known label (L may be 0).
    """

    def __init__(self, segments: DCMModel, label_alphas: np.ndarray):
        self.segments = segments
        self.label_alphas = np.asarray(label_alphas, dtype=float).reshape(-1, segments.dim)
        self._frame_log_likelihood = np.zeros(self.n_labels)

    @property
    def n_labels(self) -> int:
        return self.label_alphas.shape[0]

    @property
    def dim(self) -> int:
        return self.segments.dim

    def check_sample(self, x: Any) -> np.ndarray:
        return self.segments.check_sample(x)

    def set_frame(self, x: np.ndarray) -> np.ndarray:
        """Compute the frame's log likelihood under every label; returns it, ``(L,)``."""
        if self.n_labels:
            self._frame_log_likelihood = dcm_log_pmf_sparse(x, self.label_alphas)
        else:
            self._frame_log_likelihood = np.zeros(0)
        return self._frame_log_likelihood

    def prior_state(self) -> dict:
        state = self.segments.prior_state()
        state["labels"] = np.full((1, self.n_labels), -np.log(max(self.n_labels, 1)))
        return state

    def log_predictive(self, state: dict, x: np.ndarray) -> np.ndarray:
        return self.segments.log_predictive(state, x)

    def update(self, state: dict, x: np.ndarray) -> dict:
        labels = state["labels"]
        new = self.segments.update({k: v for k, v in state.items() if k != "labels"}, x)
        if self.n_labels:
            labels = labels + self._frame_log_likelihood[None, :]
            labels = labels - _logsumexp_rows(labels)[:, None]
        new["labels"] = labels
        return new

    def concat(self, first: dict, second: dict) -> dict:
        labels = np.concatenate([first["labels"], second["labels"]])
        out = self.segments.concat(
            {k: v for k, v in first.items() if k != "labels"},
            {k: v for k, v in second.items() if k != "labels"},
        )
        out["labels"] = labels
        return out

    def take(self, state: dict, indices: np.ndarray) -> dict:
        return {key: value[indices] for key, value in state.items()}

    def add_label(self, alpha: np.ndarray) -> None:
        """Append a label's DCM parameter (the caller extends the states' label columns)."""
        self.label_alphas = np.vstack([self.label_alphas, np.asarray(alpha)[None, :]])

    def set_label_alpha(self, index: int, alpha: np.ndarray) -> None:
        """Replace label ``index``'s parameter (online learning of a discovered place)."""
        self.label_alphas[index] = alpha


def _logsumexp_rows(values: np.ndarray) -> np.ndarray:
    peak = values.max(axis=1)
    return peak + np.log(np.exp(values - peak[:, None]).sum(axis=1))
