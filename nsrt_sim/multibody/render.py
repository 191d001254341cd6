"""Pictures of the mechanism: the MuJoCo model at a motion's state, legs coloured by force.

The picture is MuJoCo's offscreen rendering of a render-only copy of the model of
:mod:`nsrt_sim.mjcf` (same bodies and joints, so the same ``qpos``; only colours, a sky and
the drawing options differ; the committed MJCF is untouched), at the joint state that
:func:`nsrt_sim.driver.inverse` assembles for each sample of the motion. The forces that
colour the legs are passed in (N, 6) N, so any engine can supply them; this module never
imports ``analytic``.

- Camera: fixed direction in the world (so the base is seen tilted at the dish elevation),
  looking at the centre of the twelve joint centres, at a distance that frames the hexapod
  at the first frame and is kept for the whole motion.
- Legs (cylinder and piston) coloured on the diverging map :data:`COLORMAP`, symmetric about
  zero: tension (force < 0, pulls the platform toward the base) blue, compression
  (force > 0, pushes it away) red, zero white (docs/physics-notes.md sign convention).
- Base plate grey, platform gold, yokes dark; a yellow arrow along gravity; labels of the
  legs, base and platform; a colour bar; a caption with the time, the elevation, the
  engine and the largest force, composited with matplotlib (Agg).
- Output: PNG (one frame), MP4 (H.264 via imageio-ffmpeg) or GIF (one frame per 1/fps s).

The OpenGL backend is chosen by :func:`.glbackend.select_backend` (MUJOCO_GL as set,
else egl, else osmesa); :class:`Renderer` frees its contexts in :meth:`Renderer.close`
(also on ``with`` exit).
"""

from __future__ import annotations

import contextlib
import importlib
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from .. import trajectory
from ..outputs import atomic_path
from ..params import ElevationMount, PlatformParams
from ..trajectory import Motion
from . import glbackend, mjcf
from .inverse import inverse

#: Default picture size (width, height) px.
DEFAULT_SIZE = (960, 720)
#: Default frame rate of a video (frames/s).
DEFAULT_FPS = 25.0
#: Diverging colour map: low = tension (blue), centre = zero (white), high = compression (red).
COLORMAP = "RdBu_r"
#: Camera direction (deg, MuJoCo free camera): azimuth 0 looks along the elevation axis
#: (world +X at zero azimuth), so the tilt of the base is seen nearly in profile.
CAMERA_AZIMUTH_DEG = 20.0
CAMERA_ELEVATION_DEG = 15.0
#: Distance margin around the hexapod's bounding sphere.
CAMERA_MARGIN = 0.8
#: Leg radius in the picture relative to the model's (visual only).
LEG_WIDTH = 1.8
#: Largest leg radius in the picture, relative to the mean home leg length.
MAX_LEG_RADIUS = 0.06
#: File suffixes and what they hold.
SUFFIXES = {".png": "one frame", ".mp4": "video (H.264)", ".gif": "animated GIF"}
#: Resolution of the overlay figures (px per inch; the sizes are in px anyway).
_DPI = 100.0
#: Visual geoms allowed in the scene (model geoms plus the gravity arrow).
MAX_GEOMS = 400
#: H.264 quality of imageio-ffmpeg (0..10).
VIDEO_QUALITY = 8

_RGBA = {"base": (0.55, 0.57, 0.62, 0.9), "platform": (0.85, 0.68, 0.28, 1.0),
         "yoke": (0.18, 0.18, 0.2, 1.0), "gravity": (1.0, 0.85, 0.1, 1.0)}
_SKY = ((0.36, 0.40, 0.46), (0.10, 0.11, 0.13))  # top, bottom of the background gradient


class RenderError(ValueError):
    """Bad arguments to the renderer (names the argument)."""


@dataclass(frozen=True)
class FrameInfo:
    """What the caption of one frame says.

    t : s; elevation : rad or None (fixed mount); engine : label of the force source;
    title : first caption line (parameter set, model, motion).
    """

    t: float
    elevation: float | None
    engine: str
    title: str


