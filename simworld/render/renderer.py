"""Rendering a Home offscreen: colour, depth and semantic (room id) passes per robot pose.

:class:`HomeRenderer` builds the home's scene once (textures and lighting drawn from one seed)
and renders any number of poses. Per pose:

* **colour**: textured surfaces times baked light (pyrender's flat mode: no per-pixel lighting,
  which keeps software rendering fast), glass blended over what lies behind it, optional
  sensor noise and blur;
* **semantic**: every non-glass surface drawn flat, untextured, in a colour that encodes the
  id of the room it faces and its kind (wall, floor, ceiling, furniture); one sample per
  pixel and no blending, so every pixel holds exactly one label; pixels showing no room (the
  sky or ground seen through a window) are ``-1``;
* **depth**: from the same pass, metres along the optical axis, 0 where nothing was drawn.
  Glass is not in it, so the depth is that of what the camera sees through glass.

:func:`viewed_fractions` turns the semantic image into the share of pixels showing each room,
the ground truth written to a Sequence's ``viewed.npz``.
"""

from __future__ import annotations

import atexit
import weakref
from dataclasses import dataclass

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.sequence import CameraInfo
from pliss.validation import as_generator, check_positive
from simworld.render import camera as cam
from simworld.render.lighting import draw_lighting, vertex_colours
from simworld.render.materials import draw_furniture_materials, draw_room_looks, preset
from simworld.render.meshes import (
    EXTERIOR,
    GLASS,
    GROUND,
    SURFACE_KINDS,
    build_surfaces,
    ceiling_heights,
)
from simworld.render.platform import (
    INSTALL_HINT,
    BackendUnavailableError,
    gl_strings,
    largest_framebuffer,
    load_pyrender,
)
from simworld.render.pyrender_fixes import (
    cache_programs_per_renderer,
    fix_draw_order,
    keep_egl_display,
)
from simworld.render.textures import TextureSpec, make_texture
from simworld.render.visibility import home_portals, view_half_angle, visible_rooms

SKY = (0.72, 0.82, 0.93)
"""Background RGB (seen through windows above the ground)."""
GLASS_RGBA = (0.80, 0.90, 0.95, 0.18)
"""Glass colour and opacity."""
_FIXED_TEXTURES = {
    EXTERIOR: TextureSpec("paint", (0.82, 0.80, 0.76), scale=2.0),
    GROUND: TextureSpec("grass", (0.42, 0.55, 0.25), (0.20, 0.30, 0.12), scale=4.0),
}


@dataclass(frozen=True, eq=False)
class RenderResult:
    """The passes of one rendered pose.

    Attributes
    ----------
    color : (H, W, 3) uint8
        RGB image.
    depth : (H, W) float32
        Metres along the optical axis; 0 where nothing was drawn.
    room_ids : (H, W) int32
        Id of the room each pixel shows; -1 for none.
    surfaces : (H, W) int8
        What each pixel shows, indexing :data:`~simworld.render.meshes.SURFACE_KINDS`
        (wall, floor, ceiling, furniture); -1 for none.
    """

    color: np.ndarray
    depth: np.ndarray
    room_ids: np.ndarray
    surfaces: np.ndarray


def encode_labels(room_id: int, surface_kind: int) -> np.ndarray:
    """A segmentation colour ``(3,)`` uint8: ``room_id + 1`` in red and green, kind + 1 in blue."""
    code = int(room_id) + 1
    if not 0 < code < 2**16 or not 0 <= surface_kind < 255:
        raise ValueError(f"room id {room_id} or surface kind {surface_kind} out of range")
    return np.array([code & 255, code >> 8, surface_kind + 1], dtype=np.uint8)


