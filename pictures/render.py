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

from whipple.errors import InputError, RunError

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
    "render_mjcf",
    "strobe_indices",
    "carried_forward",
    "STROBE_ALPHA",
    "bicycle_mask",
    "sample_frames",
    "SHEET_VIEWS",
    "SHEET_PINNED",
    "SHEET_MAX_ANGLE",
    "SHEET_MAX_YAW",
    "SHEET_MAX_LATERAL",
    "SHEET_CAPSIZE_CLIP",
    "sheet_motion",
    "sheet_frames",
    "render_sheet_still",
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

#: Opacities of the strobe poses, most recent first.
STROBE_ALPHA = (0.45, 0.35, 0.26, 0.18)


class RenderUnavailableError(RunError):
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
            raise RenderUnavailableError(
                f"unsupported backend {backend!r} (use egl, osmesa or glfw)"
            )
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
    follow : float
        How far the look-at point follows the bicycle sideways: 0 keeps it at the middle
        of the clip's lateral range (the bicycle drifts across the frame), 1 keeps the
        bicycle centred (the drift is seen only in the ground trail).
    """

    distance: float = 2.6
    azimuth: float = 22.0
    elevation: float = -18.0
    height: float = 0.55
    ahead: float = 0.45
    follow: float = 0.6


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
            raise InputError(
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
        self._ghost_data = mj.MjData(model)
        self._perturb = mj.MjvPerturb()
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

    def _add_strobe(self, strobe: Sequence[tuple[np.ndarray, float]]) -> None:
        """Add the moving bodies at other configurations, faded to the given opacity."""
        mj = self._mj
        scn = self._scene
        d = self._ghost_data
        for qpos, alpha in strobe:
            mj.mj_resetData(self.model, d)
            d.qpos[:] = qpos
            mj.mj_kinematics(self.model, d)
            n0 = scn.ngeom
            mj.mjv_addGeoms(
                self.model, d, self._opt, self._perturb, mj.mjtCatBit.mjCAT_DYNAMIC, scn
            )
            for i in range(n0, scn.ngeom):
                g = scn.geoms[i]
                rgba = np.asarray(g.rgba, dtype=np.float32).copy()
                rgba[3] *= float(alpha)
                g.rgba[:] = rgba
                g.transparent = 1
                g.segid = -1

    def _add(self, prims: Sequence[Primitive]) -> None:
        mj = self._mj
        scn = self._scene
        eye = np.eye(3).ravel()
        camera = 0.5 * (np.asarray(scn.camera[0].pos, float) + np.asarray(scn.camera[1].pos, float))
        for prim in prims:
            if scn.ngeom >= scn.maxgeom:
                raise InputError(f"overlay: more than {scn.maxgeom} geoms in the scene")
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
        strobe: Sequence[tuple[np.ndarray, float]] = (),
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
        strobe : sequence of (ndarray (nq,), float)
            Other configurations of the bicycle drawn into the same frame, each with its
            opacity (0-1): a strobe of earlier poses.

        Returns
        -------
        ndarray, shape (height, width, 3), uint8
        """
        mj = self._mj
        self._update(qpos, lookat, view)
        self._add_strobe(strobe)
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

        Parameters
        ----------
        qpos : ndarray
            The model's positions to draw.
        lookat : ndarray, shape (3,)
            Point the camera looks at (m).
        view : View
            The camera's distance, angles and offsets.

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

    Parameters
    ----------
    width, height : int
        Size of the test context (pixels).

    Raises
    ------
    RenderUnavailableError
        With what to install, if offscreen OpenGL does not work.
    """
    _gl_context(width, height).free()
    return _backend()


#: Colours of the drawn bicycle (visual geoms of the render copy only).
FRAME_RGBA = "0.86 0.24 0.14 1"
FORK_RGBA = "0.2 0.42 0.85 1"
TYRE_RGBA = "0.1 0.1 0.1 1"
RIM_RGBA = "0.82 0.82 0.85 1"
SPOKE_RGBA = "0.62 0.62 0.66 1"
COM_RGBA = "1 0.82 0.1 1"

#: Geoms of the physics model hidden in the render copy (drawn anew as tubes and rings).
_HIDDEN = (
    "rear_frame_tube",
    "seat_tube",
    "fork",
    "handlebar",
    "rear_tyre",
    "front_tyre",
    "rear_tyre_visual",
    "front_tyre_visual",
    "rear_spoke",
    "front_spoke",
)

#: MuJoCo geom group of the added visual geoms (and group 3, hidden by default, of the
#: physics model's geoms they replace).
VISUAL_GROUP = 2
HIDDEN_GROUP = 3


def _fromto(a, b) -> str:
    return " ".join(repr(float(x)) for x in (*a, *b))


def _tube(parent, a, b, radius: float, rgba: str, name: str | None = None) -> None:
    import xml.etree.ElementTree as ET

    attrs = {
        "type": "capsule",
        "size": repr(float(radius)),
        "fromto": _fromto(a, b),
        "rgba": rgba,
        "contype": "0",
        "conaffinity": "0",
        "group": str(VISUAL_GROUP),
        "mass": "0",
    }
    if name:
        attrs["name"] = name
    ET.SubElement(parent, "geom", attrs)


def _wheel(body, r: float, n: int = 24, spokes: int = 8) -> None:
    """Tyre ring, rim ring and spokes in the wheel's x-z plane (hub at the origin)."""
    ang = 2.0 * np.pi * np.arange(n + 1) / n
    tyre_r, rim_r = 0.02, 0.007
    ring = np.stack([np.cos(ang), np.zeros_like(ang), np.sin(ang)], -1)
    for k in range(n):
        _tube(body, (r - tyre_r) * ring[k], (r - tyre_r) * ring[k + 1], tyre_r, TYRE_RGBA)
        rr = r - 2 * tyre_r - rim_r
        _tube(body, rr * ring[k], rr * ring[k + 1], rim_r, RIM_RGBA)
    for k in range(spokes):
        t = 2.0 * np.pi * (k + 0.5) / spokes
        side = 0.025 if k % 2 else -0.025
        tip = (r - 2 * 0.02 - 0.007) * np.array([np.cos(t), 0.0, np.sin(t)])
        _tube(body, (0.0, side, 0.0), tip, 0.0025, SPOKE_RGBA)
    _tube(body, (0.0, -0.04, 0.0), (0.0, 0.04, 0.0), 0.022, RIM_RGBA)