# --------------------------------------------------------------------------- model copy

def _render_model(params: PlatformParams, variant: str, width: int,
                  height: int) -> mujoco.MjModel:
    """The model of :func:`mjcf.build` with render-only colours, a sky and the buffer size."""
    spec = mjcf.build(params, variant)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=list(_SKY[0]),
                     rgb2=list(_SKY[1]), width=256, height=256)
    m = spec.compile()
    m.vis.global_.offwidth = width
    m.vis.global_.offheight = height
    # Lit from the camera too: at low elevations the sun (from +Z) grazes the base plate.
    m.vis.headlight.ambient[:] = 0.3
    m.vis.headlight.diffuse[:] = 0.6
    # Legs drawn LEG_WIDTH times thicker, so that their colour reads, but at most
    # MAX_LEG_RADIUS of the home leg length (a flat hexapod would show fat stubs).
    l0 = float(np.mean(mjcf.leg_frames(params)["l0"]))
    for n in range(1, 7):
        for body in (f"cylinder{n}", f"piston{n}"):
            sel = m.geom_bodyid == m.body(body).id
            m.geom_size[sel, 0] = np.minimum(LEG_WIDTH * m.geom_size[sel, 0],
                                             MAX_LEG_RADIUS * l0)
    for kind in ("base", "platform"):
        m.geom_rgba[m.geom_bodyid == m.body(kind).id] = _RGBA[kind]
    for n in range(1, 7):
        m.geom_rgba[m.geom_bodyid == m.body(f"yoke{n}").id] = _RGBA["yoke"]
    if "elevation" in [m.body(i).name for i in range(m.nbody)]:
        m.geom_rgba[m.geom_bodyid == m.body("elevation").id, 3] = 0.0  # axis 11 m away
    return m


def force_colors(force: np.ndarray, limit: float) -> np.ndarray:
    """RGBA (..., 4) of forces (..., ) N on :data:`COLORMAP` over [-limit, limit] N.

    Raises RenderError for a non-positive limit and for a force beyond it (never clipped).
    """
    if not (limit > 0 and math.isfinite(limit)):
        raise RenderError(f"force limit must be a finite number > 0 N, got {limit}")
    f = np.asarray(force, dtype=float)
    if np.any(np.abs(f) > limit * (1 + 1e-12)):
        raise RenderError(f"force {np.abs(f).max():.6g} N is beyond the colour scale "
                          f"+-{limit:.6g} N (raise the force limit)")
    return np.asarray(matplotlib.colormaps[COLORMAP](0.5 + 0.5 * f / limit))


# --------------------------------------------------------------------------- renderer

