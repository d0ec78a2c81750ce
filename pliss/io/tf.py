"""A small transform tree from ``tf``/``tf_static`` messages: sensor mounts and the robot's path.

Only what an import needs: the fixed pose of a camera or laser frame relative to the base
frame (the first transform seen per edge; ``tf_static`` wins over ``tf``), and the base
frame's poses in the tree's root frame (``map``, else ``odom``) composed along the chain of
transforms above it (:func:`tf_pose_track`).
"""

from __future__ import annotations

import numpy as np

from pliss.io.sequence import Mount


def quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """``(3, 3)`` rotation matrix of the quaternion ``(x, y, z, w)`` (normalised here)."""
    q = np.array([x, y, z, w], dtype=float)
    norm = np.linalg.norm(q)
    if norm == 0:
        return np.eye(3)
    x, y, z, w = q / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _matrix(transform) -> np.ndarray:
    out = np.eye(4)
    q = transform.rotation
    out[:3, :3] = quaternion_matrix(q.x, q.y, q.z, q.w)
    t = transform.translation
    out[:3, 3] = (t.x, t.y, t.z)
    return out


def has_rotation(rotation) -> bool:
    """Whether a ``geometry_msgs/Quaternion`` can be normalised (not all zero)."""
    return bool(np.linalg.norm([rotation.x, rotation.y, rotation.z, rotation.w]) >= 1e-9)


class TransformTree:
    """Edges ``parent -> child`` of ``geometry_msgs/TransformStamped`` messages.

    A transform whose quaternion is zero has no orientation: it is left out, and the edges
    left out are named in :attr:`ignored` (``parent -> child`` -> count).
    """

    def __init__(self):
        self._edges: dict[str, tuple[str, np.ndarray, bool]] = {}  # child -> (parent, T, static)
        self.ignored: dict[str, int] = {}

    def add(self, stamped, *, static: bool) -> None:
        child = stamped.child_frame_id.lstrip("/")
        if not has_rotation(stamped.transform.rotation):
            edge = f"{stamped.header.frame_id.lstrip('/')} -> {child}"
            self.ignored[edge] = self.ignored.get(edge, 0) + 1
            return
        known = self._edges.get(child)
        if known is None or (static and not known[2]):
            self._edges[child] = (stamped.header.frame_id.lstrip("/"),
                                  _matrix(stamped.transform), static)

    def edge(self, child: str) -> tuple[str, np.ndarray] | None:
        """``(parent, (4, 4) pose of child in parent)`` of the edge above ``child``, if any."""
        known = self._edges.get(child)
        return None if known is None else (known[0], known[1])

    def _to_root(self, frame: str) -> tuple[str, np.ndarray]:
        matrix, seen = np.eye(4), {frame}
        while frame in self._edges:
            parent, edge, _ = self._edges[frame]
            matrix = edge @ matrix
            frame = parent
            if frame in seen:  # a loop: stop rather than spin
                break
            seen.add(frame)
        return frame, matrix

    def lookup(self, base: str, frame: str) -> np.ndarray | None:
        """``(4, 4)`` pose of ``frame`` in ``base``, or None when they are not connected."""
        root_a, base_in_root = self._to_root(base)
        root_b, frame_in_root = self._to_root(frame)
        if root_a != root_b:
            return None
        return np.linalg.inv(base_in_root) @ frame_in_root

    def mount(self, base: str, frame: str, *, optical: bool | None, notes: list[str]) -> Mount:
        """The :class:`Mount` of sensor ``frame`` on ``base``.

        ``optical`` says the sensor looks along its z axis (camera optical frame convention)
        rather than x (REP-103); ``None`` decides by the frame name (``*_optical_frame``).
        """
        matrix = self.lookup(base, frame)
        if matrix is None:
            notes.append(f"no transform from {base!r} to {frame!r}: mount at the base origin")
            return Mount()
        if optical is None:
            optical = frame.endswith(("optical_frame", "_optical"))
        view = matrix[:3, 2] if optical else matrix[:3, 0]
        yaw = float(np.arctan2(view[1], view[0]))
        pitch = float(np.arctan2(-view[2], np.hypot(view[0], view[1])))
        x, y, z = (float(v) for v in matrix[:3, 3])
        return Mount(x=x, y=y, z=z, yaw=yaw, pitch=pitch)


def tf_pose_track(samples: dict, tree: TransformTree, base: str):
    """The poses of ``base`` in the root of the transforms above it, from ``/tf``.

    Parameters
    ----------
    samples : dict
        Child frame -> list of ``(parent, t seconds, transform)`` of the moving edges
        (``/tf``), in arrival order.
    tree : TransformTree
        Every edge seen (the fixed ones, ``/tf_static``, among them).
    base : str
        The robot's base frame.

    Returns
    -------
    times : (N,) float or None
        The samples of the chain's busiest moving edge (None when no moving edge is above
        ``base``).
    poses : (N, 3) float
        ``[x m, y m, yaw rad]`` of ``base`` in the root frame (REP-103), each moving edge
        taken at its latest sample at or before the time (its first before that).
    chain : list of str
        The frames from ``base`` up to the root.
    n_unoriented : int
        Moving samples left out for an all-zero quaternion (no orientation).
    """
    chain, edges, frame, n_unoriented = [base], [], base, 0
    while True:
        moving = samples.get(frame)
        if moving:
            parents = [p for p, _, _ in moving]
            parent = max(dict.fromkeys(parents), key=parents.count)  # the usual parent
            if parent in chain:  # a loop: stop rather than spin
                break
            stamped = [(t, tf) for p, t, tf in moving if p == parent]
            kept = sorted(((t, tf) for t, tf in stamped if has_rotation(tf.rotation)),
                          key=lambda item: item[0])
            n_unoriented += len(stamped) - len(kept)
            if not kept:
                break
            edges.append((np.array([t for t, _ in kept]), [_matrix(tf) for _, tf in kept]))
        elif (fixed := tree.edge(frame)) is not None and fixed[0] not in chain:
            parent = fixed[0]
            edges.append(fixed[1])
        else:
            break
        chain.append(parent)
        frame = parent
    busiest = max((e for e in edges if isinstance(e, tuple)), key=lambda e: len(e[0]),
                  default=None)
    if busiest is None:
        return None, np.zeros((0, 3)), chain, n_unoriented
    times = busiest[0]
    poses = np.empty((len(times), 3))
    for k, t in enumerate(times):
        matrix = np.eye(4)
        for edge in edges:  # from the base up: the parent's pose of what is below
            if isinstance(edge, tuple):
                at = max(int(np.searchsorted(edge[0], t, side="right")) - 1, 0)
                edge = edge[1][at]
            matrix = edge @ matrix
        poses[k] = (matrix[0, 3], matrix[1, 3], np.arctan2(matrix[1, 0], matrix[0, 0]))
    return times, poses, chain, n_unoriented
