"""Videos of trials: a trial log's joint angles replayed in MuJoCo's renderer, after the fact.

Rendering never runs inside the control loop. :func:`render_trial` and :func:`render_comparison`
take finished :class:`~interrobot.control.TrialLog` objects, put each video frame's logged joint
angles into a separate copy of the robot's model (kinematics only, no physics) and draw it, so
learning runs at the same speed whether or not a video is made.

A frame shows the arm, the desired star as a grey trace, the actual end-effector path so far in
colour, and an overlay with the time and the running error. Comparisons put two or more trials
side by side (one panel each, any robots) or into one scene, the others as translucent "ghost"
arms (same robot).

Headless OpenGL: EGL is tried first, then OSMesa (``MUJOCO_GL=egl`` or ``osmesa`` picks one);
the context is made here, not by ``mujoco.Renderer``, so it does not matter whether ``mujoco``
was imported before ``MUJOCO_GL`` was set. Without ``MUJOCO_GL`` each backend is first tried in
a fresh Python process (about 1.5 s, once per process), because a failed attempt leaves PyOpenGL
and MuJoCo's GL loader bound to the failed backend. If neither works,
:class:`RenderBackendError` says what to install. MP4 files are encoded by the ``ffmpeg`` that
``imageio-ffmpeg`` ships, GIFs by Pillow (``pip install 'interrobot[render]'``).
"""

from __future__ import annotations

import copy
import errno
import importlib
import os
import subprocess
import sys
import time
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from interrobot.control import TrialLog
from interrobot.exceptions import (
    InvalidInputError,
    InvalidParameterError,
    RenderBackendError,
    UnverifiedLogWarning,
)
from interrobot.storage import atomic_path

__all__ = [
    "BACKENDS",
    "FreeCamera",
    "RenderInfo",
    "TrialScene",
    "comparison_frame",
    "default_camera",
    "gl_backend",
    "render_comparison",
    "render_first_last",
    "render_first_trials",
    "render_frames",
    "render_trial",
]

#: Headless OpenGL backends, in the order they are tried.
BACKENDS = ("egl", "osmesa")
_INSTALL_HINT = (
    "install EGL (Debian/Ubuntu: apt-get install libegl1) or OSMesa (apt-get install "
    "libosmesa6), or set MUJOCO_GL to a backend that works here"
)
#: Name of the camera that the registry models carry, framing their stars.
SCENE_CAMERA = "stars"

_DESIRED_RGBA = (0.25, 0.25, 0.25, 0.9)
#: Trail and ghost colours (matplotlib's C3, C0, C2, C1, C4): the first trial is red, as the
#: "actual" path of plot_first_trials.
_PALETTE = (
    (0.84, 0.15, 0.16),
    (0.12, 0.47, 0.71),
    (0.17, 0.63, 0.17),
    (1.0, 0.5, 0.05),
    (0.58, 0.4, 0.74),
)
_GHOST_ALPHA = 0.35


# ---------------------------------------------------------------------------------- OpenGL
_backend: str | None = None  # the backend that worked in this process


def _load_backend(name: str, width: int, height: int):
    """An OpenGL context of MuJoCo's ``mujoco.<name>`` module, made current."""
    if name in ("egl", "osmesa"):
        platform = os.environ.get("PYOPENGL_PLATFORM")
        if platform and platform.lower() != name:
            if any(m == "OpenGL" or m.startswith("OpenGL.") for m in sys.modules):
                # PyOpenGL fixes its platform at import (a failed EGL attempt leaves it at EGL):
                # drop it so that the fallback's own platform loads.
                for m in [m for m in sys.modules if m == "OpenGL" or m.startswith("OpenGL.")]:
                    del sys.modules[m]
            os.environ["PYOPENGL_PLATFORM"] = name
    module = importlib.import_module(f"mujoco.{name}")
    ctx = module.GLContext(width, height)
    ctx.make_current()
    return ctx


_PROBE = """
import mujoco, importlib
ctx = importlib.import_module("mujoco." + {name!r}).GLContext(16, 16)
ctx.make_current()
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
mujoco.MjrContext(m, 100).free()
ctx.free()
"""


