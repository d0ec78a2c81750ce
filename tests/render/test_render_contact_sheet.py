"""The contact sheet: one row per category, its tiles views into rooms of that category."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import two_room_home

from pliss.errors import PlissInputError
from simworld.render.contact_sheet import collect_views, contact_sheet

pytestmark = pytest.mark.render


def test_rows_are_the_categories_and_tiles_the_views(gl_backend):
    homes = [two_room_home(), two_room_home()]
    views = collect_views(homes, 3, np.random.default_rng(0))
    assert all(len(v) <= 3 for v in views.values())
    assert {c for h in homes for c in (r.category for r in h.rooms)} == set(views)
    sheet = contact_sheet(homes, per_category=3, width=32, height=24, backend=gl_backend, rng=0)
    assert sheet.shape == (len(views) * (24 + 22), 3 * 32, 3) and sheet.dtype == np.uint8
    first_tile = sheet[22:46, :32]
    assert first_tile.std() > 0  # rendered, not the white filler


def test_a_sheet_too_large_to_draw_is_refused_before_rendering():
    with pytest.raises(PlissInputError, match=r"\(--per-category, --width, --height\): a "
                                              r"sheet of \d+ rows of 100000 tiles .* at most "
                                              r"100,000,000"):
        contact_sheet([two_room_home()], per_category=100_000, backend="auto")