class Renderer:
    """Offscreen renderer of one parameter set's MuJoCo model (a render-only copy).

    Parameters
    ----------
    params : PlatformParams
    variant : "upu" or "ups" (the MuJoCo model drawn)
    size : (width, height) px, even numbers >= 32 (H.264 needs even sizes)

    Use as a context manager or call :meth:`close`; the GL context is freed there.

    Raises
    ------
    GLBackendError (nsrt_sim.multibody.glbackend) when no OpenGL backend works.
    """

    def __init__(self, params: PlatformParams, variant: str = "upu",
                 size: tuple[int, int] = DEFAULT_SIZE):
        self.width, self.height = _check_size(size)
        backend = glbackend.select_backend()
        self.params, self.variant = params, variant
        self.model = _render_model(params, variant, self.width, self.height)
        self.data = mujoco.MjData(self.model)
        self._gl = self._con = None
        self._gl = importlib.import_module(f"mujoco.{backend}").GLContext(self.width,
                                                                          self.height)
        self._gl.make_current()
        self._con = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scene = mujoco.MjvScene(self.model, MAX_GEOMS)
        self._opt = mujoco.MjvOption()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._cam.azimuth, self._cam.elevation = CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG
        self._cam.distance = 0.0  # set by frame_camera
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        m = self.model
        self.leg_geoms = [np.flatnonzero(np.isin(m.geom_bodyid, [m.body(f"cylinder{n}").id,
                                                                 m.body(f"piston{n}").id]))
                          for n in range(1, 7)]
        self._cyl = np.array([m.body(f"cylinder{n}").id for n in range(1, 7)])
        self._top = np.array([m.body(f"piston{n}").id for n in range(1, 7)])  # top joint
        self._base, self._plat = m.body("base").id, m.body("platform").id
        g = np.asarray(m.opt.gravity, dtype=float)
        self._gdir = g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0, 0, -1.0])

    # ---------------------------------------------------------------- state and camera

    def set_state(self, qpos: np.ndarray) -> None:
        """Joint positions (nq,) of the model (``driver.inverse(...).extras["qpos"]`` rows)."""
        q = np.asarray(qpos, dtype=float)
        if q.shape != (self.model.nq,):
            raise RenderError(f"qpos must have shape ({self.model.nq},), got {q.shape}")
        self.data.qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)

    def joint_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (6, 3) m of the base and the top joint centres at the state."""
        return self.data.xpos[self._cyl].copy(), self.data.xpos[self._top].copy()

    def frame_camera(self) -> None:
        """Point the camera at the hexapod; set its distance from the current state."""
        b, a = self.joint_centres()
        pts = np.vstack([b, a])
        centre = pts.mean(axis=0)
        r = np.linalg.norm(pts - centre, axis=1).max() + 0.1 * np.linalg.norm(b, axis=1).max()
        r = max(r, 1e-3)
        fovy = math.radians(self.model.vis.global_.fovy)
        aspect = min(1.0, self.width / self.height)
        self._cam.distance = CAMERA_MARGIN * r / math.sin(0.5 * fovy * aspect)
        self._cam.lookat[:] = centre

    def follow(self) -> None:
        """Keep the camera's direction and distance, look at the hexapod's current centre."""
        b, a = self.joint_centres()
        self._cam.lookat[:] = np.vstack([b, a]).mean(axis=0)

    # ---------------------------------------------------------------- drawing

    def render(self, force: np.ndarray, limit: float, segmentation: bool = False
               ) -> np.ndarray:
        """The 3-D view (height, width, 3) uint8 at the current state.

        force : (6,) N, actuator forces colouring the legs; limit : N, colour-scale end.
        segmentation : if True, each pixel's value is the model geom id + 1 in channel 0
        (0: background), as int32 (height, width, 1), for tests and masks.
        """
        rgba = force_colors(np.asarray(force, dtype=float).reshape(6), limit)
        for i, ids in enumerate(self.leg_geoms):
            self.model.geom_rgba[ids] = rgba[i]
        scn = self._scene
        mujoco.mjv_updateScene(self.model, self.data, self._opt, None, self._cam,
                               mujoco.mjtCatBit.mjCAT_ALL, scn)
        self._add_gravity_arrow()
        scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segmentation
        scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segmentation
        scn.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = not segmentation
        self._gl.make_current()
        mujoco.mjr_render(self._rect, scn, self._con)
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._con)
        rgb = np.flipud(rgb)  # OpenGL rows run bottom-up
        if not segmentation:
            return np.ascontiguousarray(rgb)
        seg = (rgb[..., 0].astype(np.int32) + 256 * rgb[..., 1].astype(np.int32)
               + 65536 * rgb[..., 2].astype(np.int32))  # scene segid + 1 (0: background)
        lut = np.zeros(scn.ngeom + 1, dtype=np.int32)  # -> model geom id + 1, -1: decor
        for g in scn.geoms[:scn.ngeom]:
            if g.segid >= 0:
                lut[g.segid + 1] = g.objid + 1 if g.objtype == mujoco.mjtObj.mjOBJ_GEOM else -1
        ids = lut[seg]
        return ids[..., None]

    def gravity_arrow(self) -> tuple[np.ndarray, np.ndarray]:
        """World start and end (3,) m of the gravity arrow beside the hexapod."""
        gl = mujoco.mjv_averageCamera(self._scene.camera[0], self._scene.camera[1])
        up, fwd = np.asarray(gl.up), np.asarray(gl.forward)
        right = np.cross(fwd, up)
        d = self._cam.distance
        start = np.asarray(self._cam.lookat) - 0.30 * d * right + 0.12 * d * up
        return start, start + 0.16 * d * self._gdir

    def _add_gravity_arrow(self) -> None:
        scn = self._scene
        if scn.ngeom >= scn.maxgeom:
            raise RuntimeError("scene full: raise MAX_GEOMS")
        start, end = self.gravity_arrow()
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), np.array(_RGBA["gravity"], dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW,
                             0.012 * self._cam.distance, start, end)
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        g.segid = scn.ngeom  # as mjv_updateScene numbers its geoms
        scn.ngeom += 1

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (n, 2) (column, row from the top) of world points (n, 3) m,
        for the camera of the last :meth:`render` (mjr_render's perspective projection)."""
        gl = mujoco.mjv_averageCamera(self._scene.camera[0], self._scene.camera[1])
        pos, fwd, up = (np.asarray(v, dtype=float) for v in (gl.pos, gl.forward, gl.up))
        right = np.cross(fwd, up)
        rel = np.atleast_2d(points) - pos
        z = rel @ fwd
        xn = gl.frustum_near * (rel @ right) / z
        yn = gl.frustum_near * (rel @ up) / z
        top, bottom = gl.frustum_top, gl.frustum_bottom
        half = gl.frustum_width or 0.5 * self.width / self.height * (top - bottom)
        col = (xn - (gl.frustum_center - half)) / (2 * half) * self.width
        row = (top - yn) / (top - bottom) * self.height
        return np.stack([col, row], axis=-1)

    def labels(self) -> list[tuple[str, np.ndarray]]:
        """(text, pixel (2,)) of the legs 1..6, the base and the platform (last render)."""
        b, a = self.joint_centres()
        out = [(str(i + 1), p) for i, p in enumerate(self.project(b + 0.55 * (a - b)))]
        Rb = self.data.xmat[self._base].reshape(3, 3)
        Rp = self.data.xmat[self._plat].reshape(3, 3)
        rb = 1.1 * np.linalg.norm(b - self.data.xpos[self._base], axis=1).max()
        rp = 1.1 * np.linalg.norm(a - self.data.xpos[self._plat], axis=1).max()
        gl = mujoco.mjv_averageCamera(self._scene.camera[0], self._scene.camera[1])
        left = -np.cross(np.asarray(gl.forward), np.asarray(gl.up))
        for name, c, R, r in (("base", self.data.xpos[self._base], Rb, rb),
                              ("platform", self.data.xpos[self._plat], Rp, rp)):
            n = R[:, 2]
            side = left - (left @ n) * n  # rim point on the camera's left
            side /= max(np.linalg.norm(side), 1e-12)
            out.append((name, self.project(c + r * side)[0]))
        # "g" above the arrow's tail (MuJoCo draws an arrow shorter than its connector
        # length, so its tip is not a reliable anchor).
        start, end = self.gravity_arrow()
        out.append(("g", self.project(start - 0.25 * (end - start))[0]))
        return out

    # ---------------------------------------------------------------- lifetime

    def close(self) -> None:
        """Free the MuJoCo render context and the GL context (idempotent)."""
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _check_size(size: tuple[int, int]) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise RenderError(f"size must be (width, height) in px, got {size!r}") from None
    if (w, h) != tuple(size) or w < 32 or h < 32 or w % 2 or h % 2:
        raise RenderError(f"size must be two even integers >= 32 px, got {size!r}")
    return w, h


