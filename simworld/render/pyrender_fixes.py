"""Local workarounds of pyrender2 0.2.2, each applied to one renderer or to pyrender's module.

Each is small and says what it works around; all are exercised by the rendering tests (same
pixels per seed, culled versus full renders, several renderers open at once).
"""

from __future__ import annotations


def single_sample_framebuffers(renderer_module) -> None:
    """Give pyrender's offscreen framebuffers one sample per pixel instead of four.

    pyrender renders EGL frames into a 4x multisampled framebuffer (OSMesa has none). In
    software that costs a large share of the frame, and it makes the two backends' images
    differ; with one sample both draw the same labels and all but a few pixels' colours.
    Idempotent; pyrender is only driven by simworld.render in this process.
    """
    original = renderer_module.glRenderbufferStorageMultisample
    if getattr(original, "_single_sample", False):
        return

    def storage(target, samples, internal_format, width, height):
        return original(target, 0, internal_format, width, height)

    storage._single_sample = True
    renderer_module.glRenderbufferStorageMultisample = storage


def keep_egl_display(offscreen) -> None:
    """Make ``offscreen.delete()`` destroy its EGL context but keep the display initialised.

    pyrender terminates the EGL display when a renderer is deleted, and all renderers of a
    process share that display: terminating it would break the others still open.
    """
    platform = offscreen._platform

    def delete_context():
        from OpenGL.EGL import eglDestroyContext

        if platform._egl_context is not None:
            eglDestroyContext(platform._egl_display, platform._egl_context)
        platform._egl_context = None
        platform._egl_display = None

    platform.delete_context = delete_context


def cache_programs_per_renderer(offscreen) -> None:
    """Key pyrender's shader cache without the GL context handle.

    pyrender keys compiled programs by ``OpenGL.contextdata.getContext()``; under OSMesa that
    returns a fresh ctypes object on every call, so every draw recompiled its shaders (about
    five times slower). Each renderer owns one context and one cache, so the handle adds
    nothing to the key.
    """
    cache = offscreen._renderer._program_cache
    compile_program = cache.get_program
    programs: dict[tuple, object] = {}

    def get_program(vertex_shader, fragment_shader, geometry_shader=None, defines=None):
        key = (vertex_shader, fragment_shader, geometry_shader,
               tuple(sorted((defines or {}).items())))
        if key not in programs:
            programs[key] = compile_program(vertex_shader, fragment_shader,
                                            geometry_shader=geometry_shader, defines=defines)
        return programs[key]

    cache.get_program = get_program


def fix_draw_order(offscreen, nodes) -> None:
    """Draw ``nodes`` in the given order (opaque first, transparent last), every frame.

    pyrender draws opaque nodes in the iteration order of a ``set`` (memory addresses), so
    where two surfaces tie in depth (a wall meeting the ceiling) the winner would vary between
    runs. A fixed order makes the pixels a function of the seed alone.
    """
    glass = [n for n in nodes if n.mesh.is_transparent]
    order = [n for n in nodes if not n.mesh.is_transparent] + glass
    offscreen._renderer._sorted_mesh_nodes = lambda scene: order
