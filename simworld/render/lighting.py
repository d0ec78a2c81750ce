"""Lighting baked into vertex colours: a ceiling light per room, exposure per home.

Each room has one ceiling light (position near the room's centre, intensity and colour
temperature drawn per room); each home an exposure and an ambient level. A vertex of a
surface that belongs to room ``r`` receives only room ``r``'s light, Lambertian with a soft
inverse-square fall-off: rooms are lit independently, as if walls cast perfect shadows,
which is what shadow maps would give and costs nothing per frame. The colour pass then draws
``texture * vertex colour`` without further lighting (pyrender's flat mode), which keeps
software rendering fast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point

from simworld.render.materials import Preset


@dataclass(frozen=True)
class Lighting:
    """Per-home and per-room light.

    Attributes
    ----------
    exposure : float
        Home-wide gain (1 = nominal).
    ambient : float
        Home-wide share of light reaching every surface regardless of orientation.
    positions : (R, 3) float
        Each room's ceiling light, metres.
    intensities : (R,) float
        Each room's light strength (1 = nominal).
    tints : (R, 3) float
        Each room's RGB light colour (warm to cool white), max channel 1.
    reach : (R,) float
        Metres at which each room's light falls to half (larger rooms have more lamps).
    """

    exposure: float
    ambient: float
    positions: np.ndarray
    intensities: np.ndarray
    tints: np.ndarray
    reach: np.ndarray


def _tint(temperature: float) -> np.ndarray:
    # 0 = warm (incandescent), 1 = cool (daylight), in normalised RGB.
    warm, cool = np.array([1.0, 0.86, 0.68]), np.array([0.88, 0.94, 1.0])
    return warm + (cool - warm) * np.clip(temperature, 0.0, 1.0)


def draw_lighting(home, heights: np.ndarray, rng: np.random.Generator, preset: Preset) -> Lighting:
    """Draw a home's lighting.

    Parameters
    ----------
    home : simworld.home.Home
    heights : (R,) float
        Ceiling heights, metres.
    rng : numpy.random.Generator
    preset : Preset
        ``lighting_spread`` widens every variation.

    Returns
    -------
    Lighting
    """
    spread = preset.lighting_spread
    exposure = float(np.exp(rng.normal(0.0, 0.12 * spread)))
    ambient = float(np.clip(rng.normal(0.45, 0.06 * spread), 0.2, 0.7))
    home_temperature = rng.uniform(0.0, 1.0)
    positions, intensities, tints = [], [], []
    for room in home.rooms:
        centre = room.shape.centroid
        if not room.shape.contains(centre):  # an L-shaped room: a point inside instead
            centre = room.shape.representative_point()
        candidate = np.array(centre.coords[0]) + rng.normal(0.0, 0.3, 2)
        point = candidate if room.shape.contains(Point(*candidate)) else np.array(centre.coords[0])
        positions.append([*point, heights[room.id] - 0.15])
        intensities.append(float(np.exp(rng.normal(0.0, 0.15 * spread))))
        temperature = home_temperature + rng.normal(0.0, 0.15 * spread)
        tints.append(_tint(temperature))
    reach = np.array([max(3.0, 0.6 * np.sqrt(room.area)) for room in home.rooms])
    return Lighting(exposure, ambient, np.array(positions).reshape(-1, 3),
                    np.array(intensities), np.array(tints).reshape(-1, 3), reach)


def vertex_colours(vertices: np.ndarray, normals: np.ndarray, room_id: int,
                   lighting: Lighting) -> np.ndarray:
    """Baked light per vertex.

    Parameters
    ----------
    vertices, normals : (N, 3) float
    room_id : int
        The room whose light shines on these vertices (-1: outside, daylight only).
    lighting : Lighting

    Returns
    -------
    (N, 4) float32
        RGBA multipliers in [0, 1] (alpha 1).
    """
    if room_id < 0:
        level = np.full(len(vertices), 0.9 * lighting.exposure)
        rgb = level[:, None] * np.ones(3)
    else:
        offset = lighting.positions[room_id] - vertices
        distance = np.linalg.norm(offset, axis=1)
        cosine = np.clip(np.einsum("ij,ij->i", normals, offset) / np.maximum(distance, 1e-6), 0, 1)
        falloff = 1.0 / (1.0 + (distance / lighting.reach[room_id]) ** 2)
        direct = (1.0 - lighting.ambient) * cosine * falloff * 1.6
        level = lighting.exposure * lighting.intensities[room_id] * (lighting.ambient + direct)
        rgb = level[:, None] * lighting.tints[room_id]
    out = np.ones((len(vertices), 4), dtype=np.float32)
    out[:, :3] = np.clip(rgb, 0.0, 1.0)
    return out