# --------------------------------------------------------------------------- compositing

class _Overlay:
    """Caption, colour bar and labels drawn over the 3-D view (matplotlib Agg).

    Two transparent layers composited in numpy: the colour bar, drawn once, and the texts,
    redrawn per frame (a figure of texts only, not an image).
    """

    def __init__(self, width: int, height: int, limit: float):
        self.size = (height, width)
        self.fs = max(5.0, 0.021 * height * 72 / _DPI)  # font size (pt) ~ 2 % of the height
        fig, canvas = self._figure()
        cax = fig.add_axes((0.875, 0.14, 0.022, 0.62))
        sm = matplotlib.cm.ScalarMappable(norm=Normalize(-limit, limit), cmap=COLORMAP)
        cb = fig.colorbar(sm, cax=cax)
        cb.set_label("actuator force (N)", color="w", fontsize=self.fs)
        cb.ax.tick_params(colors="w", labelsize=0.85 * self.fs)
        cb.outline.set_edgecolor("w")
        for y, va, text in ((1.02, "bottom", "compression\n(+, pushes)"),
                            (-0.02, "top", "tension\n(-, pulls)")):
            cax.text(0.5, y, text, color="w", fontsize=0.8 * self.fs, ha="center", va=va,
                     transform=cax.transAxes)
        self.static = self._layer(canvas)
        self.fig, self.canvas = self._figure()
        self.ax = self.fig.add_axes((0, 0, 1, 1))
        self.ax.set_axis_off()
        self.ax.set_xlim(-0.5, width - 0.5)
        self.ax.set_ylim(height - 0.5, -0.5)
        box = dict(facecolor="black", alpha=0.45, edgecolor="none", pad=3)
        self.caption = self.fig.text(0.012, 0.985, "", color="w", fontsize=self.fs, va="top",
                                     ha="left", bbox=box, family="monospace")
        self.tags: list = []

    def _figure(self) -> tuple[Figure, FigureCanvasAgg]:
        h, w = self.size
        fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        fig.patch.set_alpha(0.0)
        return fig, FigureCanvasAgg(fig)

    def _layer(self, canvas: FigureCanvasAgg) -> np.ndarray:
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba(), dtype=np.float32) / 255.0
        if rgba.shape[:2] != self.size:
            raise RuntimeError(f"overlay size {rgba.shape[:2]} != frame {self.size}")
        return rgba

    def draw(self, rgb: np.ndarray, caption: str,
             labels: list[tuple[str, np.ndarray]]) -> np.ndarray:
        self.caption.set_text(caption)
        for t in self.tags:
            t.remove()
        self.tags = []
        for text, (col, row) in labels:
            colour = _RGBA["gravity"] if text == "g" else "w"
            self.tags.append(self.ax.text(col, row, text, color=colour,
                                          fontsize=0.9 * self.fs, ha="center", va="center",
                                          fontweight="bold",
                                          bbox=dict(facecolor="black", alpha=0.35,
                                                    edgecolor="none", pad=1.5)))
        out = rgb.astype(np.float32) / 255.0
        for layer in (self.static, self._layer(self.canvas)):
            a = layer[..., 3:]
            out = out * (1.0 - a) + layer[..., :3] * a
        return np.round(out * 255.0).astype(np.uint8)

    def close(self) -> None:
        self.fig.clear()


