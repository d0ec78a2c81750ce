"""Place models: one DCM parameter per label, the prior ``alpha0`` (:mod:`pliss.places.prior`)
beside them, and their file format.

A place (or place category) is a Dirichlet compound multinomial over visual-word histograms
(eq. 12 of the PLISS paper); :func:`pliss.places.fitting.fit_place_models` fits them.

File format (``.npz``, no pickled objects): ``format = "pliss-places"``, ``version = 1``,
``names`` (L,) str, ``alphas`` (L, D) float, ``alpha0`` (D,) float, ``thresholds`` (L, M) float
and ``threshold_lengths`` (M,) int (the calibrated novelty thresholds,
:mod:`pliss.places.novelty`), ``significance`` float, ``threshold_prior_strength`` float
(the segment estimator's regularisation the thresholds hold for; absent in older files),
``frame_total`` float (typical counts per histogram), ``train_counts`` (L,) int (training
histograms per label), ``train_visits`` (L,) int (runs of them), ``view_ratio`` float (how
much more alike consecutive frames of one label are than the label's frames at large; absent
when unknown), ``threshold_view_ratio`` float (the one the thresholds were calibrated with;
absent for a null of independent frames), ``heldout_quantiles`` (M,) float (the level the
thresholds were set at on held-out training visits, :mod:`pliss.places.heldout`; absent for
the bootstrap's own level), ``prior_thresholds`` (M,) float (the same test's thresholds
for the prior ``alpha0``, which stand in for a place being discovered; absent in older files) and
``view_counts`` (V, D) int and ``view_labels`` (V,) int (the training frames a place keeps as
its views, :mod:`pliss.places.mixture`; absent when it keeps none), ``view_mixture_ratio``
float (the views' own ratio, by leave-one-out likelihood; absent in older files, whose
views take ``view_ratio``) and
``meta`` (a JSON string of free-form provenance). Files that instead hold
``view_concentration`` (written before the view ratio) load without it, and their
thresholds, if calibrated for shared views, are dropped: they held for another null.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.npz import load_npz, save_npz
from pliss.io.text import JSON_ERRORS, meta_json
from pliss.places.frames import (
    DEFAULT_MAX_TOTAL,
)
from pliss.places.mixture import TrainingViews
from pliss.places.views import view_concentration
from pliss.records import same_fields
from pliss.validation import check_array, check_format_version, check_label_names

FORMAT_NAME = "pliss-places"
FORMAT_VERSION = 1
DEFAULT_PRIOR_STRENGTH = 50.0
"""Frames' worth of ``alpha0`` regularising a segment's online DCM parameter (the labeler's
default, and the estimator the stored novelty thresholds are calibrated for)."""


@dataclass(frozen=True, eq=False, repr=False)
class PlaceModels:
    """Trained place models.

    Attributes
    ----------
    names : tuple of str
        ``L`` label names.
    alphas : (L, D) float
        DCM parameter per label.
    alpha0 : (D,) float
        Prior parameter of a new segment.
    thresholds : (L, M) float, optional
        Calibrated novelty thresholds per label and segment length.
    threshold_lengths : (M,) int, optional
        The segment lengths (frames) of the threshold columns.
    significance : float
        Level the thresholds were calibrated at.
    threshold_prior_strength : float, optional
        ``prior_strength`` of the segment estimator the thresholds were calibrated with: the
        statistic's null distribution depends on it, so a labeler using another value
        calibrates again (None: unknown, as in files written before it was recorded).
    frame_total : float
        Typical number of features per histogram (used by calibration).
    train_counts : (L,) int, optional
        Histograms each label was fitted to (used by calibration).
    train_visits : (L,) int, optional
        Runs of consecutive training histograms of each label: the visits, hence the views,
        its model was fitted to (used by calibration with shared views; None: unknown, each
        histogram its own view).
    view_ratio : float, optional
        How much more alike a few consecutive training frames of one label are than the
        label's frames at large (:func:`pliss.places.views.estimate_view_ratio`): a segment's
        view of a place of precision ``s`` has precision ``(s + 1) * view_ratio - 1``
        (:meth:`view_concentrations`), and the novelty test's bootstrap segments share such
        a view when the labeler is asked to (:mod:`pliss.places.novelty`). The places' kept
        views take their own ratio (``views.ratio``) when they carry one, this one when
        not (views kept before it was stored). None: unknown.
    threshold_view_ratio : float, optional
        The view ratio the stored thresholds were calibrated with (None: segments of
        independent frames, the default null).
    heldout_quantiles : (M,) float, optional
        The standardised level the stored thresholds were set at on held-out training
        visits (:mod:`pliss.places.heldout`; NaN at lengths too few windows reached). None:
        the bootstrap's own level, the default.
    prior_thresholds : (M,) float, optional
        The novelty test's thresholds for the prior ``alpha0``, calibrated with the labels'
        (same lengths, level, estimator and null, ``frame_total`` counts per histogram). A
        labeler tests a place it is still discovering (its model the segment's own fit) by
        them; such a test is of the discovery's own segment, which cannot make a place
        again, so they decide no new place (``alpha0`` itself is not tested). Stored so that
        a labeler does not stop to calibrate them at that test. None: calibrated by the
        labeler (files written before they were stored).
    views : TrainingViews, optional
        Training frames kept as the places' views: a labeler then scores a frame by each
        place's mixture of them (:mod:`pliss.places.mixture`). None: one DCM per place.
    max_total : int or None
        Histograms were thinned to at most this many counts (:func:`thin_histograms`); the
        labeler thins its input the same way.
    meta : dict
        Free-form provenance (feature kind, codebook, training files).
    """

    names: tuple[str, ...]
    alphas: np.ndarray
    alpha0: np.ndarray
    thresholds: np.ndarray | None = None
    threshold_lengths: np.ndarray | None = None
    significance: float = 0.01
    threshold_prior_strength: float | None = None
    frame_total: float = 0.0
    train_counts: np.ndarray | None = None
    train_visits: np.ndarray | None = None
    view_ratio: float | None = None
    threshold_view_ratio: float | None = None
    heldout_quantiles: np.ndarray | None = None
    prior_thresholds: np.ndarray | None = None
    max_total: int | None = DEFAULT_MAX_TOTAL
    views: TrainingViews | None = None
    meta: dict = field(default_factory=dict)

    __eq__ = same_fields  # arrays by value (pliss.records)

    def __repr__(self) -> str:
        stored = ("none" if self.thresholds is None else
                  f"{len(self.threshold_lengths)} lengths at {self.significance:g}")
        return (f"PlaceModels(names={self.names}, dim={self.dim}, thresholds: {stored}, "
                f"view_ratio={self.view_ratio}, views={self.views is not None}, "
                f"max_total={self.max_total})")

    @property
    def dim(self) -> int:
        """Words ``D`` of the histograms the models are of."""
        return int(self.alpha0.shape[0])

    @property
    def n_labels(self) -> int:
        """Places ``L``."""
        return len(self.names)

    def view_concentrations(self) -> np.ndarray | None:
        """``(L,)`` DCM precision of one view of each label (None when the ratio is unknown)."""
        if self.view_ratio is None:
            return None
        return view_concentration(self.alphas.sum(axis=1), self.view_ratio)

    def with_thresholds(
        self, thresholds, lengths, significance, prior_strength, view_ratio=None,
        heldout_quantiles=None, prior_thresholds=None,
    ) -> PlaceModels:
        """A copy holding calibrated thresholds: ``thresholds`` (L, M) and the prior's
        ``prior_thresholds`` (M,) (None: not calibrated) at ``lengths`` (M,), for the
        ``significance``, the segment estimator's ``prior_strength``, the null's
        ``view_ratio`` and the held-out level's ``heldout_quantiles`` (M,)."""
        return replace(
            self,
            thresholds=np.asarray(thresholds, dtype=float),
            threshold_lengths=np.asarray(lengths, dtype=np.int64),
            significance=float(significance),
            threshold_prior_strength=float(prior_strength),
            threshold_view_ratio=None if view_ratio is None else float(view_ratio),
            heldout_quantiles=(None if heldout_quantiles is None
                               else np.asarray(heldout_quantiles, dtype=float)),
            prior_thresholds=(None if prior_thresholds is None
                              else np.asarray(prior_thresholds, dtype=float)),
        )

    def thresholds_hold_for(
        self, significance: float, prior_strength: float, view_ratio=None, heldout=False
    ) -> bool:
        """Whether the stored thresholds were calibrated at this level for this estimator and
        this null (``view_ratio``, None for independent frames; ``heldout``, set at the level
        of held-out training visits)."""
        stored = self.threshold_view_ratio
        same_null = (stored is None and view_ratio is None) or (
            stored is not None and view_ratio is not None and np.isclose(stored, view_ratio)
        )
        return (
            self.thresholds is not None
            and self.threshold_prior_strength is not None
            and np.isclose(self.significance, significance)
            and np.isclose(self.threshold_prior_strength, prior_strength)
            and same_null
            and (self.heldout_quantiles is not None) == bool(heldout)
        )

    def save(self, path: str | os.PathLike) -> None:
        """Write the models to ``path`` (``.npz``), atomically."""
        arrays = {
            "format": np.array(FORMAT_NAME),
            "version": np.array(FORMAT_VERSION),
            "names": np.array(self.names, dtype=str),
            "alphas": self.alphas,
            "alpha0": self.alpha0,
            "significance": np.array(self.significance),
            "frame_total": np.array(self.frame_total),
            "meta": np.array(meta_json(self.meta)),
        }
        arrays["max_total"] = np.array(-1 if self.max_total is None else self.max_total)
        if self.train_counts is not None:
            arrays["train_counts"] = np.asarray(self.train_counts, dtype=np.int64)
        if self.train_visits is not None:
            arrays["train_visits"] = np.asarray(self.train_visits, dtype=np.int64)
        if self.view_ratio is not None:
            arrays["view_ratio"] = np.array(self.view_ratio)
        if self.thresholds is not None:
            arrays["thresholds"] = self.thresholds
            arrays["threshold_lengths"] = self.threshold_lengths
            if self.threshold_prior_strength is not None:
                arrays["threshold_prior_strength"] = np.array(self.threshold_prior_strength)
            if self.threshold_view_ratio is not None:
                arrays["threshold_view_ratio"] = np.array(self.threshold_view_ratio)
            if self.heldout_quantiles is not None:
                arrays["heldout_quantiles"] = self.heldout_quantiles
            if self.prior_thresholds is not None:
                arrays["prior_thresholds"] = self.prior_thresholds
        arrays.update({} if self.views is None else self.views.fields())
        save_npz(path, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> PlaceModels:
        """Read models written by :meth:`save`; a corrupt or foreign file raises clearly."""
        path = Path(path)
        fields = load_npz(path, content="place models")
        if str(fields.get("format", "")) != FORMAT_NAME:
            raise PlissInputError(
                f"field 'format': expected {FORMAT_NAME!r}, got {fields.get('format')!r}",
                source=str(path),
            )
        check_format_version(fields.get("version"), FORMAT_VERSION, source=str(path))
        for key in ("names", "alphas", "alpha0"):
            if key not in fields:
                raise PlissInputError(f"missing field {key!r}", source=str(path))
        names = check_label_names((str(n) for n in fields["names"]), "field 'names'",
                                  source=str(path))
        alphas = check_array(fields["alphas"], "alphas", ndim=2, source=str(path))
        alpha0 = check_array(fields["alpha0"], "alpha0", ndim=1, source=str(path))
        if alphas.shape != (len(names), alpha0.shape[0]):
            raise PlissInputError(
                f"field 'alphas': expected shape ({len(names)}, {alpha0.shape[0]}) for "
                f"{len(names)} names, got {alphas.shape}",
                source=str(path),
            )
        for key, values in (("alphas", alphas), ("alpha0", alpha0)):
            if (values <= 0).any():
                where = np.argwhere(values <= 0)[0]
                raise PlissInputError(f"field {key!r}: expected values > 0, got "
                                      f"{values[tuple(where)]} at {where.tolist()}",
                                      source=str(path))
        try:
            meta = json.loads(str(fields.get("meta", "{}")))
        except JSON_ERRORS:
            raise PlissInputError("field 'meta': not valid JSON", source=str(path)) from None
        thresholds, lengths = fields.get("thresholds"), fields.get("threshold_lengths")
        quantiles = fields.get("heldout_quantiles")
        prior = fields.get("prior_thresholds")
        if "threshold_view_concentration" in fields:  # a shared-view null of an older kind
            thresholds = lengths = quantiles = prior = None
        _check_thresholds(path, len(names), thresholds, lengths, heldout_quantiles=quantiles,
                          prior_thresholds=prior)
        significance = float(fields.get("significance", 0.01))
        if not 0.0 < significance < 1.0:
            raise PlissInputError(f"field 'significance': expected a level in (0, 1), got "
                                  f"{significance}", source=str(path))
        return cls(
            names=names,
            alphas=alphas,
            alpha0=alpha0,
            thresholds=thresholds,
            threshold_lengths=lengths,
            significance=significance,
            threshold_prior_strength=(float(fields["threshold_prior_strength"])
                                      if "threshold_prior_strength" in fields else None),
            frame_total=_count(fields, "frame_total", path, default=0.0, integer=False),
            train_counts=_counts(fields, "train_counts", path, len(names)),
            train_visits=_counts(fields, "train_visits", path, len(names)),
            view_ratio=_positive_or_none(fields, "view_ratio", path),
            threshold_view_ratio=_positive_or_none(fields, "threshold_view_ratio", path),
            heldout_quantiles=None if quantiles is None else quantiles.astype(float),
            prior_thresholds=None if prior is None else prior.astype(float),
            max_total=_count(fields, "max_total", path, default=None, minimum=1, absent=-1),
            views=TrainingViews.from_fields(fields, path, len(names), alpha0.shape[0]),
            meta=meta,
        )


def _counts(fields: dict, key: str, path: Path, n_labels: int) -> np.ndarray | None:
    """Per-label frame or visit counts ``(L,)``, whole and non-negative, or None."""
    if key not in fields:
        return None
    values = check_array(fields[key], key, ndim=1, nonnegative=True, integral=True,
                         source=str(path))
    if values.shape[0] != n_labels:
        raise PlissInputError(f"field {key!r}: expected one count per label ({n_labels}), got "
                              f"{values.shape[0]}", source=str(path))
    return values.astype(np.int64)


def _count(fields: dict, key: str, path: Path, *, default, minimum: float = 0,
           integer: bool = True, absent=None):
    """A scalar count (``absent``: the writer's value for none), else an error naming it."""
    if key not in fields:
        return default
    value = np.asarray(fields[key])
    if not value.ndim and np.issubdtype(value.dtype, np.number) and value == absent:
        return default
    if (value.ndim or not np.issubdtype(value.dtype, np.number) or not np.isfinite(value)
            or value < minimum or (integer and value != np.round(value))):
        kind = "an integer" if integer else "a number"
        raise PlissInputError(f"field {key!r}: expected {kind} >= {minimum:g}, got "
                              f"{value.tolist()!r}", source=str(path))
    return int(value) if integer else float(value)


def _positive_or_none(fields: dict, key: str, path: Path) -> float | None:
    if key not in fields:
        return None
    value = float(fields[key])
    if not value > 0:
        raise PlissInputError(f"field {key!r}: expected a value > 0, got {value}",
                              source=str(path))
    return value


def _check_thresholds(path, n_labels: int, thresholds, lengths, **per_length) -> None:
    """Stored thresholds ``(L, M)`` at ``lengths`` ``(M,)`` (increasing whole frames), and
    ``(M,)`` values per length (``heldout_quantiles`` may be NaN: too few held-out windows)."""
    if lengths is not None and not (lengths.ndim == 1 and lengths.size and np.isfinite(
            lengths).all() and (lengths >= 1).all() and (lengths == np.round(lengths)).all()
            and (np.diff(lengths) > 0).all()):
        raise PlissInputError(f"field 'threshold_lengths': expected increasing whole frame "
                              f"counts >= 1 (M,), got {lengths.tolist()}", source=str(path))
    m = -1 if lengths is None else lengths.size
    for key, values in {"thresholds": thresholds, **per_length}.items():
        shape = (n_labels, m) if key == "thresholds" else (m,)
        if values is not None and (lengths is None or values.shape != shape):
            raise PlissInputError(f"field {key!r}: expected shape {shape} (threshold_lengths "
                                  f"{'missing' if lengths is None else lengths.tolist()}), got "
                                  f"{values.shape}", source=str(path))
        if values is not None and key != "heldout_quantiles" and np.isnan(values).any():
            raise PlissInputError(f"field {key!r}: expected numbers, got NaN at "
                                  f"{np.argwhere(np.isnan(values))[0].tolist()}", source=str(path))
