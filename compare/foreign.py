"""Rollouts from any simulator: read, check, fit, set beside linear theory and the exact model.

Formats (``whipple compare --log FILE``):

* **MCAP** with a ``/sim/state`` channel, ``json`` message encoding, one message per
  sample: an object with numeric fields ``t`` (s), ``roll``, ``steer`` (rad) and
  optionally ``speed`` (m/s), ``roll_rate``, ``steer_rate`` (rad/s), ``yaw`` (rad),
  ``x``, ``y`` (m, rear contact point); other fields are ignored. This is what the rig
  writes (schema ``whipple.SimState``, :mod:`whipple.sim.mcaplog`); another tool writing
  the same messages needs no index, CRCs or metadata. Messages are taken in file order.
  The file must be whole (end with its footer) and every CRC it carries must verify
  (all of them in a log of the rig); a damaged or incomplete file is refused, naming the
  problem, so no verdict is given on part of a log.
* **CSV** with a header row naming the columns (any order; the same names, extra
  columns ignored), one row per sample.

Units SI, angles in radians, Meijaard et al.'s (2007) signs: x forward, y right, z down;
roll, steer and yaw positive to the right. Only ``t``, ``roll`` and ``steer`` are
required; without ``speed`` the speed is taken from ``--speed``.

Checks (each failure a :class:`LogError` naming the problem and the column): a missing
required column, a value that is not a number, NaN or infinite values, time not strictly
increasing, fewer than 10 samples, a duplicated column; bounded work, before any fit or
run (:func:`check_bounds`): at most :data:`MAX_SAMPLES` samples over at most
:data:`MAX_SPAN` s, at most :data:`MAX_EXACT_RECORDS` records of the exact model's run,
an initial speed of at most :data:`MAX_LOG_SPEED`; and a sign convention that fits only
when flipped: the fitted weave's steer-to-roll amplitude ratio must lie within 90 degrees of linear
theory's eigenvector ratio ``delta0 / phi0`` at that speed (a flipped roll or steer
turns it by 180 degrees; the eigenvalues of a fit cannot show it, only the mode shape).

Times are taken from the first sample (absolute timestamps such as Unix times are fine:
where their float rounding alone makes them uneven, they are made uniform again).

The initial state for the exact model is the first sample: ``roll``, ``steer``,
``roll_rate``/``steer_rate`` (from the columns or, where absent, the second-order
one-sided difference of the first three samples) and the speed.
"""

from __future__ import annotations

import csv
import io
import json
import math
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from whipple.errors import InputError

__all__ = [
    "REQUIRED",
    "OPTIONAL",
    "LogError",
    "ForeignLog",
    "read_foreign",
    "write_csv",
    "check_signs",
    "initial_perturbation",
    "LogComparison",
    "compare_log",
]

#: Columns a log must have.
REQUIRED: tuple[str, ...] = ("t", "roll", "steer")
#: Columns used where present.
OPTIONAL: tuple[str, ...] = ("speed", "roll_rate", "steer_rate", "yaw", "x", "y")
_MIN_SAMPLES = 10
#: Most samples a log may have.
MAX_SAMPLES = 200_000
#: Longest time a log may span (s).
MAX_SPAN = 600.0
#: Most records of the exact model's run beside a log (about 40 MB of traces).
MAX_EXACT_RECORDS = 200_000
#: Largest initial speed of a log (m/s).
MAX_LOG_SPEED = 100.0


class LogError(InputError):
    """A log that cannot be compared; the message names the file, problem and column."""


@dataclass
class ForeignLog:
    """A rollout read from a file.

    Attributes
    ----------
    path : str
    kind : str
        ``"mcap"`` or ``"csv"``.
    traces : dict of str to ndarray
        The columns of :data:`REQUIRED` and those of :data:`OPTIONAL` present, with time
        shifted to start at 0 (s).
    t0 : float
        Time of the first sample in the file (s).
    speed : float
        Initial speed (m/s): the first ``speed`` sample, else the given one.
    metadata : dict
        The rig's ``run`` metadata where the file has it.
    """

    path: str
    kind: str
    traces: dict[str, np.ndarray]
    t0: float
    speed: float
    metadata: dict = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """Sample times from the first sample (s)."""
        return self.traces["t"]