def caption_text(info: FrameInfo, force: np.ndarray) -> str:
    """The caption: title line; time, elevation, force source; the largest force."""
    f = np.asarray(force, dtype=float)
    k = int(np.argmax(np.abs(f)))
    kind = "tension" if f[k] < 0 else "compression" if f[k] > 0 else "zero"
    el = ("fixed base" if info.elevation is None
          else f"E = {math.degrees(info.elevation):5.1f} deg")
    return (f"{info.title}\n"
            f"t = {info.t:7.3f} s   {el}   forces: {info.engine}\n"
            f"largest |F| = {abs(f[k]):.0f} N on leg {k + 1} ({kind})")


# --------------------------------------------------------------------------- entry points

def frame_indices(motion: Motion, fps: float | None, time: float | None = None) -> np.ndarray:
    """Sample indices of the frames: one at ``time`` (s) if given, else every 1/fps s.

    Each frame shows the motion's sample nearest to its time (the caption gives that
    sample's time). Raises RenderError for a time outside the motion, a non-positive fps,
    or an fps above the motion's sample rate (frames would repeat samples).
    """
    t = motion.t
    if time is not None:
        if not (t[0] - 1e-9 <= time <= t[-1] + 1e-9):
            raise RenderError(f"--time {time:g} s is outside the motion ({t[0]:g}..{t[-1]:g} s)")
        return np.array([int(np.argmin(np.abs(t - time)))])
    if fps is None or not (fps > 0 and math.isfinite(fps)):
        raise RenderError(f"--fps must be a finite number > 0 frames/s, got {fps}")
    n = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    want = t[0] + np.arange(n) / fps
    if len(t) == 1:
        return np.zeros(n, dtype=int)
    j = np.clip(np.searchsorted(t, want), 1, len(t) - 1)
    idx = np.where(want - t[j - 1] <= t[j] - want, j - 1, j)  # the nearest sample
    if n > 1 and np.any(np.diff(idx) <= 0):
        rate = (len(t) - 1) / (t[-1] - t[0])
        raise RenderError(f"--fps {fps:g} is above the motion's sample rate ({rate:.4g} Hz): "
                          "frames would repeat; lower --fps or raise --sample-rate")
    return idx


