"""Label colours: one per name, the same across a report's figures."""

from __future__ import annotations

from pliss.maps.outputs import UNMATCHED, label_colours


def test_a_category_keeps_its_colour_whatever_else_a_figure_shows():
    categories = ["bathroom", "corridor", "kitchen", "living_room", "transition"]
    strip = label_colours(["kitchen", "corridor", "new-1", "new-2"], categories=categories)
    grid = label_colours(["kitchen", UNMATCHED], categories=categories)
    alone = label_colours(["living_room"], categories=categories)
    for name in categories:
        assert strip[name] == grid[name] == alone[name]
    # Without the categories, the set shown would decide: kitchen first, a colour of its own.
    assert label_colours(["kitchen"])["kitchen"] != strip["kitchen"]
    # Discovered labels come after every category; every colour of a figure differs.
    assert len({strip[n] for n in [*categories, "new-1", "new-2", UNMATCHED]}) == 8
    assert strip["transition"] == (0.45, 0.45, 0.45)
    ordered = list(label_colours(["new-1", "attic", "new-10"]))
    assert ordered.index("attic") < ordered.index("new-1") < ordered.index("new-10")


def test_no_category_is_drawn_in_transition_s_grey():
    names = [f"room-{k}" for k in range(18)]
    colours = label_colours(names)
    assert len({colours[n] for n in names}) == 18
    assert all(len(set(colours[n])) > 1 for n in names)  # no grey (r = g = b)


def test_fifty_four_labels_have_colours_of_their_own_in_natural_order():
    names = [f"new-{k}" for k in range(1, 55)]
    colours = label_colours(names)
    assert len({colours[n] for n in names}) == 54
    assert all(len(set(colours[n])) > 1 for n in names)  # no grey
    assert [n for n in colours if n.startswith("new-")] == names  # new-2 before new-10
    assert label_colours([*names, "new-55"])["new-55"] == colours["new-1"]  # then repeats
