"""Procedural, seamlessly tiling surface textures made offline with NumPy and OpenCV.

Every texture is a pure function of a :class:`TextureSpec` and a random generator: nothing is
downloaded, and the same seed gives the same pixels. Textures tile (the pattern periods divide
the image size and the noise is periodic, made in the Fourier domain), because surfaces map
them with ``REPEAT`` wrapping every ``TextureSpec.scale`` metres.

Kinds (:data:`TEXTURE_KINDS`): ``paint`` (roller-mottled flat colour), ``wallpaper`` (stripes,
diamonds or dots in a second colour), ``tiles`` (square tiles and grout, optionally a
checkerboard), ``wood`` (planks with grain), ``carpet`` (dense fibre noise), ``stone``
(flagstones: periodic Voronoi cells), ``fabric`` (a woven cross-hatch, for upholstery),
``brick`` and ``grass`` (scikit-image's bundled photographs, mirrored to tile and tinted).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pliss.validation import as_generator, check_choice, check_positive

TEXTURE_KINDS: tuple[str, ...] = (
    "paint", "wallpaper", "tiles", "wood", "carpet", "stone", "fabric", "brick", "grass",
)
"""Texture kinds :func:`make_texture` knows."""

PATTERNS: dict[str, tuple[str, ...]] = {
    "wallpaper": ("stripes", "diamonds", "dots"),
    "tiles": ("plain", "checker"),
    "wood": ("planks", "parquet"),
}
"""Pattern variants of the kinds that have several (others take ``"plain"``)."""


@dataclass(frozen=True)
class TextureSpec:
    """What a texture looks like.

    Attributes
    ----------
    kind : str
        One of :data:`TEXTURE_KINDS`.
    colour : (3,) tuple of float
        Base RGB in [0, 1].
    accent : (3,) tuple of float
        Second RGB in [0, 1] (wallpaper pattern, grout, checker tiles, wood grain).
    scale : float
        Metres one texture image spans on a surface.
    pattern : str
        A variant from :data:`PATTERNS` for kinds that have several, else ``"plain"``;
        empty picks the kind's first.
    repeats : int
        Pattern elements per image side (tiles, planks, stripes).
    """

    kind: str
    colour: tuple[float, float, float]
    accent: tuple[float, float, float] = (0.5, 0.5, 0.5)
    scale: float = 1.0
    pattern: str = ""
    repeats: int = 4

    def __post_init__(self):
        check_choice(self.kind, "kind", TEXTURE_KINDS)
        options = PATTERNS.get(self.kind, ("plain",))
        if not self.pattern:
            object.__setattr__(self, "pattern", options[0])
        check_choice(self.pattern, "pattern", options)
        check_positive(self.scale, "scale")
        check_positive(self.repeats, "repeats", integer=True)


def periodic_noise(size: int, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Smooth noise that tiles: white noise low-passed in the Fourier domain.

    Parameters
    ----------
    size : int
        Side in pixels.
    sigma : float
        Correlation length in pixels.
    rng : numpy.random.Generator

    Returns
    -------
    (size, size) float
        Zero mean, unit standard deviation.
    """
    smooth = _periodic_blur(rng.standard_normal((size, size)), sigma)
    return (smooth - smooth.mean()) / max(smooth.std(), 1e-12)


def _periodic_blur(image: np.ndarray, sigma: float) -> np.ndarray:
    # Gaussian blur with wrap-around borders (OpenCV has no wrap mode for filters).
    freq = np.fft.fftfreq(image.shape[0])
    f2 = freq[:, None] ** 2 + freq[None, :] ** 2
    return np.fft.ifft2(np.fft.fft2(image) * np.exp(-2.0 * (np.pi * sigma) ** 2 * f2)).real


def _mix(a: np.ndarray, b: np.ndarray, weight: np.ndarray) -> np.ndarray:
    weight = weight[..., None]
    return a * (1.0 - weight) + b * weight


def _paint(spec, size, rng, grid):
    mottle = 0.02 * periodic_noise(size, size / 10, rng) + 0.012 * periodic_noise(size, 1.0, rng)
    return np.asarray(spec.colour) * (1.0 + mottle[..., None])


def _wallpaper(spec, size, rng, grid):
    y, x = grid
    n = spec.repeats * 2
    phase_x, phase_y = (x * n / size) % 1.0, (y * n / size) % 1.0
    if spec.pattern == "stripes":
        motif = (phase_x < 0.35).astype(float) * 0.9
    elif spec.pattern == "diamonds":
        motif = (np.abs(phase_x - 0.5) + np.abs(phase_y - 0.5) < 0.3).astype(float) * 0.8
    else:
        motif = ((phase_x - 0.5) ** 2 + (phase_y - 0.5) ** 2 < 0.04).astype(float)
    motif = _periodic_blur(motif, 0.8)
    base = _mix(np.asarray(spec.colour), np.asarray(spec.accent), motif)
    return base * (1.0 + 0.02 * periodic_noise(size, 3.0, rng)[..., None])


