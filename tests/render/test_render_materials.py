"""Textures tile and repeat; material presets overlap across categories, hard more than easy."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.errors import PlissInputError
from simworld.generate import generate_home
from simworld.render.materials import (
    FAMILIES,
    PRESETS,
    category_weights,
    draw_furniture_materials,
    draw_room_looks,
    draw_room_materials,
    signature,
)
from simworld.render.textures import PATTERNS, TEXTURE_KINDS, TextureSpec, make_texture

CATEGORIES = ("bedroom", "kitchen", "living_room", "bathroom", "dining_room", "corridor",
              "office")


def _spec(kind):
    return TextureSpec(kind, (0.7, 0.5, 0.3), (0.3, 0.2, 0.1), pattern=PATTERNS.get(kind, ("",))[0])


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_textures_tile_seamlessly_and_repeat(kind):
    image = make_texture(_spec(kind), rng=3, size=64).astype(float)
    assert image.shape == (64, 64, 3)
    assert image.std() > 1.0  # not flat: every kind has structure or noise
    # The wrap-around seam is no sharper than the sharpest step inside the image (tile and
    # plank edges recur inside too).
    columns = np.abs(np.diff(image, axis=1)).mean(axis=(0, 2))
    assert np.abs(image[:, 0] - image[:, -1]).mean() <= columns.max() + 1.0
    rows = np.abs(np.diff(image, axis=0)).mean(axis=(1, 2))
    assert np.abs(image[0] - image[-1]).mean() <= rows.max() + 1.0
    np.testing.assert_array_equal(make_texture(_spec(kind), rng=3, size=64), image)
    if kind not in ("brick", "grass"):  # photographs: the seed has nothing to vary
        assert np.any(make_texture(_spec(kind), rng=4, size=64) != image)


def test_texture_spec_is_validated():
    with pytest.raises(PlissInputError, match="kind: expected one of"):
        TextureSpec("marble", (1, 1, 1))
    with pytest.raises(PlissInputError, match="pattern"):
        TextureSpec("tiles", (1, 1, 1), pattern="herringbone")
    with pytest.raises(PlissInputError, match="scale"):
        TextureSpec("paint", (1, 1, 1), scale=0.0)


def _overlap(p: dict, q: dict) -> float:
    """Bhattacharyya coefficient of two family distributions (1 = identical)."""
    return sum(np.sqrt(p.get(k, 0.0) * q.get(k, 0.0)) for k in set(p) | set(q))


@pytest.mark.parametrize("surface", ["wall", "floor"])
def test_categories_overlap_and_hard_shares_more(surface):
    pairs = [(a, b) for i, a in enumerate(CATEGORIES) for b in CATEGORIES[i + 1:]]
    easy = [_overlap(category_weights(a, surface, "easy"), category_weights(b, surface, "easy"))
            for a, b in pairs]
    hard = [_overlap(category_weights(a, surface, "hard"), category_weights(b, surface, "hard"))
            for a, b in pairs]
    assert all(0.0 <= v <= 1.0 + 1e-12 for v in easy + hard)
    assert np.mean(hard) > np.mean(easy) + 0.15
    assert max(easy) < 0.95  # categories stay distinguishable
    if surface == "wall":  # kitchens and bathrooms share tiles
        kitchen = category_weights("kitchen", "wall")
        bathroom = category_weights("bathroom", "wall")
        assert _overlap(kitchen, bathroom) > 0.3
    for category in CATEGORIES:
        weights = category_weights(category, surface, "hard")
        assert set(weights) <= set(FAMILIES) and sum(weights.values()) == pytest.approx(1.0)


@pytest.mark.parametrize("surface", ["wall", "floor"])
def test_easy_home_categories_have_their_own_signature_family(surface):
    # Learnable across homes: each category mostly draws one family no other category's
    # signature is; hard mixes the signatures down towards the shared pool.
    signatures = {}
    homes = CATEGORIES[:6] if surface == "floor" else CATEGORIES[:5]  # corridors: plain paint
    for category in homes:
        weights = category_weights(category, surface, "easy")
        name = max(weights, key=weights.get)
        assert weights[name] >= 0.75 and signature(category, surface) == name
        assert category_weights(category, surface, "hard")[name] < 0.5
        signatures[category] = name
    assert len(set(signatures.values())) == len(signatures), signatures


@pytest.mark.parametrize("surface", ["wall", "floor"])
@pytest.mark.parametrize("building", [("corridor", "lab", "printer_room"),
                                      ("office", "lobby", "meeting_room", "kitchen")])
def test_workplace_categories_have_their_own_signature_within_a_building(surface, building):
    # The map experiments' buildings (a lab floor, an office) are learnable from other
    # buildings as homes are: within each, every category mostly draws its own family, and
    # the signatures differ in grey-level structure (kind, pattern, grid period), which is
    # what the features see; hard mixes them down towards the shared pool.
    structures = {}
    for category in building:
        weights = category_weights(category, surface, "easy")
        name = max(weights, key=weights.get)
        assert weights[name] >= (0.5 if category == "corridor" else 0.75)
        if category != "corridor":
            assert category_weights(category, surface, "hard")[name] < 0.5
        family = FAMILIES[name]
        structures[category] = (family.kind, family.patterns, family.repeats)
    assert len(set(structures.values())) == len(structures), structures


def test_per_home_draws_are_seeded_and_vary_between_homes():
    home = generate_home(10, rng=0)
    first = draw_room_materials(home, np.random.default_rng(1))
    again = draw_room_materials(home, np.random.default_rng(1))
    other = draw_room_materials(home, np.random.default_rng(2))
    assert first == again and first != other
    assert set(draw_furniture_materials(np.random.default_rng(0))) >= {"wood", "ceramic", "screen"}
    # Learnable: across many homes the most common kitchen floor differs from the bedroom's.
    counts: dict[str, dict[str, int]] = {"kitchen": {}, "bedroom": {}}
    for seed in range(30):
        for room, specs in zip(home.rooms, draw_room_materials(home, np.random.default_rng(seed),
                                                               PRESETS["easy"]), strict=True):
            if room.category in counts:
                kind = specs["floor"].kind
                counts[room.category][kind] = counts[room.category].get(kind, 0) + 1
    top = {c: max(v, key=v.get) for c, v in counts.items()}
    assert top["kitchen"] == "tiles" and top["bedroom"] in ("carpet", "wood")


def test_signatures_and_the_families_behind_each_texture():
    assert signature("kitchen", "wall") == "white_wall_tiles"
    assert signature("corridor", "floor") == "stone_floor"
    assert signature("kitchen", "ceiling") is None  # ceilings: one mix for all
    assert signature("attic", "floor") is None  # a category with no weights of its own
    with pytest.raises(PlissInputError, match="surface"):
        signature("kitchen", "roof")
    # draw_room_looks draws what draw_room_materials draws, naming each texture's family.
    home = generate_home(6, rng=0)
    looks = draw_room_looks(home, np.random.default_rng(3))
    assert ([{surface: spec for surface, (_, spec) in room.items()} for room in looks]
            == draw_room_materials(home, np.random.default_rng(3)))
    for room in looks:
        for name, spec in room.values():
            assert spec.kind == FAMILIES[name].kind


def test_a_homes_draws_are_pinned():
    # The families and colours a seed draws are part of every recorded figure: a change to
    # the order of the draws (or to the weights) must be deliberate, and fails here first.
    home = generate_home(4, rng=0)
    looks = draw_room_looks(home, np.random.default_rng(0))
    assert [{s: name for s, (name, _) in room.items()} for room in looks] == [
        {"wall": "white_paint", "floor": "stone_floor", "ceiling": "office_ceiling"},
        {"wall": "blue_wall_tiles", "floor": "stone_floor", "ceiling": "office_ceiling"},
        {"wall": "warm_paint", "floor": "dark_wood_floor", "ceiling": "white_ceiling"},
        {"wall": "white_wall_tiles", "floor": "checker_tiles", "ceiling": "white_ceiling"}]
    hard = draw_room_looks(home, np.random.default_rng(0), "hard")
    assert [room["wall"][0] for room in hard] == [
        "white_paint", "blue_wall_tiles", "warm_paint", "white_paint"]
    np.testing.assert_allclose(hard[1]["floor"][1].colour, (0.714327, 0.715405, 0.716532),
                               atol=1e-6)
    assert hard[1]["floor"][1].scale == pytest.approx(0.854039, abs=1e-6)