_MAGIC = b"\x89MCAP0\r\n"
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, offsets start, CRC


def _mcap_damage(path: Path, data: bytes) -> str | None:
    """Why an MCAP file cannot be trusted (None when every check it allows passes).

    A file must end with its footer and magic (else it is incomplete: a killed writer or
    a cut copy). Every CRC it carries is checked: the summary's (footer), each chunk's and
    the data section's (:class:`mcap.stream_reader.StreamReader`); a CRC written as 0 means
    "not computed" by the MCAP spec and is skipped, so a foreign file without CRCs is
    read as it is. A log the rig wrote (header library ``whipple-rig``) always carries
    every CRC and is checked as :func:`whipple.sim.mcaplog.verify_log` checks it.
    """
    from mcap.reader import StreamReader
    from mcap.records import Header
    from mcap.stream_reader import CRCValidationError

    n = len(data)
    if n < 2 * len(_MAGIC) + _FOOTER.size or data[-len(_MAGIC) :] != _MAGIC:
        return (
            "incomplete MCAP file: it ends before the footer (the writer was killed or the "
            "file was cut short); the rig compares only whole files"
        )
    at = n - len(_MAGIC) - _FOOTER.size
    op, length, summary_start, _, summary_crc = _FOOTER.unpack_from(data, at)
    if op != 0x02 or length != 20:
        return "damaged MCAP file: bad footer record"
    if summary_start and summary_crc:
        if not len(_MAGIC) <= summary_start < at:
            return "damaged MCAP file: bad summary offset in the footer"
        if zlib.crc32(data[summary_start : at + 25]) != summary_crc:
            return "damaged MCAP file: summary CRC mismatch (altered after it was written)"
    library = None
    try:
        for rec in StreamReader(io.BytesIO(data), skip_magic=False, validate_crcs=True).records:
            if library is None and isinstance(rec, Header):
                library = rec.library
    except CRCValidationError as exc:
        what = type(exc.record).__name__
        return f"damaged MCAP file: {what} CRC mismatch (altered after it was written)"
    except Exception as exc:
        return f"damaged MCAP file: undecodable record ({type(exc).__name__})"
    if library == "whipple-rig":
        from whipple.sim.mcaplog import LogIntegrityError, verify_log

        try:
            verify_log(path)
        except LogIntegrityError as exc:
            return "damaged rig log: " + str(exc).removeprefix(f"{path}: ")
    return None


def _mcap_rows(path: Path) -> tuple[list[dict], dict]:
    from mcap.reader import StreamReader
    from mcap.records import Channel, Message, Metadata

    data = path.read_bytes()
    problem = _mcap_damage(path, data)
    if problem is not None:
        raise LogError(f"{path}: {problem}")
    channels: dict[int, tuple[str, str]] = {}
    rows: list[dict] = []
    meta: dict = {}
    try:
        for rec in StreamReader(io.BytesIO(data), skip_magic=False).records:
            if isinstance(rec, Channel):
                channels[rec.id] = (rec.topic, rec.message_encoding)
            elif isinstance(rec, Message):
                topic, enc = channels.get(rec.channel_id, ("", ""))
                if topic == "/sim/state":
                    if enc != "json":
                        raise LogError(f"{path}: /sim/state: message encoding {enc!r}, need json")
                    try:
                        row = json.loads(rec.data)
                    except ValueError:
                        raise LogError(
                            f"{path}: /sim/state: message {len(rows)} is not JSON"
                        ) from None
                    if not isinstance(row, dict):
                        raise LogError(f"{path}: /sim/state: a message is not a JSON object")
                    rows.append(row)
                    if len(rows) > MAX_SAMPLES:
                        raise LogError(f"{path}: more than {MAX_SAMPLES} samples (limit of a log)")
            elif isinstance(rec, Metadata) and rec.name == "run":
                meta = {k: _maybe_json(v) for k, v in rec.metadata.items()}
    except LogError:
        raise
    except Exception as exc:
        raise LogError(f"{path}: not a readable MCAP file ({type(exc).__name__})") from None
    if not channels or not any(t == "/sim/state" for t, _ in channels.values()):
        raise LogError(f"{path}: no /sim/state channel")
    return rows, meta


