"""Procedural homes from a seed.

Layout. A corridor runs along the home; rooms line both sides of it in two strips of sampled
depth, and a large room (a home's living room; the first listed category of another
building) may close one end of the corridor across both strips, which makes L- and T-shaped
footprints as well as rectangles. Room widths are sampled per category (bathrooms narrow,
living rooms wide).

The rooms are a home's (:data:`CATEGORY_ORDER`) or any listed categories with a width range
(:data:`ROOM_WIDTHS`, or given), such as a lab floor's (labs and a printer room along the
corridor) or an office's, the buildings whose images train the map experiments' place models.

Doors follow a room graph with plausible adjacency (networkx): every room starts with a door to
the corridor; pairs of neighbouring rooms that plausibly connect (kitchen-dining room,
living room-dining room, bedroom-bathroom, ...) get a door with probability ``p_extra_door``,
and a room that has such a door may lose its corridor door when the graph stays connected.
Each room gets a window on an outside wall and furniture per category
(:mod:`simworld.furnish`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import networkx as nx
import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import as_generator, check_positive
from simworld.furnish import furnish
from simworld.home import Home
from simworld.walls import DoorSpec, RoomSpec, WindowSpec, build_home

ROOM_WIDTHS: dict[str, tuple[float, float]] = {
    "living_room": (4.5, 6.0), "kitchen": (3.0, 4.0), "dining_room": (3.0, 4.0),
    "bedroom": (3.0, 4.2), "bathroom": (2.0, 2.6), "office": (2.6, 3.4),
    "lab": (5.0, 8.0), "printer_room": (2.8, 3.8), "meeting_room": (4.0, 5.5),
    "lobby": (5.0, 7.0),
}
"""Sampled width range (metres along the corridor) per category a generated room may have."""

# The order categories are drawn in: a home of n rooms has the corridor plus the first n - 1.
CATEGORY_ORDER = (
    "living_room", "kitchen", "bathroom", "bedroom", "dining_room", "office", "bedroom",
    "bathroom", "bedroom", "office", "bedroom", "bathroom", "dining_room", "bedroom",
)

PLAUSIBLE_DOORS: frozenset[frozenset[str]] = frozenset(
    frozenset(pair) for pair in [
        ("kitchen", "dining_room"), ("living_room", "dining_room"), ("living_room", "kitchen"),
        ("bedroom", "bathroom"), ("living_room", "office"), ("bedroom", "office"),
        ("lab", "lab"), ("office", "meeting_room"), ("lobby", "office"),
    ]
)
"""Category pairs that may share a door besides the corridor."""

DOOR_WIDTH = 0.9
MIN_SHARED = 1.2  # metres of shared wall a door needs


def _strip(categories: list[str], y0: float, depth: float, x0: float, rng,
           widths: dict[str, tuple[float, float]]) -> list[RoomSpec]:
    rooms, x = [], x0
    for category in categories:
        width = rng.uniform(*widths[category])
        rooms.append(RoomSpec(category, np.array([[x, y0], [x + width, y0], [x + width, y0 + depth],
                                                  [x, y0 + depth]])))
        x += width
    return rooms


def _align_ends(rooms: list[RoomSpec], x_end: float) -> list[RoomSpec]:
    """Stretch the last room of a strip so the strip ends at ``x_end``."""
    last = rooms[-1].polygon.copy()
    last[1, 0] = last[2, 0] = x_end
    return [*rooms[:-1], RoomSpec(rooms[-1].category, last)]


def _shared_length(a: RoomSpec, b: RoomSpec) -> tuple[float, np.ndarray]:
    from shapely.geometry import Polygon

    line = Polygon(a.polygon).intersection(Polygon(b.polygon))
    if line.length == 0:
        return 0.0, np.zeros(2)
    return float(line.length), np.array(line.interpolate(0.5, normalized=True).coords[0])


def generate_home(n_rooms: int | None = None, *, rng=None, furnished: bool = True,
                  wall_thickness: float = 0.1, wall_height: float = 2.5,
                  p_extra_door: float = 0.5, categories: Sequence[str] | None = None,
                  depth: tuple[float, float] = (3.2, 4.6),
                  widths: Mapping[str, tuple[float, float]] | None = None) -> Home:
    """A random home of ``n_rooms`` rooms (corridor included), reproducible from ``rng``.

    Parameters
    ----------
    n_rooms : int, optional
        Rooms including the corridor, 3 to 15 (default 8); not with ``categories``.
    rng : int or numpy.random.Generator, optional
        Seed; the same seed gives the same home.
    furnished : bool
        Place furniture per category.
    wall_thickness, wall_height : float
        Of every wall, m.
    p_extra_door : float
        Probability of a door between two plausibly connected neighbours.
    categories : sequence of str, optional
        The rooms besides the corridor, 2 to 14, each a category with a width range
        (:data:`ROOM_WIDTHS` or ``widths``); default: the first ``n_rooms - 1`` of
        :data:`CATEGORY_ORDER`, a home's. With four categories or more the first may close
        the corridor's end across both strips.
    depth : (2,) float
        Range the depth of each strip of rooms is drawn from, m (2 to 20).
    widths : mapping of str to (2,) float, optional
        Width ranges (m along the corridor, 2 to 20) of listed categories, replacing
        :data:`ROOM_WIDTHS`' or adding a category it lacks, e.g. ``{"office": (6, 10)}``
        for open-plan offices.

    Returns
    -------
    Home

    Raises
    ------
    PlissInputError
        Naming the argument: ``n_rooms`` out of range or given with ``categories``, an
        unknown category or the corridor among ``categories``, a bad ``depth`` or ``widths``.
    """
    if categories is None:
        n_rooms = int(check_positive(8 if n_rooms is None else n_rooms, "n_rooms",
                                     integer=True))
        if not 3 <= n_rooms <= len(CATEGORY_ORDER) + 1:
            raise PlissInputError(f"n_rooms (--rooms): expected 3 to "
                                  f"{len(CATEGORY_ORDER) + 1}, got {n_rooms}")
        categories = CATEGORY_ORDER[: n_rooms - 1]
    elif n_rooms is not None:
        raise PlissInputError(f"n_rooms (--rooms): {n_rooms} does not apply with categories "
                              "(--categories), whose count sets the rooms")
    categories = _check_categories(categories)
    widths = ROOM_WIDTHS | _check_widths(widths, categories)
    if unknown := sorted(set(categories) - set(widths)):
        raise PlissInputError(f"categories (--categories): no room width is known for "
                              f"{', '.join(unknown)}; expected some of "
                              f"{', '.join(sorted(ROOM_WIDTHS))}, or a width range for it in "
                              "widths (--room-width)")
    n_rooms = len(categories) + 1
    depth = _check_depth(depth)
    rng = as_generator(rng)
    end_room = categories.pop(0) if n_rooms >= 5 and rng.random() < 0.6 else None
    rng.shuffle(categories)
    corridor_width = rng.uniform(1.3, 1.7)
    depth_low, depth_high = rng.uniform(*depth, size=2)
    half = (len(categories) + 1) // 2
    low = _strip(categories[:half], 0.0, depth_low, 0.0, rng, widths)
    y_corr = depth_low
    high = []
    if categories[half:]:
        high = _strip(categories[half:], y_corr + corridor_width, depth_high, 0.0, rng, widths)
    x_end = max(r.polygon[:, 0].max() for r in low + high)
    low = _align_ends(low, x_end)
    high = _align_ends(high, x_end) if high else []
    top = y_corr + corridor_width + (depth_high if high else 0.0)
    corridor = RoomSpec("corridor", np.array([[0.0, y_corr], [x_end, y_corr],
                                              [x_end, y_corr + corridor_width],
                                              [0.0, y_corr + corridor_width]]))
    specs = [corridor, *low, *high]
    if end_room is not None:
        width = rng.uniform(*widths[end_room])
        specs.append(RoomSpec(end_room, np.array([[x_end, 0.0], [x_end + width, 0.0],
                                                  [x_end + width, top], [x_end, top]])))
    specs = [RoomSpec(s.category, s.polygon.round(3), f"{s.category}_{k}")
             for k, s in enumerate(specs)]
    doors = _choose_doors(specs, rng, p_extra_door)
    windows = _choose_windows(specs, rng)
    home = build_home(specs, doors, windows=windows, wall_thickness=wall_thickness,
                      wall_height=wall_height, name=f"procedural-{n_rooms}-rooms",
                      source="simworld.generate")
    if furnished:
        home = furnish(home, rng=rng)
    return home


def _check_categories(categories) -> list[str]:
    if isinstance(categories, str) or not isinstance(categories, Iterable):
        raise PlissInputError(f"categories (--categories): expected a sequence of category "
                              f"names, got {categories!r}")
    categories = [str(c) for c in categories]
    if not 2 <= len(categories) <= len(CATEGORY_ORDER):
        raise PlissInputError(f"categories (--categories): expected 2 to {len(CATEGORY_ORDER)} "
                              f"rooms besides the corridor, got {len(categories)}")
    if "corridor" in categories or "" in categories:
        raise PlissInputError(f"categories (--categories): expected the rooms besides the "
                              f"corridor, each named, got {categories}")
    return categories


def _check_widths(widths, categories: list[str]) -> dict[str, tuple[float, float]]:
    if widths is None:
        return {}
    if not isinstance(widths, Mapping):
        raise PlissInputError(f"widths: expected a mapping category -> (low, high) metres, "
                              f"got {widths!r}")
    out = {}
    for category, extent in widths.items():
        if category not in categories:
            raise PlissInputError(f"widths[{category!r}] (--room-width): not one of the home's "
                                  f"categories ({', '.join(sorted(set(categories)))}; "
                                  "--categories sets them)")
        try:
            low, high = (float(v) for v in np.asarray(extent, dtype=float).ravel())
        except (TypeError, ValueError):
            low = high = float("nan")
        if not 2.0 <= low <= high <= 20.0:  # a door needs 2 m of wall; 14 rooms stay in bounds
            raise PlissInputError(f"widths[{category!r}] (--room-width): expected (low, high) "
                                  f"metres with 2 <= low <= high <= 20, got {extent!r}")
        out[str(category)] = (low, high)
    return out


def _check_depth(depth) -> tuple[float, float]:
    try:
        values = np.asarray(depth, dtype=float).ravel() if np.size(depth) == 2 else None
    except (TypeError, ValueError):
        values = None
    if values is None or not (np.isfinite(values).all() and 2.0 <= values[0] <= values[1] <= 20.0):
        raise PlissInputError(f"depth (--strip-depth): expected (low, high) metres with "
                              f"2 <= low <= high <= 20, got {depth!r}")
    return float(values[0]), float(values[1])


def _choose_doors(specs: list[RoomSpec], rng, p_extra: float) -> list[DoorSpec]:
    """Corridor doors for all, plausible extra doors, some corridor doors dropped."""
    graph = nx.Graph()
    graph.add_nodes_from(range(len(specs)))
    where: dict[tuple[int, int], tuple[float, np.ndarray]] = {}
    for i in range(len(specs)):
        for j in range(i + 1, len(specs)):
            length, mid = _shared_length(specs[i], specs[j])
            if length >= MIN_SHARED:
                where[(i, j)] = (length, mid)
    for (i, j) in where:
        if i == 0:
            graph.add_edge(i, j, kind="corridor")
    for (i, j) in where:
        pair = frozenset((specs[i].category, specs[j].category))
        if i != 0 and pair in PLAUSIBLE_DOORS and rng.random() < p_extra:
            graph.add_edge(i, j, kind="extra")
    for room in rng.permutation(np.arange(1, len(specs))):
        extra = [e for e in graph.edges(room, data="kind") if e[2] == "extra"]
        if extra and graph.has_edge(0, room) and rng.random() < 0.4:
            graph.remove_edge(0, room)
            if not nx.is_connected(graph):
                graph.add_edge(0, room, kind="corridor")
    for (i, j) in where:  # any neighbour at all, if plausible ones left a room cut off
        if not nx.has_path(graph, 0, j) or not nx.has_path(graph, 0, i):
            graph.add_edge(i, j, kind="fallback")
    unreached = set(graph) - nx.node_connected_component(graph, 0)
    if unreached:
        raise PlissInputError(
            f"generated rooms {sorted(unreached)} touch no room a door could join")
    doors = []
    for i, j in sorted(tuple(sorted(e)) for e in graph.edges):
        length, mid = where[(i, j)]
        jitter = rng.uniform(-0.25, 0.25) * max(length - DOOR_WIDTH - 0.4, 0.0)
        a, b = _shared_segment(specs[i], specs[j])
        direction = (b - a) / np.linalg.norm(b - a)
        doors.append(DoorSpec(mid + jitter * direction, DOOR_WIDTH, (i, j)))
    return doors


def _shared_segment(a: RoomSpec, b: RoomSpec) -> tuple[np.ndarray, np.ndarray]:
    from shapely.geometry import Polygon

    line = Polygon(a.polygon).intersection(Polygon(b.polygon))
    coords = np.array(line.coords if hasattr(line, "coords") else
                      [c for g in line.geoms for c in g.coords])
    return coords[0], coords[-1]


def _choose_windows(specs: list[RoomSpec], rng) -> list[WindowSpec]:
    """One window per room on its longest edge lying on the outside, if 2 m or longer."""
    import shapely
    from shapely.geometry import LineString, Polygon

    outline = shapely.union_all([Polygon(s.polygon) for s in specs]).exterior.buffer(1e-6)
    windows = []
    for spec in specs:
        if spec.category == "corridor":
            continue
        ring = spec.polygon
        edges = [LineString([a, b]) for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True)]
        edges = [e for e in edges if e.length >= 2.0 and e.within(outline)]
        if edges:
            longest = max(edges, key=lambda e: e.length)
            point = longest.interpolate(rng.uniform(0.4, 0.6), normalized=True)
            width = min(1.5, 0.5 * longest.length)
            windows.append(WindowSpec(np.array(point.coords[0]), width))
    return windows
