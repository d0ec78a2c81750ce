"""PLISS's output for one frame, and its record in the RUN format (:mod:`pliss.io.run`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.records import same_fields


@dataclass(frozen=True, eq=False)
class FrameResult:
    """PLISS's output for one frame.

    Attributes
    ----------
    frame : int
    label : str
        MAP label of the MAP run length's segment.
    p_label : float
        Its probability.
    label_names : tuple of str
        Labels known at this frame (trained first, then ``new-1``, ``new-2``...).
    distribution : (L,) float
        The MAP run length's label distribution over ``label_names``.
    marginal : (L,) float
        The label distribution marginalised over run lengths.
    cp_probability : float
    map_run_length : int
    new_place : bool
        Whether a new label was created at this frame.
    forgotten : tuple of str
        Discovered labels dropped at this frame: false alarms of the novelty test (their
        segment ended up labeled as a known place) or, with ``keep_new_places=False``, every
        discovered place whose segment ended. They are absent from ``label_names``.
    """

    frame: int
    label: str
    p_label: float
    label_names: tuple[str, ...]
    distribution: np.ndarray
    marginal: np.ndarray
    cp_probability: float
    map_run_length: int
    new_place: bool
    forgotten: tuple[str, ...] = ()

    __eq__ = same_fields  # arrays by value (pliss.records)

    def to_record(self, t: float | None = None) -> dict:
        """The RUN format's per-frame record (:mod:`pliss.io.run`)."""
        return {
            "frame": self.frame,
            "t": t,
            "label": self.label,
            "p_label": self.p_label,
            "cp_probability": self.cp_probability,
            "map_run_length": self.map_run_length,
            "new_place": self.new_place,
            "forgotten": list(self.forgotten),
            "distribution": dict(zip(self.label_names, map(float, self.distribution), strict=True)),
        }


def distribution_matrix(results) -> tuple[np.ndarray, tuple[str, ...]]:
    """A run's per-frame label distributions as one array, as a RUN's ``probabilities``.

    Parameters
    ----------
    results : sequence of FrameResult
        A run's frames in order (their ``label_names`` grow as places are found and lose the
        places forgotten).

    Returns
    -------
    distributions : (T, L) float
        Each frame's ``distribution`` over ``names``; 0 for a label not known at that frame.
        Rows sum to 1: what :func:`pliss.maps.label_map` takes.
    names : tuple of str
        Every label of the run, in order of creation.
    """
    names: dict[str, int] = {}
    for result in results:
        for name in result.label_names:
            names.setdefault(name, len(names))
    out = np.zeros((len(results), len(names)))
    for row, result in enumerate(results):
        out[row, [names[n] for n in result.label_names]] = result.distribution
    return out, tuple(names)
