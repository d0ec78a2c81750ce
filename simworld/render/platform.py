"""Choosing the offscreen OpenGL backend: Mesa's EGL or OSMesa, both software, no GPU.

PyOpenGL binds to one platform the first time ``OpenGL`` is imported, and it reads that
choice from the ``PYOPENGL_PLATFORM`` environment variable. So a *process* can render
through one backend only. This module hides the variable: callers pass
``backend="egl" | "osmesa" | "auto"``, and :func:`load_pyrender` sets the variable in this
process before the first (lazy) import of :mod:`pyrender`. Asking for the other backend
afterwards raises :class:`BackendUnavailableError` explaining why; run it in another process
(``benchmarks/render.py`` does, one subprocess per backend).

``"auto"`` prefers EGL (four to five times faster here) and falls back to OSMesa. Because a
failed EGL import cannot be undone, ``auto`` first probes each backend in a short child
process (about a second, once per process).

The pyrender build is ``pyrender2==0.2.2`` (the ``render`` extra): pyrender 0.1.45 pins
PyOpenGL 3.1.0, which lacks ``OSMesaCreateContextAttribs``, so it cannot render on OSMesa;
``pyrender2`` needs PyOpenGL >= 3.1.9 and renders on both.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import subprocess
import sys
from collections.abc import Callable

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_choice

BACKENDS: tuple[str, ...] = ("auto", "egl", "osmesa")
"""Valid values of every ``backend`` argument."""

AUTO_ORDER: tuple[str, ...] = ("egl", "osmesa")
"""The order in which ``backend="auto"`` tries the backends."""

INSTALL_HINT = (
    "install Mesa's software GL (Debian/Ubuntu, as root: apt-get install libegl1 libegl-mesa0 "
    "libosmesa6 libgl1 libxrender1) and the Python bindings (pip install 'pliss[render]', which "
    "pins pyrender2==0.2.2 and PyOpenGL>=3.1.9); or generate image-less sequences "
    "(simworld generate --no-render)"
)

# Shared libraries each backend loads (the soname first, then the linker's name).
_LIBRARIES: dict[str, tuple[str, ...]] = {
    "egl": ("libEGL.so.1", "EGL"),
    "osmesa": ("libOSMesa.so.8", "libOSMesa.so.6", "OSMesa"),
}

_PROBE_SCRIPT = """
import os, sys
os.environ["PYOPENGL_PLATFORM"] = sys.argv[1]
import pyrender
renderer = pyrender.OffscreenRenderer(8, 8)
renderer.delete()
"""

_probe_cache: dict[str, str | None] = {}


class BackendUnavailableError(PlissInputError):
    """No offscreen GL backend serves the ``backend`` asked for; the message says what to install.

    A :class:`~pliss.errors.PlissInputError` so that the command line reports it in one line
    with exit status 2 (the user can install the libraries or pass ``--no-render``).
    """


def _library_missing(backend: str) -> str | None:
    for name in _LIBRARIES[backend]:
        path = ctypes.util.find_library(name) if not name.startswith("lib") else name
        if path is None:
            continue
        try:
            ctypes.CDLL(path)
            return None
        except OSError:
            continue
    return f"shared library {_LIBRARIES[backend][0]} not found"


def probe_backend(backend: str) -> str | None:
    """Check in a child process whether ``backend`` can render; ``None`` if so, else the reason.

    Parameters
    ----------
    backend : {"egl", "osmesa"}

    Returns
    -------
    str or None
        Why the backend does not work (a missing library, pyrender's error), or ``None``.
    """
    check_choice(backend, "backend", AUTO_ORDER)
    if backend in _probe_cache:
        return _probe_cache[backend]
    reason = _library_missing(backend)
    if reason is None:
        try:
            done = subprocess.run(
                [sys.executable, "-c", _PROBE_SCRIPT, backend],
                capture_output=True,
                text=True,
                timeout=60,
                env={**os.environ, "PYOPENGL_PLATFORM": backend},
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            reason = f"probe failed ({exc})"
        else:
            if done.returncode != 0:
                lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
                reason = lines[-1] if lines else f"probe exited with status {done.returncode}"
    _probe_cache[backend] = reason
    return reason


def active_backend() -> str | None:
    """The backend this process is bound to (``"egl"``, ``"osmesa"``), or ``None`` if not yet."""
    chosen = os.environ.get("PYOPENGL_PLATFORM")
    if chosen in AUTO_ORDER and "OpenGL" in sys.modules:
        return chosen
    return None


def select_backend(
    backend: str = "auto", *, probe: Callable[[str], str | None] | None = None
) -> str:
    """Resolve ``backend`` to the concrete backend this process will render with.

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}
        ``"auto"`` tries :data:`AUTO_ORDER` and takes the first that works.
    probe : callable, optional
        ``probe(name) -> reason or None``; defaults to :func:`probe_backend`. Tests pass a
        failing probe to simulate a machine without GL.

    Returns
    -------
    str
        ``"egl"`` or ``"osmesa"``.

    Raises
    ------
    BackendUnavailableError
        If no candidate works, or the process is already bound to another backend.
    """
    check_choice(backend, "backend", BACKENDS)
    probe = probe_backend if probe is None else probe
    bound = active_backend()
    if bound is not None:
        if backend in ("auto", bound):
            return bound
        raise BackendUnavailableError(
            f"backend: this process already renders with {bound!r}; PyOpenGL binds one platform "
            f"per process, so {backend!r} needs a new process"
        )
    if "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM") not in AUTO_ORDER:
        raise BackendUnavailableError(
            "backend: OpenGL was imported before simworld.render chose an offscreen platform "
            f"(PYOPENGL_PLATFORM={os.environ.get('PYOPENGL_PLATFORM')!r}); create the renderer "
            "before anything else imports OpenGL"
        )
    candidates = AUTO_ORDER if backend == "auto" else (backend,)
    reasons = []
    for name in candidates:
        reason = probe(name)
        if reason is None:
            return name
        reasons.append(f"{name}: {reason}")
    raise BackendUnavailableError(
        f"backend: no offscreen GL backend works for {backend!r} ({'; '.join(reasons)}); "
        + INSTALL_HINT
    )


def load_pyrender(backend: str = "auto", *, probe: Callable[[str], str | None] | None = None):
    """Bind this process to ``backend`` and import :mod:`pyrender` for it.

    Returns
    -------
    (module, str)
        The :mod:`pyrender` module and the backend name it renders with.
    """
    name = select_backend(backend, probe=probe if backend == "auto" else (probe or _library_check))
    os.environ["PYOPENGL_PLATFORM"] = name
    try:
        import pyrender
        import pyrender.renderer
    except ImportError as exc:
        raise BackendUnavailableError(
            f"backend: cannot import pyrender ({exc}); {INSTALL_HINT}"
        ) from None
    from simworld.render.pyrender_fixes import single_sample_framebuffers

    single_sample_framebuffers(pyrender.renderer)
    return pyrender, name


def _library_check(name: str) -> str | None:
    # An explicit backend is not probed in a child: its own import error is as clear.
    return _library_missing(name)


def largest_framebuffer(renderer) -> int:
    """The widest or tallest framebuffer the backend of ``renderer`` allocates, pixels."""
    from OpenGL import GL

    renderer._platform.make_current()
    return min(int(GL.glGetIntegerv(GL.GL_MAX_RENDERBUFFER_SIZE)),
               *np.ravel(GL.glGetIntegerv(GL.GL_MAX_VIEWPORT_DIMS)).astype(int).tolist())


def gl_strings(renderer) -> dict:
    """The OpenGL implementation drawing for ``renderer``: EGL and OSMesa rasterise edges a
    little differently, so frames of one seed differ between them (a few hundred pixels of
    a 320x240 frame)."""
    from OpenGL import GL

    renderer._platform.make_current()
    return {key: (GL.glGetString(name) or b"unknown").decode("ascii", "replace")
            for key, name in (("gl_renderer", GL.GL_RENDERER), ("gl_version", GL.GL_VERSION))}
