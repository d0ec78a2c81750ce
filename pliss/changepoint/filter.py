"""The online run-length filter shared by the exact and the particle change-point detectors.

At time ``t`` the run length ``c_t`` is the number of samples of the current segment before
``y_t``: ``c_t = 0`` means ``y_t`` starts a new segment (a change point at ``t``). The filter keeps
``log p(c_t | y_{0:t})`` for a set of hypotheses in log space and updates it with eq. 2-4 and
6 of the PLISS paper::

    p(c_t = 0,     y_t | ...) = p(y_t | prior)       * sum_r H(r + 1) p(c_{t-1} = r | ...)
    p(c_t = r + 1, y_t | ...) = p(y_t | segment r)   * (1 - H(r + 1)) p(c_{t-1} = r | ...)

Beside the sum it runs the max-product recursion of Fearnhead and Liu's online Viterbi, so the
MAP segmentation is available at any time by backtracking stored pointers (one int per step).

Subclasses decide which hypotheses survive a step (:meth:`RunLengthFilter._reduce`).
Hypotheses are ordered by increasing run length; every hypothesis is a segment defined by its
start frame, so one statistic serves it whatever path led there.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass
from typing import Any

import numpy as np

from pliss.changepoint.hazard import Hazard, constant_log_hazard
from pliss.changepoint.models.base import ObservationModel
from pliss.errors import PlissInputError


@dataclass(frozen=True)
class StepResult:
    """What one update of the filter says about the newest sample.

    Attributes
    ----------
    t : int
        0-based index of the sample.
    cp_probability : float
        ``p(c_t = 0 | y_{0:t})``: probability that a segment starts at ``t`` (1 at ``t = 0``).
    map_run_length : int
        Most probable run length ``c_t``.
    log_evidence : float
        ``log p(y_t | y_{0:t-1})``.
    n_hypotheses : int
        Hypotheses kept after the step.
    """

    t: int
    cp_probability: float
    map_run_length: int
    log_evidence: float
    n_hypotheses: int


def logsumexp(values: np.ndarray) -> float:
    """``log(sum(exp(values)))`` of a 1-D array, stable (a lean version of SciPy's)."""
    peak = values.max()
    if not np.isfinite(peak):
        return float(peak)
    return float(peak + np.log(np.exp(values - peak).sum()))


def log1mexp(log_p: np.ndarray) -> np.ndarray:
    """``log(1 - exp(log_p))`` for ``log_p <= 0``, accurate near both ends."""
    log_p = np.asarray(log_p, dtype=float)
    # Both branches are evaluated: log_p = 0 (a certain change) is -inf, not a warning.
    with np.errstate(divide="ignore"):
        return np.where(log_p > -0.693, np.log(-np.expm1(log_p)), np.log1p(-np.exp(log_p)))


class RunLengthFilter:
    """Online run-length posterior over an observation model and a hazard.

    Parameters
    ----------
    model : ObservationModel
        See :mod:`pliss.changepoint.models.base`.
    hazard : Hazard
        See :mod:`pliss.changepoint.hazard`.
    record_threshold : float, optional
        If given, keep ``(t, run_length, probability)`` of every hypothesis at least this
        probable, for plots of the posterior (:meth:`posterior_triplets`).
    map_segmentation : bool
        Keep the online Viterbi pointers (8 bytes a step) so :meth:`changepoints` works.
        Without them memory is constant in the stream's length.
    """

    def __init__(
        self,
        model: ObservationModel,
        hazard: Hazard,
        *,
        record_threshold: float | None = None,
        map_segmentation: bool = True,
    ):
        self.model = model
        self.hazard = hazard
        self.record_threshold = record_threshold
        self._prior = model.prior_state()
        self._constant_log_h = constant_log_hazard(hazard)
        self.t = -1
        self._states = None
        self.run_lengths = np.zeros(0, dtype=np.int64)
        self.log_probs = np.zeros(0)
        self._log_max = np.zeros(0)
        self.map_segmentation = map_segmentation
        self._backpointers = array("q")  # 8 bytes a step: the MAP segmentation's memory
        self._records: list[np.ndarray] = []
        self._rng_mark = None  # (generator, its state) before the step drew from it
        self._generation = getattr(model, "generation", None)  # of the registry its states use

    def __repr__(self) -> str:
        settings = ", ".join(f"{k}={v}" for k, v in self._repr_settings().items())
        return (f"{type(self).__name__}({self.model!r}, {self.hazard!r}"
                + (f", {settings}" if settings else "")
                + f", frames={self.t + 1}, hypotheses={self.run_lengths.shape[0]})")

    def _repr_settings(self) -> dict:
        return {}

    def _reduce(
        self, log_probs: np.ndarray, run_lengths: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Indices of the hypotheses to keep and their new log probabilities, or None for all
        (``run_lengths`` ascending, one a hypothesis)."""
        return None

    def update(self, x: Any) -> StepResult:
        """Absorb one sample and return what the posterior says about it.

        A step that raises (the model refusing the sample, an interrupt) leaves the filter as
        it was before it: the same time, hypotheses, pointers, records and random stream, so
        the caller may go on with the next sample.
        """
        x = self.model.check_sample(x)
        generation = getattr(self.model, "generation", None)
        if generation != self._generation:
            if self._states is not None:
                raise PlissInputError(
                    f"model: {self.model!r} was compacted by another filter since this one's "
                    "last sample, so its states' columns mean other counts now; give each "
                    "filter its own model")
            self._generation = generation  # nothing absorbed yet: take the compacted registry
            self.refresh_prior()
        marks = (self.t, len(self._backpointers), len(self._records))
        # The step replaces these (never changes them in place): kept to put back.
        kept = (self.run_lengths, self.log_probs, self._states, self._log_max)
        self._rng_mark = None
        try:
            return self._step(x)
        except BaseException:
            self.t = marks[0]
            del self._backpointers[marks[1]:]
            del self._records[marks[2]:]
            self.run_lengths, self.log_probs, self._states, self._log_max = kept
            if self._rng_mark is not None:
                self._rng_mark[0].bit_generator.state = self._rng_mark[1]
            raise

    def _mark_rng(self, rng: np.random.Generator) -> None:
        """Note ``rng``'s state before a step draws from it, so a failed step gives it back."""
        self._rng_mark = (rng, rng.bit_generator.state)

    def _step(self, x: Any) -> StepResult:
        # The step changes the time, the pointers, the records and the random stream as it
        # goes and assigns its new hypotheses at the end; update() restores all on failure.
        self.t += 1
        log_pred_new = float(self.model.log_predictive(self._prior, x)[0])
        if self.t == 0:
            log_joint = np.array([log_pred_new])
            log_max = log_joint.copy()
            run_lengths = np.zeros(1, dtype=np.int64)
            if self.map_segmentation:
                self._backpointers.append(-1)
        else:
            log_pred = self.model.log_predictive(self._states, x)
            if self._constant_log_h is None:
                log_h = self.hazard.log_hazard(self.run_lengths)
                log_stay = log1mexp(log_h)
                log_cp_prior = logsumexp(self.log_probs + log_h)
            else:  # the previous posterior sums to one
                log_h = log_cp_prior = self._constant_log_h
                log_stay = float(log1mexp(log_h))
            log_joint = np.concatenate(
                [[log_cp_prior + log_pred_new], self.log_probs + log_stay + log_pred]
            )
            ended = self._log_max + log_h
            best = int(np.argmax(ended))
            if self.map_segmentation:
                self._backpointers.append(int(self.run_lengths[best]))
            log_max = np.concatenate(
                [[ended[best] + log_pred_new], self._log_max + log_stay + log_pred]
            )
            run_lengths = np.concatenate([[0], self.run_lengths + 1])
        log_evidence = float(logsumexp(log_joint))
        log_probs = log_joint - log_evidence
        cp_probability = float(np.exp(log_probs[0]))
        map_run_length = int(run_lengths[np.argmax(log_probs)])
        if self.record_threshold is not None:
            keep = log_probs >= np.log(self.record_threshold)
            self._records.append(
                np.column_stack(
                    [np.full(keep.sum(), self.t), run_lengths[keep], np.exp(log_probs[keep])]
                )
            )
        # Which hypotheses survive never depends on their statistics (only on weights and
        # run lengths), so only the survivors' statistics are gathered and updated.
        indices = None
        reduced = self._reduce(log_probs, run_lengths)
        if reduced is not None:
            indices, log_probs = reduced
            run_lengths, log_max = run_lengths[indices], log_max[indices]
        states = self._updated_states(x, indices)
        self.run_lengths, self.log_probs, self._states = run_lengths, log_probs, states
        self._log_max = log_max - log_max.max()
        return StepResult(
            self.t, cp_probability, map_run_length, log_evidence, int(run_lengths.shape[0])
        )

    def _updated_states(self, x: np.ndarray, indices: np.ndarray | None) -> Any:
        """The statistics after ``x`` of the hypotheses kept, ``indices`` of the fresh segment
        followed by the previous step's (all for None)."""
        if self.t == 0:
            states = self.model.update(self._prior, x)
            return states if indices is None else self.model.take(states, indices)
        concat_take = getattr(self.model, "concat_take", None)
        update_in_place = getattr(self.model, "update_in_place", None)
        if concat_take is None or update_in_place is None:
            states = self.model.concat(self.model.update(self._prior, x),
                                       self.model.update(self._states, x))
            return states if indices is None else self.model.take(states, indices)
        return update_in_place(concat_take(self._prior, self._states, indices), x)

    @property
    def states(self) -> Any:
        """The model statistics of the current hypotheses (ordered as ``run_lengths``)."""
        return self._states

    @states.setter
    def states(self, value: Any) -> None:
        self._states = value

    def refresh_prior(self) -> None:
        """Ask the model for its prior again (after the model itself changed)."""
        self._prior = self.model.prior_state()

    def compact(self, segments, held: list = ()) -> list:
        """Compact the registry of ``segments`` (the :class:`DCMModel` of these hypotheses'
        statistics, :meth:`DCMModel.compact`) to what the hypotheses and the rows ``held``
        elsewhere hold; returns ``held`` renumbered (a no-op before the first sample)."""
        if self._states is None:
            return list(held)
        self._states, *held = segments.compact([self._states, *held])
        self._generation = getattr(self.model, "generation", None)
        self.refresh_prior()  # its registered columns were as many as before
        return held

    @property
    def map_index(self) -> int:
        """Index of the most probable current hypothesis."""
        return int(np.argmax(self.log_probs))

    def changepoints(self) -> np.ndarray:
        """MAP segmentation of the samples so far: the first index of each segment but 0.

        Raises
        ------
        RuntimeError
            When the filter was made with ``map_segmentation=False`` (no pointers kept).
        """
        if not self.map_segmentation:
            raise RuntimeError("changepoints() needs map_segmentation=True")
        if self.t < 0:
            return np.zeros(0, dtype=np.int64)
        starts = []
        end = self.t
        run_length = int(self.run_lengths[np.argmax(self._log_max)])
        while True:
            start = end - run_length
            if start <= 0:
                break
            starts.append(start)
            end = start - 1
            run_length = self._backpointers[start]
        return np.array(starts[::-1], dtype=np.int64)

    def posterior_triplets(self) -> np.ndarray:
        """``(K, 3)`` rows ``(t, run_length, probability)`` recorded so far."""
        if not self._records:
            return np.zeros((0, 3))
        return np.concatenate(self._records)