def _maybe_json(v: str):
    try:
        return json.loads(v)
    except ValueError:
        return v


def _csv_columns(path: Path) -> dict[str, list[str]]:
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise LogError(f"{path}: not a text (CSV) file") from None
    reader = csv.reader(io.StringIO(text))
    n = 1
    try:
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise LogError(f"{path}: empty CSV file") from None
        dup = next((h for h in header if header.count(h) > 1), None)
        if dup is not None:
            raise LogError(f"{path}: line 1: column {_short(dup)} appears more than once")
        cols: dict[str, list[str]] = {h: [] for h in header}
        rows = 0
        for n, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise LogError(f"{path}: line {n}: {len(row)} fields, the header has {len(header)}")
            rows += 1
            if rows > MAX_SAMPLES:
                raise LogError(f"{path}: more than {MAX_SAMPLES} samples (limit of a log)")
            for h, c in zip(header, row, strict=True):
                cols[h].append(c)
    except csv.Error as exc:
        raise LogError(f"{path}: line {n + 1}: not CSV ({exc})") from None
    return cols


def _short(name: str, width: int = 24) -> str:
    """A column name quoted for a message, cut to ``width`` characters."""
    return repr(name if len(name) <= width else name[: width - 3] + "...")


def _names(names) -> str:
    """At most six column names for a message, each cut short."""
    names = sorted(names)
    shown = ", ".join(_short(n) for n in names[:6])
    return shown + (f" and {len(names) - 6} more" if len(names) > 6 else "") or "none"


def _origin(t: np.ndarray) -> np.ndarray:
    """Times from the first sample (s), uniform again where only the rounding of
    absolute timestamps (e.g. Unix times, 1.7e9 s: 2.4e-7 s apart) made them uneven."""
    shifted = t - t[0]
    n = t.size
    if np.spacing(abs(t[0])) <= np.spacing(shifted[-1]):
        return shifted  # times near 0: no precision was lost
    grid = np.arange(n) * (shifted[-1] / (n - 1))
    # each absolute time was rounded to its float: half a spacing, twice (t and t[0])
    tol = 2.0 * float(np.spacing(np.max(np.abs(t))))
    return grid if np.max(np.abs(shifted - grid)) <= tol else shifted


def check_bounds(log: ForeignLog) -> None:
    """Refuse a log whose comparison would not be bounded work (one-line LogError).

    The span (:data:`MAX_SPAN`), the samples (:data:`MAX_SAMPLES`), the records of the
    exact model's run from the first sample (:data:`MAX_EXACT_RECORDS`: at the log's rate
    where it is uniform, else at 1 kHz; also the memory guard, as ``simulate``'s) and the
    initial speed (:data:`MAX_LOG_SPEED`) are checked before any fit or run.

    Parameters
    ----------
    log : ForeignLog
        The log as read (times in s from its first sample, speed in m/s).
    """
    t = log.t
    span = float(t[-1])
    if span > MAX_SPAN:
        raise LogError(
            f"{log.path}: column 't': spans {span:g} s, more than the {MAX_SPAN:g} s a log may span"
        )
    if not log.speed <= MAX_LOG_SPEED:
        raise LogError(
            f"{log.path}: column 'speed': initial speed {log.speed:g} m/s, more than "
            f"{MAX_LOG_SPEED:g} m/s"
        )
    rate, _ = _exact_rate(t)
    records = span * rate + 1
    if records > MAX_EXACT_RECORDS:
        raise LogError(
            f"{log.path}: column 't': {span:g} s at {rate:g} Hz would need {records:.3g} "
            f"records of the exact model (limit {MAX_EXACT_RECORDS}); resample the log"
        )


