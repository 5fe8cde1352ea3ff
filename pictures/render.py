"""Offscreen MuJoCo rendering of the complete eigenmotions (assignment task e).

The MuJoCo model of :mod:`models.mjcf` is placed *kinematically* on the linear
eigenmotion of :mod:`pictures.modeshapes` (no simulation): rear contact point at
``(x, y)``, rear frame yaw ``psi`` and lean ``phi``, steer ``delta``, wheels rolled by the
distance travelled, and the rear-frame pitch that puts the front tyre on the ground
(solved with :func:`sim.kinematics.contact_points`; it is of second order, below 1e-3 rad
in these clips). Over it the renderer draws the linear prediction in translucent green:
a stick bicycle placed by small-angle geometry (:func:`pictures.modeshapes.ghost_polylines`)
and the first-order paths of the rear and front contact points; the red dots are the
contact points of the MuJoCo model, from its exact kinematics.

The camera moves forward at the constant speed ``v`` (its look-at point is
``x = v t + ahead``); sideways it stays at the middle of the clip's lateral range, so the
reader sees the bicycle drift and turn.

Headless OpenGL
    The backend comes from ``MUJOCO_GL``, which is set to ``egl`` when this module is
    imported if it is not set already. Without a GPU, EGL runs on Mesa's software
    renderer (llvmpipe). The GL context is created here (``mujoco.egl`` /
    ``mujoco.osmesa`` / ``mujoco.glfw``), not through :class:`mujoco.Renderer`, so the
    choice does not depend on which module imported :mod:`mujoco` first. Where no
    backend works, :class:`RenderUnavailableError` says what to install.

Determinism
    Nothing here is random and the scene depends only on the inputs, so the same call
    gives the same bytes (tested on Mesa llvmpipe).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import itertools

import numpy as np

from whipple.linear.conventions import vector_to_mujoco
from whipple.linear.parameters import ParameterSet

from .modeshapes import Eigenmotion, front_contact, ghost_polylines

__all__ = [
    "INSTALL_HINT",
    "DEFAULT_SIZE",
    "RenderUnavailableError",
    "View",
    "Primitive",
    "OffscreenRenderer",
    "check_gl",
    "build_render_model",
    "eigenmotion_qpos",
    "follow_lookat",
    "overlay_primitives",
    "render_eigenmotion",
    "bicycle_mask",
    "sample_frames",
    "pitch_of",
    "movie_encoders",
    "write_movie",
]

#: What to install on Debian/Ubuntu for headless EGL rendering on Mesa.
INSTALL_HINT = "apt-get install libegl1 libegl-mesa0 libopengl0 libgl1-mesa-dri"

#: Default frame size (width, height) in pixels.
DEFAULT_SIZE = (640, 480)

_GHOST = (0.1, 0.75, 0.2, 0.45)
_GHOST_PATH = (0.1, 0.6, 0.15, 0.9)
_GHOST_FRONT = (0.35, 0.8, 0.45, 0.9)
_MJ_CONTACT = (0.85, 0.1, 0.1, 1.0)


class RenderUnavailableError(RuntimeError):
    """No usable OpenGL for offscreen rendering; the message says what to install."""


def _fail(backend: str, exc: BaseException) -> RenderUnavailableError:
    detail = " ".join(f"{type(exc).__name__}: {exc}".split())[:300]
    return RenderUnavailableError(
        f"render: no usable OpenGL for offscreen rendering (MUJOCO_GL={backend!r}; {detail}); "
        f"use MUJOCO_GL=egl and install Mesa's EGL: {INSTALL_HINT}"
    )


def _backend() -> str:
    return os.environ.get("MUJOCO_GL", "egl").strip().lower() or "egl"


def _mujoco():
    try:
        import mujoco
    except Exception as exc:  # MuJoCo raises at import for a bad or broken MUJOCO_GL
        raise _fail(_backend(), exc) from None
    return mujoco


def _gl_context(width: int, height: int):
    backend = _backend()
    _mujoco()
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        elif backend in ("glfw", "glx"):
            from mujoco.glfw import GLContext
        else:
            raise RuntimeError(f"unsupported backend {backend!r} (use egl, osmesa or glfw)")
        # A class default for ``_context``: a constructor that fails half way (OSMesa
        # without libOSMesa) leaves an object whose ``__del__`` would otherwise raise.
        safe = type("GLContext", (GLContext,), {"_context": None})
        ctx = safe(width, height)
        ctx.make_current()
    except Exception as exc:
        raise _fail(backend, exc) from None
    return ctx


@dataclass(frozen=True)
class View:
    """Free camera that follows the bicycle forward.

    Attributes
    ----------
    distance : float
        Camera distance from the look-at point (m).
    azimuth : float
        MuJoCo azimuth (deg): the camera looks along ``(cos az, sin az)`` in the ground
        plane of MuJoCo axes; 30 is from behind and to the right of the bicycle
        (the camera looks forward and to the left).
    elevation : float
        Elevation (deg), negative looking down.
    height : float
        Height of the look-at point (m).
    ahead : float
        Look-at point ahead of the rear contact's forward position ``v t`` (m).
    """

    distance: float = 3.0
    azimuth: float = 30.0
    elevation: float = -28.0
    height: float = 0.5
    ahead: float = 0.5


@dataclass(frozen=True)
class Primitive:
    """A geom drawn over the model: a capsule or line between two points, or a sphere.

    Attributes
    ----------
    kind : str
        ``capsule``, ``line`` (drawn as a GL line) or ``sphere``.
    a : ndarray (3,)
        Start point or centre (m, MuJoCo axes).
    b : ndarray (3,) or None
        End point of a capsule (m).
    radius : float
        Radius (m); for a ``line`` its width (pixels).
    rgba : tuple of float
        Colour and opacity.
    """

    kind: str
    a: np.ndarray
    b: np.ndarray | None
    radius: float
    rgba: tuple[float, float, float, float]


class OffscreenRenderer:
    """Renders RGB frames and segmentation masks of a model into memory.

    Parameters
    ----------
    model : mujoco.MjModel
        The model; its offscreen buffer size is raised to fit if needed.
    width, height : int
        Frame size (pixels).
    max_geom : int
        Room in the scene for model geoms plus overlays.

    Raises
    ------
    RenderUnavailableError
        If no OpenGL context can be made.
    ValueError
        For a bad size.
    """

    def __init__(
        self,
        model,
        width: int = DEFAULT_SIZE[0],
        height: int = DEFAULT_SIZE[1],
        max_geom: int = 4000,
    ):
        if not (16 <= width <= 4096 and 16 <= height <= 4096):
            raise ValueError(
                f"size: width and height must be 16..4096 pixels, got {width}x{height}"
            )
        mj = _mujoco()
        self._mj = mj
        self.model = model
        self.width, self.height = int(width), int(height)
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), self.width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), self.height)
        self._gl = _gl_context(self.width, self.height)
        try:
            self._con = mj.MjrContext(model, mj.mjtFontScale.mjFONTSCALE_100)
            mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        except Exception as exc:
            self._gl.free()
            raise _fail(_backend(), exc) from None
        self._max_geom = int(max_geom)
        self._scene = mj.MjvScene(model, maxgeom=self._max_geom)
        self._opt = mj.MjvOption()
        self._cam = mj.MjvCamera()
        self._cam.type = mj.mjtCamera.mjCAMERA_FREE
        self._data = mj.MjData(model)
        self._rect = mj.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.zeros((self.height, self.width, 3), dtype=np.uint8)

    def close(self) -> None:
        """Free the GL resources (also done on garbage collection)."""
        if getattr(self, "_con", None) is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
        if getattr(self, "_gl", None) is not None:
            self._gl.free()
            self._gl = None

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    def _update(self, qpos: np.ndarray, lookat: np.ndarray, view: View) -> None:
        mj = self._mj
        self._gl.make_current()
        mj.mj_resetData(self.model, self._data)
        self._data.qpos[:] = qpos
        self._data.qvel[:] = 0.0
        mj.mj_forward(self.model, self._data)
        cam = self._cam
        cam.lookat[:] = lookat
        cam.distance = view.distance
        cam.azimuth = view.azimuth
        cam.elevation = view.elevation
        # A fresh scene per frame: a reused MjvScene carries state from the previous frame
        # into the next (hundreds of pixels differ on Mesa), which would make a frame
        # depend on what was drawn before it.
        self._scene = mj.MjvScene(self.model, maxgeom=self._max_geom)
        mj.mjv_updateScene(
            self.model, self._data, self._opt, None, cam, mj.mjtCatBit.mjCAT_ALL, self._scene
        )

    def _add(self, prims: Sequence[Primitive]) -> None:
        mj = self._mj
        scn = self._scene
        eye = np.eye(3).ravel()
        camera = 0.5 * (np.asarray(scn.camera[0].pos, float) + np.asarray(scn.camera[1].pos, float))
        for prim in prims:
            if scn.ngeom >= scn.maxgeom:
                raise ValueError(f"overlay: more than {scn.maxgeom} geoms in the scene")
            g = scn.geoms[scn.ngeom]
            rgba = np.asarray(prim.rgba, dtype=np.float32)
            size = np.array([prim.radius, prim.radius, prim.radius])
            if prim.kind == "line":
                mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_LINE, size, np.zeros(3), eye, rgba)
                mj.mjv_connector(
                    g,
                    mj.mjtGeom.mjGEOM_LINE,
                    prim.radius,
                    np.asarray(prim.a, float),
                    np.asarray(prim.b, float),
                )
            elif prim.kind == "sphere":
                mj.mjv_initGeom(
                    g, mj.mjtGeom.mjGEOM_SPHERE, size, np.asarray(prim.a, float), eye, rgba
                )
            else:
                mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_CAPSULE, size, np.zeros(3), eye, rgba)
                mj.mjv_connector(
                    g,
                    mj.mjtGeom.mjGEOM_CAPSULE,
                    prim.radius,
                    np.asarray(prim.a, float),
                    np.asarray(prim.b, float),
                )
            # mjv_initGeom leaves these fields as they were in the (reused or freshly
            # allocated) scene memory; left so, the transparency and depth order of the
            # ghost change from frame to frame (measured: ~16 pixels in 1 of ~100 frames).
            g.category = mj.mjtCatBit.mjCAT_DECOR
            g.transparent = int(rgba[3] < 1.0)
            g.objtype = mj.mjtObj.mjOBJ_UNKNOWN
            g.objid = -1
            g.segid = -1
            g.camdist = float(np.linalg.norm(np.asarray(g.pos, float) - camera))
            scn.ngeom += 1

    def render(
        self,
        qpos: np.ndarray,
        lookat: np.ndarray,
        view: View = View(),
        overlay: Sequence[Primitive] = (),
        text: tuple[str, str] | None = None,
    ) -> np.ndarray:
        """One RGB frame.

        Parameters
        ----------
        qpos : ndarray (nq,)
            Configuration of the model.
        lookat : ndarray (3,)
            Camera look-at point (m, MuJoCo axes).
        view : View
            Camera distance and angles.
        overlay : sequence of Primitive
            Extra geoms (the linear prediction).
        text : (str, str), optional
            Two columns of text for the top-left corner (MuJoCo's overlay font).

        Returns
        -------
        ndarray, shape (height, width, 3), uint8
        """
        mj = self._mj
        self._update(qpos, lookat, view)
        self._add(overlay)
        self._scene.flags[mj.mjtRndFlag.mjRND_SEGMENT] = 0
        self._scene.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = 0
        mj.mjr_render(self._rect, self._scene, self._con)
        if text is not None:
            mj.mjr_overlay(
                mj.mjtFont.mjFONT_NORMAL,
                mj.mjtGridPos.mjGRID_TOPLEFT,
                self._rect,
                text[0],
                text[1],
                self._con,
            )
        mj.mjr_readPixels(self._rgb, None, self._rect, self._con)
        return np.flipud(self._rgb).copy()

    def segment(self, qpos: np.ndarray, lookat: np.ndarray, view: View = View()) -> np.ndarray:
        """Model geom id seen at each pixel (-1 for none), without overlays.

        Returns
        -------
        ndarray, shape (height, width), int
        """
        mj = self._mj
        self._update(qpos, lookat, view)
        scn = self._scene
        scn.flags[mj.mjtRndFlag.mjRND_SEGMENT] = 1
        scn.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mj.mjr_render(self._rect, scn, self._con)
            mj.mjr_readPixels(self._rgb, None, self._rect, self._con)
        finally:
            scn.flags[mj.mjtRndFlag.mjRND_SEGMENT] = 0
            scn.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = 0
        px = np.flipud(self._rgb).astype(np.int64)
        seg = px[..., 0] + (px[..., 1] << 8) + (px[..., 2] << 16) - 1
        lut = np.full(scn.ngeom + 1, -1, dtype=np.int64)
        for i in range(scn.ngeom):
            g = scn.geoms[i]
            if g.objtype == mj.mjtObj.mjOBJ_GEOM:
                lut[i] = g.objid
        seg = np.where((seg >= 0) & (seg < scn.ngeom), seg, scn.ngeom)
        return lut[seg]


def check_gl(width: int = 32, height: int = 32) -> str:
    """Make (and free) a GL context; return the backend name.

    Raises
    ------
    RenderUnavailableError
        With what to install, if offscreen OpenGL does not work.
    """
    _gl_context(width, height).free()
    return _backend()


def build_render_model(p: ParameterSet):
    """The MuJoCo model of :func:`models.mjcf.build_model` (profile ``fast``) for drawing.

    Raises
    ------
    RenderUnavailableError
        If MuJoCo cannot be imported because of the OpenGL setting.
    """
    _mujoco()
    from whipple.models.mjcf import build_model

    model = build_model(p, "fast")
    # Brighter headlight than the model's default, for software-rendered stills.
    model.vis.headlight.ambient[:] = 0.45
    model.vis.headlight.diffuse[:] = 0.55
    return model


def bicycle_mask(model, seg: np.ndarray) -> np.ndarray:
    """Pixels of a segmentation (:meth:`OffscreenRenderer.segment`) showing the bicycle."""
    body = np.append(np.asarray(model.geom_bodyid), 0)
    return body[np.where(seg >= 0, seg, model.ngeom)] > 0


def _rotation(yaw_mj: np.ndarray, roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """``Rz(yaw) Rx(roll) Ry(pitch)`` (MuJoCo axes), shape (n, 3, 3)."""
    cz, sz = np.cos(yaw_mj), np.sin(yaw_mj)
    cx, sx = np.cos(roll), np.sin(roll)
    cy, sy = np.cos(pitch), np.sin(pitch)
    o, z = np.ones_like(cz), np.zeros_like(cz)
    rz = np.stack(
        [np.stack([cz, -sz, z], -1), np.stack([sz, cz, z], -1), np.stack([z, z, o], -1)], -2
    )
    rx = np.stack(
        [np.stack([o, z, z], -1), np.stack([z, cx, -sx], -1), np.stack([z, sx, cx], -1)], -2
    )
    ry = np.stack(
        [np.stack([cy, z, sy], -1), np.stack([z, o, z], -1), np.stack([-sy, z, cy], -1)], -2
    )
    return rz @ rx @ ry


def _quat(rot: np.ndarray) -> np.ndarray:
    mj = _mujoco()
    out = np.zeros((rot.shape[0], 4))
    for i, r in enumerate(rot):
        mj.mju_mat2Quat(out[i], np.ascontiguousarray(r).ravel())
    return out


def eigenmotion_qpos(model, motion: Eigenmotion, pitch: bool = True) -> np.ndarray:
    """Configurations of the MuJoCo model along a linear eigenmotion.

    Parameters
    ----------
    model : mujoco.MjModel
        Model of :func:`build_render_model`.
    motion : Eigenmotion
        The linear motion (Meijaard axes).
    pitch : bool
        Solve the rear-frame pitch for the front tyre to touch the ground (else 0, the
        linear value).

    Returns
    -------
    ndarray, shape (n, nq)
        ``qpos`` per sample: rear contact at ``(x, -y, 0)`` in MuJoCo axes, orientation
        ``Rz(-psi) Rx(phi) Ry(pitch)``, steer ``delta``, wheel angles ``x / r``.
    """
    from whipple.sim.kinematics import Geometry, contact_points

    g = Geometry.from_model(model)
    n = len(motion)
    yaw, roll = -motion.psi, motion.phi
    contact = np.stack([motion.x, -motion.y, np.zeros(n)], -1)
    f = g.qadr["rear_frame"]

    def qpos_at(theta: np.ndarray) -> np.ndarray:
        rot = _rotation(yaw, roll, theta)
        axle = np.einsum("nij,j->ni", rot, g.rear_axle)
        down = np.array([0.0, 0.0, -1.0]) + axle[:, 2:3] * axle
        down /= np.linalg.norm(down, axis=-1, keepdims=True)
        q = np.zeros((n, model.nq))
        q[:, f : f + 3] = contact - g.r_rear * down
        q[:, f + 3 : f + 7] = _quat(rot)
        q[:, g.qadr["steer"]] = motion.delta
        q[:, g.qadr["rear_wheel"]] = motion.x / g.r_rear
        q[:, g.qadr["front_wheel"]] = motion.x / g.r_front
        return q

    theta = np.zeros(n)
    if pitch:
        h = 1e-6
        for _ in range(20):
            z0 = contact_points(g, qpos_at(theta))[1][:, 2]
            if np.max(np.abs(z0)) < 1e-12:
                break
            z1 = contact_points(g, qpos_at(theta + h))[1][:, 2]
            theta = theta - z0 * h / (z1 - z0)
    return qpos_at(theta)


def follow_lookat(motion: Eigenmotion, view: View = View()) -> np.ndarray:
    """Camera look-at points moving forward at the constant speed ``v`` (m, MuJoCo axes).

    Returns
    -------
    ndarray, shape (n, 3)
        ``(v t + ahead, -(min y + max y) / 2, height)``: forward with the bicycle's speed,
        sideways fixed at the middle of the lateral range of the clip.
    """
    n = len(motion)
    y_mid = -0.5 * (float(np.min(motion.y)) + float(np.max(motion.y)))
    return np.stack(
        [motion.speed * motion.t + view.ahead, np.full(n, y_mid), np.full(n, view.height)], -1
    )


def _polyline(
    points: np.ndarray, radius: float, rgba, step: int = 1, kind: str = "line"
) -> list[Primitive]:
    pts = points[::step]
    if step > 1 and len(points) and not np.array_equal(pts[-1], points[-1]):
        pts = np.vstack([pts, points[-1:]])
    return [Primitive(kind, a, b, radius, rgba) for a, b in itertools.pairwise(pts)]


def overlay_primitives(
    p: ParameterSet, motion: Eigenmotion, qpos: np.ndarray, model, k: int
) -> list[Primitive]:
    """Linear prediction and MuJoCo contact trail to draw over frame ``k``.

    Parameters
    ----------
    p : ParameterSet
    motion : Eigenmotion
    qpos : ndarray (n, nq)
        From :func:`eigenmotion_qpos`.
    model : mujoco.MjModel
    k : int
        Frame index.

    Returns
    -------
    list of Primitive
        Green: the linear ghost bicycle at ``t_k`` and the linear rear (dark) and front
        (light) contact paths of the whole clip. Red: the MuJoCo model's rear and front
        contact points at the samples up to ``t_k``.
    """
    from whipple.sim.kinematics import Geometry, contact_points

    prims: list[Primitive] = []
    lift = np.array([0.0, 0.0, 0.004])
    n = len(motion)
    step = max(1, n // 60)
    rear = vector_to_mujoco(np.stack([motion.x, motion.y, np.zeros(n)], -1)) + lift
    xf, yf = front_contact(p, motion)
    front = vector_to_mujoco(np.stack([xf, yf, np.zeros(n)], -1)) + lift
    prims += _polyline(rear, 3.0, _GHOST_PATH, step)
    prims += _polyline(front, 2.0, _GHOST_FRONT, step)
    sl = slice(k, k + 1)
    for line in ghost_polylines(
        p, motion.phi[sl], motion.delta[sl], motion.psi[sl], motion.x[sl], motion.y[sl]
    ):
        prims += _polyline(vector_to_mujoco(line[0]), 4.0, _GHOST)
    g = Geometry.from_model(model)
    mr, mf = contact_points(g, qpos[: k + 1 : max(1, n // 25)])
    for pt in (*mr, *mf):
        prims.append(Primitive("sphere", pt + lift, None, 0.014, _MJ_CONTACT))
    return prims


def _caption(p: ParameterSet, motion: Eigenmotion, k: int) -> tuple[str, str]:
    s = motion.shape.eigenvalue
    lam = f"{s.real:+.3f} {s.imag:+.3f}i" if s.imag else f"{s.real:+.3f}"
    left = "bicycle\nspeed\nmode\neigenvalue\ntime"
    right = f"{p.name}\n{motion.speed:g} m/s\n{motion.shape.mode}\n{lam} 1/s\n{motion.t[k]:.2f} s"
    return left, right


def render_eigenmotion(
    p: ParameterSet,
    motion: Eigenmotion,
    frames: Sequence[int] | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
    view: View = View(),
    ghost: bool = True,
    text: bool = True,
    model=None,
    renderer: OffscreenRenderer | None = None,
) -> np.ndarray:
    """Render frames of a complete eigenmotion.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    motion : Eigenmotion
        From :func:`pictures.modeshapes.complete_eigenmotion`.
    frames : sequence of int, optional
        Sample indices to render; default all.
    size : (int, int)
        Width and height (pixels).
    view : View
        Camera.
    ghost : bool
        Draw the linear prediction and the contact trail.
    text : bool
        Caption in the top-left corner.
    model : mujoco.MjModel, optional
        Default :func:`build_render_model`.
    renderer : OffscreenRenderer, optional
        Reused if given (must match ``size`` and ``model``).

    Returns
    -------
    ndarray, shape (n_frames, height, width, 3), uint8

    Raises
    ------
    RenderUnavailableError
        Without usable OpenGL.
    """
    if model is None:
        model = renderer.model if renderer is not None else build_render_model(p)
    qpos = eigenmotion_qpos(model, motion)
    lookat = follow_lookat(motion, view)
    idx = range(len(motion)) if frames is None else [int(k) for k in frames]
    own = renderer is None
    r = OffscreenRenderer(model, *size) if own else renderer
    try:
        out = []
        for k in idx:
            prims = overlay_primitives(p, motion, qpos, model, k) if ghost else ()
            cap = _caption(p, motion, k) if text else None
            out.append(r.render(qpos[k], lookat[k], view, prims, cap))
    finally:
        if own:
            r.close()
    return np.stack(out) if out else np.zeros((0, size[1], size[0], 3), np.uint8)


def sample_frames(n: int, count: int) -> list[int]:
    """``count`` indices spread evenly over ``0 .. n-1`` (first and last included)."""
    if count <= 1:
        return [0]
    return sorted({round(i * (n - 1) / (count - 1)) for i in range(count)})


def pitch_of(qpos: np.ndarray) -> np.ndarray:
    """Rear-frame pitch (rad, the ``Ry`` angle) of configurations from :func:`eigenmotion_qpos`.

    From the third row ``(-cos(roll) sin(pitch), sin(roll), cos(roll) cos(pitch))`` of
    ``Rz Rx Ry``. Assumes the free joint's quaternion at ``qpos[:, 3:7]``.
    """
    from whipple.sim.kinematics import quat_to_mat

    rot = quat_to_mat(np.atleast_2d(qpos)[:, 3:7])
    return np.arctan2(-rot[:, 2, 0], rot[:, 2, 2])


def movie_encoders() -> dict[str, str]:
    """Movie formats that can be written here, with the encoder of each.

    Returns
    -------
    dict of str to str
        ``gif`` if Pillow is installed (it comes with Matplotlib), ``mp4`` if an
        ``ffmpeg`` executable is on ``PATH``.
    """
    import shutil

    out = {}
    try:
        import PIL  # noqa: F401
    except ImportError:
        pass
    else:
        out["gif"] = "Pillow"
    exe = shutil.which("ffmpeg")
    if exe:
        out["mp4"] = f"ffmpeg ({exe}, libx264)"
    return out


def write_movie(path, frames: np.ndarray, fps: float = 25.0) -> str:
    """Write frames as an animated GIF (Pillow) or an MP4 (ffmpeg), by the file suffix.

    Parameters
    ----------
    path : str or Path
        ``.gif`` or ``.mp4`` file.
    frames : ndarray, shape (n, height, width, 3), uint8
    fps : float
        Frames per second (1/s).

    Returns
    -------
    str
        The encoder used.

    Raises
    ------
    ValueError
        For another suffix, no frames, or a format with no encoder here (``movie: ...``).
    """
    import subprocess
    from pathlib import Path

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    enc = movie_encoders()
    if fmt not in ("gif", "mp4"):
        raise ValueError(f"movie: format must be gif or mp4, got {path.name!r}")
    if fmt not in enc:
        have = ", ".join(enc) or "none"
        raise ValueError(f"movie: no {fmt} encoder here (available: {have})")
    frames = np.asarray(frames, dtype=np.uint8)
    if frames.ndim != 4 or frames.shape[0] == 0 or frames.shape[-1] != 3:
        raise ValueError(f"movie: need frames of shape (n, h, w, 3), got {frames.shape}")
    if fmt == "gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(
            path,
            save_all=True,
            append_images=imgs[1:],
            duration=round(1000.0 / fps),
            loop=0,
            optimize=False,
        )
        return enc["gif"]
    _, h, w, _ = frames.shape
    cmd = [
        "ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264",
        "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(path),
    ]  # fmt: skip
    res = subprocess.run(cmd, input=frames.tobytes(), capture_output=True, check=False)
    if res.returncode != 0:
        msg = " ".join(res.stderr.decode(errors="replace").split())[:200]
        raise ValueError(f"movie: ffmpeg failed for {path.name!r} ({msg})")
    return enc["mp4"]
