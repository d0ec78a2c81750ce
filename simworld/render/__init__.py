"""Offscreen rendering of simworld homes: colour, depth and semantic passes.

Importing this package imports none of its modules (each export on first use) and never
OpenGL; the GL backend (``"egl"``, ``"osmesa"`` or
``"auto"``) is bound when the first :class:`HomeRenderer` is created
(:mod:`simworld.render.platform`).

Modules: ``platform`` (backend choice), ``textures`` (procedural textures), ``materials``
(families and per-category presets), ``furniture`` (meshes per kind), ``meshes`` (a home as
triangle batches), ``lighting`` (baked light), ``camera`` (intrinsics, frames, depth tests),
``renderer`` (the passes), ``sequence`` (frames and viewed fractions into a Sequence),
``contact_sheet`` (frames by category).
"""

from importlib import import_module

__all__ = [
    "BACKENDS", "BackendUnavailableError", "HomeRenderer", "RenderResult", "camera_from_degrees",
    "check_camera", "project", "select_backend", "surface_fractions", "viewed_fractions",
    "visible_by_depth",
]

_MODULES = {
    "camera_from_degrees": "camera", "check_camera": "camera", "project": "camera",
    "visible_by_depth": "camera", "BACKENDS": "platform", "BackendUnavailableError": "platform",
    "select_backend": "platform", "HomeRenderer": "renderer", "RenderResult": "renderer",
    "surface_fractions": "renderer", "viewed_fractions": "renderer",
}


def __getattr__(name: str):
    # Imported on first use: a command's options (simworld generate --help) need no meshes.
    if name in _MODULES:
        return getattr(import_module(f"simworld.render.{_MODULES[name]}"), name)
    raise AttributeError(f"module 'simworld.render' has no attribute {name!r}")