def _probe(name: str) -> str | None:
    """Why backend ``name`` cannot render, tried in a fresh Python process; None if it can.

    A failed attempt leaves PyOpenGL and MuJoCo's GL loader bound to that backend, so the
    fallback is chosen in a subprocess and only a backend that works is loaded here.
    """

    env = {**os.environ, "MUJOCO_GL": name, "PYOPENGL_PLATFORM": name}
    try:
        res = subprocess.run(
            [sys.executable, "-c", _PROBE.format(name=name)],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    if res.returncode == 0:
        return None
    lines = [line.strip() for line in res.stderr.splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {res.returncode}"


def _open_gl(width: int, height: int):
    """(backend name, current GL context): MUJOCO_GL's choice, else EGL then OSMesa."""
    global _backend
    requested = os.environ.get("MUJOCO_GL", "").lower().strip()
    probe = _backend is None and requested not in ("egl", "osmesa", "glfw")
    if _backend is not None:
        order = [_backend]
    elif not probe:
        order = [requested]
    else:
        order = list(BACKENDS)
    errors = []
    for name in order:
        # Choosing: a backend is loaded here only after a fresh process showed that it works.
        reason = _probe(name) if probe else None
        if reason is None:
            try:
                ctx = _load_backend(name, width, height)
            except Exception as exc:  # noqa: BLE001 - a missing library surfaces as many types
                reason = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            else:
                _backend = name
                return name, ctx
        errors.append(f"{name}: {reason[:160]}")
    raise RenderBackendError(
        f"no headless OpenGL backend works for rendering ({'; '.join(errors)}); {_INSTALL_HINT}"
    )


def gl_backend() -> str:
    """The OpenGL backend rendering uses in this process (opens a tiny context to find it).

    Raises:
        RenderBackendError: Neither EGL nor OSMesa works; the message says what to install.
    """
    name, ctx = _open_gl(16, 16)
    ctx.free()
    return name


# ---------------------------------------------------------------------------------- cameras
@dataclass(frozen=True)
class FreeCamera:
    """A camera orbiting a point (MuJoCo's free camera).

    lookat: Point the camera looks at [m], shape (3,).
    distance: Distance from the camera to ``lookat`` [m].
    azimuth: Heading of the viewing direction in the x-y plane, from +x towards +y [deg].
    elevation: Angle of the viewing direction above the horizon (negative: looking down) [deg].
    """

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float

    def forward(self) -> np.ndarray:
        """Unit viewing direction (from the camera to ``lookat``)."""
        az, el = np.radians(self.azimuth), np.radians(self.elevation)
        return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])

    def mjcf(self, name: str = SCENE_CAMERA) -> str:
        """The same view as a fixed MJCF ``<camera>`` element (position and x/y axes)."""
        f = self.forward()
        pos = np.asarray(self.lookat) - self.distance * f
        right = np.cross(f, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, f)
        fmt = " ".join
        return (
            f'<camera name="{name}" pos="{fmt(f"{v:.4f}" for v in pos)}" '
            f'xyaxes="{fmt(f"{v:.4f}" for v in (*right, *up))}"/>'
        )


