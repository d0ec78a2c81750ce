"""Read the HIST.npz files ``pliss features`` writes: ``histograms`` (T, D), optional ``labels``."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.npz import load_npz
from pliss.io.text import read_text
from pliss.places.frames import check_histograms


def read_histograms(
    path: str | os.PathLike, *, dim: int | None = None, need_labels: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """Histograms ``(T, D)`` int64 and labels ``(T,)`` str (or None) from a HIST.npz.

    Raises
    ------
    PlissInputError
        Unreadable file, missing arrays, no histograms, negative or fractional counts, a
        width other than ``dim``, or labels that do not match the histograms one to one.
    """
    path = Path(path)
    arrays = load_npz(path, ("histograms",), content="histograms")
    histograms, labels = arrays["histograms"], arrays.get("labels")
    histograms = check_histograms(histograms, "histograms", dim=dim, source=str(path))
    if histograms.shape[0] == 0:
        raise PlissInputError("field 'histograms': expected at least one histogram, got none",
                              source=str(path))
    if labels is not None:
        labels = np.asarray(labels).astype(str)
        if labels.shape != (histograms.shape[0],):
            raise PlissInputError(
                f"field 'labels': expected {histograms.shape[0]} labels (one per histogram), "
                f"got shape {labels.shape}",
                source=str(path),
            )
    elif need_labels:
        raise PlissInputError("expected an array named 'labels' to train on", source=str(path))
    return histograms, labels


def histogram_features(path: str | os.PathLike) -> dict | None:
    """The features a HIST.npz of ``pliss features`` was computed with: ``{"kind", "levels",
    "n_words"}``, or None for histograms made otherwise (without those fields)."""
    arrays = load_npz(Path(path), ("histograms",), content="histograms")
    if not {"kind", "levels", "n_words"} <= set(arrays):
        return None
    try:
        return {"kind": str(arrays["kind"]), "levels": int(arrays["levels"]),
                "n_words": int(arrays["n_words"])}
    except (TypeError, ValueError):
        raise PlissInputError("fields 'kind', 'levels', 'n_words': expected a name and two "
                              "integers", source=str(path)) from None


def check_same_features(hist: str | os.PathLike, made: dict | None, models: str) -> None:
    """Refuse histograms of other features than the place models' ``made`` (as recorded by
    ``pliss fit-places``, or the ``kind`` and ``levels`` of a ``pliss train`` model whose
    ``places.npz`` they are; the keys ``made`` has are compared): their widths can agree
    (256 SIFT words and CENTRIST 3x3's 256 codes, each on a two-level pyramid, are 1,024
    bins)."""
    features = histogram_features(hist)
    if made and features and {key: features.get(key) for key in made} != made:
        raise PlissInputError(f"the histograms are {features}, the place models {models} were "
                              f"fitted to {made}; compute them with the same features",
                              source=str(hist))


def model_features(places: str | os.PathLike) -> dict | None:
    """``{"kind", "levels"}`` of the ``pliss train`` model whose ``places.npz`` is ``places``
    (its ``model.json`` beside it), or None."""
    meta_path = Path(places).parent / "model.json"
    if Path(places).name != "places.npz" or not meta_path.is_file():
        return None
    try:
        meta = json.loads(read_text(meta_path))
        return {"kind": str(meta["kind"]), "levels": int(meta["levels"])}
    except (KeyError, TypeError, ValueError, RecursionError):  # ValueError: bad JSON too
        return None  # a damaged model.json is for `pliss run` to name
