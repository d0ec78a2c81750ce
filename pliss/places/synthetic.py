"""Synthetic histogram streams with ground truth, shared by tests, docs and benchmarks.

Places are DCMs over ``dim`` words: each place's word distribution mixes a distribution shared
by the whole world with one of its own (so places overlap, as real rooms do), and its precision
sets how much frames of one place vary. A tour visits places for random dwell times, revisits
trained places, and enters places no model was trained on. With a ``view_concentration``, the
frames of one visit share a view, as a camera's consecutive frames do: the visit draws its
word proportions ``theta ~ Dir(alpha)`` once and its frames from ``DCM(c theta)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.records import same_fields
from pliss.validation import SeedLike, as_generator, check_positive, check_probability


@dataclass(frozen=True, eq=False, repr=False)
class PlaceStream:
    """A synthetic stream and its truth.

    Attributes
    ----------
    histograms : (T, D) int64
    labels : (T,) str
        Place name per frame (``place-k`` for trained places, ``unseen-k`` for the others).
    changepoints : (K,) int
        First frame of every visit but the first.
    alphas : dict
        Place name -> ``(D,)`` DCM parameter.
    world : (D,) float
        The shared word distribution (its scaled version is a natural ``alpha0``).
    """

    histograms: np.ndarray
    labels: np.ndarray
    changepoints: np.ndarray
    alphas: dict
    world: np.ndarray

    __eq__ = same_fields  # arrays by value (pliss.records)

    def __repr__(self) -> str:
        n, dim = self.histograms.shape
        return (f"PlaceStream(frames={n}, dim={dim}, places={sorted(self.alphas)}, "
                f"changepoints={len(self.changepoints)})")


def place_alphas(
    names, *, dim: int, precision: float, sharing: float, rng
) -> tuple[dict, np.ndarray]:
    """DCM parameters of places that share ``sharing`` of their word mass with the world."""
    world = rng.dirichlet(np.full(dim, 0.5))
    alphas = {}
    for name in names:
        own = rng.dirichlet(np.full(dim, 0.2))
        alphas[name] = precision * (sharing * world + (1.0 - sharing) * own) + 1e-3
    return alphas, world


def sample_histograms(
    alpha: np.ndarray, n: int, total: int, rng, view_concentration: float | None = None
) -> np.ndarray:
    """``(n, D)`` histograms of ``total`` counts from ``DCM(alpha)``; with
    ``view_concentration``, ``n`` frames of one visit (module docstring)."""
    if view_concentration is not None:
        view = rng.dirichlet(alpha)
        alpha = np.maximum(view_concentration * view, 1e-6)
    theta = rng.gamma(np.broadcast_to(alpha, (n, alpha.shape[0])))
    theta /= theta.sum(axis=1, keepdims=True)
    return np.vstack([rng.multinomial(total, p) for p in theta]).astype(np.int64)


def make_place_stream(
    *,
    n_known: int = 5,
    n_unseen: int = 2,
    dim: int = 1024,
    frame_total: int = 1200,
    n_visits: int = 20,
    dwell=(60, 200),
    precision: float = 400.0,
    sharing: float = 0.5,
    view_concentration: float | None = None,
    view_frames: int | None = None,
    rng: SeedLike = None,
) -> PlaceStream:
    """A tour over ``n_known`` trained and ``n_unseen`` unseen places.

    Every unseen place is visited once, after every trained place has been visited; trained
    places are revisited. Consecutive visits are to different places. With
    ``view_concentration``, each visit's frames share a view (module docstring), or, with
    ``view_frames`` too, each run of ``view_frames`` frames of a visit does (a camera turning
    from one wall to the next).

    Parameters
    ----------
    n_known, n_unseen : int
        Places the stream revisits (``place-k``) and visits once at its end (``unseen-k``).
    dim : int
        Words ``D`` of a histogram.
    frame_total : int
        Counts of every histogram.
    n_visits : int
        Visits of the trained places (the unseen ones come after).
    dwell : (int, int)
        Frames of a visit, drawn uniformly in this closed range.
    precision : float
        ``sum(alpha)`` of every place's DCM.
    sharing : float
        Share in [0, 1] of each place's word mass taken from the world's distribution.
    view_concentration : float, optional
        Precision of a view (a visit's, or ``view_frames``' frames') around its place.
    view_frames : int, optional
        Frames sharing one view within a visit (with ``view_concentration``).
    rng : int or numpy.random.Generator, optional

    Returns
    -------
    PlaceStream
    """
    rng = as_generator(rng)
    n_unseen = int(check_positive(n_unseen, "n_unseen", strict=False, integer=True))
    n_known, dim, frame_total, n_visits = (
        int(check_positive(value, name, integer=True)) for name, value in
        (("n_known", n_known), ("dim", dim), ("frame_total", frame_total),
         ("n_visits", n_visits)))
    check_positive(precision, "precision")
    check_probability(sharing, "sharing", open_interval=False)
    if view_concentration is not None:
        check_positive(view_concentration, "view_concentration")
    low, high = (int(check_positive(v, "dwell", integer=True)) for v in dwell)
    if low > high:
        raise PlissInputError(f"dwell: expected (shortest, longest) frames of a visit, got "
                              f"{tuple(dwell)}")
    if n_known < 2 or n_visits < n_known + n_unseen:
        raise PlissInputError(
            f"n_visits: expected at least n_known + n_unseen = {n_known + n_unseen} visits and "
            f"n_known >= 2, got n_visits={n_visits}, n_known={n_known}"
        )
    known = [f"place-{k}" for k in range(n_known)]
    unseen = [f"unseen-{k}" for k in range(n_unseen)]
    alphas, world = place_alphas(
        known + unseen, dim=dim, precision=precision, sharing=sharing, rng=rng
    )
    order = list(rng.permutation(known))
    while len(order) < n_visits - n_unseen:
        choice = known[rng.integers(n_known)]
        if choice != order[-1]:
            order.append(choice)
    for name in unseen:  # unseen places enter after the first tour, between known ones
        slot = int(rng.integers(n_known, len(order) + 1))
        order.insert(slot, name)
    for k in range(1, len(order)):  # keep neighbours distinct after the insertions
        if order[k] == order[k - 1]:
            order[k] = next(
                n for n in known if n not in (order[k - 1], order[min(k + 1, len(order) - 1)])
            )
    lengths = rng.integers(low, high + 1, len(order))
    step = None
    if view_frames is not None:
        if view_concentration is None:
            raise PlissInputError("view_frames: the frames of a view share it only with a "
                                  "view_concentration; give both")
        step = int(check_positive(view_frames, "view_frames", integer=True))
    histograms = np.vstack(
        [
            sample_histograms(alphas[name], min(step or m, m - first), frame_total, rng,
                              view_concentration)
            for name, m in zip(order, lengths.tolist(), strict=True)
            for first in range(0, m, step or m)
        ]
    )
    labels = np.repeat(np.array(order, dtype=str), lengths)
    return PlaceStream(histograms, labels, np.cumsum(lengths)[:-1], alphas, world)


def training_set(
    stream: PlaceStream,
    *,
    per_place: int = 100,
    frame_total: int | None = None,
    view_concentration: float | None = None,
    visit_frames: int = 20,
    rng: SeedLike = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Fresh labeled histograms of the trained places (``place-k``) of ``stream``, in time
    order; with ``view_concentration``, in visits of ``visit_frames`` frames sharing a view.

    Parameters
    ----------
    stream : PlaceStream
    per_place : int
        Histograms drawn for each trained place.
    frame_total : int, optional
        Counts of each (default: the stream's).
    view_concentration : float, optional
        Precision of a visit's view around its place (default: independent frames).
    visit_frames : int
        Frames of a training visit (with ``view_concentration``).
    rng : int or numpy.random.Generator, optional

    Returns
    -------
    histograms : (n_known * per_place, D) int64
    labels : (n_known * per_place,) str
    """
    rng = as_generator(rng)
    per_place = int(check_positive(per_place, "per_place", integer=True))
    visit_frames = int(check_positive(visit_frames, "visit_frames", integer=True))
    if frame_total is not None:
        frame_total = int(check_positive(frame_total, "frame_total", integer=True))
    total = frame_total or int(np.median(stream.histograms.sum(axis=1)))
    names = [n for n in stream.alphas if n.startswith("place-")]
    visit = per_place if view_concentration is None else visit_frames
    histograms = np.vstack(
        [
            sample_histograms(stream.alphas[n], min(visit, per_place - first), total, rng,
                              view_concentration)
            for n in names
            for first in range(0, per_place, visit)
        ]
    )
    return histograms, np.repeat(np.array(names, dtype=str), per_place)