def _camera_basis(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return right, np.cross(right, f)


def default_camera(
    star_points: np.ndarray,
    arm_points: np.ndarray | None = None,
    arm_radii: np.ndarray | None = None,
    *,
    base: np.ndarray | None = None,
    fovy: float = 45.0,
    aspect: float = 4 / 3,
    margin: float = 1.2,
    azimuth: float | None = None,
    elevation: float | None = None,
) -> FreeCamera:
    """A camera framing a star and the arm that tracks it.

    The camera looks at the star's plane from its side away from the base, turned 35° further
    away from the base and raised 20° (a horizontal star is seen from 60° above), and backs off
    until every point of the star and of the arm is inside the picture with ``margin``.

    Args:
        star_points: Points of the desired path [m], shape (m, 3).
        arm_points: Further points to keep in view, e.g. the arm's geoms over the trial [m],
            shape (p, 3).
        arm_radii: Radius of a sphere around each arm point that must be in view too [m],
            shape (p,); default 0.
        base: The arm's base [m], shape (3,); default the origin (the registry's base frame).
        fovy: Vertical field of view [deg].
        aspect: Width / height of the picture.
        margin: Extent of the picture over the extent of the points.
        azimuth, elevation: The viewing direction [deg] (see :class:`FreeCamera`) instead of
            the one computed from the star.
    """
    star = np.asarray(star_points, dtype=float).reshape(-1, 3)
    if len(star) == 0 or not np.all(np.isfinite(star)):
        raise InvalidInputError("a camera needs finite star points of shape (m, 3)")
    if arm_points is None:
        pts, radii = star, np.zeros(len(star))
    else:
        arm = np.asarray(arm_points, dtype=float).reshape(-1, 3)
        r = np.zeros(len(arm)) if arm_radii is None else np.asarray(arm_radii, dtype=float)
        pts, radii = np.vstack([star, arm]), np.concatenate([np.zeros(len(star)), r])
    base = np.zeros(3) if base is None else np.asarray(base, dtype=float)
    centre = 0.5 * (star.min(axis=0) + star.max(axis=0))
    normal = np.linalg.svd(star - star.mean(axis=0), full_matrices=False)[2][-1]
    outward = centre - base
    if abs(normal[2]) < 0.9:
        if normal[:2] @ outward[:2] < 0:
            normal = -normal
        a0 = np.degrees(np.arctan2(-normal[1], -normal[0]))
        # Turn towards the side beyond the star (the camera then sees the arm reach out).
        turn = np.radians([a0 + 35.0, a0 - 35.0])
        away = -np.cos(turn) * outward[0] - np.sin(turn) * outward[1]
        az, el = float(np.degrees(turn[int(np.argmax(away))])), -20.0
    else:  # a horizontal star: look down on it from beyond it
        az = float(np.degrees(np.arctan2(-outward[1], -outward[0]))) if outward[:2].any() else 180.0
        el = -60.0
    az = az if azimuth is None else float(azimuth)
    el = el if elevation is None else float(elevation)
    cam = FreeCamera(tuple(centre), 1.0, az, el)
    f = cam.forward()
    right, up = _camera_basis(f)
    lookat = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    # Centre the projected extents, then back off until the widest point fits.
    rel = pts - lookat
    x, y = rel @ right, rel @ up
    lookat = lookat + right * 0.5 * (x.max() + x.min()) + up * 0.5 * (y.max() + y.min())
    rel = pts - lookat
    x, y, z = rel @ right, rel @ up, rel @ f
    tan_y = np.tan(np.radians(fovy) / 2)
    tan_x = tan_y * aspect
    ax, ay = np.abs(x) + radii, np.abs(y) + radii
    dist = np.max(np.maximum(ax * margin / tan_x, ay * margin / tan_y) - z)
    return FreeCamera(tuple(float(v) for v in lookat), float(max(dist, 1e-3)), *_angles(cam))


def _angles(cam: FreeCamera) -> tuple[float, float]:
    return float((cam.azimuth + 180.0) % 360.0 - 180.0), float(cam.elevation)


def _arm_points(model: mujoco.MjModel, q: np.ndarray, every: int = 10):
    """Centres and bounding radii of the model's geoms (planes left out) over a joint path:
    (points of shape (p, 3), radii of shape (p,))."""
    d = mujoco.MjData(model)
    keep = model.geom_type != mujoco.mjtGeom.mjGEOM_PLANE
    pts = []
    for qk in q[::every]:
        d.qpos[:] = qk
        mujoco.mj_kinematics(model, d)
        pts.append(d.geom_xpos[keep].copy())
    radii = np.tile(model.geom_rbound[keep], len(pts))
    return np.concatenate(pts), radii


# ---------------------------------------------------------------------------------- one scene
def _pose(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Positions of bodies, geoms, cameras and lights at ``data.qpos`` (no dynamics)."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_camlight(model, data)


def _camera_name(model: mujoco.MjModel, cid: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, cid) or f"#{cid}"


class TrialScene:
    """One robot's scene, drawn offscreen: a copy of its model, data for the arm and its ghosts,
    a camera, and a MuJoCo render context (a GL context must be current, see
    :func:`render_frames`).

    Args:
        robot: The :class:`~interrobot.robots.Robot` whose log is drawn.
        width, height: Picture size [pixels].
        camera: A camera name of the model, ``"auto"`` (see :func:`default_camera`), a
            :class:`FreeCamera`, or ``None``: the model's ``stars`` camera if it has one, else
            ``"auto"``.
        frame_logs: Logs whose desired paths and arm motion an ``"auto"`` camera frames.
        n_ghosts: Ghost arms drawn besides the solid one.
        samples: Multisamples per pixel (anti-aliasing); 0 is twice as fast in software.
    """

    def __init__(
        self,
        robot,
        width: int,
        height: int,
        *,
        camera: str | FreeCamera | None = None,
        frame_logs: Sequence[TrialLog] = (),
        n_ghosts: int = 0,
        samples: int = 0,
    ) -> None:

        m = copy.deepcopy(robot.model)
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), width)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), height)
        # MuJoCo offsets even a mono camera by half the eye separation: none, so that a free
        # camera sits where default_camera put it.
        m.vis.global_.ipd = 0.0
        # Multisampling halves the frame rate of software OpenGL; a single frame keeps it.
        m.vis.quality.offsamples = samples
        self.model = m
        self.width, self.height = width, height
        self.data = mujoco.MjData(m)
        self.ghosts = [mujoco.MjData(m) for _ in range(n_ghosts)]
        self.option = mujoco.MjvOption()
        self.perturb = mujoco.MjvPerturb()
        self.camera = self._camera(camera, frame_logs)
        n_trace = sum(2 * (len(log.t) // 2 + 2) for log in frame_logs)
        n_arm = (m.ngeom + m.nsite + 10) * (n_ghosts + 1)
        self.scene = mujoco.MjvScene(m, maxgeom=n_arm + n_trace)
        scales = mujoco.mjtFontScale
        font = scales.mjFONTSCALE_150 if height >= 600 else scales.mjFONTSCALE_100
        if height < 200:
            font = scales.mjFONTSCALE_50
        self.context = mujoco.MjrContext(m, font.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.context)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._line = max(1.5, height / 200.0)

    def _camera(self, camera, frame_logs) -> mujoco.MjvCamera:
        m = self.model
        cam = mujoco.MjvCamera()
        if camera is None:
            has = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, SCENE_CAMERA) >= 0
            camera = SCENE_CAMERA if has else "auto"
        if isinstance(camera, str) and camera != "auto":
            cid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, camera)
            if cid < 0:
                names = [_camera_name(m, i) for i in range(m.ncam)]
                raise InvalidParameterError(
                    f"model has no camera named {camera!r}; its cameras are "
                    f"{names or 'none'} (or use 'auto')"
                )
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = cid
            return cam
        if camera == "auto":
            if not frame_logs:
                raise InvalidParameterError("an 'auto' camera needs the logs it frames")
            star = np.concatenate([log.x_d for log in frame_logs])
            parts = [_arm_points(m, log.q[: log.n_done + 1]) for log in frame_logs]
            arm = np.concatenate([p for p, _ in parts])
            radii = np.concatenate([r for _, r in parts])
            camera = default_camera(
                star, arm, radii, fovy=float(m.vis.global_.fovy), aspect=self.width / self.height
            )
        if not isinstance(camera, FreeCamera):
            raise InvalidParameterError(
                f"camera must be a camera name, 'auto' or a FreeCamera, got {camera!r}"
            )
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = camera.lookat
        cam.distance = camera.distance
        cam.azimuth = camera.azimuth
        cam.elevation = camera.elevation
        return cam

    def _add_polyline(self, points: np.ndarray, rgba) -> None:
        scn = self.scene
        n = min(len(points) - 1, scn.maxgeom - scn.ngeom)
        line = mujoco.mjtGeom.mjGEOM_LINE
        color = np.asarray(rgba, dtype=np.float32)
        zeros3, eye = np.zeros(3), np.eye(3).ravel()
        for i in range(n):
            g = scn.geoms[scn.ngeom]
            mujoco.mjv_initGeom(g, line, zeros3, zeros3, eye, color)
            mujoco.mjv_connector(g, line, self._line, points[i], points[i + 1])
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scn.ngeom += 1

    def draw(
        self,
        q: np.ndarray,
        *,
        ghosts: Sequence[tuple[np.ndarray, tuple]] = (),
        traces: Sequence[tuple[np.ndarray, tuple]] = (),
        overlay: Sequence[tuple[str, str, str]] = (),
    ) -> np.ndarray:
        """One picture, shape (height, width, 3), uint8, top row first.

        Args:
            q: Joint angles of the solid arm [rad], shape (n,).
            ghosts: (joint angles, RGB) of translucent arms.
            traces: (points [m] of shape (m, 3), RGBA) polylines.
            overlay: (grid position: "topleft"/"bottomleft"/..., left column, right column)
                text blocks.
        """
        m, d, scn = self.model, self.data, self.scene
        d.qpos[:] = q
        _pose(m, d)
        mujoco.mjv_updateScene(
            m, d, self.option, self.perturb, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, scn
        )
        for (qg, rgb), dg in zip(ghosts, self.ghosts, strict=False):
            dg.qpos[:] = qg
            _pose(m, dg)
            first = scn.ngeom
            mujoco.mjv_addGeoms(
                m, dg, self.option, self.perturb, mujoco.mjtCatBit.mjCAT_DYNAMIC.value, scn
            )
            for i in range(first, scn.ngeom):
                scn.geoms[i].rgba[:] = (*rgb, _GHOST_ALPHA)
        for points, rgba in traces:
            if len(points) >= 2:
                self._add_polyline(points, rgba)
        con = self.context
        # Each scene has its own offscreen buffer in the one GL context: bind this one.
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, con)
        mujoco.mjr_render(self.rect, scn, con)
        for where, left, right in overlay:
            grid = getattr(mujoco.mjtGridPos, f"mjGRID_{where.upper()}")
            mujoco.mjr_overlay(
                mujoco.mjtFont.mjFONT_NORMAL, grid, self.rect, left, right, con
            )
        mujoco.mjr_readPixels(self._rgb, None, self.rect, con)
        return np.flipud(self._rgb).copy()

    def free(self) -> None:
        self.context.free()


