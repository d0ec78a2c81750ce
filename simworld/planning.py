"""Free-space path planning on a grid, for tours through a Home.

A planner rasterises the home once (walls, furniture, outside), keeps the distance of every
cell to the nearest obstacle, and answers shortest-path queries between two points with a
minimum-cost path (scikit-image's MCP) whose cost grows near obstacles, restricted to the
cells of the rooms the leg may use. Paths are shortened by line-of-sight and their corners
rounded, never closer to an obstacle than the robot's radius.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from pliss.errors import PlissInputError
from simworld.home import Home
from simworld.occupancy import grid_geometry, obstacle_mask, room_id_grid


class GridPlanner:
    """Shortest collision-free paths for a round robot in ``home``.

    Parameters
    ----------
    home : Home
    robot_radius : float
        Metres; cells closer than this to an obstacle are blocked.
    resolution : float
        Metres per planning cell.
    comfort : float
        Metres from obstacles below which moving costs extra, so paths keep off walls.
    """

    def __init__(self, home: Home, *, robot_radius: float = 0.25, resolution: float = 0.05,
                 comfort: float = 0.6):
        self.home = home
        self.robot_radius = float(robot_radius)
        self.geometry = grid_geometry(home, resolution, margin=0.3)
        self.room_ids = room_id_grid(home, self.geometry)
        blocked = obstacle_mask(home, self.geometry, 0.05) | (self.room_ids < 0)
        self.clearance = ndimage.distance_transform_edt(~blocked) * resolution
        self.free = self.clearance >= self.robot_radius
        self.costs = 1.0 + 3.0 * np.clip(comfort - self.clearance, 0.0, None) / comfort

    def cell(self, xy) -> tuple[int, int]:
        i, j = self.geometry.world_to_cell(np.asarray(xy, dtype=float))
        return int(i), int(j)

    def point(self, ij) -> np.ndarray:
        ij = np.asarray(ij, dtype=float)
        res = self.geometry.resolution
        return np.stack([self.geometry.origin[0] + (ij[..., 1] + 0.5) * res,
                         self.geometry.origin[1] + (ij[..., 0] + 0.5) * res], axis=-1)

    def is_free(self, xy) -> bool:
        i, j = self.cell(xy)
        h, w = self.geometry.shape
        return 0 <= i < h and 0 <= j < w and bool(self.free[i, j])

    def free_points(self, room_id: int, min_clearance: float) -> np.ndarray:
        """Centres ``(K, 2)`` of free cells of room ``room_id`` at least ``min_clearance`` clear;
        the clearest cells if none is that clear."""
        in_room = (self.room_ids == room_id) & self.free
        if not in_room.any():
            return np.empty((0, 2))
        good = in_room & (self.clearance >= min_clearance)
        if not good.any():
            good = in_room & (self.clearance >= self.clearance[in_room].max() - 1e-9)
        return self.point(np.argwhere(good))

    def plan(self, start, goal, rooms: tuple[int, ...], *, what: str) -> np.ndarray:
        """A path ``(K, 2)`` metres from ``start`` to ``goal`` through the cells of ``rooms``.

        Raises
        ------
        PlissInputError
            If no free path exists; the message says ``what`` the leg was for.
        """
        source = self.home.source or self.home.name
        allowed = self.free & np.isin(self.room_ids, rooms)
        allowed = ndimage.binary_dilation(allowed, iterations=2) & self.free
        si, sj = self.cell(start)
        gi, gj = self.cell(goal)
        for label, (i, j) in (("start", (si, sj)), ("goal", (gi, gj))):
            h, w = allowed.shape
            if not (0 <= i < h and 0 <= j < w and allowed[i, j]):
                where = np.round(self.point((i, j)), 2).tolist()
                raise PlissInputError(
                    f"trajectory: {what}: the {label} point {where} has no room for a robot "
                    f"of radius {self.robot_radius} m", source=source)
        rows, cols = np.nonzero(allowed)
        r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
        costs = np.where(allowed[r0:r1, c0:c1], self.costs[r0:r1, c0:c1], np.inf)
        mcp = MCP_Geometric(costs, fully_connected=True)
        cumulative, _ = mcp.find_costs([(si - r0, sj - c0)], [(gi - r0, gj - c0)])
        if not np.isfinite(cumulative[gi - r0, gj - c0]):
            raise PlissInputError(
                f"trajectory: {what}: no free path for a robot of radius {self.robot_radius} m",
                source=source)
        cells = np.array(mcp.traceback((gi - r0, gj - c0))) + np.array([r0, c0])
        path = self.point(cells)
        path[0], path[-1] = start, goal
        return self.smooth(self.shortcut(path))

    def segment_clear(self, a, b) -> bool:
        """Whether the straight segment ``a -> b`` keeps the robot's radius from obstacles."""
        n = int(np.ceil(np.hypot(*(np.subtract(b, a))) / (0.5 * self.geometry.resolution))) + 1
        pts = np.linspace(a, b, max(n, 2))
        ij = self.geometry.world_to_cell(pts)
        h, w = self.free.shape
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < h) & (ij[:, 1] >= 0) & (ij[:, 1] < w)
        return bool(inside.all() and self.free[ij[:, 0], ij[:, 1]].all())

    def shortcut(self, path: np.ndarray) -> np.ndarray:
        """Greedy line-of-sight shortening."""
        out, k = [path[0]], 0
        while k < len(path) - 1:
            far = len(path) - 1
            while far > k + 1 and not self.segment_clear(path[k], path[far]):
                far = max(k + 1, (k + far) // 2) if far - k > 8 else far - 1
            out.append(path[far])
            k = far
        return np.array(out)

    def smooth(self, path: np.ndarray, iterations: int = 3) -> np.ndarray:
        """Round corners (Chaikin), keeping a corner wherever rounding would hit an obstacle."""
        for _ in range(iterations):
            if len(path) < 3:
                return path
            q = 0.75 * path[:-1] + 0.25 * path[1:]
            r = 0.25 * path[:-1] + 0.75 * path[1:]
            candidate = np.concatenate([path[:1], np.stack([q, r], 1).reshape(-1, 2), path[-1:]])
            if not all(self.segment_clear(a, b) for a, b in itertools.pairwise(candidate)):
                return path
            path = candidate
        return path
