"""Tours through a Home: room order by the room graph, legs by free-space planning, yaw policies.

Tour. A depth-first walk of the room graph over the enterable rooms from a start room, so the
robot backtracks through rooms it has seen (revisits, as in a real run); after it, ``revisits``
more rooms are drawn at random and reached along the graph's shortest paths, and further
random visits extend the run until ``n_frames`` frames exist. Rooms that are not enterable
(glass-walled meeting rooms) are never entered: when the robot is in a room with a door to one,
it goes to that door and *peeks* in (turns to face through the door, dwells, sweeps and turns
back).

Legs. Between two rooms the robot goes to a point 0.6 m before the door, through the door
centre to a point 0.6 m past it; in a room it goes to a random point with clearance. Each leg is
planned on the grid (:class:`simworld.planning.GridPlanner`) within the rooms it joins, so tours
always pass by way of doors.

Motion. Positions advance ``speed / frame_rate`` metres per frame; yaw follows the path heading
at most ``angular_speed / frame_rate`` radians per frame, and the robot turns in place when the
heading error is large. Yaw policies: ``"ahead"`` (look where it goes), ``"look_around"`` (a
full turn at every room visit), ``"mixed"`` (a full turn at a visit with probability
``p_look_around``). Poses are REP-103 ``[x, y, yaw]``, yaw CCW from +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import as_generator, check_choice, check_positive
from simworld.home import Home
from simworld.planning import GridPlanner

YAW_POLICIES = ("ahead", "look_around", "mixed")
APPROACH = 0.6  # metres before and after a door
MAX_FRAMES = 10**6
"""Frames a trajectory may hold (28 hours at 10 Hz): a full tour that needs more is refused."""


@dataclass(frozen=True)
class TrajectoryConfig:
    """How the robot moves (keyword-only; metres, seconds, radians)."""

    speed: float = 0.5
    frame_rate: float = 10.0
    angular_speed: float = 1.0
    yaw_policy: str = "mixed"
    p_look_around: float = 0.5
    peek_dwell: float = 1.5
    revisits: int = 2
    robot_radius: float = 0.25
    resolution: float = 0.05

    def __post_init__(self):
        check_choice(self.yaw_policy, "yaw_policy", YAW_POLICIES)
        for name in ("speed", "frame_rate", "angular_speed", "robot_radius", "resolution"):
            check_positive(getattr(self, name), name)


@dataclass(frozen=True)
class Trajectory:
    """A run: ``times`` ``(T,)`` s, ``poses`` ``(T, 3)`` ``[x m, y m, yaw rad]``, the plan."""

    times: np.ndarray
    poses: np.ndarray
    room_order: tuple[int, ...]
    peeks: tuple[int, ...]
    frame_rate: float
    skipped: tuple[int, ...] = ()


def _wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


class _Motion:
    """Turns way-points into frames under the speed and turn-rate limits."""

    def __init__(self, position, yaw, config: TrajectoryConfig, limit: int):
        self.step = config.speed / config.frame_rate
        self.turn = config.angular_speed / config.frame_rate
        self.frame_rate = config.frame_rate
        self.poses = [(float(position[0]), float(position[1]), float(yaw))]
        self.limit = limit

    @property
    def full(self) -> bool:
        return len(self.poses) >= self.limit

    @property
    def position(self) -> np.ndarray:
        return np.array(self.poses[-1][:2])

    def face(self, target: float) -> None:
        x, y, yaw = self.poses[-1]
        while not self.full:
            err = float(_wrap(target - yaw))
            if abs(err) <= 1e-9:
                return
            yaw = float(_wrap(yaw + np.clip(err, -self.turn, self.turn)))
            self.poses.append((x, y, yaw))

    def spin(self, angle: float) -> None:
        x, y, yaw = self.poses[-1]
        for k in range(1, int(np.ceil(abs(angle) / self.turn)) + 1):
            if self.full:
                return
            turned = np.sign(angle) * min(k * self.turn, abs(angle))
            self.poses.append((x, y, float(_wrap(yaw + turned))))

    def dwell(self, seconds: float) -> None:
        for _ in range(round(seconds * self.frame_rate)):
            if self.full:
                return
            self.poses.append(self.poses[-1])

    def follow(self, path: np.ndarray) -> None:
        seg = np.diff(path, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        total = lengths.sum()
        if total < 1e-9:
            return
        arc = np.concatenate([[0.0], np.cumsum(lengths)])
        # No more stations than frames left: a tiny step (a slow robot, a high frame rate)
        # would otherwise lay out billions of them along one leg.
        remaining = self.limit - len(self.poses)
        stations = np.arange(self.step, min(total + 1e-9, self.step * (remaining + 0.5)),
                             self.step)
        if total - (stations[-1] if len(stations) else 0.0) > 1e-6:
            stations = np.append(stations, total)
        xs = np.interp(stations, arc, path[:, 0])
        ys = np.interp(stations, arc, path[:, 1])
        for x, y in zip(xs, ys, strict=True):
            if self.full:
                return
            px, py, yaw = self.poses[-1]
            heading = float(np.arctan2(y - py, x - px))
            if abs(_wrap(heading - yaw)) > 4 * self.turn:
                self.face(heading)
                if self.full:
                    return
                yaw = self.poses[-1][2]
            yaw = float(_wrap(yaw + np.clip(_wrap(heading - yaw), -self.turn, self.turn)))
            self.poses.append((float(x), float(y), yaw))


def _passable_graph(home: Home, planner: GridPlanner) -> nx.Graph:
    """Enterable rooms with free space, joined by the doors the robot fits through."""
    graph = nx.Graph()
    for room in home.rooms:
        if room.enterable and len(planner.free_points(room.id, 0.0)):
            graph.add_node(room.id)
    for k, door in enumerate(home.doors):
        a, b = door.rooms
        if a in graph and b in graph:
            before, after, _ = _door_points(home, k, a, planner)
            if planner.segment_clear(before, after):
                doors = graph.edges[a, b]["doors"] if graph.has_edge(a, b) else ()
                graph.add_edge(a, b, doors=(*doors, k))
    return graph


def _tour(home: Home, graph: nx.Graph, start: int, rng) -> list[int]:
    """Depth-first walk over ``graph`` from ``start``, backtracking steps included."""
    order, seen, last_new = [start], {start}, [0]

    def visit(room: int) -> None:
        neighbours = [n for n in graph.neighbors(room) if n not in seen]
        rng.shuffle(neighbours)
        for n in neighbours:
            if n in seen:
                continue
            seen.add(n)
            order.append(n)
            last_new[0] = len(order) - 1
            visit(n)
            order.append(room)

    visit(start)
    del order[last_new[0] + 1 :]  # no need to walk back to the start at the end
    return order


def make_trajectory(home: Home, n_frames: int | None = None, *,
                    config: TrajectoryConfig | None = None, rng=None,
                    start_room: int | None = None, skip_unreachable: bool = False) -> Trajectory:
    """A tour of ``home`` of ``n_frames`` frames (default: one full tour plus revisits).

    Parameters
    ----------
    home : Home
    n_frames : int, optional
        Frames to produce, at most ``MAX_FRAMES``; the tour is cut or extended by random
        visits to fit.
    config : TrajectoryConfig, optional
    rng : int or numpy.random.Generator, optional
    start_room : int, optional
        Default: a random room of the largest group of rooms the robot can pass between.
    skip_unreachable : bool
        Tour only the rooms the robot can reach and list the others in ``Trajectory.skipped``
        instead of raising.

    Raises
    ------
    PlissInputError
        If an enterable room cannot be reached (no free space in it, or no door on the way the
        robot fits through), naming the rooms; or a leg has no free path; or the trajectory
        would hold more than ``MAX_FRAMES`` frames.
    """
    config = config or TrajectoryConfig()
    rng = as_generator(rng)
    if n_frames is not None:
        n_frames = int(check_positive(n_frames, "n_frames", integer=True))
        if n_frames > MAX_FRAMES:
            raise PlissInputError(f"n_frames (--frames): expected at most {MAX_FRAMES:,} frames "
                                  f"({MAX_FRAMES / config.frame_rate / 3600:.3g} h at "
                                  f"{config.frame_rate:g} Hz), got {n_frames:,}")
    enterable = [r.id for r in home.rooms if r.enterable]
    if not enterable:
        raise PlissInputError("trajectory: the home has no enterable room",
                              source=home.source or home.name)
    planner = GridPlanner(home, robot_radius=config.robot_radius, resolution=config.resolution)
    passable = _passable_graph(home, planner)
    if start_room is None:
        groups = sorted(nx.connected_components(passable), key=lambda g: (-len(g), min(g)))
        if not groups:
            raise PlissInputError("trajectory: no room has space for the robot",
                                  source=home.source or home.name)
        start_room = int(rng.choice(sorted(groups[0])))
    if start_room not in passable:
        raise PlissInputError(f"trajectory: start room {start_room} has no space for the robot",
                              source=home.source or home.name)
    reached = nx.node_connected_component(passable, start_room)
    skipped = tuple(sorted(set(enterable) - reached))
    if skipped and not skip_unreachable:
        names = [f"{r} ({home.rooms[r].name}, {home.rooms[r].category})" for r in skipped]
        raise PlissInputError(
            f"trajectory: cannot reach room(s) {', '.join(names)} from room {start_room}: no "
            f"free space in them or no door on the way wide enough for a robot of radius "
            f"{config.robot_radius} m (skip_unreachable, --skip-unreachable, tours the rest)",
            source=home.source or home.name)
    graph = passable.subgraph(reached)
    enterable = sorted(reached)
    order = _tour(home, graph, start_room, rng)
    for _ in range(config.revisits):
        target = int(rng.choice(enterable))
        order += nx.shortest_path(graph, order[-1], target)[1:]
    limit = int(n_frames) if n_frames is not None else MAX_FRAMES + 1  # one more: too long
    points = planner.free_points(start_room, 0.6)
    if not len(points):
        raise PlissInputError(f"trajectory: room {home.rooms[start_room].name} has no free space",
                              source=home.source or home.name)
    motion = _Motion(points[rng.integers(len(points))], rng.uniform(-np.pi, np.pi), config, limit)
    peeked: list[int] = []
    k = 0
    while not motion.full:
        if k == len(order):
            if n_frames is None:
                break
            target = int(rng.choice(enterable))
            order += nx.shortest_path(graph, order[-1], target)[1:] or [target]
            if len(order) == k:
                break
        room = order[k]
        if k > 0 and order[k - 1] != room:
            _cross(home, graph, planner, motion, order[k - 1], room)
        if motion.full:
            break
        _visit(home, planner, motion, room, config, rng, peeked)
        k += 1
    if n_frames is None and motion.full:
        raise PlissInputError(
            f"trajectory: one tour of the home needs more than {MAX_FRAMES:,} frames at "
            f"{motion.step:.3g} m and {motion.turn:.3g} rad a frame (speed {config.speed:g} "
            f"m/s, angular speed {config.angular_speed:g} rad/s, at {config.frame_rate:g} "
            "Hz); give n_frames (--frames), higher speeds or a lower frame rate",
            source=home.source or home.name)
    poses = np.array(motion.poses[: limit])
    times = np.arange(len(poses)) / config.frame_rate
    return Trajectory(times, poses, tuple(order[:k]), tuple(peeked), config.frame_rate, skipped)


def _door_between(graph: nx.Graph, home: Home, a: int, b: int, near) -> int:
    doors = graph.edges[a, b]["doors"]
    return min(doors, key=lambda d: np.hypot(*(home.doors[d].position - near)))


def _door_points(home: Home, door_id: int, inside: int,
                 planner: GridPlanner) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where to cross door ``door_id`` from room ``inside``: (before, after, unit direction).

    The crossing is the point of the doorway nearest its centre whose before and after points
    (``APPROACH`` metres, or a little less or more) and the straight line between them are free.
    """
    door = home.doors[door_id]
    into = door.normal if door.rooms[0] == inside else -door.normal
    along = np.array([door.normal[1], -door.normal[0]])
    offsets = np.linspace(-0.5, 0.5, 21) * max(door.width - 2 * planner.robot_radius, 0.0)
    for offset in offsets[np.argsort(np.abs(offsets), kind="stable")]:
        centre = door.position + offset * along
        for reach in (APPROACH, 0.45, 0.8, 1.0):
            before, after = centre - reach * into, centre + reach * into
            if planner.segment_clear(before, after):
                return before, after, into
    return door.position - APPROACH * into, door.position + APPROACH * into, into