# ---------------------------------------------------------------------------------- trials
def _as_trials(trials, robots) -> tuple[list[str], list[TrialLog], list]:
    if isinstance(trials, TrialLog):
        trials = {"": trials}
    if not isinstance(trials, Mapping):
        raise InvalidInputError(
            "trials must be a TrialLog or a mapping of label -> TrialLog, got "
            f"{type(trials).__name__}"
        )
    labels, logs = list(trials), list(trials.values())
    if not logs or not all(isinstance(log, TrialLog) for log in logs):
        raise InvalidInputError("trials must map labels to at least one TrialLog")
    robots = list(robots) if isinstance(robots, list | tuple) else [robots] * len(logs)
    if len(robots) != len(logs):
        raise InvalidInputError(f"{len(logs)} trials but {len(robots)} robots")
    for label, log, robot in zip(labels, logs, robots, strict=True):
        if log.q.shape[1] != robot.n_dof:
            raise InvalidInputError(
                f"trial {label!r} has {log.q.shape[1]} joints but {robot.name!r} has "
                f"{robot.n_dof}: render a log with the robot that made it"
            )
        if len(log.t) < 2:
            raise InvalidInputError(f"trial {label!r} has fewer than two samples")
        _check_maker(label, log, robot)
    return labels, logs, robots