def _vec3(text: str) -> np.ndarray:
    return np.array([float(x) for x in text.split()])


def render_mjcf(p: ParameterSet) -> str:
    """MJCF of the render copy: the physics model with a drawn frame, fork and wheels.

    The physics model of :func:`models.mjcf.build_mjcf` (profile ``fast``) draws the
    bicycle as thin lines and flat discs. This copy adds *visual-only* geoms (no contact:
    ``contype = conaffinity = 0``; no mass: the model's inertias are explicit; group
    :data:`VISUAL_GROUP`): a diamond frame (chain and seat stays, seat, top, down and head
    tubes, saddle) on the rear frame, fork blades, crown, stem and handlebar on the front
    frame, and tyre, rim and spokes on each wheel, placed from the model's own hub
    positions and steer axis (the frame tubes between them are schematic: a bottom
    bracket 0.27 m above the ground at 0.4 w and a 73° seat tube); it hides the line
    geoms they replace (group :data:`HIDDEN_GROUP`, not drawn); and it lights the scene
    brighter: a light ground and a sky (the headlight is raised in
    :func:`build_render_model`). Bodies,
    joints, inertias and the tyre geoms are unchanged, so :mod:`sim.kinematics` reads the
    same geometry from it.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    """
    import xml.etree.ElementTree as ET

    from whipple.models.mjcf import build_mjcf

    q = p.values
    root = ET.fromstring(build_mjcf(p, "fast", warn=False))
    geoms = {g.get("name"): g for g in root.iter("geom") if g.get("name")}
    bodies = {b.get("name"): b for b in root.iter("body")}
    for name in _HIDDEN:
        geoms[name].set("group", str(HIDDEN_GROUP))
    for name in ("rear_frame_com", "front_frame_com"):  # mass centres: yellow, not frame red
        geoms[name].set("rgba", COM_RGBA)
    # The model's default geom colour (dark blue-grey) overrides the ground's material
    # colour and darkens the checker; white lets the texture show as it is.
    geoms["ground"].set("rgba", "1 1 1 1")
    # Steer axis and hubs, as the physics model has them.
    rear, front = bodies["rear_frame"], bodies["front_frame"]
    front_pos = _vec3(front.get("pos"))  # front hub in rear-frame coordinates
    joint = front.find("joint")
    anchor = _vec3(joint.get("pos"))  # on the steer axis, front-frame coordinates
    down = _vec3(joint.get("axis"))
    up = -down / np.linalg.norm(down)
    rr, rf, w = float(q["rR"]), float(q["rF"]), float(q["w"])
    # Front frame: fork blades from the hub to the crown, steerer, stem and handlebar.
    crown = anchor + 0.1 * up
    top_height = max(2.0 * rf + 0.1, -float(q["zH"]) + 0.1, 0.75)  # above the ground
    t_top = (top_height - rf - anchor[2]) / up[2]
    top = anchor + t_top * up
    side = np.array([0.0, 0.05, 0.0])
    for sgn in (1.0, -1.0):
        _tube(front, sgn * side, crown + sgn * side, 0.013, FORK_RGBA)
    _tube(front, crown + side, crown - side, 0.016, FORK_RGBA)
    stem = top + np.array([0.07, 0.0, 0.05])
    _tube(front, top - 0.02 * up, stem, 0.015, FORK_RGBA)
    bar = np.array([0.0, 0.25, 0.0])
    _tube(front, stem + bar, stem - bar, 0.013, FORK_RGBA, name="bar")
    for sgn in (1.0, -1.0):
        _tube(front, stem + sgn * 0.8 * bar, stem + sgn * bar, 0.018, TYRE_RGBA)
    # Rear frame (origin at the rear hub): a diamond frame reaching the head tube.
    head_low, head_top = front_pos + crown + 0.02 * up, front_pos + top - 0.03 * up
    bracket = np.array([0.4 * w, 0.0, 0.27 - rr])
    seat_dir = np.array([-np.cos(np.radians(73.0)), 0.0, np.sin(np.radians(73.0))])
    seat = bracket + seat_dir * (head_top[2] - bracket[2]) / seat_dir[2]
    frame = 0.02
    _tube(rear, head_low, front_pos + top, 0.026, FRAME_RGBA, name="head_tube")
    _tube(rear, seat, head_top, frame, FRAME_RGBA, name="top_tube")
    _tube(rear, bracket, head_low + 0.03 * up, 0.024, FRAME_RGBA, name="down_tube")
    _tube(rear, bracket, seat + 0.08 * seat_dir, frame, FRAME_RGBA, name="seat_tube_drawn")
    for sgn in (1.0, -1.0):
        _tube(rear, sgn * side, bracket + 0.5 * sgn * side, 0.012, FRAME_RGBA)
        _tube(rear, sgn * side, seat + 0.5 * sgn * side, 0.012, FRAME_RGBA)
    saddle = seat + 0.14 * seat_dir
    _tube(rear, saddle - np.array([0.1, 0, 0]), saddle + np.array([0.1, 0, 0]), 0.03,
          "0.15 0.15 0.15 1")  # fmt: skip
    _tube(rear, bracket - side, bracket + side, 0.03, RIM_RGBA)
    _wheel(bodies["rear_wheel"], rr)
    _wheel(bodies["front_wheel"], rf)
    # Brighter scene: light checker ground, a sky gradient.
    for tex in root.iter("texture"):
        if tex.get("name") == "grid":
            tex.set("rgb1", "0.6 0.62 0.6")
            tex.set("rgb2", "0.46 0.48 0.46")
    for mat in root.iter("material"):
        if mat.get("name") == "grid":
            mat.set("emission", "0")
            mat.set("specular", "0")
            mat.set("reflectance", "0")
    asset = root.find("asset")
    ET.SubElement(asset, "texture", {"name": "sky", "type": "skybox", "builtin": "gradient",
                                     "rgb1": "0.75 0.86 0.97", "rgb2": "1 1 1",
                                     "width": "64", "height": "64"})  # fmt: skip
    return ET.tostring(root, encoding="unicode")


