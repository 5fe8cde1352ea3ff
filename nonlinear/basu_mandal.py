"""Basu-Mandal, Chatterjee & Papadopoulos (2007) coordinates, converted once, here.

Basu-Mandal et al. ("Hands-free circular motions of a benchmark bicycle", Proc. R. Soc. A
463:1983-2003, 2007) describe the benchmark bicycle with a ground frame whose ``x`` points
backward, ``y`` to the right and ``z`` up (Meijaard's axes turned by pi about ``y``), and
the coordinates

==========  =====================================  ====================================
Basu-Mandal meaning                                this package (Meijaard axes)
==========  =====================================  ====================================
x, y, z     rear wheel centre                      ``-X_c, Y_c, -Z_c`` of the centre
theta       yaw of the rear frame                  ``-yaw``
psi         lean of the rear wheel from horizontal ``pi/2 - roll``
phi         pitch of the rear frame                ``pi - pitch``
psi_f       steer                                  ``-steer``
beta_r      rear wheel rotation (rel. to frame)    ``-rear_wheel``
beta_f      front wheel rotation (rel. to frame)   ``-front_wheel``
==========  =====================================  ====================================

The same map is used by DynamicistToolKit (``dtk.bicycle.basu_to_moore_input``, to
Moore's 2012 coordinates, whose roll, steer and wheel angles are Meijaard's and whose
pitch is Meijaard's plus lambda). Rates and accelerations map with the same signs. That
the wheel angles are relative to their frames is checked by the published speeds: the
rear contact speed ``-rR (pitch' + theta_R')`` computed from them equals the speed of the
published rear wheel centre velocity (see ``tests/test_nonlinear.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .model import Whipple, _add, _cross

__all__ = ["to_meijaard_state", "from_meijaard", "accelerations"]


def to_meijaard_state(basu: Mapping[str, float], model: Whipple) -> np.ndarray:
    """This package's state (:data:`~whipple.nonlinear.model.STATE_NAMES`) of a Basu-Mandal state.

    Parameters
    ----------
    basu : mapping of str to float
        ``z``, ``theta``, ``psi``, ``phi``, ``psi_f`` (m, rad) and the rates ``psid``,
        ``psi_fd``, ``beta_rd`` (rad/s); optional ``x``, ``y`` (m, rear wheel centre),
        ``beta_r``, ``beta_f`` (rad), default 0. The other published rates are
        dependent and not used.
    model : Whipple
        The bicycle (for the rear wheel radius).

    Returns
    -------
    ndarray, shape (11,)
    """
    yaw = -basu["theta"]
    roll = math.pi / 2 - basu["psi"]
    rr = model.rR
    # rear wheel centre = contact + rR * (-sin(yaw) sin(roll), cos(yaw) sin(roll), -cos(roll))
    xc = -basu.get("x", 0.0) + rr * math.sin(yaw) * math.sin(roll)
    yc = basu.get("y", 0.0) - rr * math.cos(yaw) * math.sin(roll)
    return np.array([
        xc, yc, yaw, roll, math.pi - basu["phi"], -basu["psi_f"],
        -basu.get("beta_r", 0.0), -basu.get("beta_f", 0.0),
        -basu["psid"], -basu["psi_fd"], -basu["beta_rd"],
    ])  # fmt: skip


def from_meijaard(model: Whipple, y) -> dict[str, float]:
    """Basu-Mandal coordinates, rates and accelerations of a state of this package.

    Parameters
    ----------
    model : Whipple
    y : sequence of 11 floats
        State (:data:`~whipple.nonlinear.model.STATE_NAMES`).

    Returns
    -------
    dict of str to float
        ``x, y, z, theta, psi, phi, psi_f, beta_r, beta_f`` (m, rad), the same names
        with ``d`` (rates) and ``dd`` (accelerations) appended, in Basu-Mandal's axes.
    """
    y = [float(v) for v in y]
    qd, qdd = model.accelerations(y)
    pts = model.points(y)
    acc = model.body_accelerations(y)
    c = pts["rear_centre"]
    rc = (c[0] - y[0], c[1] - y[1], c[2])
    # velocity of the centre = contact velocity + (yaw' e_z + roll' e_x1) x rc
    wl = (qd[3] * math.cos(y[2]), qd[3] * math.sin(y[2]), qd[2])
    vc = _add((qd[0], qd[1], 0.0), _cross(wl, rc))
    ac = acc["rear_centre"]
    out = {
        "x": -c[0], "y": c[1], "z": -c[2],
        "xd": -vc[0], "yd": vc[1], "zd": -vc[2],
        "xdd": -ac[0], "ydd": ac[1], "zdd": -ac[2],
    }  # fmt: skip
    names = (("theta", 2, -1.0, 0.0), ("psi", 3, -1.0, math.pi / 2),
             ("phi", 4, -1.0, math.pi), ("psi_f", 5, -1.0, 0.0),
             ("beta_r", 6, -1.0, 0.0), ("beta_f", 7, -1.0, 0.0))  # fmt: skip
    for name, i, sign, offset in names:
        out[name] = offset + sign * y[i]
        out[name + "d"] = sign * float(qd[i])
        out[name + "dd"] = sign * float(qdd[i])
    return {k: float(v) for k, v in out.items()}


def accelerations(basu: Mapping[str, float], model: Whipple) -> dict[str, float]:
    """The accelerations this model gives at a Basu-Mandal state, in their coordinates.

    Parameters
    ----------
    basu : mapping
        As for :func:`to_meijaard_state`.
    model : Whipple

    Returns
    -------
    dict of str to float
        ``xdd, ydd, zdd`` (m/s^2, rear wheel centre), ``thetadd, psidd, phidd, psi_fdd,
        beta_rdd, beta_fdd`` (rad/s^2).
    """
    full = from_meijaard(model, to_meijaard_state(basu, model))
    return {k: v for k, v in full.items() if k.endswith("dd")}