def check_trials(trials, robots) -> None:
    """Check logs against their robots before any rendering (what :func:`render_frames`
    checks): each has the robot's joints and was made by it (see :func:`_check_maker`)."""
    _as_trials(trials, robots)


def _check_maker(label: str, log: TrialLog, robot) -> None:
    """A log names the robot that made it (name and card hash): another robot is refused. A log
    older than that is refused if its torque limits are not the robot's, else rendered with a
    warning that it could not be checked (docs/reliability.md)."""
    this = (robot.name, getattr(robot, "card_hash", None) or "")
    if log.robot:
        if (log.robot, log.card_hash) != this:
            raise InvalidInputError(
                f"trial {label!r} was made by {_maker(log.robot, log.card_hash)}, not by "
                f"{_maker(*this)}: render a log with the robot that made it"
            )
        return
    if not np.array_equal(log.torque_limits, robot.torque_limits):
        raise InvalidInputError(
            f"trial {label!r} names no robot (an older log) and its torque limits "
            f"{np.round(log.torque_limits, 6).tolist()} are not {robot.name!r}'s "
            f"{np.round(robot.torque_limits, 6).tolist()}: render it with the robot that made it"
        )
    warnings.warn(
        f"trial {label!r} names no robot (an older log): rendered with {robot.name!r}, whose "
        "joint count and torque limits it matches, unchecked otherwise",
        UnverifiedLogWarning,
        stacklevel=2,  # one location: shown once however often the logs are checked
    )


def _maker(name: str, card_hash: str) -> str:
    return f"{name!r}" + (f" (card {card_hash[:10]})" if card_hash else "")


def _check_video_args(fps: float, size, speed: float) -> tuple[int, int]:
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidParameterError(f"fps must be a positive number of frames per s, got {fps}")
    if not (np.isfinite(speed) and speed > 0):
        raise InvalidParameterError(f"speed must be positive (1 = real time), got {speed}")
    return check_size(size)


