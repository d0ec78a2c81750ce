"""Offscreen rendering of simworld homes: colour, depth and semantic passes.

Importing this package does not import OpenGL; the GL backend (``"egl"``, ``"osmesa"`` or
``"auto"``) is bound when the first :class:`HomeRenderer` is created
(:mod:`simworld.render.platform`).

Modules: ``platform`` (backend choice), ``textures`` (procedural textures), ``materials``
(families and per-category presets), ``furniture`` (meshes per kind), ``meshes`` (a home as
triangle batches), ``lighting`` (baked light), ``camera`` (intrinsics, frames, depth tests),
``renderer`` (the passes), ``sequence`` (frames and viewed fractions into a Sequence),
``contact_sheet`` (frames by category).
"""

from simworld.render.camera import camera_from_degrees, check_camera, project, visible_by_depth
from simworld.render.platform import BACKENDS, BackendUnavailableError, select_backend
from simworld.render.renderer import (
    HomeRenderer,
    RenderResult,
    surface_fractions,
    viewed_fractions,
)

__all__ = [
    "BACKENDS", "BackendUnavailableError", "HomeRenderer", "RenderResult", "camera_from_degrees",
    "check_camera", "project", "select_backend", "surface_fractions", "viewed_fractions",
    "visible_by_depth",
]
