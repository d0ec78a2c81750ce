"""Visual-word codebooks: k-means centres, nearest-centre assignment, a safe file format.

Learning uses scikit-learn's ``MiniBatchKMeans`` (mini-batch Lloyd steps from the best of 3
k-means++ seedings by inertia, one run from it): 100k x 128 descriptors into 256 words take a
few seconds on one core, where SciPy's ``kmeans2`` takes minutes. Its centres sit a little
above full k-means' in inertia (about 3 % on 6,800 SIFT descriptors into 256 words). One seed
reproduces the codebook.

Some descriptors mix units (the texton filter bank puts colour, blur and derivative responses
side by side), so a codebook may standardise each dimension by the learning set's mean and
standard deviation before clustering (diagonal whitening, as TextonBoost does). Centres live in
the standardised space; assignment folds the standardisation into one matrix product, so it
costs the same either way.

Files are ``.npz`` without pickled objects: ``format`` (``"pliss-codebook"``), ``version``,
``kind``, ``centres`` (K, D) float32, ``mean`` (D,) and ``scale`` (D,) float32.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.npz import load_npz, save_npz
from pliss.records import same_fields
from pliss.validation import (
    SeedLike,
    as_generator,
    check_array,
    check_format_version,
    check_positive,
)

FORMAT_NAME = "pliss-codebook"
FORMAT_VERSION = 1
_ASSIGN_CHUNK = 4096  # rows per matrix product: the (chunk, K) scores stay in cache


@dataclass(frozen=True, eq=False)
class Codebook:
    """K visual words in a D-dimensional descriptor space.

    Attributes
    ----------
    kind : str
        The feature kind whose descriptors it quantises (``"sift"``, ``"centrist5"``, ...).
    centres : (K, D) float32
        Word centres in the standardised space ``(x - mean) / scale``.
    mean, scale : (D,) float32
        Standardisation (zeros and ones when none).
    source : str or None
        File it was read from, for error messages.
    """

    kind: str
    centres: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    source: str | None = field(default=None, compare=False)

    __eq__ = same_fields  # arrays by value (pliss.records)

    @property
    def n_words(self) -> int:
        """Words K (cluster centres)."""
        return int(self.centres.shape[0])

    @property
    def width(self) -> int:
        """Descriptor dimension D."""
        return int(self.centres.shape[1])

    @cached_property
    def _projection(self) -> tuple[np.ndarray, np.ndarray]:
        # ||z - c||^2 with z = (x - m) / s equals ||z||^2 - 2 (x . c/s - m/s . c) + ||c||^2, so
        # argmin_c = argmax_c (x @ W - b) with W = (c / s).T and b = ||c||^2 / 2 + (m / s) . c.
        centres = self.centres.astype(np.float64)
        weights = (centres / self.scale).T
        bias = 0.5 * (centres**2).sum(axis=1) + centres @ (self.mean / self.scale)
        return np.ascontiguousarray(weights, dtype=np.float32), bias.astype(np.float32)

    def assign(self, descriptors: np.ndarray) -> np.ndarray:
        """Nearest word of each descriptor (Euclidean in the standardised space).

        Parameters
        ----------
        descriptors : (N, D) float
            In the descriptor's own units.

        Returns
        -------
        (N,) intp
            Word indices in ``[0, K)``.
        """
        descriptors = np.asarray(descriptors, dtype=np.float32)
        if descriptors.ndim != 2 or descriptors.shape[1] != self.width:
            raise PlissInputError(
                f"descriptors: expected shape (N, {self.width}) for this codebook, got "
                f"{descriptors.shape}", source=self.source,
            )
        weights, bias = self._projection
        words = np.empty(len(descriptors), np.intp)
        buffer = np.empty((min(len(descriptors), _ASSIGN_CHUNK), self.n_words), np.float32)
        for start in range(0, len(descriptors), _ASSIGN_CHUNK):
            part = descriptors[start : start + _ASSIGN_CHUNK]
            scores = buffer[: len(part)]  # one buffer: no fresh pages per chunk
            np.matmul(part, weights, out=scores)
            scores -= bias
            scores.argmax(axis=1, out=words[start : start + len(part)])
        return words


def check_codebook(codebook, *, kind: str, width: int) -> Codebook:
    """Return ``codebook`` if it quantises ``width``-D descriptors of ``kind``; raise otherwise."""
    if not isinstance(codebook, Codebook):
        raise PlissInputError(
            f"codebook: kind {kind!r} needs a Codebook of {width}-D descriptors, got "
            f"{type(codebook).__name__}"
        )
    if codebook.width != width:
        raise PlissInputError(
            f"codebook: kind {kind!r} expects descriptors of width {width}, the codebook's centres "
            f"have width {codebook.width} (a codebook of kind {codebook.kind!r}?)",
            source=codebook.source,
        )
    if codebook.kind != kind:
        raise PlissInputError(
            f"codebook: expected a codebook of kind {kind!r}, got kind {codebook.kind!r}",
            source=codebook.source,
        )
    return codebook


def learn_codebook(
    descriptors: np.ndarray, *, kind: str, n_words: int = 256, standardise: bool = False,
    rng: SeedLike = None, batch_size: int = 1024, n_init: int = 3, max_iter: int = 100,
) -> Codebook:
    """Cluster descriptors into ``n_words`` words with mini-batch k-means.

    Parameters
    ----------
    descriptors : (N, D) float
        Learning set, ``N >= n_words``.
    kind : str
        Feature kind recorded in the codebook.
    n_words : int
        K, the number of words (256 in the paper).
    standardise : bool
        Scale each dimension to zero mean and unit variance first.
    rng : int or numpy.random.Generator, optional
        Seed; the same seed and data give the same codebook.
    batch_size, n_init, max_iter : int
        ``MiniBatchKMeans`` settings.

    Returns
    -------
    Codebook
    """
    from sklearn.cluster import MiniBatchKMeans

    descriptors = check_array(descriptors, "descriptors", ndim=2, dtype=np.float32)
    n_words = int(check_positive(n_words, "n_words", integer=True))
    if len(descriptors) < n_words:
        raise PlissInputError(
            f"descriptors: k-means into {n_words} words (n_words, --words) needs at least "
            f"{n_words} descriptors, got {len(descriptors)}: ask for fewer words or more images"
        )
    distinct = len(np.unique(descriptors, axis=0))
    if distinct < n_words:  # flat images: k-means would repeat one word
        raise PlissInputError(
            f"descriptors: only {distinct} distinct among {len(descriptors)} (flat or repeated "
            f"images?); k-means into {n_words} words needs at least {n_words}")
    width = descriptors.shape[1]
    mean = np.zeros(width, np.float32)
    scale = np.ones(width, np.float32)
    if standardise:
        mean = descriptors.mean(axis=0, dtype=np.float64).astype(np.float32)
        std = descriptors.std(axis=0, dtype=np.float64)
        scale = np.where(std > 1e-12, std, 1.0).astype(np.float32)
    points = (descriptors - mean) / scale
    seed = int(as_generator(rng).integers(2**31 - 1))
    kmeans = MiniBatchKMeans(
        n_clusters=n_words, init="k-means++", n_init=n_init, max_iter=max_iter,
        batch_size=batch_size, random_state=seed,
    )
    kmeans.fit(points)
    centres = kmeans.cluster_centers_.astype(np.float32)
    return Codebook(kind=kind, centres=centres, mean=mean, scale=scale)


def save_codebook(path: str | os.PathLike, codebook: Codebook) -> None:
    """Write ``codebook`` to ``path`` (``.npz``, atomically, no pickle)."""
    save_npz(
        path, format=np.array(FORMAT_NAME), version=np.array(FORMAT_VERSION),
        kind=np.array(codebook.kind), centres=codebook.centres, mean=codebook.mean,
        scale=codebook.scale,
    )


def load_codebook(path: str | os.PathLike) -> Codebook:
    """Read a codebook written by :func:`save_codebook`, checking every field."""
    path = Path(path)
    source = str(path)
    fields = load_npz(path, ("format", "version", "kind", "centres", "mean", "scale"),
                      content=f"a {FORMAT_NAME} file")
    if str(fields["format"]) != FORMAT_NAME:
        raise PlissInputError(
            f"field 'format': expected {FORMAT_NAME!r}, got {str(fields['format'])!r}",
            source=source,
        )
    check_format_version(fields["version"], FORMAT_VERSION, source=source)
    centres = check_array(fields["centres"], "centres", ndim=2, dtype=np.float32, min_rows=1,
                          source=source)
    width = centres.shape[1]
    vectors = {}
    for key in ("mean", "scale"):
        vectors[key] = check_array(fields[key], key, ndim=1, dtype=np.float32, source=source)
        if vectors[key].shape != (width,):
            raise PlissInputError(
                f"field {key!r}: expected shape ({width},) to match centres, got "
                f"{vectors[key].shape}", source=source,
            )
    if (vectors["scale"] <= 0).any():
        k = int(np.argmax(vectors["scale"] <= 0))
        raise PlissInputError(f"field 'scale': expected positive values, got "
                              f"{vectors['scale'][k]} at {k}", source=source)
    return Codebook(kind=str(fields["kind"]), centres=centres, mean=vectors["mean"],
                    scale=vectors["scale"], source=source)