def check_size(size) -> tuple[int, int]:
    """(width, height) of a video panel as ints, or InvalidParameterError: even, 16-4096."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"size must be (width, height) in pixels, got {size!r}"
        ) from None
    if w < 16 or h < 16 or w % 2 or h % 2 or w > 4096 or h > 4096:
        raise InvalidParameterError(
            f"size must be even width and height in [16, 4096] pixels (H.264 needs even sizes), "
            f"got {w}x{h}"
        )
    return w, h


def _duration(log: TrialLog) -> float:
    return float(log.t[log.n_done] - log.t[0])


def frame_times(trials, *, fps: float = 30.0, speed: float = 1.0) -> np.ndarray:
    """Trial times [s] of the video frames: from 0 to the end of the longest trial, ``speed``
    trial seconds per video second (1 = real time)."""
    logs = [trials] if isinstance(trials, TrialLog) else list(dict(trials).values())
    duration = max(_duration(log) for log in logs)
    n = int(np.floor(duration * fps / speed + 1e-9)) + 1
    return np.arange(n) * (speed / fps)


def _simplify(points: np.ndarray, tol: float) -> np.ndarray:
    """Indices of a polyline's points that keep it within ``tol`` [m] (Ramer-Douglas-Peucker).

    Every line segment is one draw call for MuJoCo, so a star's straight rays are drawn with a
    few segments instead of hundreds.
    """
    n = len(points)
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg = points[b] - points[a]
        rel = points[a + 1 : b] - points[a]
        length = np.linalg.norm(seg)
        if length > 0:
            dist = np.linalg.norm(np.cross(rel, seg / length), axis=1)
        else:
            dist = np.linalg.norm(rel, axis=1)
        i = int(np.argmax(dist))
        if dist[i] > tol:
            keep[a + 1 + i] = True
            stack += [(a, a + 1 + i), (a + 1 + i, b)]
    return np.flatnonzero(keep)


class _Replay:
    """What one log shows at a time τ: the sample index, the trail, the running error."""

    def __init__(self, log: TrialLog) -> None:
        self.log = log
        self.dt = float(log.t[1] - log.t[0])
        k = log.n_done
        self.err = np.linalg.norm(log.x_ee[: k + 1] - log.x_d[: k + 1], axis=1)
        # Running RMS over samples 1..k, as TrialMetrics.ee_rms over the whole trial.
        sq = np.concatenate([[0.0], np.cumsum(self.err[1:] ** 2)])
        self.rms = np.sqrt(sq / np.maximum(np.arange(k + 1), 1))
        span = float(np.ptp(log.x_d, axis=0).max()) if len(log.x_d) else 0.0
        tol = 0.003 * max(span, 1e-3)
        self.desired = log.x_d[_simplify(log.x_d, tol)]
        self._trail_idx = _simplify(log.x_ee[: k + 1], tol)

    def index(self, tau: float) -> int:
        return int(min(round(tau / self.dt), self.log.n_done))

    def trail(self, k: int) -> np.ndarray:
        idx = self._trail_idx[: np.searchsorted(self._trail_idx, k)]
        return np.vstack([self.log.x_ee[idx], self.log.x_ee[k]])

    def status(self, k: int) -> str:
        if k >= self.log.n_done and self.log.diverged:
            return "diverged"
        return f"{self.err[k] * 1e3:.1f} mm (RMS {self.rms[k] * 1e3:.1f} mm)"


def render_frames(
    trials,
    robots,
    *,
    times: np.ndarray | None = None,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    camera: str | FreeCamera | None = None,
    speed: float = 1.0,
    layout: str = "side",
) -> Iterator[np.ndarray]:
    """The frames of a trial or a comparison, as RGB arrays (top row first).

    Args:
        trials: A :class:`TrialLog`, or a mapping label -> TrialLog (comparisons, in order).
        robots: The robot of the logs, or one robot per log.
        times: Trial times of the frames [s]; default :func:`frame_times`.
        fps: Video frames per second.
        size: (width, height) of one panel [pixels].
        camera: See :class:`TrialScene`.
        speed: Trial seconds per video second (1 = real time).
        layout: ``"side"``: one panel per trial, side by side (output width n·width);
            ``"ghost"``: one scene, the first trial's arm solid and the others translucent
            (all logs of one robot).

    Yields:
        Frames of shape (height, n_panels·width, 3), uint8.
    """
    labels, logs, robots = _as_trials(trials, robots)
    w, h = _check_video_args(fps, size, speed)
    if layout not in ("side", "ghost"):
        raise InvalidParameterError(f"layout must be 'side' or 'ghost', got {layout!r}")
    if layout == "ghost" and len({(r.name, r.n_dof) for r in robots}) > 1:
        raise InvalidParameterError(
            "a ghost comparison shows trials of one robot; use layout='side' for several robots"
        )
    if times is None:
        times = frame_times(dict(zip(labels, logs, strict=True)), fps=fps, speed=speed)
    replays = [_Replay(log) for log in logs]
    backend, ctx = _open_gl(w, h)
    scenes: list[TrialScene] = []
    try:
        if layout == "side":
            scenes = [
                TrialScene(robot, w, h, camera=camera, frame_logs=[log])
                for robot, log in zip(robots, logs, strict=True)
            ]
        else:
            scenes = [
                TrialScene(robots[0], w, h, camera=camera, frame_logs=logs, n_ghosts=len(logs) - 1)
            ]
        for tau in times:
            ks = [r.index(float(tau)) for r in replays]
            if layout == "side":
                panels = []
                for i, (scene, rep, k) in enumerate(zip(scenes, replays, ks, strict=True)):
                    title = labels[i] or robots[i].name
                    panels.append(
                        scene.draw(
                            rep.log.q[k],
                            traces=[
                                (rep.desired, _DESIRED_RGBA),
                                (rep.trail(k), (*_PALETTE[0], 1.0)),
                            ],
                            overlay=[
                                ("topleft", f"{title}\ntime\nerror",
                                 f"\n{tau:.2f} s\n{rep.status(k)}"),
                                ("bottomleft", "grey: desired star   red: end effector", ""),
                            ],
                        )
                    )
                yield np.hstack(panels) if len(panels) > 1 else panels[0]
            else:
                rows_l, rows_r = ["time"], [f"{tau:.2f} s"]
                traces = [(replays[0].desired, _DESIRED_RGBA)]
                for i, (rep, k) in enumerate(zip(replays, ks, strict=True)):
                    colour = _PALETTE[i % len(_PALETTE)]
                    traces.append((rep.trail(k), (*colour, 1.0)))
                    what = "solid" if i == 0 else "ghost"
                    rows_l.append(f"{labels[i] or f'trial {i + 1}'} ({what})")
                    rows_r.append(rep.status(k))
                ghosts = [
                    (replays[i].log.q[ks[i]], _PALETTE[i % len(_PALETTE)])
                    for i in range(1, len(replays))
                ]
                yield scenes[0].draw(
                    replays[0].log.q[ks[0]],
                    ghosts=ghosts,
                    traces=traces,
                    overlay=[
                        ("topleft", "\n".join(rows_l), "\n".join(rows_r)),
                        ("bottomleft", "grey: desired star; paths in the arms' colours", ""),
                    ],
                )
    finally:
        for scene in scenes:
            scene.free()
        ctx.free()


# ---------------------------------------------------------------------------------- files
@dataclass
class RenderInfo:
    """What a render wrote.

    path: The video file.
    n_frames: Frames written.
    size: (width, height) of the video [pixels].
    fps: Frames per second.
    backend: OpenGL backend used ("egl" or "osmesa").
    wall_time: Time spent rendering and encoding [s].
    """

    path: str
    n_frames: int
    size: tuple[int, int]
    fps: float
    backend: str
    wall_time: float


def _video_format(path: str) -> str:
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".mp4", ".gif"):
        raise InvalidParameterError(f"video path must end in .mp4 or .gif, got {path!r}")
    return ext[1:]


def _write_video(frames: Iterator[np.ndarray], path: str, fps: float) -> tuple[int, tuple]:
    fmt = _video_format(path)
    with atomic_path(path, "." + fmt) as tmp:
        try:
            return _write_mp4(frames, tmp, fps) if fmt == "mp4" else _write_gif(frames, tmp, fps)
        except OSError as exc:  # checked while the partial file still takes its space
            raise _write_error(exc, path) from None


def _write_mp4(frames: Iterator[np.ndarray], tmp: str, fps: float) -> tuple[int, tuple]:
    try:
        import imageio_ffmpeg  # optional (the render extra)
    except ImportError:
        raise RenderBackendError(
            "writing MP4 needs imageio-ffmpeg: pip install 'interrobot[render]'"
        ) from None
    n, shape, writer = 0, (0, 0), None
    for frame in frames:
        if writer is None:
            shape = (frame.shape[1], frame.shape[0])
            writer = imageio_ffmpeg.write_frames(
                tmp,
                shape,
                fps=fps,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=2,
                output_params=["-preset", "veryfast"],
                ffmpeg_log_level="quiet",  # its failures are reported in one line (_write_error)
            )
            writer.send(None)
        writer.send(np.ascontiguousarray(frame))
        n += 1
    if writer is not None:
        writer.close()
    return n, shape


def _write_gif(frames: Iterator[np.ndarray], tmp: str, fps: float) -> tuple[int, tuple]:
    from PIL import Image  # optional (the render extra)

    images = [Image.fromarray(f).quantize(colors=128) for f in frames]
    if not images:
        return 0, (0, 0)
    images[0].save(
        tmp,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(20, int(round(1000 / fps))),
        loop=0,
    )
    return len(images), images[0].size


#: Free space below which a failed video write is put down to a full disk [bytes].
FULL_DISK = 1 << 20


def _write_error(exc: OSError, path: str) -> OSError:
    """One line for a video that could not be written: ENOSPC ("No space left on device") when
    the write said so or its file system is (nearly) full, since ffmpeg only shows a broken
    pipe; else the first line of the error (imageio-ffmpeg's has its command below)."""
    folder = os.path.dirname(os.path.abspath(path))
    try:
        st = os.statvfs(folder)
        free = (st.f_bfree if os.geteuid() == 0 else st.f_bavail) * st.f_frsize
    except (OSError, AttributeError):
        free = None
    if exc.errno == errno.ENOSPC or (free is not None and free < FULL_DISK):
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), path)
    why = (exc.strerror or str(exc) or type(exc).__name__).strip().splitlines()[0]
    return OSError(exc.errno, f"writing the video failed ({why})", path)


