"""The grid CRF and alpha-expansion: brute-force oracles, bounds, walls, validation."""

import itertools

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry, OccupancyMap
from pliss.maps.accumulate import Accumulation
from pliss.maps.alpha_expansion import alpha_expansion
from pliss.maps.crf import GridEnergy, build_energy, check_adjacency, potts, read_adjacency

BACKENDS = ["pymaxflow", "scipy"]


def random_energy(rng, shape, n_labels, label_cost):
    h, w = shape
    return GridEnergy(
        unary=rng.random((h, w, n_labels)) * 2.0, label_cost=label_cost,
        right_weights=rng.random((h, w - 1)), down_weights=rng.random((h - 1, w)),
        active=np.ones(shape, bool),
    )


def brute_force(energy):
    shape, n_labels = energy.active.shape, energy.n_labels
    labelings = np.array(list(itertools.product(range(n_labels), repeat=int(np.prod(shape)))))
    values = [energy.energy(x.reshape(shape)) for x in labelings]
    return min(values)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seed", range(4))
def test_two_labels_equal_brute_force(seed, backend):
    pytest.importorskip("maxflow") if backend == "pymaxflow" else None
    rng = np.random.default_rng(seed)
    cost = np.array([[0.1, 1.3], [1.3, 0.2]]) * rng.uniform(0.5, 2.0)
    energy = random_energy(rng, (3, 4), 2, cost)
    result = alpha_expansion(energy, backend=backend)
    assert result.energy == pytest.approx(brute_force(energy), abs=1e-9)
    assert result.energy == pytest.approx(energy.energy(result.labels))
    assert result.energy <= result.initial_energy


@pytest.mark.parametrize("seed", range(4))
def test_three_labels_within_the_expansion_bound(seed):
    rng = np.random.default_rng(10 + seed)
    metric = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 1.5], [2.0, 1.5, 0.0]]) * 2.0
    energy = random_energy(rng, (3, 3), 3, metric)
    optimum = brute_force(energy)
    result = alpha_expansion(energy, backend="scipy")
    c = metric[metric > 0].max() / metric[metric > 0].min()
    assert optimum - 1e-9 <= result.energy <= 2 * c * optimum
    assert alpha_expansion(energy, backend="auto").energy <= 2 * c * optimum


def test_non_metric_matrix_never_raises_the_energy():
    # kitchen-bathroom made dear: V[0, 2] > V[0, 1] + V[1, 2] is not a metric.
    cost = np.array([[0.0, 0.2, 5.0], [0.2, 0.0, 0.2], [5.0, 0.2, 0.0]])
    rng = np.random.default_rng(3)
    energy = random_energy(rng, (3, 3), 3, cost)
    start = rng.integers(0, 3, (3, 3))
    result = alpha_expansion(energy, labels=start, backend="scipy")
    assert brute_force(energy) - 1e-9 <= result.energy <= energy.energy(start)


def test_backends_agree_and_match_pymaxflow_aexpansion_grid():
    maxflow = pytest.importorskip("maxflow")
    rng = np.random.default_rng(7)
    h, w, n_labels = 30, 40, 3
    unary = rng.random((h, w, n_labels)) * 3
    energy = GridEnergy(unary, potts(n_labels), np.ones((h, w - 1)), np.ones((h - 1, w)),
                        np.ones((h, w), bool))
    ours = alpha_expansion(energy, backend="pymaxflow")
    fallback = alpha_expansion(energy, backend="scipy")
    reference = energy.energy(maxflow.aexpansion_grid(unary, potts(n_labels)))
    assert ours.energy <= reference + 1e-9
    assert fallback.energy <= reference * (1 + 1e-3)


def two_sided_accumulation(shape=(6, 10)):
    """Left: confident label 0. Right: a slight preference for label 1."""
    totals = np.zeros((*shape, 2))
    totals[:, :5] = [0.99, 0.01]
    totals[:, 5:] = [0.4, 0.6]
    geometry = GridGeometry(shape, 0.1, (0, 0))
    return Accumulation(totals, np.ones(shape, int), totals.sum(-1), geometry)