def _cross(home: Home, graph: nx.Graph, planner: GridPlanner, motion: _Motion, a: int,
           b: int) -> None:
    door_id = _door_between(graph, home, a, b, motion.position)
    before, after, _ = _door_points(home, door_id, a, planner)
    what = (f"leaving room {a} ({home.rooms[a].name}) for room {b} ({home.rooms[b].name}) "
            f"through door {door_id}")
    motion.follow(planner.plan(motion.position, before, (a,), what=what))
    if not motion.full:
        motion.follow(planner.plan(before, after, (a, b), what=what))


def _visit(home: Home, planner: GridPlanner, motion: _Motion, room: int,
           config: TrajectoryConfig, rng, peeked: list[int]) -> None:
    name = f"room {room} ({home.rooms[room].name}, {home.rooms[room].category})"
    points = planner.free_points(room, 0.6)
    if not len(points):
        raise PlissInputError(f"trajectory: cannot reach {name}: no free space in it",
                              source=home.source or home.name)
    goal = points[rng.integers(len(points))]
    motion.follow(planner.plan(motion.position, goal, (room,), what=f"crossing {name}"))
    if motion.full:
        return
    spin = config.yaw_policy == "look_around" or (
        config.yaw_policy == "mixed" and rng.random() < config.p_look_around)
    if spin:
        motion.spin(float(rng.choice([-1.0, 1.0])) * 2 * np.pi)
    for other in home.room_graph.neighbors(room):
        if home.rooms[other].enterable or motion.full:
            continue
        door_id = _door_between(home.room_graph, home, room, other, motion.position)
        before, _, into = _door_points(home, door_id, room, planner)
        motion.follow(planner.plan(motion.position, before, (room,),
                                   what=f"peeking into room {other} from {name}"))
        if motion.full:
            return
        heading = float(np.arctan2(into[1], into[0]))
        motion.face(heading)
        motion.dwell(config.peek_dwell)
        motion.spin(0.6)
        motion.spin(-1.2)
        motion.face(heading)
        peeked.append(other)