def render_comparison(
    trials: Mapping[str, TrialLog],
    robots,
    path: str | os.PathLike,
    *,
    layout: str = "side",
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    camera: str | FreeCamera | None = None,
    speed: float = 1.0,
) -> RenderInfo:
    """Write a video (``.mp4``, or ``.gif``) of several trials, side by side or as ghosts.

    E.g. scratch vs transfer first trials (the paper's Fig. 6a as a video), or trial 1 vs the
    last trial of one run. Arguments as :func:`render_frames`; ``size`` is one panel's.

    Raises:
        RenderBackendError: No headless OpenGL (the message says what to install).
    """
    path = os.fspath(path)
    _video_format(path)
    start = time.perf_counter()
    frames = render_frames(
        trials, robots, fps=fps, size=size, camera=camera, speed=speed, layout=layout
    )
    n, shape = _write_video(frames, path, fps)
    return RenderInfo(path, n, shape, fps, _backend or "", time.perf_counter() - start)


def render_trial(
    log: TrialLog,
    robot,
    path: str | os.PathLike,
    *,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    camera: str | FreeCamera | None = None,
    speed: float = 1.0,
    label: str = "",
) -> RenderInfo:
    """Write a video (``.mp4``, or ``.gif``) of one trial, in real time by default.

    Args:
        log: The trial (from :func:`~interrobot.control.run_trial`, or ``TrialLog.load``).
        robot: The robot that made it (``load_robot(name)`` or ``Robot.from_mjcf``).
        path: Output file, ``.mp4`` or ``.gif``.
        fps: Frames per second.
        size: (width, height) [pixels], even numbers.
        camera: A camera of the model, ``"auto"``, a :class:`FreeCamera`, or ``None`` (the
            model's ``stars`` camera, else ``"auto"``).
        speed: Trial seconds per video second (1 = real time).
        label: Title in the overlay (default: the robot's name).
    """
    return render_comparison(
        {label: log}, robot, path, fps=fps, size=size, camera=camera, speed=speed
    )


