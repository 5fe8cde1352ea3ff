"""MuJoCo's own linearisation of steady upright rolling, and its weave and capsize speeds.

Method
    1. Start upright at speed ``v`` (:func:`sim.state.initial_state`) and step for
       ``settle`` seconds, so that the soft contacts reach their equilibrium.
    2. ``mujoco.mjd_transitionFD`` (centred differences) gives the discrete transition
       matrix ``A`` (``2 nv = 18`` states: tangent-space positions, velocities) of one
       time step about that state. Steady upright rolling is a relative equilibrium, so
       ``A`` does not depend on where along the motion it is taken.
    3. Mode separation. The left-right mirror symmetry of the model decouples the
       lateral states ``[y, roll, yaw, steer]`` and their rates from the in-plane ones
       (``x, z``, pitch, wheel angles, forward speed: all neutral or stiff contact modes),
       so only the 8x8 lateral block is kept. In it the lateral position ``y`` and the
       heading are cyclic; after replacing the world-frame lateral velocity by the
       heading-frame one (``u_y = v_y - v_x yaw + v_z roll``) their columns are unit
       vectors, and deleting their rows and columns leaves a 6x6 matrix whose
       eigenvalues are exactly the four physical modes and the two stiff lateral-contact
       modes (``|lambda| ~ 1/timeconst_friction``), which are dropped.
    4. Continuous eigenvalues ``log(z) / dt`` (principal branch, ``|Im| dt << pi``),
       ordered as :data:`sim.theory.MODE_NAMES`.

The weave speed (a complex pair crosses the imaginary axis) and capsize speed (a real
eigenvalue crosses zero) of the MuJoCo model follow by Brent's method on the Hurwitz
test and the product of these eigenvalues (:func:`critical_speeds`), which do not depend
on the names of the modes.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from .rollout import Simulator, _collecting
from .theory import _order, linear_eigenvalues

__all__ = ["Linearisation", "linearise", "critical_speeds", "CriticalSpeeds"]


@dataclass(frozen=True)
class Linearisation:
    """MuJoCo's linearisation about steady upright rolling at one speed.

    Attributes
    ----------
    speed : float
        Rolling speed at the linearisation point, after settling (m/s).
    eigenvalues : ndarray, shape (4,), complex
        Physical modes (1/s), order :data:`sim.theory.MODE_NAMES`.
    stiff : ndarray, shape (2,), complex
        The two lateral contact modes (1/s), dropped.
    full_spectrum : ndarray, shape (2 nv,), complex
        Continuous eigenvalues of the whole transition matrix (1/s), for inspection.
    cyclic_residual : float
        Largest off-unit entry of the cyclic columns (dimensionless); small values confirm
        that the reduction is exact.
    dt : float
        Time step (s).
    """

    speed: float
    eigenvalues: np.ndarray
    stiff: np.ndarray
    full_spectrum: np.ndarray
    cyclic_residual: float
    dt: float


@_collecting
def linearise(
    sim: Simulator, speed: float, *, settle: float = 0.02, eps: float = 1e-6
) -> Linearisation:
    """Linearise the MuJoCo model about steady upright rolling.

    Parameters
    ----------
    sim : Simulator
        Model and data (the data is overwritten).
    speed : float
        Rolling speed (m/s).
    settle : float
        Time (s) stepped upright before differencing, so the contacts reach equilibrium.
    eps : float
        Finite-difference step (``mjd_transitionFD``).

    Returns
    -------
    Linearisation
    """
    m, d = sim.model, sim.data
    if not speed > 0.0:
        raise InputError(f"speed: must be positive, got {speed!r}")
    sim.reset(*sim.initial_state(speed))
    mujoco.mj_step(m, d, max(1, round(settle / m.opt.timestep)))
    sim._check()
    nv = m.nv
    a = np.zeros((2 * nv, 2 * nv))
    mujoco.mjd_transitionFD(m, d, eps, True, a, None, None, None)
    sim._check()
    dt = m.opt.timestep
    full = np.log(np.linalg.eigvals(a).astype(complex)) / dt
    va = sim.geometry.vadr
    free, steer = va["rear_frame"], va["steer"]
    # Lateral states: y, roll (local x rotation), yaw (local z rotation), steer, and rates.
    pos = [free + 1, free + 3, free + 5, steer]
    lat = pos + [nv + i for i in pos]
    al = a[np.ix_(lat, lat)]
    t = np.eye(8)
    t[4, 2] = -d.qvel[free]  # u_y = v_y - v_x * yaw
    t[4, 1] = d.qvel[free + 2]  # + v_z * roll
    ap = t @ al @ np.linalg.inv(t)
    cyc, rest = [0, 2], [1, 3, 4, 5, 6, 7]
    residual = float(np.abs(ap[np.ix_(rest, cyc)]).max())
    z = np.linalg.eigvals(ap[np.ix_(rest, rest)])
    lam = np.log(z.astype(complex)) / dt
    lam = lam[np.argsort(np.abs(lam))]
    phys, stiff = lam[:4], lam[4:]
    phys = phys[_order(phys)]
    n_real = int(np.sum(np.abs(phys.imag) <= 1e-9 * np.maximum(1.0, np.abs(phys))))
    if n_real in (0, 4):
        # Four real roots or two pairs: which of them is the weave is not structural;
        # take the order of the theory's names (linear.eigen) by nearest match.
        ref = linear_eigenvalues(sim.params, speed)[0]
        perms = np.array(list(itertools.permutations(range(4))))
        cost = np.abs(phys[perms] - ref).sum(axis=1)
        phys = phys[perms[int(np.argmin(cost))]]
    speed_now = float(
        sim.geometry.r_rear
        * (d.qvel[va["rear_wheel"]] + d.qvel[free + 4])  # spin + pitch rate about the axle
    )
    return Linearisation(
        speed=speed_now,
        eigenvalues=phys,
        stiff=stiff,
        full_spectrum=full,
        cyclic_residual=residual,
        dt=dt,
    )


@dataclass(frozen=True)
class CriticalSpeeds:
    """Stability boundaries of the MuJoCo model and of the linear theory (m/s).

    A field is ``None`` where the theory has no such crossing (e.g. no capsize speed for
    a bicycle that is stable at all high speeds).

    Attributes
    ----------
    weave, capsize : float or None
        Weave and capsize speeds of the MuJoCo model (m/s).
    weave_theory, capsize_theory : float or None
        The same of the linear theory (m/s).
    """

    weave: float | None
    capsize: float | None
    weave_theory: float | None
    capsize_theory: float | None

    def as_dict(self) -> dict[str, float | None]:
        """Plain dict."""
        return {
            "weave": self.weave,
            "capsize": self.capsize,
            "weave_theory": self.weave_theory,
            "capsize_theory": self.capsize_theory,
        }


def _hurwitz_sign(lam: np.ndarray) -> float:
    """``prod_{i<j} (lam_i + lam_j)``, real: the sign of the Hurwitz test ``R``.

    Orlando's formula gives the third Hurwitz determinant of the quartic
    ``A s^4 + ... + E`` as ``A^3 prod_{i<j} (lam_i + lam_j)``, so this product (1/s^6)
    has the sign of :mod:`whipple.linear.stability`'s ``R`` and vanishes exactly where a
    complex pair crosses the imaginary axis (or two real roots sum to zero). It does not
    depend on which eigenvalue is called which.
    """
    i, j = np.triu_indices(len(lam), 1)
    return float(np.prod(lam[i] + lam[j]).real)


def _constant_sign(lam: np.ndarray) -> float:
    """``prod lam_i``, real (1/s^4): ``E / A``, zero where a real root crosses zero."""
    return float(np.prod(lam).real)


def critical_speeds(
    p: ParameterSet,
    profile: Profile | str | None = None,
    *,
    bracket_width: float = 0.3,
    xtol: float = 1e-6,
    sim: Simulator | None = None,
) -> CriticalSpeeds:
    """Weave and capsize speeds of the MuJoCo model by root-finding on its linearisation.

    Each crossing that the linear theory has (:func:`linear.stability.summary`: the first
    weave and capsize speeds) is searched for in the MuJoCo model's linearisation within
    ``bracket_width`` of the theory's speed; a crossing the theory does not have is
    ``None`` for both.

    The functions whose zeros are found are those that define the theory's speeds,
    computed from MuJoCo's four physical eigenvalues ``lam`` (:func:`linearise`): the
    capsize speed is a zero of ``prod lam_i`` (``E / A``: a real root crosses zero), the
    weave speed of ``prod_{i<j} (lam_i + lam_j)`` (the Hurwitz test ``R`` by Orlando's
    formula: a complex pair crosses the imaginary axis). Neither depends on which
    eigenvalue carries which mode name, so the search follows the root that actually
    crosses zero even where four real roots swap names along the speed (the reason 14
    of 200 random bicycles failed with a search on the eigenvalue named capsize).
    Brent's method on the bracket ``[max(v0 - w, v0 / 2), v0 + w]``; when its ends have
    the same sign (two crossings inside), on brackets ``w / 4`` and ``w / 16`` wide.

    Parameters
    ----------
    p : ParameterSet
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
    bracket_width : float
        Half-width ``w`` (m/s) of the search bracket around the linear-theory speed.
    xtol : float
        Absolute tolerance of the roots (m/s).
    sim : Simulator, optional
        A model of ``p`` in ``profile`` to reuse (its data is overwritten; the result
        is the same as with a new one).

    Returns
    -------
    CriticalSpeeds

    Raises
    ------
    ValueError
        If the theory has neither crossing, or the model has no sign change within the
        bracket of a crossing the theory has, or the weave root found is not a complex
        pair on the imaginary axis.
    """
    from whipple.linear.stability import summary

    th = summary(p)
    vw, vc = th.weave_speed, th.capsize_speed
    if vw is None and vc is None:
        raise InputError(f"bike: '{p.name}' has neither a weave nor a capsize speed")
    if sim is None:
        sim = Simulator(p, profile)

    def root(v0: float | None, fn, name: str) -> float | None:
        if v0 is None:
            return None
        values: dict[float, float] = {}

        def f(v: float) -> float:
            if v not in values:
                values[v] = fn(linearise(sim, v).eigenvalues)
            return values[v]

        for w in (bracket_width, bracket_width / 4, bracket_width / 16):
            lo, hi = max(v0 - w, 0.5 * v0), v0 + w
            if f(lo) == 0.0:
                return lo
            if f(hi) == 0.0:
                return hi
            if (f(lo) < 0) != (f(hi) < 0):
                return brentq(f, lo, hi, xtol=xtol)
        raise InputError(
            f"profile: the MuJoCo model has no {name} speed within {bracket_width} m/s of "
            f"the theory ({v0:.4f} m/s)"
        )

    weave = root(vw, _hurwitz_sign, "weave")
    if weave is not None:
        lam = linearise(sim, weave).eigenvalues
        pair = lam[np.abs(lam.imag) > 1e-9 * np.maximum(1.0, np.abs(lam))]
        scale = max(1.0, float(np.abs(lam).max()))
        if not pair.size or float(np.abs(pair.real).min()) > 1e-3 * scale:
            raise InputError(
                f"profile: the MuJoCo model's zero of the Hurwitz test near the theory's "
                f"weave speed ({vw:.4f} m/s) is at {weave:.4f} m/s, where no complex pair "
                "is on the imaginary axis"
            )
    capsize = root(vc, _constant_sign, "capsize")
    return CriticalSpeeds(weave=weave, capsize=capsize, weave_theory=vw, capsize_theory=vc)
