"""Materials: named families of surfaces, and per-category distributions over them.

A room's look must be *learnable* across homes (kitchens tend to have tiles) yet *varied*
(not every kitchen is the same, and a bathroom can share the kitchen's tiles). So:

* A **family** (:data:`FAMILIES`, e.g. ``"white_tiles"``, ``"oak_floor"``) is a distribution
  over textures: a kind and pattern, a colour (mean and spread in HSV), a scale range.
* A **preset** (:data:`PRESETS`: ``"easy"``, ``"hard"``) gives, per room category and surface
  (``wall``, ``floor``, ``ceiling``), weights over families. The weights overlap on purpose.
  ``hard`` mixes every category's weights with a shared pool (``share``), so categories look
  more alike, and leans walls towards plain paint: frames that show only a wall then tell
  little about the room, as in the VPC data.
* :func:`draw_room_materials` draws, per home, a family per (category, surface) and a concrete
  colour per room from the family's spread; rooms of a category in one home mostly agree.

A home may ask for families by name in ``home.extra["materials"]``:
``{room_id or room name: {"wall" | "floor" | "ceiling": family name}}``. An unknown family,
room or surface is a :class:`~pliss.errors.PlissInputError` naming it and listing the choices.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, replace

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_choice
from simworld.render.textures import TextureSpec

SURFACES: tuple[str, ...] = ("wall", "floor", "ceiling")


@dataclass(frozen=True)
class Family:
    """A distribution over textures: kind, patterns, HSV colour mean and spread, scale range.

    ``accent_shift`` is added to the drawn colour's HSV to make the accent colour.
    """

    kind: str
    hsv: tuple[float, float, float]
    spread: tuple[float, float, float] = (0.03, 0.08, 0.08)
    accent_shift: tuple[float, float, float] = (0.0, 0.0, -0.25)
    scale: tuple[float, float] = (1.0, 1.5)
    patterns: tuple[str, ...] = ("",)
    repeats: tuple[int, ...] = (4,)

    def draw(self, rng: np.random.Generator) -> TextureSpec:
        """One concrete :class:`TextureSpec` from this family."""
        h, s, v = (
            np.asarray(self.hsv) + rng.normal(0.0, 1.0, 3) * np.asarray(self.spread)
        ).tolist()
        colour = colorsys.hsv_to_rgb(h % 1.0, float(np.clip(s, 0, 1)), float(np.clip(v, 0.05, 1)))
        ah, as_, av = h + self.accent_shift[0], s + self.accent_shift[1], v + self.accent_shift[2]
        accent = colorsys.hsv_to_rgb(
            ah % 1.0, float(np.clip(as_, 0, 1)), float(np.clip(av, 0.02, 1))
        )
        return TextureSpec(
            kind=self.kind,
            colour=tuple(colour),
            accent=tuple(accent),
            scale=float(rng.uniform(*self.scale)),
            pattern=str(rng.choice(self.patterns)),
            repeats=int(rng.choice(self.repeats)),
        )


_P, _WP, _T, _W = "paint", "wallpaper", "tiles", "wood"
# name: Family(kind, hsv, spread, accent_shift, scale range, patterns, repeats)
FAMILIES: dict[str, Family] = {
    # walls
    "white_paint": Family(_P, (0.12, 0.04, 0.92), (0.05, 0.03, 0.04)),
    "warm_paint": Family(_P, (0.10, 0.28, 0.85), (0.03, 0.10, 0.06)),
    "cool_paint": Family(_P, (0.55, 0.18, 0.80), (0.06, 0.08, 0.06)),
    "green_paint": Family(_P, (0.28, 0.25, 0.72), (0.04, 0.08, 0.08)),
    "pastel_paint": Family(_P, (0.90, 0.20, 0.88), (0.08, 0.08, 0.05)),
    "striped_wallpaper": Family(_WP, (0.10, 0.20, 0.88), (0.05, 0.08, 0.05), (0.04, 0.15, -0.22),
                                (0.8, 1.2), ("stripes",), (3, 4, 6)),
    "patterned_wallpaper": Family(_WP, (0.30, 0.15, 0.85), (0.25, 0.08, 0.05), (0.10, 0.25, -0.30),
                                  (0.6, 1.0), ("diamonds", "dots"), (3, 4)),
    "white_wall_tiles": Family(_T, (0.55, 0.03, 0.93), (0.05, 0.02, 0.03), (0.0, 0.0, -0.25),
                               (0.9, 1.2), ("plain",), (4,)),
    "blue_wall_tiles": Family(_T, (0.56, 0.35, 0.80), (0.04, 0.10, 0.08), (0.0, 0.0, -0.45),
                              (0.6, 0.8), ("plain",), (8,)),
    "brick": Family("brick", (0.03, 0.55, 0.60), (0.02, 0.08, 0.08), (0.03, -0.35, 0.25),
                    (1.5, 2.0)),
    # floors
    "oak_floor": Family(_W, (0.08, 0.55, 0.70), (0.015, 0.08, 0.08), (0.0, 0.1, -0.25),
                        (1.5, 2.5), ("planks",), (4, 6)),
    "dark_wood_floor": Family(_W, (0.05, 0.60, 0.40), (0.015, 0.08, 0.06), (0.0, 0.1, -0.15),
                              (1.5, 2.5), ("planks",), (4, 6)),
    "parquet": Family(_W, (0.07, 0.60, 0.62), (0.015, 0.08, 0.08), (0.0, 0.1, -0.20),
                      (1.0, 1.5), ("parquet",), (4,)),
    "beige_carpet": Family("carpet", (0.10, 0.25, 0.72), (0.03, 0.08, 0.08)),
    "grey_carpet": Family("carpet", (0.60, 0.08, 0.45), (0.05, 0.04, 0.08)),
    "red_carpet": Family("carpet", (0.99, 0.55, 0.50), (0.02, 0.10, 0.08)),
    "floor_tiles": Family(_T, (0.09, 0.12, 0.80), (0.04, 0.06, 0.08), (0.0, 0.0, -0.25),
                          (1.2, 2.0), ("plain",), (4,)),
    "small_floor_tiles": Family(_T, (0.55, 0.10, 0.75), (0.10, 0.06, 0.10), (0.0, 0.0, -0.25),
                                (0.8, 1.2), ("plain",), (6, 8)),
    "checker_tiles": Family(_T, (0.10, 0.05, 0.90), (0.05, 0.03, 0.04), (0.0, 0.0, -0.75),
                            (1.2, 2.0), ("checker",), (6, 8)),
    "stone_floor": Family("stone", (0.10, 0.12, 0.62), (0.04, 0.05, 0.08), (0.0, 0.0, -0.15),
                          (1.5, 2.5), ("plain",), (3, 4)),
    "vinyl_floor": Family(_T, (0.45, 0.10, 0.68), (0.10, 0.05, 0.06), (0.0, 0.0, -0.25),
                          (2.0, 3.0), ("plain",), (4,)),
    # ceilings
    "white_ceiling": Family(_P, (0.10, 0.02, 0.95), (0.02, 0.01, 0.02), scale=(2.0, 3.0)),
    "office_ceiling": Family(_T, (0.10, 0.03, 0.90), (0.02, 0.01, 0.02), (0.0, 0.0, -0.25),
                             (1.8, 2.4), ("plain",), (3,)),
}
"""The named families; :func:`family` looks one up with a helpful error."""

# Per category: {surface: {family: weight}}. Each category has a signature family per
# surface (weight 8 against 1 or 2 for the rest): tiled kitchens with a checkered floor,
# mosaic bathrooms, wallpapered carpeted bedrooms, brick living rooms on dark wood, striped
# dining rooms on parquet, painted corridors on stone. The rarer alternatives overlap other
# categories (tiles in kitchens and bathrooms, paint everywhere), so a category is learnable
# from other homes' rooms yet not every kitchen looks the same. The signatures differ in
# grey-level structure (grid period, stripes, bricks, planks), not only in colour: the
# features see no colour.
_EASY: dict[str, dict[str, dict[str, float]]] = {
    "bedroom": {
        "wall": {"patterned_wallpaper": 8, "pastel_paint": 1, "warm_paint": 1},
        "floor": {"beige_carpet": 8, "red_carpet": 1, "oak_floor": 1},
    },
    "kitchen": {
        "wall": {"white_wall_tiles": 8, "blue_wall_tiles": 1, "white_paint": 1},
        "floor": {"checker_tiles": 8, "floor_tiles": 1, "vinyl_floor": 1},
    },
    "living_room": {
        "wall": {"brick": 8, "striped_wallpaper": 1, "warm_paint": 1},
        "floor": {"dark_wood_floor": 8, "oak_floor": 1, "red_carpet": 1},
    },
    "bathroom": {
        "wall": {"blue_wall_tiles": 8, "white_wall_tiles": 1, "cool_paint": 1},
        "floor": {"small_floor_tiles": 8, "stone_floor": 1},
    },
    "dining_room": {
        "wall": {"striped_wallpaper": 8, "patterned_wallpaper": 1, "warm_paint": 1},
        "floor": {"parquet": 8, "oak_floor": 1},
    },
    "corridor": {
        "wall": {"white_paint": 4, "cool_paint": 2, "warm_paint": 1},
        "floor": {"stone_floor": 8, "vinyl_floor": 1, "floor_tiles": 1},
    },
    # Workplaces (the map paper's buildings) follow the same rule: painted carpeted offices,
    # brick lobbies on stone, striped meeting rooms on oak, tiled labs on vinyl, wallpapered
    # printer rooms on carpet; within a building each differs from the others in structure.
    "office": {
        "wall": {"cool_paint": 8, "white_paint": 1, "green_paint": 1},
        "floor": {"grey_carpet": 8, "vinyl_floor": 1, "oak_floor": 1},
    },
    "lobby": {
        "wall": {"brick": 8, "warm_paint": 1, "white_paint": 1},
        "floor": {"stone_floor": 8, "floor_tiles": 1, "oak_floor": 1},
    },
    "meeting_room": {
        "wall": {"striped_wallpaper": 8, "cool_paint": 1, "white_paint": 1},
        "floor": {"oak_floor": 8, "grey_carpet": 1, "parquet": 1},
    },
    "lab": {
        "wall": {"white_wall_tiles": 8, "white_paint": 1, "cool_paint": 1},
        "floor": {"vinyl_floor": 8, "floor_tiles": 1, "grey_carpet": 1},
    },
    "printer_room": {
        "wall": {"patterned_wallpaper": 8, "green_paint": 1, "white_paint": 1},
        "floor": {"grey_carpet": 8, "small_floor_tiles": 1, "vinyl_floor": 1},
    },
}
_DEFAULT = {
    "wall": {"white_paint": 2, "warm_paint": 1, "cool_paint": 1},
    "floor": {"oak_floor": 1, "grey_carpet": 1, "floor_tiles": 1},
}
_CEILING = {"white_ceiling": 4, "office_ceiling": 1}
_OFFICE_CEILING = {"white_ceiling": 1, "office_ceiling": 4}
_SHARED_POOL = {
    "wall": {"white_paint": 5, "warm_paint": 2, "cool_paint": 2, "white_wall_tiles": 1},
    "floor": {"oak_floor": 2, "floor_tiles": 2, "grey_carpet": 2, "vinyl_floor": 1},
}


@dataclass(frozen=True)
class Preset:
    """A difficulty preset.

    Attributes
    ----------
    name : str
    share : float
        Weight in [0, 1] of the shared pool mixed into every category's weights.
    colour_spread : float
        Multiplier of every family's colour spread (more variety within a category).
    same_home_agreement : float
        Probability that a room reuses its home's family for its category.
    lighting_spread : float
        Multiplier of the per-home and per-room lighting variation.
    """

    name: str
    share: float
    colour_spread: float
    same_home_agreement: float
    lighting_spread: float


PRESETS: dict[str, Preset] = {
    "easy": Preset("easy", share=0.0, colour_spread=1.0, same_home_agreement=0.8,
                   lighting_spread=1.0),
    "hard": Preset("hard", share=0.6, colour_spread=1.6, same_home_agreement=0.5,
                   lighting_spread=1.6),
}


def family(name: str, *, where: str = "material") -> Family:
    """The family called ``name``; an unknown name raises, listing the known ones."""
    if name not in FAMILIES:
        raise PlissInputError(
            f"{where}: unknown material {name!r}; expected one of {', '.join(FAMILIES)}"
        )
    return FAMILIES[name]


def preset(name: str | Preset) -> Preset:
    """Look up a preset by name (a :class:`Preset` passes through)."""
    if isinstance(name, Preset):
        return name
    return PRESETS[check_choice(name, "preset", PRESETS)]


def category_weights(
    category: str, surface: str, preset_name: str | Preset = "easy"
) -> dict[str, float]:
    """Normalised family weights for ``surface`` of a room of ``category`` under a preset."""
    check_choice(surface, "surface", SURFACES)
    chosen = preset(preset_name)
    if surface == "ceiling":
        base = (
            _OFFICE_CEILING
            if category in ("office", "lab", "printer_room", "meeting_room")
            else _CEILING
        )
        pool = _CEILING
    else:
        base = _EASY.get(category, _DEFAULT)[surface]
        pool = _SHARED_POOL[surface]
    names = sorted(set(base) | set(pool))
    own = np.array([base.get(n, 0.0) for n in names]) / sum(base.values())
    shared = np.array([pool.get(n, 0.0) for n in names]) / sum(pool.values())
    mixed = (1.0 - chosen.share) * own + chosen.share * shared
    return dict(zip(names, (mixed / mixed.sum()).tolist(), strict=True))


def _draw_family(weights: dict[str, float], rng: np.random.Generator) -> str:
    names = list(weights)
    return names[int(rng.choice(len(names), p=np.array([weights[n] for n in names])))]


def _spread_family(base: Family, factor: float) -> Family:
    if factor == 1.0:
        return base
    return replace(base, spread=tuple(factor * s for s in base.spread))


def requested_materials(home) -> dict[int, dict[str, str]]:
    """Validate ``home.extra["materials"]`` into ``{room id: {surface: family}}``."""
    requested = (getattr(home, "extra", None) or {}).get("materials", {}) or {}
    by_name = {room.name: room.id for room in home.rooms if room.name}
    out: dict[int, dict[str, str]] = {}
    for key, surfaces in requested.items():
        if isinstance(key, str) and key in by_name:
            room_id = by_name[key]
        else:
            try:
                room_id = int(key)
            except (TypeError, ValueError):
                room_id = -1
        if not 0 <= room_id < len(home.rooms):
            raise PlissInputError(
                f"materials: room {key!r} is not a room id (0..{len(home.rooms) - 1}) or name "
                f"({', '.join(sorted(by_name)) or 'no named rooms'})"
            )
        if not isinstance(surfaces, dict):
            raise PlissInputError(f"materials[{key!r}]: expected a mapping surface -> material")
        for surface, name in surfaces.items():
            where = f"materials[{key!r}][{surface!r}]"
            if surface not in SURFACES:
                raise PlissInputError(
                    f"{where}: unknown surface; expected one of {', '.join(SURFACES)}"
                )
            family(name, where=where)
            out.setdefault(room_id, {})[surface] = name
    return out


def signature(category: str, surface: str) -> str | None:
    """The family a room of ``category`` draws most often for its ``surface`` (``wall`` or
    ``floor``) on the easy preset: its signature. None for a ceiling and for a category
    without weights of its own (it draws from the default mix)."""
    check_choice(surface, "surface", SURFACES)
    weights = _EASY.get(category, {}).get(surface)
    return max(weights, key=weights.get) if weights else None


def draw_room_materials(
    home, rng: np.random.Generator, preset_name: str | Preset = "easy"
) -> list[dict[str, TextureSpec]]:
    """Draw every room's wall, floor and ceiling texture for one home.

    Parameters
    ----------
    home : simworld.home.Home
    rng : numpy.random.Generator
    preset_name : str or Preset

    Returns
    -------
    list of dict
        ``result[room_id][surface]`` is a :class:`TextureSpec`.
    """
    return [{surface: spec for surface, (_, spec) in room.items()}
            for room in draw_room_looks(home, rng, preset_name)]


def draw_room_looks(
    home, rng: np.random.Generator, preset_name: str | Preset = "easy"
) -> list[dict[str, tuple[str, TextureSpec]]]:
    """:func:`draw_room_materials` with the family each texture was drawn from (the same
    draws from ``rng``): ``result[room_id][surface]`` is ``(family name, TextureSpec)``."""
    chosen = preset(preset_name)
    requested = requested_materials(home)
    home_choice: dict[tuple[str, str], str] = {}
    result = []
    for room in home.rooms:
        specs = {}
        for surface in SURFACES:
            name = requested.get(room.id, {}).get(surface)
            if name is None:
                weights = category_weights(room.category, surface, chosen)
                key = (room.category, surface)
                if key not in home_choice:
                    home_choice[key] = _draw_family(weights, rng)
                agree = rng.uniform() < chosen.same_home_agreement
                name = home_choice[key] if agree else _draw_family(weights, rng)
            spread = _spread_family(FAMILIES[name], chosen.colour_spread)
            specs[surface] = (name, spread.draw(rng))
        result.append(specs)
    return result


# Furniture parts by role: {role: {family: weight}}, drawn once per home (one home, one style).
FURNITURE_FAMILIES: dict[str, Family] = {
    "light_wood": Family(_W, (0.09, 0.45, 0.78), (0.02, 0.08, 0.06), (0.0, 0.1, -0.2),
                         (0.8, 1.2), ("planks",), (6,)),
    "dark_wood": Family(_W, (0.05, 0.60, 0.38), (0.015, 0.08, 0.06), (0.0, 0.1, -0.12),
                        (0.8, 1.2), ("planks",), (6,)),
    "white_laminate": Family(_P, (0.10, 0.03, 0.90), (0.02, 0.02, 0.03), scale=(1.0, 1.0)),
    "fabric": Family("fabric", (0.60, 0.35, 0.55), (0.30, 0.15, 0.12), (0.0, 0.0, -0.15),
                     (0.4, 0.6)),
    "linen": Family("fabric", (0.12, 0.06, 0.92), (0.05, 0.03, 0.03), (0.0, 0.0, -0.1),
                    (0.4, 0.6)),
    "ceramic": Family(_P, (0.55, 0.02, 0.96), (0.02, 0.01, 0.02), scale=(1.0, 1.0)),
    "steel": Family(_P, (0.58, 0.04, 0.75), (0.02, 0.02, 0.05), scale=(1.0, 1.0)),
    "black": Family(_P, (0.60, 0.10, 0.10), (0.02, 0.05, 0.03), scale=(1.0, 1.0)),
    "plastic": Family(_P, (0.10, 0.04, 0.82), (0.05, 0.02, 0.05), scale=(1.0, 1.0)),
    "countertop": Family("stone", (0.08, 0.10, 0.50), (0.05, 0.05, 0.15), (0.0, 0.0, 0.2),
                         (0.8, 1.2), ("plain",), (4,)),
    "books": Family(_WP, (0.00, 0.60, 0.60), (0.5, 0.1, 0.1), (0.35, 0.0, -0.15),
                    (0.3, 0.4), ("stripes",), (3,)),
}
ROLE_WEIGHTS: dict[str, dict[str, float]] = {
    "wood": {"light_wood": 3, "dark_wood": 2, "white_laminate": 1},
    "upholstery": {"fabric": 1},
    "bedding": {"linen": 2, "fabric": 1},
    "ceramic": {"ceramic": 1},
    "metal": {"steel": 2, "white_laminate": 1},
    "screen": {"black": 1},
    "plastic": {"plastic": 2, "black": 1},
    "top": {"countertop": 2, "light_wood": 1, "white_laminate": 1},
    "books": {"books": 1},
}
"""Furniture part roles (:mod:`simworld.render.furniture`) and the families each draws from."""


def draw_furniture_materials(
    rng: np.random.Generator, preset_name: str | Preset = "easy"
) -> dict[str, TextureSpec]:
    """One texture per furniture role for a home: ``{role: TextureSpec}``."""
    chosen = preset(preset_name)
    out = {}
    for role, weights in ROLE_WEIGHTS.items():
        total = sum(weights.values())
        name = _draw_family({k: v / total for k, v in weights.items()}, rng)
        out[role] = _spread_family(FURNITURE_FAMILIES[name], chosen.colour_spread).draw(rng)
    return out