def comparison_frame(
    trials,
    robots,
    path: str | os.PathLike,
    *,
    t: float | None = None,
    layout: str = "side",
    size: tuple[int, int] = (640, 480),
    camera: str | FreeCamera | None = None,
) -> str:
    """Write one frame of a trial or a comparison as a PNG (e.g. for a README).

    Args:
        t: Trial time of the frame [s]; default the end of the longest trial (the whole path).
        Others: as :func:`render_frames`.
    """
    from PIL import Image  # optional (the render extra)

    labels, logs, _ = _as_trials(trials, robots)
    if t is None:
        t = max(_duration(log) for log in logs)
    if not np.isfinite(t) or t < 0:
        raise InvalidParameterError(f"t must be a trial time >= 0 s, got {t}")
    frame = next(
        render_frames(
            dict(zip(labels, logs, strict=True)),
            robots,
            times=np.array([t]),
            size=size,
            camera=camera,
            layout=layout,
        )
    )
    path = os.fspath(path)
    with atomic_path(path, ".png") as tmp:
        Image.fromarray(frame).save(tmp, format="PNG", optimize=True)
    return path


def render_first_last(
    first: TrialLog,
    last: TrialLog,
    robot,
    path: str | os.PathLike,
    *,
    n_trials: int | None = None,
    **kwargs,
) -> RenderInfo:
    """The first and the last trial of a learning run side by side (``learn --video``).

    Args:
        first, last: Logs of trial 1 and of the last trial (``LearningResult.first_log`` and
            ``last_log``, or ``Store.first_log`` and ``Store.last_log``).
        n_trials: Number of the last trial, for its label.
        kwargs: As :func:`render_comparison` (``fps``, ``size``, ``camera``, ``layout``, ...).
    """
    last_label = f"trial {n_trials}" if n_trials else "last trial"
    return render_comparison({"trial 1": first, last_label: last}, robot, path, **kwargs)


def render_first_trials(
    logs: Mapping[str, TrialLog],
    robot,
    out_dir: str | os.PathLike,
    *,
    name: str = "E4_first_trial_paths",
    size: tuple[int, int] = (480, 360),
    camera: str | FreeCamera | None = "auto",
    **kwargs,
) -> tuple[str, str]:
    """First trials of several initialisations side by side, as ``name.mp4`` and one frame
    ``name_video.png`` (the whole paths), e.g. beside ``E4_first_trial_paths.png``.

    Args:
        logs: Label -> first-trial log (e.g. random / transfer-PA / transfer-LPA of the youbot's
            Star 2, from ``Store.first_log``), in panel order.
        robot: The robot of the logs.
        out_dir: Folder of the two files.
        name: Their name without extension.
        size, camera, kwargs: As :func:`render_comparison`; ``"auto"`` frames the star.

    Returns:
        (video path, frame path).
    """
    out_dir = os.fspath(out_dir)
    video = render_comparison(
        logs, robot, os.path.join(out_dir, name + ".mp4"), size=size, camera=camera, **kwargs
    )
    frame = comparison_frame(
        logs, robot, os.path.join(out_dir, name + "_video.png"), size=size, camera=camera
    )
    return video.path, frame
