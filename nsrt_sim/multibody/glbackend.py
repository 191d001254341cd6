"""Choice of the OpenGL backend for MuJoCo's offscreen renderer, made before MuJoCo renders.

MuJoCo reads ``MUJOCO_GL`` when ``mujoco`` is first imported (an invalid value makes that
import fail), and PyOpenGL fixes its platform on its first import, so a backend that failed
in this process cannot be followed by another one. Hence each candidate is tried in a
short-lived subprocess (a GL context and a ``MjrContext`` of an empty model), and this module
imports neither mujoco nor OpenGL itself: the CLI calls :func:`select_backend` before
anything imports mujoco, and an invalid ``MUJOCO_GL`` gets one clear error instead of an
import-time traceback.

Order: a ``MUJOCO_GL`` set by the user is the only candidate; otherwise ``egl`` (headless,
GPU or Mesa's software rasteriser), then ``osmesa`` (software). The renderer then creates
the context of the chosen backend directly (``mujoco.egl.GLContext``, ...), whatever
``MUJOCO_GL`` was when mujoco was imported.
"""

from __future__ import annotations

import os
import subprocess
import sys

#: Backends tried, in order, when MUJOCO_GL is not set.
AUTO_BACKENDS = ("egl", "osmesa")
#: MUJOCO_GL values -> the mujoco module providing the GLContext (Linux; glx means glfw).
BACKEND_MODULES = {"egl": "egl", "osmesa": "osmesa", "glfw": "glfw", "glx": "glfw"}
#: MUJOCO_GL values with which MuJoCo disables rendering.
DISABLED = ("disable", "disabled", "off", "false", "0")
#: Seconds allowed for one probe (importing mujoco and creating a context on a loaded machine).
PROBE_TIMEOUT = 120.0
#: What to install, for the error message.
INSTALL_HINT = ("install EGL (Debian/Ubuntu: apt install libegl1 libgl1-mesa-dri) or OSMesa "
                "(apt install libosmesa6), or set MUJOCO_GL to a working backend")

_PROBE = """\
import importlib, os, sys
try:
    ctx = importlib.import_module("mujoco." + sys.argv[1]).GLContext(16, 16)
    ctx.make_current()
    import mujoco
    con = mujoco.MjrContext(mujoco.MjModel.from_xml_string("<mujoco/>"),
                            mujoco.mjtFontScale.mjFONTSCALE_100)
    con.free()
    ctx.free()
except BaseException as e:  # one line, and no __del__ noise of a half-made context
    print("fail:", type(e).__name__ + ":", (str(e).splitlines() or [""])[0], flush=True)
    os._exit(1)
print("ok")
"""

_chosen: str | None = None


class GLBackendError(ValueError):
    """No OpenGL backend for offscreen rendering works (the message says what to install)."""


def _probe(backend: str) -> str | None:
    """None if ``backend`` renders in a fresh interpreter, else the reason (one line)."""
    env = {**os.environ, "MUJOCO_GL": backend}
    try:
        out = subprocess.run([sys.executable, "-c", _PROBE, BACKEND_MODULES[backend]],
                             env=env, capture_output=True, text=True, timeout=PROBE_TIMEOUT)
    except subprocess.TimeoutExpired:
        return f"no answer in {PROBE_TIMEOUT:.0f} s"
    if out.returncode == 0 and out.stdout.strip().endswith("ok"):
        return None
    fail = [s[5:].strip() for s in out.stdout.splitlines() if s.startswith("fail:")]
    errs = [s.strip() for s in out.stderr.splitlines() if s.strip()]
    reason = fail[0] if fail else errs[-1] if errs else f"exit code {out.returncode}"
    return reason if len(reason) <= 160 else reason[:157] + "..."


def select_backend() -> str:
    """The OpenGL backend to render with: ``"egl"``, ``"osmesa"`` or ``"glfw"``.

    A ``MUJOCO_GL`` set in the environment is respected (and only checked); otherwise egl,
    then osmesa, each tried in a subprocess. The choice is cached for the process and written
    to ``MUJOCO_GL`` when it was unset (so a later ``import mujoco`` agrees).

    Returns
    -------
    str, the mujoco module name of the backend (``mujoco.<name>.GLContext``)

    Raises
    ------
    GLBackendError
        ``MUJOCO_GL`` is invalid or disables rendering, or no backend works; the message
        names the backends tried, why each failed, and what to install.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user in DISABLED:
        raise GLBackendError(f"MUJOCO_GL={user!r} disables rendering; unset it (egl, then "
                             "osmesa, are then tried) or set it to egl, osmesa or glfw")
    if user and user not in BACKEND_MODULES:
        raise GLBackendError(f"MUJOCO_GL={user!r} is not an OpenGL backend (known: "
                             f"{', '.join(BACKEND_MODULES)}); unset it to choose automatically")
    candidates = (user,) if user else AUTO_BACKENDS
    reasons = []
    for b in candidates:
        why = _probe(b)
        if why is None:
            if not user:
                os.environ["MUJOCO_GL"] = b
            _chosen = BACKEND_MODULES[b]
            return _chosen
        reasons.append(f"MUJOCO_GL={b}: {why}")
    raise GLBackendError("no OpenGL backend for offscreen rendering works ("
                         + "; ".join(reasons) + "); " + INSTALL_HINT)
