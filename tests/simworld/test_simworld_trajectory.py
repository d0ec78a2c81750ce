"""Tours: smooth motion through doors, yaw limits, free space, peeks, revisits, errors."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon
from simworld_cases import two_rooms

from pliss.errors import PlissInputError
from simworld.generate import generate_home
from simworld.scene import load_scene
from simworld.trajectory import TrajectoryConfig, make_trajectory
from simworld.walls import DoorSpec, RoomSpec, build_home


def obstacles(home):
    shapes = [Polygon(c) for c, _ in home.wall_pieces(0.05)]
    shapes += [Polygon(f.footprint) for f in home.furniture]
    return shapely.union_all(shapes)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_motion_limits_free_space_and_doors(seed):
    home = generate_home(10, rng=seed)
    config = TrajectoryConfig(speed=0.5, frame_rate=10.0, angular_speed=1.0)
    run = make_trajectory(home, 700, config=config, rng=seed)
    poses = run.poses
    assert poses.shape == (700, 3) and run.times.tolist() == pytest.approx(np.arange(700) / 10)
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    turn = np.abs((np.diff(poses[:, 2]) + np.pi) % (2 * np.pi) - np.pi)
    assert step.max() <= 0.05 + 1e-9 and turn.max() <= 0.1 + 1e-9
    moving = step > 1e-6
    heading = np.arctan2(*np.diff(poses[:, :2], axis=0)[:, ::-1].T)
    off = np.abs((heading - poses[1:, 2] + np.pi) % (2 * np.pi) - np.pi)[moving]
    assert np.median(off) < 0.05  # REP-103 yaw: looks where it goes (yaw CCW from +x)
    # Always at least the robot radius (less one planning cell) from walls and furniture.
    clearance = shapely.distance(obstacles(home), shapely.points(poses[:, :2]))
    assert clearance.min() >= config.robot_radius - config.resolution
    # Room changes only between rooms a door joins, and only near that door.
    ids = home.room_at(poses[:, :2])
    assert (ids >= 0).all()
    for k in np.flatnonzero(ids[1:] != ids[:-1]):
        a, b = ids[k], ids[k + 1]
        assert home.room_graph.has_edge(a, b)
        assert home.door_distance(poses[k + 1, :2]) < 0.1


def test_full_tour_visits_every_room_and_revisits():
    home = generate_home(8, rng=4)
    run = make_trajectory(home, None, rng=0)
    ids = home.room_at(run.poses[:, :2])
    assert set(ids.tolist()) == set(range(len(home.rooms)))
    runs = [ids[0], *ids[1:][ids[1:] != ids[:-1]]]
    assert len(runs) > len(set(runs))  # some room is entered twice
    assert list(dict.fromkeys(run.room_order)) != list(run.room_order)


def test_glass_meeting_rooms_are_looked_into_never_entered():
    home = load_scene("glass_office")
    meeting = {r.id for r in home.rooms if r.category == "meeting_room"}
    run = make_trajectory(home, None, rng=1)
    ids = home.room_at(run.poses[:, :2])
    assert not meeting & set(ids.tolist())
    assert set(run.peeks) == meeting
    for room in meeting:  # at some frame the robot faces into the room through its door
        door = next(d for d in home.doors if room in d.rooms)
        into = door.normal if door.rooms[1] == room else -door.normal
        facing = np.stack([np.cos(run.poses[:, 2]), np.sin(run.poses[:, 2])], axis=1) @ into
        near = np.hypot(*(run.poses[:, :2] - door.position).T) < 1.0
        assert (near & (facing > 0.99)).sum() >= 10


def test_yaw_policies():
    home = two_rooms()
    ahead = make_trajectory(home, None, config=TrajectoryConfig(yaw_policy="ahead"), rng=0)
    around = make_trajectory(home, None, config=TrajectoryConfig(yaw_policy="look_around"),
                             rng=0)
    def spun(run):
        still = np.hypot(*np.diff(run.poses[:, :2], axis=0).T) < 1e-9
        turn = np.abs((np.diff(run.poses[:, 2]) + np.pi) % (2 * np.pi) - np.pi)
        return turn[still].sum()
    assert spun(around) > spun(ahead) + 2 * np.pi * 2  # a full turn in each of 3 rooms
    with pytest.raises(PlissInputError, match="yaw_policy"):
        TrajectoryConfig(yaw_policy="sideways")


def test_same_seed_same_trajectory():
    home = generate_home(6, rng=2)
    a, b = make_trajectory(home, 300, rng=9), make_trajectory(home, 300, rng=9)
    np.testing.assert_array_equal(a.poses, b.poses)
    assert not np.array_equal(a.poses, make_trajectory(home, 300, rng=10).poses)


def test_a_room_behind_a_too_narrow_door_cannot_be_reached():
    a = RoomSpec("bedroom", np.array([[0, 0], [4, 0], [4, 3], [0, 3]]), "left")
    b = RoomSpec("kitchen", np.array([[4, 0], [8, 0], [8, 3], [4, 3]]), "right")
    narrow_door = DoorSpec(np.array([4.0, 1.5]), 0.4)  # narrower than the robot
    home = build_home([a, b], [narrow_door], name="narrow",
                      source="narrow.yaml")
    with pytest.raises(PlissInputError, match=r"narrow.yaml: trajectory: cannot reach room\(s\) "
                                              r"[01] \((left|right)"):
        make_trajectory(home, 100, rng=0)
    run = make_trajectory(home, 100, rng=0, skip_unreachable=True)
    assert len(run.skipped) == 1
    assert set(home.room_at(run.poses[:, :2]).tolist()) == {1 - run.skipped[0]}
    assert Point(run.poses[0, :2]).within(home.rooms[1 - run.skipped[0]].shape)


def test_a_tiny_step_is_laid_out_only_as_far_as_the_frames_go():
    home = generate_home(4, rng=0)
    slow = TrajectoryConfig(speed=1e-9, frame_rate=10.0)  # 1e-10 m a frame
    run = make_trajectory(home, 50, config=slow, rng=0)
    assert run.poses.shape == (50, 3)
    assert np.hypot(*np.diff(run.poses[:, :2], axis=0).T).max() <= 1e-10 + 1e-15
    with pytest.raises(PlissInputError, match=r"needs more than 1,000,000 frames at 1e-10 m "
                                              r"and 0.1 rad a frame .*give n_frames \(--frames\)"):
        make_trajectory(home, None, config=slow, rng=0)
    with pytest.raises(PlissInputError, match=r"n_frames \(--frames\): expected at most "
                                              r"1,000,000 frames .*got 2,000,000"):
        make_trajectory(home, 2_000_000, rng=0)


def test_the_cap_on_stations_keeps_tours_as_they_were():
    # The first frames of a tour cut short equal the same frames of a longer one.
    home = generate_home(6, rng=1)
    short, long = make_trajectory(home, 120, rng=3), make_trajectory(home, 400, rng=3)
    assert np.array_equal(short.poses, long.poses[:120])
    # Tours made before the cap was written (one full tour; 700 frames of another home).
    full = make_trajectory(generate_home(8, rng=0), None, rng=0).poses
    assert full.shape == (2404, 3) and full.sum() == pytest.approx(27685.115135863995, abs=1e-6)
    assert full[-1] == pytest.approx([1.025, 5.625, 2.979717148115295], abs=1e-9)
    cut = make_trajectory(generate_home(8, rng=1), 700, rng=1).poses
    assert cut.sum() == pytest.approx(11464.052254956672, abs=1e-6)
