"""MAP labeling of a :class:`~pliss.maps.crf.GridEnergy` by alpha-expansion (Boykov et al.).

Each move lets any set of cells switch to one label ``alpha``; the best such move is a
minimum s-t cut. Cycles over the labels repeat until none lowers the energy. A pairwise
term that is not submodular for a move (a non-metric adjacency matrix) is truncated for that
move and the move is kept only if the true energy drops, so the energy never rises.

Max-flow backends, chosen by ``backend``:

* ``"pymaxflow"``: PyMaxflow's Boykov-Kolmogorov solver through its low-level grid API
  (``add_grid_edges`` with per-edge capacities, ``add_grid_tedges``). Fastest. PyMaxflow is
  GPL-3.0, so it is only the optional extra ``pliss[graphcut]`` of this BSD project.
* ``"scipy"``: SciPy's ``maximum_flow`` (BSD, Dinic) on capacities scaled to integers.
* ``"auto"``: ``"pymaxflow"`` when it is installed, else ``"scipy"``.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, maximum_flow

from pliss.errors import PlissInputError
from pliss.maps.crf import GridEnergy
from pliss.validation import check_array, check_choice

BACKENDS = ("auto", "pymaxflow", "scipy")
INTEGER_CAPACITY = 2**24  # largest scaled capacity for SciPy's integer max-flow
RIGHT = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 0]])
DOWN = np.array([[0, 0, 0], [0, 0, 0], [0, 1, 0]])


@dataclass(frozen=True)
class ExpansionResult:
    """Outcome of :func:`alpha_expansion`.

    Attributes
    ----------
    labels : (H, W) int
        MAP labeling (inactive cells hold -1).
    energy, initial_energy : float
        Energy after and before.
    n_cycles : int
        Passes over the labels, the last one without improvement included.
    backend : str
        The max-flow backend used.
    """

    labels: np.ndarray
    energy: float
    initial_energy: float
    n_cycles: int
    backend: str


def resolve_backend(backend: str) -> str:
    """Turn ``"auto"`` into the backend that will run; check an explicit choice is installed."""
    check_choice(backend, "backend", BACKENDS)
    have = importlib.util.find_spec("maxflow") is not None
    if backend == "auto":
        return "pymaxflow" if have else "scipy"
    if backend == "pymaxflow" and not have:
        raise PlissInputError(
            "backend: 'pymaxflow' needs PyMaxflow (GPL-3.0), not installed; "
            "pip install 'pliss[graphcut]' or use backend='scipy'"
        )
    return backend


def _move_terms(energy: GridEnergy, labels: np.ndarray, alpha: int):
    """Unary costs for (keep, take alpha) and cut capacities of the binary expansion move."""
    h, w = labels.shape
    unary = energy.unary
    cost_keep = np.take_along_axis(unary, labels[..., None], axis=-1)[..., 0]
    cost_alpha = unary[..., alpha].copy()
    v = energy.label_cost
    n_labels = v.shape[0]
    v_flat, to_alpha, from_alpha = v.ravel(), v[:, alpha], v[alpha]
    d_value = v[alpha, alpha]
    pair = {}
    for name, weights, p, q in (
        ("right", energy.right_weights, labels[:, :-1], labels[:, 1:]),
        ("down", energy.down_weights, labels[:-1, :], labels[1:, :]),
    ):
        b = weights * to_alpha[p]  # p keeps, q takes alpha
        c = weights * from_alpha[q]  # p takes alpha, q keeps
        d = weights * d_value
        a = np.minimum(weights * v_flat[p * n_labels + q], b + c - d)  # truncation: submodular
        sl_p = (slice(None), slice(0, w - 1)) if name == "right" else (slice(0, h - 1), slice(None))
        sl_q = (slice(None), slice(1, w)) if name == "right" else (slice(1, h), slice(None))
        # E(x_p, x_q) = A + (C - A) x_p + (D - C) x_q + (B + C - A - D)(1 - x_p) x_q,
        # with x = 1 meaning "take alpha"; the constant A does not move the cut.
        cost_alpha[sl_p] += c - a
        cost_alpha[sl_q] += d - c
        pad = np.zeros((h, w))
        pad[sl_p] = np.maximum(b + c - a - d, 0.0)  # paid when p keeps, q takes alpha
        pair[name] = pad
    return cost_keep, cost_alpha, pair["right"], pair["down"]


def _cut_pymaxflow(cost_keep, cost_alpha, right, down) -> np.ndarray:
    import maxflow

    h, w = cost_keep.shape
    graph = maxflow.Graph[float](h * w, 2 * h * w)
    nodes = graph.add_grid_nodes((h, w))
    graph.add_grid_edges(nodes, weights=right, structure=RIGHT, symmetric=False)
    graph.add_grid_edges(nodes, weights=down, structure=DOWN, symmetric=False)
    # Source capacity is paid by sink-side nodes (those that take alpha).
    graph.add_grid_tedges(nodes, cost_alpha, cost_keep)
    graph.maxflow()
    return graph.get_grid_segments(nodes)


def _cut_scipy(cost_keep, cost_alpha, right, down) -> np.ndarray:
    h, w = cost_keep.shape
    n = h * w
    source, sink = n, n + 1
    low = np.minimum(cost_keep, cost_alpha)
    to_alpha, to_keep = (cost_alpha - low).ravel(), (cost_keep - low).ravel()
    ids = np.arange(n).reshape(h, w)
    tails = [np.full(n, source), ids.ravel(), ids[:, :-1].ravel(), ids[:-1, :].ravel()]
    heads = [ids.ravel(), np.full(n, sink), ids[:, 1:].ravel(), ids[1:, :].ravel()]
    caps = [to_alpha, to_keep, right[:, :-1].ravel(), down[:-1, :].ravel()]
    tail, head, cap = np.concatenate(tails), np.concatenate(heads), np.concatenate(caps)
    keep = cap > 0
    top = cap.max() if keep.any() else 0.0
    if top <= 0:
        return np.zeros((h, w), bool)
    scaled = np.rint(cap[keep] * (INTEGER_CAPACITY / top)).astype(np.int32)
    graph = sp.csr_array((scaled, (tail[keep], head[keep])), shape=(n + 2, n + 2))
    graph.sum_duplicates()
    flow = maximum_flow(graph, source, sink, method="dinic").flow
    residual = (graph - flow).tocsr()
    residual.data = (residual.data > 0).astype(np.int8)
    residual.eliminate_zeros()
    reached = breadth_first_order(residual, source, directed=True, return_predecessors=False)
    take_alpha = np.ones(n + 2, bool)
    take_alpha[reached] = False
    return take_alpha[:n].reshape(h, w)


def alpha_expansion(
    energy: GridEnergy,
    *,
    labels: np.ndarray | None = None,
    backend: str = "auto",
    max_cycles: int | None = None,
) -> ExpansionResult:
    """Minimise ``energy`` by alpha-expansion.

    Parameters
    ----------
    energy : GridEnergy
        The grid CRF.
    labels : (H, W) int, optional
        Starting labeling; default the per-cell minimum of the data term.
    backend : {"auto", "pymaxflow", "scipy"}
        Max-flow solver (see the module docstring for licences).
    max_cycles : int, optional
        Stop after this many passes over the labels (default: until no move helps).

    Returns
    -------
    ExpansionResult
        For a metric adjacency the result is within ``2 max V / min V`` of the optimum
        (Boykov, Veksler, Zabih 2001); with two labels and a submodular term it is optimal.
    """
    backend = resolve_backend(backend)
    cut = _cut_pymaxflow if backend == "pymaxflow" else _cut_scipy
    n_labels = energy.n_labels
    if labels is None:
        current = np.argmin(energy.unary, axis=-1)
    else:
        current = check_array(labels, "labels", ndim=2, dtype=np.int64).copy()
        if current.shape != energy.active.shape or current.min() < 0 or current.max() >= n_labels:
            raise PlissInputError(
                f"labels: expected shape {energy.active.shape} with values in [0, {n_labels}), "
                f"got shape {current.shape}"
            )
    initial = value = energy.energy(current)
    tolerance = 1e-9 * max(1.0, abs(initial))
    cycles = 0
    # A move depends only on the current labeling: once alpha has been tried (or just
    # expanded) with no change since, trying it again cannot help.
    version, settled = 0, np.full(n_labels, -1)
    while (settled < version).any() and (max_cycles is None or cycles < max_cycles):
        cycles += 1
        for alpha in range(n_labels):
            if settled[alpha] == version:
                continue
            take = cut(*_move_terms(energy, current, alpha)) & energy.active
            if take.any():
                proposal = np.where(take, alpha, current)
                new_value = energy.energy(proposal)
                if new_value < value - tolerance:
                    current, value, version = proposal, new_value, version + 1
            settled[alpha] = version
    out = np.where(energy.active, current, -1)
    return ExpansionResult(out, value, initial, cycles, backend)