def render(params: PlatformParams, motion: Motion, force: np.ndarray, path: str | Path, *,
           engine: str, variant: str = "upu", time: float | None = None,
           fps: float = DEFAULT_FPS, size: tuple[int, int] = DEFAULT_SIZE,
           force_limit: float | None = None, progress: bool = True) -> Path:
    """Draw the hexapod along ``motion`` with the legs coloured by ``force``.

    Parameters
    ----------
    params : PlatformParams
    motion : Motion (N samples)
    force : (N, 6) N, actuator forces at the motion's samples (positive = compression)
    path : .png (the frame at ``time``, default the first sample), .mp4 or .gif (every
        1/fps s of the motion)
    engine : label of the force source for the caption (e.g. "analytic exact")
    variant : MuJoCo model drawn, "upu" or "ups"
    time : s, the frame of a PNG (nearest sample); not for videos
    fps : frames/s of a video (at most the motion's sample rate)
    size : (width, height) px, even
    force_limit : N, end of the symmetric colour scale (default the largest |force| of the
        motion, so all frames share one scale)
    progress : tqdm progress bar (stderr) for videos

    Returns
    -------
    Path written.

    Raises
    ------
    RenderError (bad argument, named), GLBackendError (no OpenGL backend), DriverError
    (a pose the MuJoCo model cannot assemble).
    """
    _check_size(size)
    path, suffix, F, idx = _frames_to_draw(motion, force, path, time, fps)
    limit = float(np.abs(F).max()) if force_limit is None else float(force_limit)
    if not limit > 0:
        limit = 1.0  # all forces exactly zero: any scale shows them neutral
    force_colors(F[idx], limit)  # checks the limit before any rendering
    sel = motion.select(idx)
    qpos = inverse(params, sel, variant=variant).extras["qpos"]
    title = f"{params.name} 6-{variant.upper()} (MuJoCo model {params.name}_{variant}), " \
            f"{motion.name}"
    elevated = isinstance(params.mount, ElevationMount)
    with Renderer(params, variant, size) as r:
        overlay = _Overlay(r.width, r.height, limit)
        r.set_state(qpos[0])
        r.frame_camera()

        def frame(k: int) -> np.ndarray:
            r.set_state(qpos[k])
            r.follow()
            rgb = r.render(F[idx[k]], limit)
            info = FrameInfo(float(sel.t[k]), float(sel.elevation[k]) if elevated else None,
                             engine, title)
            return overlay.draw(rgb, caption_text(info, F[idx[k]]), r.labels())

        try:
            # Written beside the target and renamed when complete: an error or Ctrl-C
            # leaves no truncated file and never replaces a complete one.
            with atomic_path(path, suffix=suffix) as tmp:
                if suffix == ".png":
                    import imageio.v3 as iio

                    iio.imwrite(tmp, frame(0), extension=".png")
                else:
                    _write_video(tmp, path.name, frame, len(idx), fps, progress)
        finally:
            overlay.close()
    return path


