"""A planar laser scanner: exact vectorised ray casting against line segments, plus noise.

Scans follow ``sensor_msgs/LaserScan``: beam ``k`` points at ``angle_min + k *
angle_increment`` in the laser frame (CCW from the laser's x axis), ranges in metres, ``inf``
where a beam has no valid return (nothing within ``range_max``, a dropout, or a return closer
than ``range_min``).

Ray casting is exact (closed-form ray/segment intersection) and vectorised over poses and
beams. Each segment is first turned into the interval of beams whose directions it subtends
from the laser, so only beam/segment pairs that can intersect are solved: the work per scan
grows with the home's depth complexity, not with beams x segments.

Glass. ``glass="transparent"`` lets beams through glass walls, ``"opaque"`` returns from them
like any wall, and ``"specular"`` returns only from beams within ``glass_max_incidence`` of the
glass's normal (a laser sees glass only when it hits it nearly head-on).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.sequence import LaserInfo, Mount
from pliss.validation import as_generator, check_array, check_choice, check_positive
from simworld.home import Home

GLASS_MODES = ("transparent", "opaque", "specular")


@dataclass(frozen=True)
class LaserModel:
    """A laser's geometry and noise.

    Attributes
    ----------
    n_beams : int
        Beams per scan.
    angle_min, angle_increment : float
        Radians, LaserScan convention.
    range_min, range_max : float
        Metres.
    mount : Mount
        Pose on the robot; ``z`` is the scan plane's height (m) above the floor.
    sigma : float
        Standard deviation (m) of additive Gaussian range noise.
    sigma_per_metre : float
        Extra standard deviation per metre of range.
    p_dropout : float
        Probability that a beam returns nothing (``inf``).
    glass : {"transparent", "opaque", "specular"}
        What glass walls do to beams.
    glass_max_incidence : float
        Radians from the normal within which ``"specular"`` glass returns.
    """

    n_beams: int = 360
    angle_min: float = -np.pi
    angle_increment: float = 2 * np.pi / 360
    range_min: float = 0.05
    range_max: float = 10.0
    mount: Mount = field(default_factory=lambda: Mount(z=0.3))
    sigma: float = 0.01
    sigma_per_metre: float = 0.0
    p_dropout: float = 0.0
    glass: str = "transparent"
    glass_max_incidence: float = np.deg2rad(15.0)

    def __post_init__(self):
        check_choice(self.glass, "glass", GLASS_MODES)
        check_positive(self.n_beams, "n_beams", integer=True)
        check_positive(self.sigma, "sigma (--laser-noise)", strict=False)
        check_positive(self.sigma_per_metre, "sigma_per_metre", strict=False)
        if not 0.0 <= self.p_dropout < 1.0:
            raise PlissInputError(f"p_dropout: expected a probability in [0, 1), got "
                                  f"{self.p_dropout!r}")
        if not 0.0 <= self.range_min < self.range_max:
            raise PlissInputError(f"range_min, range_max: expected 0 <= range_min < range_max "
                                  f"(m), got {self.range_min!r}, {self.range_max!r}")

    @property
    def info(self) -> LaserInfo:
        """The parameters as written to ``sequence.json``."""
        return LaserInfo(float(self.angle_min), float(self.angle_increment), int(self.n_beams),
                         float(self.range_min), float(self.range_max), self.mount)

    @property
    def angles(self) -> np.ndarray:
        """``(B,)`` beam angles in the laser frame, radians."""
        return self.angle_min + self.angle_increment * np.arange(self.n_beams)


def _beam_ranges(start, width, increment, n_beams):
    """First beam and beam count ``(k0, n)`` covering ``[start, start + width]`` radians."""
    k0 = np.floor(start / increment).astype(np.int64)
    k1 = np.minimum(np.ceil((start + width) / increment).astype(np.int64), n_beams - 1)
    k0 = np.maximum(k0, 0)
    return k0, np.maximum(k1 - k0 + 1, 0)


def cast_rays(
    origins: np.ndarray,
    headings: np.ndarray,
    segments: np.ndarray,
    *,
    angle_min: float,
    angle_increment: float,
    n_beams: int,
    range_max: float = np.inf,
    specular: np.ndarray | None = None,
    max_incidence: float = np.pi / 2,
    closed: np.ndarray | None = None,
) -> np.ndarray:
    """Exact distance along each beam to the nearest segment.

    Parameters
    ----------
    origins : (T, 2) float
        Laser positions, metres.
    headings : (T,) float
        Laser yaw in the map frame, radians.
    segments : (S, 2, 2) float
        Obstacles ``[[x0, y0], [x1, y1]]``, metres.
    angle_min, angle_increment : float
        Beam ``k`` points at ``heading + angle_min + k * angle_increment``.
    n_beams : int
    range_max : float
        Segments entirely farther than this are skipped (their hits would be discarded).
    specular : (S,) bool, optional
        Segments that return only within ``max_incidence`` of their normal.
    closed : (S,) bool, optional
        Edges of counter-clockwise outlines of solids: skipped when the laser is on their
        inner (left) side, where a nearer edge of the same outline always hits first.

    Returns
    -------
    (T, B) float
        Distances in metres, ``inf`` where a beam hits nothing.
    """
    origins = np.asarray(origins, dtype=float).reshape(-1, 2)
    headings = np.asarray(headings, dtype=float).reshape(-1)
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    out = np.full((len(origins), n_beams), np.inf)
    if not len(segments) or not len(origins):
        return out
    two_pi = 2 * np.pi
    cos_limit = np.cos(max_incidence)
    chunk = max(1, 200_000 // (len(segments) * 4))
    for c0 in range(0, len(origins), chunk):
        o = origins[c0 : c0 + chunk]
        a = segments[None, :, 0, :] - o[:, None, :]  # (t, S, 2)
        e = np.broadcast_to(segments[None, :, 1, :] - segments[None, :, 0, :], a.shape)
        b = a + e
        # Distance from the laser to each segment, to skip far ones.
        u = np.clip(-np.einsum("tsk,tsk->ts", a, e) / np.maximum(np.einsum("tsk,tsk->ts", e, e),
                                                                  1e-300), 0.0, 1.0)
        near = np.hypot(a[..., 0] + u * e[..., 0], a[..., 1] + u * e[..., 1]) <= range_max
        if closed is not None:  # back faces: the laser lies to the left of the edge
            near &= ~closed[None] | (e[..., 0] * a[..., 1] - e[..., 1] * a[..., 0] >= 0)
        rel = (-headings[c0 : c0 + chunk, None] - angle_min) % two_pi
        ang_a = (np.arctan2(a[..., 1], a[..., 0]) + rel) % two_pi
        ang_b = (np.arctan2(b[..., 1], b[..., 0]) + rel) % two_pi
        delta = (ang_b - ang_a + np.pi) % two_pi - np.pi
        start = np.where(delta >= 0, ang_a, ang_b)
        width = np.abs(delta)
        t_idx, s_idx = np.nonzero(near)
        start, width = start[t_idx, s_idx], width[t_idx, s_idx]
        # The interval may wrap past 2 pi: cover [start, 2pi) and [0, start + width - 2pi].
        pieces = [_beam_ranges(start, width, angle_increment, n_beams),
                  _beam_ranges(start - two_pi, width, angle_increment, n_beams)]
        for k0, count in pieces:
            total = int(count.sum())
            if total == 0:
                continue
            pair = np.repeat(np.arange(len(k0)), count)
            first = np.cumsum(count) - count
            k = k0[pair] + (np.arange(total) - first[pair])
            t, s = t_idx[pair], s_idx[pair]
            theta = headings[c0 + t] + angle_min + k * angle_increment
            dx, dy = np.cos(theta), np.sin(theta)
            ax, ay = a[t, s, 0], a[t, s, 1]
            ex, ey = e[t, s, 0], e[t, s, 1]
            denom = dx * ey - dy * ex
            with np.errstate(divide="ignore", invalid="ignore"):
                r = (ax * ey - ay * ex) / denom
                v = (ax * dy - ay * dx) / denom
            ok = (denom != 0) & (r > 0) & (v >= 0) & (v <= 1)
            if specular is not None:
                sin_hit = np.abs(denom) / np.hypot(ex, ey)  # cosine of the incidence angle
                ok &= ~specular[s] | (sin_hit >= cos_limit)
            flat = (c0 + t[ok]) * n_beams + k[ok]
            np.minimum.at(out.reshape(-1), flat, r[ok])
    return out


def simulate_scans(home: Home, poses: np.ndarray, model: LaserModel | None = None, *,
                   rng=None, noise: bool = True) -> np.ndarray:
    """Laser scans ``(T, B)`` metres from robot poses ``(T, 3)`` ``[x, y, yaw]`` in ``home``.

    Walls (with their openings at the scan height) and furniture taller than the scan plane
    are obstacles; glass behaves as ``model.glass`` says. With ``noise`` the model's range
    noise and dropouts are applied using ``rng``.
    """
    model = model or LaserModel()
    poses = check_array(poses, "poses", ndim=2)
    if poses.shape[1] != 3:
        raise PlissInputError(f"poses: expected shape (T, 3) [x, y, yaw], got {poses.shape}")
    rng = as_generator(rng)
    segments, glass, closed = home.sided_obstacle_segments(model.mount.z)
    specular = None
    if model.glass == "transparent":
        segments, closed, glass = segments[~glass], closed[~glass], glass[~glass]
    elif model.glass == "specular":
        specular = glass
    m = model.mount
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    origins = poses[:, :2] + np.stack([c * m.x - s * m.y, s * m.x + c * m.y], axis=1)
    ranges = cast_rays(origins, poses[:, 2] + m.yaw, segments, angle_min=model.angle_min,
                       angle_increment=model.angle_increment, n_beams=model.n_beams,
                       range_max=model.range_max, specular=specular,
                       max_incidence=model.glass_max_incidence, closed=closed)
    if noise:
        std = model.sigma + model.sigma_per_metre * np.where(np.isfinite(ranges), ranges, 0.0)
        ranges = ranges + rng.normal(size=ranges.shape) * std
        if model.p_dropout > 0:
            ranges[rng.random(ranges.shape) < model.p_dropout] = np.inf
    ranges[(ranges > model.range_max) | (ranges < model.range_min)] = np.inf
    return ranges