def _exact_rate(t: np.ndarray) -> tuple[float, bool]:
    """Record rate (Hz) of the exact model's run for times ``t`` (s, from 0), and whether
    ``t`` is uniform (then the run records at the log's times; else at 1 kHz)."""
    dt = np.diff(t)
    uniform = bool(np.allclose(t, np.arange(t.size) * dt[0], rtol=0, atol=1e-9))
    return (1.0 / float(dt[0]) if uniform else 1000.0), uniform


def read_foreign(path: str | Path, speed: float | None = None) -> ForeignLog:
    """Read and check one log (MCAP by its magic bytes, otherwise CSV).

    Parameters
    ----------
    path : str or Path
    speed : float, optional
        Initial speed (m/s) for a log without a ``speed`` column.

    Returns
    -------
    ForeignLog

    Raises
    ------
    LogError
        Naming the file, the problem and the column (see the module docstring).
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError as exc:
        raise LogError(f"{path}: cannot read ({exc.strerror})") from None
    meta: dict = {}
    if not head:
        raise LogError(f"{path}: empty file")
    if path.suffix.lower() == ".mcap" and not head.startswith(b"\x89MCAP"):
        raise LogError(f"{path}: not an MCAP file (no MCAP magic at the start)")
    if head.startswith(b"\x89MCAP"):
        kind = "mcap"
        rows, meta = _mcap_rows(path)
        names = set().union(*(r.keys() for r in rows)) if rows else set()
        raw = {}
        for name in (*REQUIRED, *OPTIONAL):
            if name not in names:
                continue
            vals = []
            for i, r in enumerate(rows):
                v = r.get(name)
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise LogError(f"{path}: column {name!r}: message {i} has {v!r}, not a number")
                vals.append(float(v))
            raw[name] = np.array(vals)
    else:
        kind = "csv"
        cols = _csv_columns(path)
        names = set(cols)
        raw = {}
        for name in (*REQUIRED, *OPTIONAL):
            if name not in cols:
                continue
            try:
                raw[name] = np.array([float(c) for c in cols[name]])
            except ValueError:
                bad = next(c for c in cols[name] if not _is_float(c))
                row = cols[name].index(bad) + 2
                raise LogError(
                    f"{path}: column {name!r}: line {row} has {bad!r}, not a number"
                ) from None
    missing = [c for c in REQUIRED if c not in raw]
    if missing:
        raise LogError(
            f"{path}: column {missing[0]!r}: missing (a log needs {', '.join(REQUIRED)}; "
            f"found {_names(names)})"
        )
    n = raw["t"].size
    if n < _MIN_SAMPLES:
        raise LogError(f"{path}: column 't': {n} samples, need at least {_MIN_SAMPLES}")
    for name, vals in raw.items():
        bad = np.nonzero(~np.isfinite(vals))[0]
        if bad.size:
            i = int(bad[0])
            what = "NaN" if math.isnan(vals[i]) else "infinite"
            raise LogError(f"{path}: column {name!r}: {what} at sample {i} (t index {i})")
    dt = np.diff(raw["t"])
    if np.any(dt <= 0):
        i = int(np.nonzero(dt <= 0)[0][0]) + 1
        raise LogError(
            f"{path}: column 't': time not strictly increasing at sample {i} "
            f"(t = {float(raw['t'][i - 1])!r} then {float(raw['t'][i])!r} s)"
        )
    t0 = float(raw["t"][0])
    traces = dict(raw)
    traces["t"] = _origin(raw["t"])
    if "speed" in traces:
        v0 = float(traces["speed"][0])
    elif speed is not None:
        v0 = float(speed)
    else:
        raise LogError(
            f"{path}: column 'speed': missing, and no --speed given (the linear theory and "
            "the exact model need the initial speed)"
        )
    if not v0 > 0:
        raise LogError(f"{path}: column 'speed': initial speed must be positive, got {v0!r}")
    log = ForeignLog(str(path), kind, traces, t0, v0, meta)
    check_bounds(log)
    return log


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def write_csv(path: str | Path, traces: dict[str, np.ndarray]) -> None:
    """Write traces as a CSV log (columns of :data:`REQUIRED` and :data:`OPTIONAL` present;
    ``%.17g``, which round-trips every double).

    Parameters
    ----------
    path : str or Path
        The output file.
    traces : dict of str to ndarray
        Columns by name (units as :data:`REQUIRED` and :data:`OPTIONAL` say).
    """
    names = [c for c in (*REQUIRED, *OPTIONAL) if c in traces]
    cols = [np.asarray(traces[c], dtype=float) for c in names]
    lines = [",".join(names)]
    lines += [",".join(f"{x:.17g}" for x in row) for row in zip(*cols, strict=True)]
    Path(path).write_text("\n".join(lines) + "\n")


def check_signs(log: ForeignLog, fit, p) -> float | None:
    """Phase (rad) of the fitted weave shape against linear theory's; raise when flipped.

    Parameters
    ----------
    log : ForeignLog
    fit : compare.modal.TraceFit
        Fit of the log's roll and steer.
    p : ParameterSet

    Returns
    -------
    float or None
        ``arg((a_steer / a_roll) / (delta0 / phi0))`` in (-pi, pi], or ``None`` when no
        weave was fitted (the check is then not possible).

    Raises
    ------
    LogError
        When the phase is more than 90 degrees off (naming ``steer``).
    """
    from whipple.linear.eigen import eigen

    vp = fit.fits.get("varpro") if fit.fits else None
    if vp is None or fit.refused:
        return None
    k = int(np.argmax(vp.eigenvalues.imag))
    if vp.eigenvalues[k].imag <= 0:
        return None
    a_roll, a_steer = vp.amplitudes[0, k], vp.amplitudes[1, k]
    vec = eigen(p, [log.speed]).vectors[0][:2, 0]
    if a_roll == 0 or vec[0] == 0:
        return None
    phase = float(np.angle((a_steer / a_roll) / (vec[1] / vec[0])))
    if abs(phase) > math.pi / 2:
        raise LogError(
            f"{log.path}: column 'steer': the sign convention looks flipped: the weave's "
            f"steer/roll phase is {math.degrees(phase):+.0f} degrees from linear theory's "
            "(negating steer, or roll, would fit); the rig needs Meijaard's signs, roll and "
            "steer positive to the right"
        )
    return phase


def initial_perturbation(log: ForeignLog):
    """The first sample as a :class:`whipple.sim.state.Perturbation` (rates from columns or
    the second-order one-sided difference of the first three samples).

    Parameters
    ----------
    log : ForeignLog
        The log.
    """
    from whipple.sim.state import Perturbation

    tr = log.traces
    t = tr["t"]

    def rate(name: str, col: str) -> float:
        if col in tr:
            return float(tr[col][0])
        y = tr[name]
        h1, h2 = t[1] - t[0], t[2] - t[0]
        # derivative at t[0] of the parabola through the first three samples
        return float(
            -(h1 + h2) / (h1 * h2) * y[0] + h2 / (h1 * (h2 - h1)) * y[1]
            - h1 / (h2 * (h2 - h1)) * y[2]
        )  # fmt: skip

    return Perturbation(
        roll=float(tr["roll"][0]),
        steer=float(tr["steer"][0]),
        roll_rate=rate("roll", "roll_rate"),
        steer_rate=rate("steer", "steer_rate"),
        label=f"first sample of {Path(log.path).name}",
    )


@dataclass
class LogComparison:
    """One log beside linear theory and the exact model.

    Attributes
    ----------
    log : ForeignLog
    fit : compare.modal.TraceFit
        Fit of the log (modes against linear theory).
    exact_fit : compare.modal.TraceFit
        Fit of the exact model's run from the log's first sample.
    phase : float or None
        Weave shape phase against theory (rad, :func:`check_signs`).
    trajectory : compare.trajectory.TrajectoryError
        The log against the exact model (channels the log has).
    passed : bool
        The weave fitted and every compared eigenvalue within the eigenvalue gate, and
        roll and steer within the trajectory tolerance.
    exact_status : str
    """

    log: ForeignLog
    fit: object
    exact_fit: object
    phase: float | None
    trajectory: object
    passed: bool
    exact_status: str

    def as_dict(self) -> dict:
        """JSON-ready dict."""

        def modes(f):
            return {
                "window": f.window,
                "refused": f.refused,
                "modes": [m.as_dict() for m in f.modes],
            }

        return {
            "path": self.log.path,
            "kind": self.log.kind,
            "speed": self.log.speed,
            "samples": int(self.log.t.size),
            "duration": float(self.log.t[-1]),
            "columns": sorted(self.log.traces),
            "passed": self.passed,
            "weave_phase_rad": self.phase,
            "fit": modes(self.fit),
            "exact": {"status": self.exact_status, **modes(self.exact_fit)},
            "trajectory": self.trajectory.as_dict(),
        }


def compare_log(
    p,
    log: ForeignLog,
    *,
    settings=None,
    tolerance: float | None = None,
    rtol: float | None = None,
    trajectory_tolerance: float | None = None,
) -> LogComparison:
    """Fit a log, check its signs, run the exact model from its first sample, gate.

    Parameters
    ----------
    p : ParameterSet
        The bicycle of the log (``--bike``).
    log : ForeignLog
    settings : compare.modal.FitSettings, optional
    tolerance, rtol : float, optional
        Eigenvalue gate (1/s; relative), default that of :mod:`compare.pipeline`.
    trajectory_tolerance : float, optional
        Largest roll/steer error against the exact model relative to peak, default
        :data:`compare.nonlinear.DEFAULT_TRAJECTORY_TOLERANCE`.

    Returns
    -------
    LogComparison

    Raises
    ------
    LogError
        For a flipped sign convention.
    """
    from whipple.linear.eigen import eigenvalues

    from .modal import FitSettings, fit_traces
    from .nonlinear import DEFAULT_TRAJECTORY_TOLERANCE
    from .pipeline import DEFAULT_RTOL, DEFAULT_TOLERANCE, _judge
    from .trajectory import trajectory_errors

    settings = settings or FitSettings()
    tolerance = DEFAULT_TOLERANCE if tolerance is None else tolerance
    rtol = DEFAULT_RTOL if rtol is None else rtol
    ttol = DEFAULT_TRAJECTORY_TOLERANCE if trajectory_tolerance is None else trajectory_tolerance
    tr = log.traces
    lam = eigenvalues(p, log.speed)[0]
    fit = fit_traces(tr["t"], tr["roll"], tr["steer"], lam, settings)
    phase = check_signs(log, fit, p)
    pert = initial_perturbation(log)
    t = tr["t"]
    rate, uniform = _exact_rate(t)
    from whipple.sim.engines import ExactEngine

    engine = ExactEngine(p)
    run = engine.run(log.speed, float(t[-1]), pert, record_rate=rate, on_singular="stop")
    ex = {k: np.asarray(v) for k, v in run.traces.items()}
    if not uniform:
        from scipy.interpolate import CubicSpline

        n = int(np.searchsorted(t, ex["t"][-1], side="right"))
        ex = {k: (t[:n] if k == "t" else CubicSpline(ex["t"], v)(t[:n])) for k, v in ex.items()}
    test = {k: v for k, v in tr.items()}
    exact_fit = fit_traces(ex["t"], ex["roll"], ex["steer"], lam, settings)
    traj = trajectory_errors(ex, test)
    passed = _judge(fit.modes, fit.refused, tolerance, rtol) and traj.worst <= ttol
    return LogComparison(log, fit, exact_fit, phase, traj, passed, run.status)