def build_render_model(p: ParameterSet):
    """The render copy of the MuJoCo model (:func:`render_mjcf`), compiled.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.

    Raises
    ------
    RenderUnavailableError
        If MuJoCo cannot be imported because of the OpenGL setting.
    """
    mj = _mujoco()
    model = mj.MjModel.from_xml_string(render_mjcf(p))
    # Brighter headlight than the model's default, for software-rendered stills.
    model.vis.headlight.ambient[:] = 0.55
    model.vis.headlight.diffuse[:] = 0.6
    model.vis.headlight.specular[:] = 0.1
    return model


def bicycle_mask(model, seg: np.ndarray) -> np.ndarray:
    """Pixels of a segmentation (:meth:`OffscreenRenderer.segment`) showing the bicycle.

    Parameters
    ----------
    model : mujoco.MjModel
        The render model.
    seg : ndarray
        Geom id at each pixel, from :meth:`OffscreenRenderer.segment`.
    """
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

    Parameters
    ----------
    motion : Eigenmotion
        The linear eigenmotion.
    view : View
        The camera's distance, angles and offsets (m, deg).

    Returns
    -------
    ndarray, shape (n, 3)
        ``(v t + ahead, -(y_mid + follow (y - y_mid)), height)`` with ``y_mid`` the middle
        of the clip's lateral range: forward with the bicycle's speed, sideways part of
        the way after it (:attr:`View.follow`), so that a close camera keeps the whole
        bicycle in the frame and the drift still shows.
    """
    n = len(motion)
    y_mid = 0.5 * (float(np.min(motion.y)) + float(np.max(motion.y)))
    y = y_mid + view.follow * (np.asarray(motion.y, dtype=float) - y_mid)
    return np.stack([motion.speed * motion.t + view.ahead, -y, np.full(n, view.height)], -1)


def _polyline(
    points: np.ndarray, radius: float, rgba, step: int = 1, kind: str = "line"
) -> list[Primitive]:
    pts = points[::step]
    if step > 1 and len(points) and not np.array_equal(pts[-1], points[-1]):
        pts = np.vstack([pts, points[-1:]])
    return [Primitive(kind, a, b, radius, rgba) for a, b in itertools.pairwise(pts)]


def overlay_primitives(
    p: ParameterSet,
    motion: Eigenmotion,
    qpos: np.ndarray,
    model,
    k: int,
    trail_to: int | None = None,
) -> list[Primitive]:
    """Linear prediction and the MuJoCo contact trail to draw over frame ``k``.

    Parameters
    ----------
    p : ParameterSet
    motion : Eigenmotion
    qpos : ndarray (n, nq)
        From :func:`eigenmotion_qpos`.
    model : mujoco.MjModel
    k : int
        Frame index.
    trail_to : int, optional
        Last sample of the red trail (default ``k``; the contact sheet draws the whole
        clip's track).

    Returns
    -------
    list of Primitive
        Green: the linear ghost bicycle at ``t_k`` and the linear rear (dark) and front
        (light) contact paths of the whole clip. Red: the trail of the MuJoCo model's rear
        contact up to ``t_k`` (a line) and its front contact points (dots).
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
    # The MuJoCo rear contact's trail up to t_k (a red line on the ground, over the green
    # prediction it follows) and its front contact as dots.
    end = k if trail_to is None else int(trail_to)
    mr, _ = contact_points(g, qpos[: end + 1])
    if end > 0:
        prims += _polyline(mr + lift, 0.011, _MJ_CONTACT, step, kind="capsule")
    _, mf = contact_points(g, qpos[: end + 1 : max(1, n // 25)])
    for pt in mf:
        prims.append(Primitive("sphere", pt + lift, None, 0.014, _MJ_CONTACT))
    return prims


def carried_forward(model, motion: Eigenmotion, qpos: np.ndarray, index, k: int) -> np.ndarray:
    """Configurations of samples ``index`` moved forward by ``v (t_k - t_j)``.

    They are the poses seen from a frame that moves straight ahead with the bicycle's
    speed (the strobe): what stays is the eigenmotion itself, the lean, steer, yaw and
    sideways drift.

    Parameters
    ----------
    model : mujoco.MjModel
        The render model.
    motion : Eigenmotion
        The linear eigenmotion.
    qpos : ndarray, shape (n, nq)
        Its configurations.
    index : sequence of int
        The samples to move.
    k : int
        The sample of the frame drawn.
    """
    mj = _mujoco()
    f = int(model.jnt_qposadr[mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, "rear_frame")])
    out = np.array(qpos, dtype=float, copy=True)
    t = np.asarray(motion.t)
    out[:, f] += motion.speed * (t[k] - t[np.asarray(index)])
    return out


def strobe_indices(n: int, k: int, count: int = len(STROBE_ALPHA)) -> list[int]:
    """Samples of the strobe poses drawn with frame ``k`` (of a clip of ``n`` samples).

    ``count`` earlier samples spread over the motion so far, most recent first: at
    ``k - j k / (count + 1)`` for ``j = 1 .. count`` (rounded; repeats and ``k`` itself
    dropped). A still thus shows the history of the motion up to its instant: the large
    early poses of a decaying mode, the small early poses of a growing one; the spacing
    ``k / 5`` does not divide a weave clip's two periods, so the poses fall at different
    phases of the swing.

    Parameters
    ----------
    n : int
        Number of samples of the clip.
    k : int
        The frame drawn.
    count : int
        Number of strobe poses.
    """
    if k <= 0 or count <= 0:
        return []
    k = min(int(k), n - 1)
    out: list[int] = []
    for j in range(1, count + 1):
        i = round(k - j * k / (count + 1))
        if 0 <= i < k and i not in out:
            out.append(i)
    return out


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
    strobe: int | None = None,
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
    strobe : int, optional
        Earlier poses of the MuJoCo bicycle drawn faded into each frame
        (:func:`strobe_indices`: spread over the motion up to the frame; opacities
        :data:`STROBE_ALPHA`), carried forward to the
        bicycle's present position (:func:`carried_forward`). Default: 4 for stills
        (``frames`` given), none for a whole clip (a movie shows the motion itself).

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
    n_strobe = (len(STROBE_ALPHA) if frames is not None else 0) if strobe is None else strobe
    try:
        out = []
        for k in idx:
            prims = overlay_primitives(p, motion, qpos, model, k) if ghost else ()
            cap = _caption(p, motion, k) if text else None
            back = strobe_indices(len(motion), k, min(n_strobe, len(STROBE_ALPHA)))
            moved = carried_forward(model, motion, qpos[back], back, k) if back else []
            poses = list(zip(moved, STROBE_ALPHA, strict=False))
            out.append(r.render(qpos[k], lookat[k], view, prims, cap, poses))
    finally:
        if own:
            r.close()
    return np.stack(out) if out else np.zeros((0, size[1], size[0], 3), np.uint8)


#: Cameras of the contact sheet, per mode (name, view): each shows what moves. The weave
#: (lean and steer together, a sinuous track) from behind and above; the capsize (nearly
#: pure lean) from straight behind, low; the castor (nearly pure steer) from above.
SHEET_VIEWS: dict[str, tuple[str, View]] = {
    "weave": (
        "from behind and above",
        View(distance=3.6, azimuth=0.0, elevation=-45.0, height=0.3, ahead=0.6, follow=0.8),
    ),
    "capsize": (
        "from behind",
        View(distance=2.5, azimuth=0.0, elevation=-14.0, height=0.5, ahead=0.5, follow=1.0),
    ),
    "castor": (
        "from above",
        View(distance=2.4, azimuth=0.0, elevation=-72.0, height=0.2, ahead=0.6, follow=1.0),
    ),
}

#: Contact sheet: modes whose strobe poses are moved to the still's rear contact point
#: (sideways too, not only forward): the capsize's lean and the castor's steer are then
#: seen as a fan about one place; the weave keeps its sideways sway.
SHEET_PINNED: tuple[str, ...] = ("capsize", "castor")

#: Contact sheet: largest lean and steer (rad) of each mode's picture, larger than
#: :data:`pictures.modeshapes.MODE_MAX_ANGLE` (0.35 rad = 20°, 0.5 rad = 29°), with yaw
#: within :data:`SHEET_MAX_YAW`, drift within :data:`SHEET_MAX_LATERAL` and the capsize
#: clip at most :data:`SHEET_CAPSIZE_CLIP` long: exaggerated for the eye, beyond the
#: small angles of the linear theory.
SHEET_MAX_ANGLE: dict[str, float] = {"weave": 0.35, "capsize": 0.5, "castor": 0.5}
#: Contact sheet: bound on the yaw (rad).
SHEET_MAX_YAW = 0.6
#: Contact sheet: bound on the sideways excursion (m).
SHEET_MAX_LATERAL = 3.0
#: Contact sheet: longest capsize clip (s): above 4 m/s the slow spiral would otherwise
#: reach the yaw and drift bounds with a lean of a few degrees.
SHEET_CAPSIZE_CLIP = 0.8


def sheet_motion(p: ParameterSet, speed: float, mode: str) -> Eigenmotion:
    """The complete eigenmotion drawn in the contact sheet (amplitudes of the sheet).

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    speed : float
        Forward speed (m/s).
    mode : str
        ``weave``, ``capsize`` or ``castor``.

    Returns
    -------
    Eigenmotion
        :func:`pictures.modeshapes.complete_eigenmotion` with lean and steer up to
        :data:`SHEET_MAX_ANGLE`, yaw up to :data:`SHEET_MAX_YAW` and drift up to
        :data:`SHEET_MAX_LATERAL`.
    """
    from .modeshapes import complete_eigenmotion, mode_shape, motion_duration

    shape = mode_shape(p, speed, mode)
    duration = motion_duration(shape)
    if mode == "capsize":
        duration = min(duration, SHEET_CAPSIZE_CLIP)
    return complete_eigenmotion(
        p,
        shape,
        duration=duration,
        max_angle=SHEET_MAX_ANGLE.get(mode, 0.35),
        max_yaw=SHEET_MAX_YAW,
        max_lateral=SHEET_MAX_LATERAL,
    )


def sheet_frames(motion: Eigenmotion, count: int = len(STROBE_ALPHA)) -> tuple[int, list[int]]:
    """The instant of a contact-sheet still and its strobe poses.

    Parameters
    ----------
    motion : Eigenmotion
        The motion (:func:`sheet_motion`).
    count : int
        Number of strobe poses.

    Returns
    -------
    (int, list of int)
        The sample of the largest deflection ``max(|phi|, |delta|)`` (the start of a
        decaying mode, the end of a growing one), and ``count`` other samples spread
        evenly over the clip, nearest in time first (so the most opaque strobe pose is
        the nearest): the poses before and after, carried to the still's place.
    """
    n = len(motion)
    k = int(np.argmax(np.maximum(np.abs(motion.phi), np.abs(motion.delta))))
    grid = sample_frames(n, count + 1)
    if k not in grid and len(grid) > count:
        grid.pop(int(np.argmin([abs(i - k) for i in grid])))
    others = sorted((i for i in grid if i != k), key=lambda i: (abs(i - k), i))
    return k, others[:count]


def render_sheet_still(
    p: ParameterSet, motion: Eigenmotion, renderer: OffscreenRenderer
) -> tuple[np.ndarray, dict]:
    """One still of the contact sheet: the mode at its largest deflection, its own camera.

    The MuJoCo bicycle at the sample of :func:`sheet_frames`, with faded poses of the
    same clip before and after it (carried to its forward position, :func:`carried_forward`;
    for the modes of :data:`SHEET_PINNED` also to its sideways position),
    the green linear prediction, and the red rear-contact track of the whole clip, seen
    from the camera of :data:`SHEET_VIEWS` for the mode.

    Parameters
    ----------
    p : ParameterSet
        The bicycle.
    motion : Eigenmotion
        From :func:`sheet_motion`.
    renderer : OffscreenRenderer
        The renderer (of :func:`build_render_model`).

    Returns
    -------
    (ndarray, dict)
        The frame (height, width, 3) and its label: ``mode``, ``speed`` (m/s), ``t`` (s),
        ``view`` (the camera's name), ``lean_deg`` and ``steer_deg`` (largest over the
        clip, degrees), ``amplitude`` (rad).
    """
    model = renderer.model
    mode = motion.shape.mode
    name, view = SHEET_VIEWS.get(mode, SHEET_VIEWS["weave"])
    qpos = eigenmotion_qpos(model, motion)
    lookat = follow_lookat(motion, view)
    k, back = sheet_frames(motion)
    prims = overlay_primitives(p, motion, qpos, model, k, trail_to=len(motion) - 1)
    moved = carried_forward(model, motion, qpos[back], back, k) if back else []
    if back and mode in SHEET_PINNED:
        mj = _mujoco()
        f = int(model.jnt_qposadr[mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, "rear_frame")])
        moved[:, f + 1] += motion.y[np.asarray(back)] - motion.y[k]  # MuJoCo y = -y
    poses = list(zip(moved, STROBE_ALPHA, strict=False))
    frame = renderer.render(qpos[k], lookat[k], view, prims, None, poses)
    info = {
        "mode": mode,
        "speed": motion.speed,
        "t": float(motion.t[k]),
        "view": name,
        "lean_deg": float(np.degrees(np.max(np.abs(motion.phi)))),
        "steer_deg": float(np.degrees(np.max(np.abs(motion.delta)))),
        "amplitude": motion.amplitude,
    }
    return frame, info


def sample_frames(n: int, count: int) -> list[int]:
    """``count`` indices spread evenly over ``0 .. n-1`` (first and last included).

    Parameters
    ----------
    n : int
        Number of samples.
    count : int
        Number of indices wanted.
    """
    if count <= 1:
        return [0]
    return sorted({round(i * (n - 1) / (count - 1)) for i in range(count)})


def pitch_of(qpos: np.ndarray) -> np.ndarray:
    """Rear-frame pitch (rad, the ``Ry`` angle) of configurations from :func:`eigenmotion_qpos`.

    From the third row ``(-cos(roll) sin(pitch), sin(roll), cos(roll) cos(pitch))`` of
    ``Rz Rx Ry``. Assumes the free joint's quaternion at ``qpos[:, 3:7]``.

    Parameters
    ----------
    qpos : ndarray, shape (n, nq)
        Configurations.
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
        raise InputError(f"movie: format must be gif or mp4, got {path.name!r}")
    if fmt not in enc:
        have = ", ".join(enc) or "none"
        raise InputError(f"movie: no {fmt} encoder here (available: {have})")
    frames = np.asarray(frames, dtype=np.uint8)
    if frames.ndim != 4 or frames.shape[0] == 0 or frames.shape[-1] != 3:
        raise InputError(f"movie: need frames of shape (n, h, w, 3), got {frames.shape}")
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
        raise InputError(f"movie: ffmpeg failed for {path.name!r} ({msg})")
    return enc["mp4"]
