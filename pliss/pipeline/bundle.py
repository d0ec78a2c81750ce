"""A trained model bundle: everything ``pliss run`` needs to turn images into place labels.

The bundle is one folder (``MODEL``), written atomically:

* ``model.json``: ``format = "pliss-model"``, ``version = 1``, ``kind`` (a
  :data:`pliss.features.KINDS` name), ``levels`` (finest pyramid level), ``max_side`` (image
  resizing of :class:`pliss.features.FeatureExtractor`, null for none), ``codebook`` (file
  name or null), ``places`` (file name) and ``meta`` (training provenance: sources, ``every``,
  frame counts per label);
* ``places.npz``: the :class:`pliss.places.PlaceModels` (names, alphas, alpha0, thresholds);
* ``codebook.npz``: the :class:`pliss.features.Codebook`, for every kind but ``centrist3``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from pliss.errors import PlissInputError
from pliss.features import Codebook, FeatureExtractor, load_codebook, save_codebook
from pliss.features.registry import get_kind
from pliss.io.atomic import atomic_directory
from pliss.io.text import JSON_ERRORS, meta_json, read_text
from pliss.places import PlaceModels
from pliss.records import same_fields
from pliss.validation import check_format_version

FORMAT_NAME = "pliss-model"
FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False, repr=False)
class ModelBundle:
    """Feature extraction settings and place models, saved and loaded together.

    Attributes
    ----------
    kind : str
        Feature kind (``sift``, ``centrist3``, ``centrist5``, ``texton``).
    levels : int
        Finest spatial-pyramid level (1: the paper's two-level pyramid).
    max_side : int or None
        Longer image side features are computed at (pixels).
    codebook : Codebook or None
        Visual words (None for ``centrist3``).
    places : PlaceModels
        One DCM per trained label and the prior ``alpha0``.
    meta : dict
        JSON-serialisable provenance.
    """

    kind: str
    levels: int
    max_side: int | None
    codebook: Codebook | None
    places: PlaceModels
    meta: dict = field(default_factory=dict)

    __eq__ = same_fields  # arrays by value (pliss.records)

    def __repr__(self) -> str:
        words = None if self.codebook is None else self.codebook.n_words
        return (f"ModelBundle(kind={self.kind!r}, levels={self.levels}, "
                f"max_side={self.max_side}, codebook_words={words}, places={self.places!r})")

    def extractor(self) -> FeatureExtractor:
        """The :class:`FeatureExtractor` the models were trained with."""
        return FeatureExtractor(self.kind, codebook=self.codebook, levels=self.levels,
                                max_side=self.max_side)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the bundle folder ``path`` (replaced only once complete)."""
        path = Path(path)
        with atomic_directory(path, marker="model.json") as tmp:
            self.places.save(tmp / "places.npz")
            if self.codebook is not None:
                save_codebook(tmp / "codebook.npz", self.codebook)
            description = {
                "format": FORMAT_NAME, "version": FORMAT_VERSION, "kind": self.kind,
                "levels": self.levels, "max_side": self.max_side,
                "codebook": None if self.codebook is None else "codebook.npz",
                "places": "places.npz", "labels": list(self.places.names), "meta": self.meta,
            }
            (tmp / "model.json").write_text(meta_json(description, indent=2), encoding="utf-8")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> ModelBundle:
        """Read a bundle folder; a missing or foreign file raises naming it."""
        path = Path(path)
        description_path = path / "model.json"
        if not description_path.is_file():
            raise PlissInputError("not a model folder: model.json is missing",
                                  source=str(description_path))
        try:
            description = json.loads(read_text(description_path))
        except JSON_ERRORS as exc:
            raise PlissInputError(f"not a model folder ({exc})",
                                  source=str(description_path)) from None
        if not isinstance(description, dict) or description.get("format") != FORMAT_NAME:
            raise PlissInputError(f"field 'format': expected {FORMAT_NAME!r}",
                                  source=str(description_path))
        source = str(description_path)
        check_format_version(description.get("version"), FORMAT_VERSION, source=source)
        for key in ("kind", "levels", "places"):
            if key not in description:
                raise PlissInputError(f"missing field {key!r}", source=source)
        try:  # the extractor's own checks (kind, levels, max_side), named by this file
            kind = get_kind(str(description["kind"])).name
            levels, max_side = description["levels"], description.get("max_side")
            for key, value in (("levels", levels), ("max_side", max_side)):
                if not (_is_integer(value) or (value is None and key == "max_side")):
                    raise PlissInputError(f"{key}: expected an integer, got {value!r}")
        except PlissInputError as exc:
            raise PlissInputError(f"field {exc}", source=source) from None
        if not isinstance(description.get("meta", {}), (dict, type(None))):
            raise PlissInputError(f"field 'meta': expected an object, got "
                                  f"{description['meta']!r}", source=source)
        codebook = None
        if description.get("codebook"):
            codebook = load_codebook(path / str(description["codebook"]))
        places = PlaceModels.load(path / str(description["places"]))
        labels = description.get("labels")
        if labels is not None and labels != list(places.names):
            raise PlissInputError(
                f"field 'labels': {labels!r} disagree with the place models' names "
                f"{list(places.names)} ({description['places']}); the folder mixes two models",
                source=source)
        bundle = cls(kind=kind, levels=levels, max_side=max_side, codebook=codebook,
                     places=places, meta=dict(description.get("meta") or {}))
        try:
            extractor = bundle.extractor()  # checks kind, codebook and levels agree
        except PlissInputError as exc:
            raise PlissInputError(f"fields 'kind', 'levels', 'max_side' and 'codebook' make no "
                                  f"feature extractor: {exc}", source=source) from None
        if extractor.dimension != places.dim:
            raise PlissInputError(
                f"places.npz: expected {extractor.dimension} bins ({kind}, levels "
                f"{bundle.levels}), got {places.dim}", source=str(path))
        return bundle


def _is_integer(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