def _tiles(spec, size, rng, grid):
    y, x = grid
    n = spec.repeats
    cell = size / n
    ix, iy = (x // cell).astype(int), (y // cell).astype(int)
    tone = 1.0 + 0.05 * rng.standard_normal((n, n))[iy, ix]
    base = np.broadcast_to(np.asarray(spec.colour), (size, size, 3)).copy()
    if spec.pattern == "checker":
        base[(ix + iy) % 2 == 1] = np.asarray(spec.accent)
    fx, fy = (x % cell) / cell, (y % cell) / cell
    grout_half = 0.035
    grout = ((np.minimum(fx, 1 - fx) < grout_half) | (np.minimum(fy, 1 - fy) < grout_half)).astype(
        float
    )
    grout_colour = 0.55 * np.asarray(spec.colour) + 0.25
    glaze = 1.0 + 0.015 * periodic_noise(size, 2.0, rng)
    return _mix(base * (tone * glaze)[..., None], np.broadcast_to(grout_colour, base.shape), grout)


def _wood(spec, size, rng, grid):
    y, x = grid
    n = spec.repeats
    plank = size / n
    row = (y // plank).astype(int)
    if spec.pattern == "parquet":
        # Alternate plank rows run across: swap axes in a checkerboard of squares.
        col = (x // plank).astype(int)
        across = (row + col) % 2 == 1
        along_coord = np.where(across, y, x)
        across_coord = np.where(across, x, y)
        row = np.where(across, col + n, row)
    else:
        # Plank ends staggered per row.
        offset = rng.integers(0, size, size=n)[np.minimum(row, n - 1)]
        along_coord = (x + offset) % size
        across_coord = y
    warp = 6.0 * periodic_noise(size, size / 16, rng)
    grain = 0.5 + 0.5 * np.sin(2 * np.pi * (across_coord + warp) * 12.0 / size)
    tone = 1.0 + 0.10 * rng.standard_normal(2 * n)[row % (2 * n)]
    base = _mix(np.asarray(spec.colour), np.asarray(spec.accent), 0.35 * grain)
    seam = np.minimum(across_coord % plank, plank - across_coord % plank) < 1.0
    if spec.pattern == "planks":
        seam |= np.minimum(along_coord % size, size - along_coord % size) < 1.0
    base = base * tone[..., None]
    base[seam] *= 0.55
    return base


def _carpet(spec, size, rng, grid):
    fibres = 0.10 * periodic_noise(size, 0.6, rng) + 0.05 * periodic_noise(size, size / 12, rng)
    return np.asarray(spec.colour) * (1.0 + fibres[..., None])


def _stone(spec, size, rng, grid):
    y, x = grid
    n_cells = max(4, spec.repeats**2)
    seeds = rng.uniform(0, size, size=(n_cells, 2))
    nearest = np.full((size, size), np.inf)
    second = np.full((size, size), np.inf)
    owner = np.zeros((size, size), dtype=int)
    for k, (sx, sy) in enumerate(seeds):
        dx = np.abs(x - sx)
        dy = np.abs(y - sy)
        d = np.hypot(np.minimum(dx, size - dx), np.minimum(dy, size - dy))  # wrap: tiles
        closer = d < nearest
        second = np.where(closer, nearest, np.minimum(second, d))
        owner = np.where(closer, k, owner)
        nearest = np.where(closer, d, nearest)
    tone = rng.uniform(0.0, 1.0, size=n_cells)[owner]
    base = _mix(np.asarray(spec.colour), np.asarray(spec.accent), 0.6 * tone)
    base = base * (1.0 + 0.06 * periodic_noise(size, 1.5, rng))[..., None]
    joint = (second - nearest) < 2.0
    base[joint] *= 0.5
    return base


def _fabric(spec, size, rng, grid):
    y, x = grid
    period = size / (spec.repeats * 16)
    weave = 0.5 + 0.25 * (np.sin(2 * np.pi * x / period) + np.sin(2 * np.pi * y / period))
    base = _mix(np.asarray(spec.colour), np.asarray(spec.accent), 0.25 * weave)
    return base * (1.0 + 0.04 * periodic_noise(size, size / 20, rng))[..., None]


def _photo(spec, size, rng, grid, name: str = "brick"):
    from skimage import data  # bundled with scikit-image; no download

    photo = getattr(data, name)().astype(float) / 255.0
    if name == "brick":
        photo = np.rot90(photo)  # courses horizontal
    tile = np.concatenate([photo, photo[:, ::-1]], axis=1)
    tile = np.concatenate([tile, tile[::-1]], axis=0)  # mirrored twice: tiles seamlessly
    tile = cv2.resize(tile, (size, size), interpolation=cv2.INTER_AREA)
    shade = (tile - tile.mean()) / max(tile.std(), 1e-6)
    weight = np.clip(0.5 + 0.25 * shade, 0.0, 1.0)
    return _mix(np.asarray(spec.accent), np.asarray(spec.colour), weight)


_MAKERS = {
    "paint": _paint,
    "wallpaper": _wallpaper,
    "tiles": _tiles,
    "wood": _wood,
    "carpet": _carpet,
    "stone": _stone,
    "fabric": _fabric,
    "brick": _photo,
    "grass": lambda spec, size, rng, grid: _photo(spec, size, rng, grid, "grass"),
}


def make_texture(spec: TextureSpec, rng=None, *, size: int = 256) -> np.ndarray:
    """Render ``spec`` as an image.

    Parameters
    ----------
    spec : TextureSpec
    rng : int or numpy.random.Generator, optional
        Seed of the texture's noise and per-tile variation.
    size : int
        Side in pixels; a multiple of 16 keeps every pattern period whole.

    Returns
    -------
    (size, size, 3) uint8
        RGB, tiling seamlessly.

    Examples
    --------
    >>> make_texture(TextureSpec("tiles", (0.9, 0.9, 0.9)), rng=0, size=64).shape
    (64, 64, 3)
    """
    size = int(check_positive(size, "size", integer=True))
    rng = as_generator(rng)
    grid = np.mgrid[0:size, 0:size].astype(float)
    image = _MAKERS[spec.kind](spec, size, rng, (grid[0], grid[1]))
    return (np.clip(image, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
