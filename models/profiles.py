"""Simulation profiles: time step, contact softness and solver settings of the MJCF model.

A profile fixes everything in the model that is a numerical choice rather than a
parameter of the bicycle. The error and cost of each built-in profile are measured and
documented in ``docs/sim.md``.

The contact model is MuJoCo's soft constraint. Its error against the rolling constraint
of the Whipple model comes from the friction (no-slip) rows: MuJoCo drives the slip
velocity to zero with the reference acceleration ``-2 v / timeconst_friction`` but
leaves the ``dJ/dt qvel`` term out of the constraint acceleration, so leaning, steering
wheels creep sideways at a speed proportional to ``timeconst_friction``, which shifts
the weave eigenvalue by about ``7 timeconst_friction`` 1/s (benchmark, 5 m/s). The normal
time constant, the impedance, ``impratio`` and ``noslip`` hardly matter. The profiles
therefore set ``timeconst_friction`` to MuJoCo's minimum of two time steps (elliptic
cone, which honours ``solreffriction``) and trade accuracy for cost through the time
step alone.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

__all__ = ["DEFAULT_PROFILE", "VERDICT_PROFILE", "Profile", "PROFILES", "get_profile"]
from whipple.errors import InputError


@dataclass(frozen=True)
class Profile:
    """Numerical settings of the MuJoCo model.

    Attributes
    ----------
    name : str
        Short name.
    timestep : float
        Integration time step (s).
    timeconst : float
        Contact time constant, first element of ``solref`` (s).
    dampratio : float
        Contact damping ratio, second element of ``solref`` (1 is critical).
    timeconst_friction : float or None
        Time constant of the friction (rolling) constraints, ``solreffriction`` (s);
        ``None``: the same as ``timeconst``.
    dmin, dmax : float
        Constraint impedance at zero and at ``width`` penetration (``solimp``), in (0, 1).
    width : float
        Penetration over which the impedance goes from ``dmin`` to ``dmax`` (m).
    integrator : str
        MJCF integrator name: ``Euler``, ``implicitfast``, ``implicit`` or ``RK4``.
    cone : str
        Friction cone, ``elliptic`` or ``pyramidal``.
    impratio : float
        Ratio of friction-to-normal constraint impedance (dimensionless).
    friction : float
        Sliding friction coefficient of the tyres on the ground (dimensionless); large
        enough never to be reached by rolling motions.
    solver : str
        Constraint solver, ``Newton``, ``CG`` or ``PGS``.
    iterations : int
        Largest number of solver iterations per step.
    tolerance : float
        Solver tolerance (dimensionless).
    tyre_half_width : float
        Lateral semi-axis of the ellipsoid tyres (m); the knife edge is the limit of zero.
    description : str
        One line on what the profile is for.
    """

    name: str
    timestep: float
    timeconst: float
    dampratio: float = 1.0
    timeconst_friction: float | None = None
    dmin: float = 0.9999
    dmax: float = 0.9999
    width: float = 0.001
    integrator: str = "Euler"
    cone: str = "elliptic"
    impratio: float = 1.0
    friction: float = 2.0
    solver: str = "Newton"
    iterations: int = 50
    tolerance: float = 1e-10
    tyre_half_width: float = 1e-4
    description: str = ""

    def as_dict(self) -> dict[str, object]:
        """Return the settings as a plain dict (for metadata records)."""
        return asdict(self)

    def with_(self, **changes: object) -> Profile:
        """Return a copy with some settings changed (``name`` gets a ``*`` suffix).

        Parameters
        ----------
        **changes
            New values of the profile's fields (their units: s, m, ...).
        """
        if "name" not in changes:
            changes["name"] = self.name if self.name.endswith("*") else self.name + "*"
        return replace(self, **changes)

    def validate(self) -> None:
        """Check the settings; raise ValueError naming the bad one."""
        if not self.timestep > 0.0:
            raise InputError(f"profile '{self.name}': timestep must be positive")
        for key in ("timeconst", "timeconst_friction"):
            val = getattr(self, key)
            if val is not None and not val >= 2.0 * self.timestep * (1.0 - 1e-12):
                raise InputError(
                    f"profile '{self.name}': {key} {val:g} s must be at least twice the "
                    f"timestep {self.timestep:g} s (MuJoCo clamps it otherwise)"
                )
        for key in ("dmin", "dmax"):
            val = getattr(self, key)
            if not 0.0 < val < 1.0:
                raise InputError(f"profile '{self.name}': {key} must lie in (0, 1), got {val}")
        if self.integrator not in ("Euler", "implicitfast", "implicit", "RK4"):
            raise InputError(f"profile '{self.name}': unknown integrator {self.integrator!r}")
        if self.cone not in ("elliptic", "pyramidal"):
            raise InputError(f"profile '{self.name}': unknown cone {self.cone!r}")
        if self.solver not in ("Newton", "CG", "PGS"):
            raise InputError(f"profile '{self.name}': unknown solver {self.solver!r}")
        if not self.tyre_half_width > 0.0:
            raise InputError(f"profile '{self.name}': tyre_half_width must be positive")


#: Built-in profiles, keyed by name. Errors and costs: docs/sim.md.
PROFILES: dict[str, Profile] = {
    "accurate": Profile(
        name="accurate",
        timestep=1e-5,
        timeconst=1e-3,
        timeconst_friction=2e-5,
        description="reference: weave eigenvalue within ~2e-4 1/s of theory, ~1 s per sim s",
    ),
    "fast": Profile(
        name="fast",
        timestep=1e-4,
        timeconst=1e-3,
        timeconst_friction=2e-4,
        description="tests and sweeps: weave eigenvalue within ~2e-3 1/s, ~0.08 s per sim s",
    ),
    "coarse": Profile(
        name="coarse",
        timestep=2e-4,
        timeconst=1e-3,
        timeconst_friction=4e-4,
        description="base of the Richardson-extrapolated runs (sim.richardson); ~4e-3 1/s alone",
    ),
}


#: The one default profile of the library: every function that takes ``profile=None``
#: uses it. The command line resolves ``--profile NAME`` once and passes the object in.
DEFAULT_PROFILE = "fast"
#: The profile a verdict is made with by default (``compare``'s gate, the nonlinear study,
#: the MuJoCo check of the special designs): the reference, ``accurate``. Functions that
#: record the profile's name in a report take the name and default to this.
VERDICT_PROFILE = "accurate"


def get_profile(profile: str | Profile | None = None) -> Profile:
    """Return a built-in profile by name, or check and return a given one.

    This is the one place a profile name is resolved. Library functions take a
    :class:`Profile` (or ``None`` for :data:`DEFAULT_PROFILE`); a name given to them is
    resolved here once, at their edge, and the object is what travels inward.

    Parameters
    ----------
    profile : str, Profile or None
        A built-in name (:data:`PROFILES`), a profile object (validated and returned), or
        ``None`` for :data:`DEFAULT_PROFILE`.

    Returns
    -------
    Profile

    Raises
    ------
    ValueError
        For an unknown name or invalid settings; the message names ``profile``.
    """
    if profile is None:
        profile = DEFAULT_PROFILE
    if isinstance(profile, Profile):
        profile.validate()
        return profile
    try:
        prof = PROFILES[profile]
    except KeyError:
        raise InputError(
            f"profile: unknown profile {profile!r} (choose from {', '.join(PROFILES)})"
        ) from None
    prof.validate()
    return prof