@pytest.mark.parametrize("backend", BACKENDS)
def test_labels_never_leak_across_a_zero_weight_wall(backend):
    pytest.importorskip("maxflow") if backend == "pymaxflow" else None
    accumulation = two_sided_accumulation()
    open_grid = OccupancyMap(np.zeros((6, 10)), 0.1, (0.0, 0.0, 0.0))
    leaked = alpha_expansion(build_energy(accumulation, open_grid, smoothness=20.0),
                             backend=backend).labels
    assert (leaked == 0).all()  # without a wall the confident side takes everything
    occupancy = np.zeros((6, 10))
    occupancy[:, 5] = 1.0  # a wall column; edges touching it have weight 0
    walled = OccupancyMap(occupancy, 0.1, (0.0, 0.0, 0.0))
    energy = build_energy(accumulation, walled, smoothness=20.0)
    assert energy.right_weights[:, 4:6].max() == 0.0
    labels = alpha_expansion(energy, backend=backend).labels
    assert (labels[:, :5] == 0).all() and (labels[:, 6:] == 1).all()


def test_unviewed_cells_excluded_or_filled():
    totals = np.zeros((3, 5, 2))
    totals[:, :2] = [1.0, 0.0]
    counts = (totals.sum(-1) > 0).astype(int)
    accumulation = Accumulation(totals, counts, totals.sum(-1), GridGeometry((3, 5), 0.1, (0, 0)))
    grid = OccupancyMap(np.zeros((3, 5)), 0.1, (0.0, 0.0, 0.0))
    excluded = alpha_expansion(build_energy(accumulation, grid, unviewed="exclude")).labels
    assert (excluded[:, 2:] == -1).all() and (excluded[:, :2] == 0).all()
    filled = alpha_expansion(build_energy(accumulation, grid, unviewed="uniform")).labels
    assert (filled == 0).all()


def test_adjacency_validation_names_the_problem():
    assert check_adjacency(potts(3), 3).shape == (3, 3)
    dear = potts(3)
    dear[0, 2] = dear[2, 0] = 10.0  # kitchen next to bathroom made dear: allowed
    check_adjacency(dear, 3)
    with pytest.raises(PlissInputError, match="3x3"):
        check_adjacency(potts(2), 3)
    with pytest.raises(PlissInputError, match="non-negative"):
        check_adjacency(-potts(3), 3)
    below = potts(3) + np.diag([0.0, 2.0, 0.0])
    with pytest.raises(PlissInputError, match="below a same-label cost"):
        check_adjacency(below, 3)
    skew = potts(3)
    skew[0, 1] = 2.0
    with pytest.raises(PlissInputError, match="symmetric"):
        check_adjacency(skew, 3)
    with pytest.raises(PlissInputError, match="smoothness"):
        build_energy(two_sided_accumulation(), None, smoothness=-1.0)
    # 1e308 overflowed the cut's costs to inf (PyMaxflow's loop never ended).
    with pytest.raises(PlissInputError, match=r"smoothness \(--smoothness\) 1e\+308 times the "
                                              r"largest adjacency cost 1: expected at most 1e\+06"):
        build_energy(two_sided_accumulation(), None, smoothness=1e308)
    with pytest.raises(PlissInputError, match=r"1000 times the largest adjacency cost 2000"):
        build_energy(two_sided_accumulation(), None, smoothness=1e3,
                     adjacency=np.array([[0.0, 2e3], [2e3, 0.0]]))
    assert build_energy(two_sided_accumulation(), None, smoothness=1e6).label_cost.max() == 1e6


def test_read_adjacency_reorders_by_name(tmp_path):
    path = tmp_path / "adjacency.csv"
    path.write_text(",office,kitchen\nkitchen,0,3\noffice,3,0\n", encoding="utf-8")
    with pytest.raises(PlissInputError, match="below a same-label cost"):
        read_adjacency(path, ("kitchen", "office"))
    path.write_text(",office,kitchen\nkitchen,2,0\noffice,0,2\n", encoding="utf-8")
    np.testing.assert_array_equal(read_adjacency(path, ("kitchen", "office")), [[0, 2], [2, 0]])
    with pytest.raises(PlissInputError, match="one column per label"):
        read_adjacency(path, ("kitchen", "office", "bathroom"))
    # A short row raised numpy's "inhomogeneous shape" message; a word named no cell.
    path.write_text(",office,kitchen\nkitchen,2\noffice,0,2\n", encoding="utf-8")
    with pytest.raises(PlissInputError, match=r"adjacency\.csv: row 'kitchen': expected 2 "
                                              r"values \(one per column\), got 1"):
        read_adjacency(path, ("kitchen", "office"))
    path.write_text(",office,kitchen\nkitchen,2,0\noffice,far,2\n", encoding="utf-8")
    with pytest.raises(PlissInputError, match=r"row 'office', column 'office': expected a "
                                              r"number, got 'far'"):
        read_adjacency(path, ("kitchen", "office"))


