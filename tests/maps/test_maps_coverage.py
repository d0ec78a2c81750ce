"""Exact fractional coverage: invariants, hand cases and the shapely reference."""

import numpy as np
import pytest
import shapely

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.maps.coverage import polygon_coverage, polygon_coverage_shapely

GRID = GridGeometry((100, 120), 0.2, (-3.3, -2.1))


def star_polygon(rng, centre, n=30, r_max=6.0):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = rng.uniform(0.3, r_max, n)
    return centre + np.c_[radii * np.cos(angles), radii * np.sin(angles)]


def dense(coverage, shape):
    out = np.zeros(shape)
    out[coverage.rows, coverage.cols] = coverage.fractions
    return out


@pytest.mark.parametrize("seed", range(10))
def test_fractions_sum_to_area_and_lie_in_unit_interval(seed):
    rng = np.random.default_rng(seed)
    polygon = star_polygon(rng, np.array([8.0, 8.0]), r_max=5.0)  # well inside the grid
    coverage = polygon_coverage(polygon, GRID)
    assert coverage.fractions.min() > 0 and coverage.fractions.max() <= 1.0
    assert abs(coverage.area_cells * GRID.resolution**2 - shapely.Polygon(polygon).area) < 1e-9
    cells = coverage.rows * GRID.shape[1] + coverage.cols
    assert np.unique(cells).size == cells.size


@pytest.mark.parametrize("seed", range(5))
def test_matches_shapely_cell_by_cell_even_past_the_grid_edge(seed):
    rng = np.random.default_rng(100 + seed)
    polygon = star_polygon(rng, rng.uniform([-3, -2], [21, 18]))
    ours = dense(polygon_coverage(polygon, GRID), GRID.shape)
    reference = dense(polygon_coverage_shapely(polygon, GRID), GRID.shape)
    np.testing.assert_allclose(ours, reference, atol=1e-9)
    box = shapely.box(*np.array(GRID.extent)[[0, 2, 1, 3]])
    clipped = shapely.Polygon(polygon).intersection(box).area
    assert abs(ours.sum() * GRID.resolution**2 - clipped) < 1e-9


def test_hand_case_half_cells_and_orientation():
    grid = GridGeometry((4, 4), 1.0, (0.0, 0.0))
    # Covers cell (1, 1) fully and the halves of (1, 0) and (1, 2) along x.
    ring = np.array([[0.5, 1.0], [2.5, 1.0], [2.5, 2.0], [0.5, 2.0]])
    for polygon in (ring, ring[::-1]):
        got = dense(polygon_coverage(polygon, grid), grid.shape)
        expected = np.zeros((4, 4))
        expected[1, :3] = [0.5, 1.0, 0.5]
        np.testing.assert_allclose(got, expected, atol=1e-12)


def test_triangle_splits_a_cell_in_half():
    grid = GridGeometry((2, 2), 0.5, (0.0, 0.0))
    got = dense(polygon_coverage(np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]]), grid), (2, 2))
    np.testing.assert_allclose(got, [[0.5, 0], [0, 0]], atol=1e-12)


def test_degenerate_and_outside_polygons_cover_nothing():
    assert polygon_coverage(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), GRID).rows.size == 0
    far = np.array([[100.0, 100.0], [101.0, 100.0], [101.0, 101.0]])
    assert polygon_coverage(far, GRID).area_cells == 0.0


def test_bad_vertices_are_rejected():
    with pytest.raises(PlissInputError, match="vertices"):
        polygon_coverage(np.zeros((2, 2)), GRID)
    with pytest.raises(PlissInputError, match="finite"):
        polygon_coverage(np.array([[0.0, 0.0], [1.0, np.nan], [1.0, 1.0]]), GRID)


def test_a_polygon_covers_the_same_cells_wherever_the_map_s_origin_lies():
    """The exact area's sums in grid units far from the origin left cells covered at 1e-12
    (walls behind a viewed surface counted as viewed), more of them the farther the origin."""
    rng = np.random.default_rng(2)
    near = GridGeometry((200, 200), 0.05, (0.0, 0.0))
    far = GridGeometry((4200, 4200), 0.05, (-200.0, -150.0))  # the same cells, 3,000+ away
    for _ in range(20):
        centre = rng.uniform(2.0, 8.0, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, 6))
        ring = centre + rng.uniform(0.5, 1.5, (6, 1)) * np.c_[np.cos(angles), np.sin(angles)]
        ring[::2] = np.round(ring[::2] / 0.05) * 0.05  # on cell boundaries, as ray hits lie
        a, b = polygon_coverage(ring, near), polygon_coverage(ring, far)
        np.testing.assert_array_equal(b.rows - 3000, a.rows)
        np.testing.assert_array_equal(b.cols - 4000, a.cols)
        np.testing.assert_allclose(b.fractions, a.fractions, rtol=0, atol=1e-9)
        assert a.fractions.min() > 1e-9