def decode_labels(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(H, W, 3)`` uint8 segmentation image -> room ids ``(H, W)`` int32, kinds ``(H, W)`` int8.

    Both are -1 where nothing was drawn.
    """
    image = np.asarray(image, dtype=np.int32)
    room_ids = (image[..., 0] + (image[..., 1] << 8) - 1).astype(np.int32)
    return room_ids, (image[..., 2] - 1).astype(np.int8)


def surface_fractions(surfaces: np.ndarray) -> np.ndarray:
    """``(K,)`` share of the image's pixels showing each surface kind (wall, floor, ...)."""
    kinds = np.asarray(surfaces).ravel()
    counts = np.bincount(kinds[kinds >= 0], minlength=len(SURFACE_KINDS))[: len(SURFACE_KINDS)]
    return counts / max(kinds.size, 1)


def viewed_fractions(room_ids: np.ndarray, n_rooms: int) -> np.ndarray:
    """Share of the image showing each room.

    Parameters
    ----------
    room_ids : (H, W) int
        A semantic pass (-1 for no room).
    n_rooms : int

    Returns
    -------
    (n_rooms,) float
        Fractions of all pixels; they sum to 1 minus the share showing no room.
    """
    ids = np.asarray(room_ids).ravel()
    counts = np.bincount(ids[ids >= 0], minlength=n_rooms)[:n_rooms]
    return counts / max(ids.size, 1)


MAX_IMAGE_SIDE = 16384
"""Widest and tallest image rendered (OSMesa's largest framebuffer; 1 GiB of RGBA)."""


def _check_framebuffer(renderer, camera: CameraInfo) -> None:
    """Refuse an image larger than the backend's largest framebuffer (pyrender allocates it at
    the first frame, where OpenGL's error names neither the width nor the height)."""
    largest = largest_framebuffer(renderer)
    if max(camera.width, camera.height) > largest:
        raise PlissInputError(
            f"camera: {camera.width}x{camera.height} px is larger than the OpenGL backend's "
            f"largest framebuffer, {largest} px a side (--width, --height)")


class HomeRenderer:
    """Renders one home from any robot pose.

    Parameters
    ----------
    home : simworld.home.Home
    camera : pliss.io.CameraInfo
        Image size, horizontal field of view (radians) and mount on the robot.
    backend : {"auto", "egl", "osmesa"}
        Offscreen GL backend (see :mod:`simworld.render.platform`; one per process).
    preset : {"easy", "hard"} or Preset
        Material and lighting difficulty (:mod:`simworld.render.materials`).
    rng : int or numpy.random.Generator, optional
        Seed of materials, lighting, furniture details and sensor noise.
    noise_std : float
        Standard deviation of additive Gaussian pixel noise, in grey levels (0-255).
    blur_sigma : float
        Gaussian blur of the colour image, pixels (0: none).
    texture_size : int
        Pixels per texture side.
    cull : bool
        Skip rooms no chain of doors, glass walls or windows lets the camera see
        (:mod:`simworld.render.visibility`); the pixels are the same either way.

    Attributes
    ----------
    room_families : list of dict
        Per room id, the material family its ``wall``, ``floor`` and ``ceiling`` were drawn
        from (:data:`simworld.render.materials.FAMILIES`).

    Examples
    --------
    >>> renderer = HomeRenderer(home, camera, rng=0)          # doctest: +SKIP
    >>> result = renderer.render([1.0, 2.0, 0.0])             # doctest: +SKIP
    >>> viewed_fractions(result.room_ids, len(home.rooms))    # doctest: +SKIP
    """

    def __init__(self, home, camera: CameraInfo, *, backend: str = "auto",
                 preset: str = "easy", rng=None, noise_std: float = 0.0, blur_sigma: float = 0.0,
                 texture_size: int = 256, cull: bool = True):
        self.home = home
        self.camera = cam.check_camera(camera)
        self.preset = _preset(preset)
        self.noise_std = check_positive(noise_std, "noise_std", strict=False)
        self.blur_sigma = check_positive(blur_sigma, "blur_sigma", strict=False)
        widest = min(self.camera.width, self.camera.height) / 10
        if self.blur_sigma > widest:  # flattens the image, at a cost that grows with it
            raise PlissInputError(f"blur_sigma (--blur): expected at most a tenth of the image's "
                                  f"smaller side, {widest:g} px, got {self.blur_sigma:g}")
        if max(self.camera.width, self.camera.height) > MAX_IMAGE_SIDE:
            raise PlissInputError(
                f"camera: {self.camera.width}x{self.camera.height} px is larger than "
                f"{MAX_IMAGE_SIDE} px a side, the largest framebuffer rendered (--width, --height)")
        self.cull = bool(cull)
        self._portals = home_portals(home)
        self._half_angle = view_half_angle(self.camera)
        rng = as_generator(rng)
        self._pyrender, self.backend = load_pyrender(backend)
        heights = ceiling_heights(home)
        textures = self._textures(rng)
        self.lighting = draw_lighting(home, heights, rng, self.preset)
        surfaces = build_surfaces(home, rng=rng, room_heights=heights)
        self._noise_seed = int(rng.integers(2**62))
        self._scene, self._colour_nodes, self._seg_nodes = self._build_scene(
            surfaces, textures, texture_size, rng)
        try:
            renderer = self._pyrender.OffscreenRenderer(self.camera.width, self.camera.height)
        except Exception as exc:  # the GL stack's own errors vary by backend and driver
            raise BackendUnavailableError(
                f"backend {self.backend!r}: cannot create an offscreen context ({exc}); "
                + INSTALL_HINT
            ) from None
        try:
            _check_framebuffer(renderer, self.camera)
            self._gl = gl_strings(renderer)
        except BaseException:
            if self.backend == "egl" and _LIVE["egl"] > 0:  # as close() does
                keep_egl_display(renderer)
            renderer.delete()
            raise
        self._renderer = renderer
        cache_programs_per_renderer(self._renderer)
        fix_draw_order(self._renderer, [*self._colour_nodes, *self._seg_nodes])
        _LIVE[self.backend] += 1
        _OPEN.add(self)

    def provenance(self) -> dict:
        """How this renderer draws its frames: the ``render`` block of ``sequence.json``
        (``docs/dataset-format.md``).

        Returns
        -------
        dict
            ``preset`` (the preset's name), ``noise_std`` (grey levels), ``blur_sigma``
            (pixels), ``materials``: per room, its ``room_id`` and the family names of its
            ``wall``, ``floor`` and ``ceiling``, and what drew the frames: ``backend``
            (``"egl"`` or ``"osmesa"``), ``gl_renderer`` and ``gl_version`` (OpenGL's
            strings; the backends' pixels differ slightly for one seed). JSON-ready: plain
            str, int and float.
        """
        return {"preset": self.preset.name, "noise_std": self.noise_std,
                "blur_sigma": self.blur_sigma, "backend": self.backend, **self._gl,
                "materials": [{"room_id": k, **room} for k, room in enumerate(self.room_families)]}

    # -- construction ----------------------------------------------------------------------
    def _textures(self, rng: np.random.Generator) -> dict[str, TextureSpec]:
        specs = dict(_FIXED_TEXTURES)
        looks = draw_room_looks(self.home, rng, self.preset)
        self.room_families = [{surface: name for surface, (name, _) in room.items()}
                              for room in looks]
        for room_id, surfaces in enumerate(looks):
            for surface, (_, spec) in surfaces.items():
                specs[f"{surface}:{room_id}"] = spec
        for role, spec in draw_furniture_materials(rng, self.preset).items():
            specs[f"furniture:{role}"] = spec
        return specs

    def _build_scene(self, surfaces, textures, texture_size, rng):
        pr = self._pyrender
        scene = pr.Scene(bg_color=(*SKY, 1.0), ambient_light=(1.0, 1.0, 1.0))
        by_material: dict[tuple[int, str], list] = {}
        by_room: dict[int, list] = {}
        for surface in surfaces:
            # One node per (room, material): rooms the camera cannot see are skipped whole.
            by_material.setdefault((surface.room_id, surface.material), []).append(surface)
            if surface.room_id >= 0 and not surface.glass:
                by_room.setdefault(surface.room_id, []).append(surface)
        images: dict[TextureSpec, object] = {}
        colour_nodes = {}
        for (room_id, material), group in sorted(by_material.items()):
            if material == GLASS:
                pr_material = pr.MetallicRoughnessMaterial(baseColorFactor=GLASS_RGBA,
                                                           alphaMode="BLEND", doubleSided=True)
                scale = 1.0
            else:
                spec = textures[material]
                if spec not in images:
                    texture_rng = np.random.default_rng(rng.integers(2**62))
                    image = make_texture(spec, texture_rng, size=texture_size)
                    images[spec] = pr.Texture(source=image, source_channels="RGB",
                                              sampler=_sampler(pr))
                pr_material = pr.MetallicRoughnessMaterial(baseColorTexture=images[spec])
                scale = spec.scale
            positions = np.concatenate([s.vertices for s in group]).astype(np.float32)
            colours = np.concatenate(
                [vertex_colours(s.vertices, s.normals, s.room_id, self.lighting) for s in group])
            primitive = pr.Primitive(
                positions=positions,
                normals=np.concatenate([s.normals for s in group]).astype(np.float32),
                texcoord_0=(np.concatenate([s.uv for s in group]) / scale).astype(np.float32),
                color_0=colours, indices=_merged_faces(group), material=pr_material)
            colour_nodes[scene.add(pr.Mesh([primitive]))] = room_id
        # The semantic pass: one node per room, its labels in vertex colours drawn flat and
        # untextured (one sample per pixel, no blending: every pixel gets exactly one label).
        seg_nodes = {}
        label_material = pr.MetallicRoughnessMaterial(baseColorFactor=(1.0, 1.0, 1.0, 1.0))
        for room_id, group in sorted(by_room.items()):
            labels = [np.broadcast_to(np.append(encode_labels(room_id, _kind(s)) / 255.0, 1.0),
                                      (len(s.vertices), 4)) for s in group]
            primitive = pr.Primitive(
                positions=np.concatenate([s.vertices for s in group]).astype(np.float32),
                color_0=np.concatenate(labels).astype(np.float32),
                indices=_merged_faces(group), material=label_material)
            mesh = pr.Mesh([primitive])
            mesh.is_visible = False
            seg_nodes[scene.add(mesh)] = room_id
        camera = pr.IntrinsicsCamera(fx=self.camera.focal, fy=self.camera.focal,
                                     cx=self.camera.width / 2, cy=self.camera.height / 2,
                                     znear=cam.Z_NEAR, zfar=cam.Z_FAR)
        self._camera_node = scene.add(camera, pose=np.eye(4))
        return scene, colour_nodes, seg_nodes

    # -- rendering -------------------------------------------------------------------------
    def render(self, pose, *, frame: int = 0) -> RenderResult:
        """Render the three passes for robot ``pose`` ``[x m, y m, yaw rad]`` in the map frame
        (REP-103: yaw counter-clockwise about z from +x).

        ``frame`` seeds this frame's sensor noise, so any frame can be re-rendered alone.
        """
        rooms = self._visible(pose)  # once for both passes
        depth, room_ids, surfaces = self._semantic(pose, rooms)
        return RenderResult(self._color(pose, frame, rooms), depth, room_ids, surfaces)

    def _visible(self, pose) -> set[int] | None:
        if not self.cull:
            return None
        return visible_rooms(self.home, self._portals, pose, self.camera, self._half_angle)

    def render_color(self, pose, *, frame: int = 0) -> np.ndarray:
        """Only the colour pass: ``(H, W, 3)`` uint8."""
        return self._color(pose, frame, self._visible(pose))

    def render_semantic(self, pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Depth ``(H, W)`` float32 metres, room ids ``(H, W)`` int32 and surface kinds
        ``(H, W)`` int8 (both -1 where nothing was drawn)."""
        return self._semantic(pose, self._visible(pose))

    def _color(self, pose, frame: int, rooms: set[int] | None) -> np.ndarray:
        pr = self._pyrender
        self._scene.set_pose(self._camera_node, cam.gl_camera_pose(pose, self.camera))
        for node, room_id in self._colour_nodes.items():
            node.mesh.is_visible = rooms is None or room_id < 0 or room_id in rooms
        color, _ = self._renderer.render(self._scene, flags=pr.RenderFlags.FLAT)
        return self._sensor(np.array(color[..., :3]), frame)

    def _semantic(self, pose, rooms: set[int] | None):
        pr = self._pyrender
        self._scene.set_pose(self._camera_node, cam.gl_camera_pose(pose, self.camera))
        drawn = [node for node, room_id in self._seg_nodes.items()
                 if rooms is None or room_id in rooms]
        for node in self._colour_nodes:
            node.mesh.is_visible = False
        for node in drawn:
            node.mesh.is_visible = True
        self._scene.bg_color = np.zeros(4)  # label 0: nothing drawn
        try:
            seg, depth = self._renderer.render(self._scene, flags=pr.RenderFlags.FLAT)
        finally:
            self._scene.bg_color = np.array([*SKY, 1.0])
            for node in drawn:
                node.mesh.is_visible = False
        return (np.array(depth, dtype=np.float32), *decode_labels(seg[..., :3]))

    def _sensor(self, color: np.ndarray, frame: int) -> np.ndarray:
        if self.blur_sigma > 0:
            color = cv2.GaussianBlur(color, (0, 0), self.blur_sigma)
        if self.noise_std > 0:
            noise_rng = np.random.default_rng([self._noise_seed, int(frame)])
            noisy = color + noise_rng.normal(0.0, self.noise_std, color.shape)
            color = np.clip(noisy + 0.5, 0, 255).astype(np.uint8)
        return color

    def viewed_fractions(self, result: RenderResult) -> np.ndarray:
        """``(R,)`` share of ``result``'s pixels showing each room of the home."""
        return viewed_fractions(result.room_ids, len(self.home.rooms))

    def visible_points(self, points, pose, result: RenderResult | None = None) -> np.ndarray:
        """``(P,)`` bool: which map points ``(P, 3)`` the camera sees from ``pose`` (depth test)."""
        depth = result.depth if result is not None else self.render_semantic(pose)[0]
        return cam.visible_by_depth(points, depth, pose, self.camera)

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if getattr(self, "_renderer", None) is not None:
            _LIVE[self.backend] -= 1
            if self.backend == "egl" and _LIVE["egl"] > 0:
                keep_egl_display(self._renderer)
            self._renderer.delete()
            self._renderer = None

    def __del__(self) -> None:
        # A renderer dropped without close() must still take the shared-display path: left to
        # pyrender's own finaliser it would terminate the EGL display under the others.
        self.close()

    def __enter__(self) -> HomeRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _preset(name):
    return preset(name)


_LIVE = {"egl": 0, "osmesa": 0}
"""Open renderers per backend in this process."""
_OPEN: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _close_open_renderers() -> None:
    # Free GL contexts before the interpreter tears PyOpenGL down (else it prints noise).
    for renderer in list(_OPEN):
        renderer.close()


def _kind(surface) -> int:
    return SURFACE_KINDS.index(surface.material.split(":")[0])


def _sampler(pr):
    # Bilinear within the nearest mipmap level: trilinear costs a software rasteriser about
    # twice as much per textured pixel for a difference invisible at these resolutions.
    gltf = pr.constants.GLTF
    return pr.Sampler(magFilter=gltf.LINEAR, minFilter=gltf.LINEAR_MIPMAP_NEAREST)


def _merged_faces(group) -> np.ndarray:
    offsets = np.cumsum([0] + [len(s.vertices) for s in group[:-1]])
    faces = [s.faces + o for s, o in zip(group, offsets, strict=True)]
    return np.concatenate(faces).astype(np.uint32)