def _frames_to_draw(motion: Motion, force: np.ndarray, path: str | Path, time: float | None,
                    fps: float) -> tuple[Path, str, np.ndarray, np.ndarray]:
    """The checked output path and its suffix, the forces (N, 6) N and the samples to draw
    (:func:`frame_indices`) of :func:`render`; :class:`RenderError` naming a bad argument."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise RenderError(f"output {path}: unknown type {path.suffix or '(none)'!r} "
                          f"(known: {', '.join(SUFFIXES)})")
    F = np.asarray(force, dtype=float)
    if F.shape != (len(motion), 6) or not np.all(np.isfinite(F)):
        raise RenderError(f"force must be a finite ({len(motion)}, 6) array in N, "
                          f"got shape {F.shape}")
    if suffix != ".png" and time is not None:
        raise RenderError("--time selects the frame of a .png; a video shows the whole motion")
    if suffix == ".png":
        idx = frame_indices(motion, None, motion.t[0] if time is None else time)
    else:
        idx = frame_indices(motion, fps)
    return path, suffix, F, idx


def _frames(name: str, frame, n: int, progress: bool):
    from tqdm import tqdm

    for k in tqdm(range(n), desc=f"render {name}", unit="frame", disable=not progress):
        yield frame(k)


def _write_video(tmp: Path, name: str, frame, n: int, fps: float, progress: bool) -> None:
    """Write the ``n`` frames to ``tmp`` (.mp4: H.264 as they come; .gif: encoded once all
    are drawn). On an error or interrupt ffmpeg is killed, not waited for, and a GIF is
    never encoded, so the caller's clean-up follows at once."""
    import imageio.v3 as iio

    if tmp.suffix.lower() == ".gif":  # frame duration in ms, loop forever
        frames = list(_frames(name, frame, n, progress))
        iio.imwrite(tmp, np.stack(frames), extension=".gif", is_batch=True,
                    duration=1000.0 / fps, loop=0)
        return
    import imageio_ffmpeg

    first = True
    gen = None
    try:
        for rgb in _frames(name, frame, n, progress):
            if first:
                gen = imageio_ffmpeg.write_frames(
                    str(tmp), (rgb.shape[1], rgb.shape[0]), fps=fps, codec="libx264",
                    quality=VIDEO_QUALITY, macro_block_size=2, ffmpeg_log_level="error")
                gen.send(None)
                first = False
            gen.send(np.ascontiguousarray(rgb))
    except BaseException:
        if gen is not None:  # KeyboardInterrupt into the writer: it kills ffmpeg at once
            with contextlib.suppress(BaseException):
                gen.throw(KeyboardInterrupt())
        raise
    if gen is not None:
        gen.close()  # ffmpeg finishes the file


def write_model_picture(params: PlatformParams, out: str | Path, variant: str = "upu",
                        size: tuple[int, int] = DEFAULT_SIZE) -> Path:
    """Write ``out/model.png``: the model at home, at rest, at the default-motion elevation.

    The legs are coloured by the static forces of the MuJoCo exact inverse
    (:func:`nsrt_sim.driver.inverse`). Raises GLBackendError when no OpenGL backend works.
    """
    el = params.default_motion.elevation if isinstance(params.mount, ElevationMount) else None
    motion = trajectory.static(params, np.array([0.0]), elevation=el)
    res = inverse(params, motion, variant=variant)
    return render(params, motion.select(np.array([0])), res.actuator_force,
                  Path(out) / "model.png", engine="MuJoCo exact inverse (at rest)",
                  variant=variant, size=size, progress=False)