def test_auto_backend_falls_back_to_scipy_without_pymaxflow(monkeypatch):
    import importlib
    import importlib.util

    module = importlib.import_module("pliss.maps.alpha_expansion")
    real = importlib.util.find_spec
    monkeypatch.setattr(module.importlib.util, "find_spec",
                        lambda name: None if name == "maxflow" else real(name))
    assert module.resolve_backend("auto") == "scipy"
    with pytest.raises(PlissInputError, match=r"pliss\[graphcut\]"):
        module.resolve_backend("pymaxflow")
    with pytest.raises(PlissInputError, match="expected one of"):
        module.resolve_backend("gco")


@pytest.mark.parametrize("factor, shape", [(1, (7, 9)), (2, (9, 12)), (3, (10, 14)),
                                           (4, (16, 20)), (4, (17, 23)), (5, (12, 13)),
                                           (6, (19, 24))])
def test_wall_weights_cut_the_edges_a_wall_lies_across(factor, shape):
    """On a label grid of ``factor x factor`` map cells, an edge is cut exactly when an
    occupied map cell meets the segment between the two label cells' centres along a
    stretch of it, not only at an end (shapely as the oracle); the map is padded with its
    last row and column, as the label grid pads it."""
    from shapely.geometry import LineString, box

    from pliss.maps.crf import wall_weights

    rng = np.random.default_rng(factor * 100 + shape[1])
    occupancy = (rng.random(shape) < 0.04).astype(float)
    grid = OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0))
    right, down = wall_weights(grid, factor)
    h, w = -(-shape[0] // factor), -(-shape[1] // factor)
    assert right.shape == (h, w - 1) and down.shape == (h - 1, w)
    padded = np.pad(occupancy > 0.5, ((0, h * factor - shape[0]), (0, w * factor - shape[1])),
                    mode="edge")
    walls = [box(c, r, c + 1, r + 1) for r, c in zip(*np.nonzero(padded), strict=True)]

    def cut(a, b):  # label cells (i, j): centres in map-cell units, (column, row)
        segment = LineString([((a[1] + 0.5) * factor, (a[0] + 0.5) * factor),
                              ((b[1] + 0.5) * factor, (b[0] + 0.5) * factor)])
        return any(segment.intersection(wall).length > 0 for wall in walls)

    expected_right = [[0.0 if cut((i, j), (i, j + 1)) else 1.0 for j in range(w - 1)]
                      for i in range(h)]
    expected_down = [[0.0 if cut((i, j), (i + 1, j)) else 1.0 for j in range(w)]
                     for i in range(h - 1)]
    np.testing.assert_array_equal(right, expected_right)
    np.testing.assert_array_equal(down, expected_down)
    assert 0 < right.sum() < right.size  # the draw has both kinds of edge


@pytest.mark.parametrize("factor, shape", [(1, (7, 9)), (2, (9, 12)), (3, (10, 14)),
                                           (4, (17, 23)), (6, (19, 24))])
def test_a_window_s_wall_weights_are_the_whole_grid_s_there(factor, shape):
    from pliss.maps.crf import wall_weights

    rng = np.random.default_rng(factor)
    grid = OccupancyMap((rng.random(shape) < 0.08).astype(float), 0.05, (0.0, 0.0, 0.0))
    right, down = wall_weights(grid, factor)
    h, w = down.shape[0] + 1, right.shape[1] + 1
    for _ in range(20):  # windows anywhere, the last row and column (the padding's) too
        r0, c0 = rng.integers(0, h), rng.integers(0, w)
        r1, c1 = rng.integers(r0 + 1, h + 1), rng.integers(c0 + 1, w + 1)
        got_right, got_down = wall_weights(grid, factor, (slice(r0, r1), slice(c0, c1)))
        np.testing.assert_array_equal(got_right, right[r0:r1, c0:c1 - 1])
        np.testing.assert_array_equal(got_down, down[r0:r1 - 1, c0:c1])
    with pytest.raises(ValueError, match="step 1"):
        wall_weights(grid, factor, (slice(0, h, 2), slice(None)))


@pytest.mark.parametrize("factor", [2, 3, 4, 5, 6])
def test_a_one_cell_wall_parts_only_the_edge_it_lies_across(factor):
    """A one-cell wall at every column offset inside label column 1: one of the two edges
    of that column is cut, the other kept, except where the wall holds the column's centre
    (an odd factor's middle cell), which parts both. A wall touching a centre's column line
    (an even factor's) cut both before."""
    from pliss.maps.crf import wall_weights

    for offset in range(factor):
        occupancy = np.zeros((3 * factor, 3 * factor))
        occupancy[:, factor + offset] = 1.0
        right, _ = wall_weights(OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0)), factor)
        centre = factor % 2 == 1 and offset == factor // 2
        left_cut, right_cut = right[1, 0] == 0.0, right[1, 1] == 0.0
        assert (left_cut and right_cut) if centre else (left_cut != right_cut), offset
        assert left_cut == (offset <= (factor - 1) // 2), offset


def test_a_wall_in_the_padding_rows_still_parts_the_last_label_row():
    """A 17 x 16 map at factor 4: the last label row's centres lie in the padding (rows
    17-19), where a wall of every row was unseen and its labels smoothed across it."""
    from pliss.maps.crf import wall_weights

    occupancy = np.zeros((17, 16))
    occupancy[:, 9] = 1.0
    right, _ = wall_weights(OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0)), 4)
    np.testing.assert_array_equal(right[:, 1], 0.0)  # every label row, the last too
    np.testing.assert_array_equal(right[:, [0, 2]], 1.0)


