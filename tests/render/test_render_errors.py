"""Bad input and missing GL: clear errors, nothing rendered."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import box_home

from pliss.errors import PlissInputError
from pliss.io.sequence import CameraInfo
from simworld.home import Furniture, Home
from simworld.render.camera import camera_from_degrees, check_camera
from simworld.render.furniture import BUILDERS, furniture_parts
from simworld.render.materials import FAMILIES, draw_room_materials, requested_materials
from simworld.render.platform import BackendUnavailableError, select_backend


@pytest.mark.parametrize("width, height, fov, field", [
    (320, 240, 0.0, "fov"), (320, 240, -10.0, "fov"), (320, 240, 180.0, "fov"),
    (0, 240, 65.0, "camera.width"), (320, 0, 65.0, "camera.height"),
    (320.5, 240, 65.0, "camera.width"),
])
def test_impossible_camera_is_refused(width, height, fov, field):
    with pytest.raises(PlissInputError, match=field):
        camera_from_degrees(width, height, fov)


def test_check_camera_names_hfov():
    with pytest.raises(PlissInputError, match=r"camera.hfov: .*\(0, pi\)"):
        check_camera(CameraInfo(width=10, height=10, hfov=float("nan")))


def test_missing_material_names_room_surface_and_choices():
    home = box_home()
    bad = Home(home.rooms, home.walls, home.doors, extra={"materials": {0: {"floor": "lava"}}})
    with pytest.raises(PlissInputError, match=r"materials\[0\]\['floor'\]: unknown material 'lava'"
                                              r"; expected one of white_paint"):
        draw_room_materials(bad, np.random.default_rng(0))
    surface = Home(home.rooms, home.walls, home.doors, extra={"materials": {0: {"roof": "brick"}}})
    with pytest.raises(PlissInputError, match="unknown surface"):
        requested_materials(surface)
    room = Home(home.rooms, home.walls, home.doors, extra={"materials": {"attic": {}}})
    with pytest.raises(PlissInputError, match="room 'attic'"):
        requested_materials(room)


def test_requested_material_is_used():
    home = box_home()
    chosen = Home(home.rooms, home.walls, home.doors,
                  extra={"materials": {0: {"wall": "brick", "floor": "checker_tiles"}}})
    specs = draw_room_materials(chosen, np.random.default_rng(0))[0]
    assert specs["wall"].kind == FAMILIES["brick"].kind == "brick"
    assert specs["floor"].pattern == "checker"


def test_unknown_furniture_kind_lists_the_known_ones():
    item = Furniture("spaceship", np.zeros(2), np.ones(2), room_id=0)
    with pytest.raises(PlissInputError, match=r"spaceship.*expected one of armchair"):
        furniture_parts(item, np.random.default_rng(0))
    assert {"bed", "wardrobe", "sofa", "tv_unit", "table", "chair", "counter", "cabinet",
            "stove", "fridge", "toilet", "sink", "bathtub", "desk", "monitor", "shelf",
            "printer"} <= set(BUILDERS)


def test_backend_choice_is_validated():
    with pytest.raises(PlissInputError, match="backend: expected one of 'auto', 'egl', 'osmesa'"):
        select_backend("vulkan")


def _no_gl(name: str) -> str:
    return f"simulated: shared library for {name} not found"


def test_no_backend_error_says_what_to_install(monkeypatch):
    import simworld.render.platform as platform

    # As if this process had not bound a backend yet (other tests may have rendered).
    monkeypatch.setattr(platform, "active_backend", lambda: None)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.delitem(sys.modules, "OpenGL", raising=False)
    with pytest.raises(BackendUnavailableError) as info:
        select_backend("auto", probe=_no_gl)
    message = str(info.value)
    assert "egl: simulated" in message and "osmesa: simulated" in message
    assert "apt-get install libegl1 libegl-mesa0 libosmesa6" in message
    assert "pliss[render]" in message and "--no-render" in message


def test_no_backend_error_from_the_renderer_in_a_fresh_process():
    # A fresh interpreter has not bound PyOpenGL yet, as on a machine without Mesa.
    script = textwrap.dedent("""
        import sys
        sys.path.insert(0, sys.argv[1])
        import simworld.render.platform as platform
        platform.probe_backend = lambda name: "simulated: not installed"
        platform._library_missing = lambda name: "simulated: not installed"
        from conftest import box_home
        from simworld.render import HomeRenderer, camera_from_degrees
        try:
            HomeRenderer(box_home(), camera_from_degrees(16, 12, 65), backend=sys.argv[2])
        except platform.BackendUnavailableError as exc:
            print("ERROR", exc)
            print("OPENGL" if "OpenGL" in sys.modules else "NO-OPENGL")
    """)
    from pathlib import Path

    here = str(Path(__file__).parent)
    for backend in ("auto", "osmesa"):
        out = subprocess.run([sys.executable, "-c", script, here, backend], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        assert "ERROR backend: no offscreen GL backend works" in out.stdout
        assert "apt-get install" in out.stdout
        assert "NO-OPENGL" in out.stdout  # nothing was bound before the error


def test_a_blur_wider_than_the_image_is_refused(gl_backend):
    from simworld.render.renderer import HomeRenderer

    with pytest.raises(PlissInputError, match=r"blur_sigma \(--blur\): expected at most a tenth "
                                              r"of the image's smaller side, 1.2 px, got 1e\+12"):
        HomeRenderer(box_home(), camera_from_degrees(16, 12, 65), backend=gl_backend,
                     blur_sigma=1e12)
    with HomeRenderer(box_home(), camera_from_degrees(16, 12, 65), backend=gl_backend,
                      blur_sigma=1.2) as blurred:
        assert blurred.render([2.0, 1.5, 0.0]).color.shape == (12, 16, 3)


def test_an_image_larger_than_the_framebuffer_is_refused_and_a_renderer_still_opens(gl_backend):
    from simworld.render import renderer as module
    from simworld.render.platform import largest_framebuffer
    from simworld.render.renderer import HomeRenderer

    # A renderer open meanwhile (a shared EGL display) still renders after the refusals.
    with HomeRenderer(box_home(), camera_from_degrees(16, 12, 65), backend=gl_backend) as fine:
        with pytest.raises(PlissInputError, match=r"camera: 100000x12 px is larger than 16384 "
                                                  r"px a side, .*\(--width, --height\)"):
            HomeRenderer(box_home(), camera_from_degrees(100000, 12, 65), backend=gl_backend)
        # Within that bound, the backend's own limit (here made small) is asked for.
        limit = module.MAX_IMAGE_SIDE
        try:
            module.MAX_IMAGE_SIDE = 10**6
            largest = largest_framebuffer(fine._renderer)
            with pytest.raises(PlissInputError, match=r"larger than the OpenGL backend's largest "
                                                      r"framebuffer, \d+ px a side"):
                HomeRenderer(box_home(), camera_from_degrees(largest + 1, 12, 65),
                             backend=gl_backend)
        finally:
            module.MAX_IMAGE_SIDE = limit
        assert fine.render([2.0, 1.5, 0.0]).color.shape == (12, 16, 3)