def test_a_grid_a_float_product_away_is_the_same_grid():
    """0.05 m x 3 is 0.15000000000000002 m: an accumulation at 0.15 m over a 0.05 m map was
    refused as another grid."""
    occupancy = np.zeros((9, 12))
    geometry = GridGeometry((3, 4), 0.15, (0.0, 0.0))
    totals = np.ones((3, 4, 2)) / 2
    accumulation = Accumulation(totals, np.ones((3, 4), int), totals.sum(-1), geometry)
    energy = build_energy(accumulation, OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0)))
    assert energy.right_weights.shape == (3, 3)


def test_a_label_cell_a_wall_passes_through_smooths_with_its_side():
    """A wall one map cell thick inside a 4x4 block made that label cell a wall cell with
    no edges, so its noisy label stayed; read on the map's cells, it smooths with the cells
    on its side of the wall, and the wall still parts the two sides."""
    factor = 4
    occupancy = np.zeros((6 * factor, 10 * factor))
    occupancy[:, 5 * factor + 3] = 1.0  # in label column 5, near its right edge
    grid = OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0))
    totals = np.zeros((6, 10, 2))
    totals[:, :6] = [0.9, 0.1]
    totals[:, 6:] = [0.1, 0.9]
    totals[2, 5] = [0.3, 0.7]  # a noisy reading in the label cell the wall passes through
    geometry = GridGeometry((6, 10), 0.2, (0.0, 0.0))
    accumulation = Accumulation(totals, np.ones((6, 10), int), totals.sum(-1), geometry)
    energy = build_energy(accumulation, grid, smoothness=2.0)
    assert energy.right_weights[2, 4] == 1.0 and energy.right_weights[2, 5] == 0.0
    labels = alpha_expansion(energy, backend="scipy").labels
    assert labels[2, 5] == 0  # it kept label 1, edgeless
    assert (labels[:, :6] == 0).all() and (labels[:, 6:] == 1).all()
    with pytest.raises(PlissInputError, match="a map it coarsens"):
        build_energy(accumulation, OccupancyMap(occupancy[:, :30], 0.05, (0.0, 0.0, 0.0)))
