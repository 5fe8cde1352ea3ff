"""MCAP logs of rollouts: a streaming writer that survives SIGKILL, and a reader.

File layout
    * metadata record ``run`` (written first): bicycle name and source, ``parameters``
      and ``parameters_used`` (JSON), ``inertia_adjustments`` (JSON list), ``profile``
      (JSON), ``perturbation`` (JSON), ``speed``, ``duration``, ``mujoco_version``,
      ``git_revision``, ``rig`` (package name and version).
    * topic ``/linear/eigenvalues`` (one message at ``t = 0``): the linear prediction at
      the initial speed, ``modes`` (names), ``real``, ``imag`` (1/s) and flat fields
      ``weave_real``, ``weave_imag``, ``capsize``, ``castor``.
    * topic ``/sim/state`` (one message per record): the traces of :data:`STATE_FIELDS`
      (SI units, radians, Meijaard signs; see :data:`sim.rollout.TRACE_UNITS`).
    * metadata record ``result`` (written last): ``status``, ``fall_time``,
      ``n_records``, ``n_steps``, ``wall_time`` (s), ``t_end`` (s), ``speed_start``,
      ``speed_end`` (m/s), ``energy_start``, ``energy_end`` (J), ``max_slip`` (m/s).

    * topic ``/tf`` (``foxglove.FrameTransforms``, one message per record) and the
      ``foxglove.SceneUpdate`` topics ``/bicycle`` (the bodies, at ``t = 0``),
      ``/linear/ghost`` (the linear prediction, at ``t = 0``), ``/contact_path`` (the
      path so far, one per block) and ``/contact_path/tail`` (the rest of it, one per
      record): the bicycle in 3D for Foxglove (:mod:`sim.foxglove`, which says why this
      design), in MuJoCo's z-up axes.

All messages are JSON with a JSON-Schema (``jsonschema`` encoding; Foxglove's published
schemas for the Foxglove topics), so Foxglove opens them. Log (and publish) times are
on a real clock: the run's start time (wall clock, ``run.start_time_ns`` and
``run.start_time`` in the metadata) plus the simulated time; the Foxglove payloads carry
their log times as ``timestamp`` (the viewer files transforms by it) and nothing else of
the wall clock, so two runs of the same inputs write the same messages but for those.

Crash safety
    The writer closes the current chunk and flushes the file after every block of
    ``block_duration`` simulated seconds (0.5 s by default), so a process killed with
    SIGKILL leaves every completed block on disk; only the summary section at the end and
    the block in progress are missing. :func:`read_log` reads such a file record by
    record and reports ``complete = False``; :func:`recover` (``whipple log recover
    killed.mcap fixed.mcap``) rewrites it as a complete, indexed file for viewers.
"""

from __future__ import annotations

import io
import itertools
import json
import math
import os
import struct
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from mcap.reader import StreamReader
from mcap.records import Channel, Message, Metadata

from whipple.errors import InputError
from whipple.linear.parameters import ParameterSet
from whipple.models.profiles import Profile

from . import foxglove as fx
from .inputs import describe_input
from .live import LiveServer
from .live import current as current_live
from .mcapstream import MAGIC, BlockWriter
from .rollout import TRACE_UNITS, Rollout, Simulator
from .signals import deferred_signals, run_status
from .state import Perturbation
from .theory import MODE_NAMES, linear_eigenvalues

__all__ = [
    "STATE_TOPIC",
    "EIGEN_TOPIC",
    "TF_TOPIC",
    "SCENE_TOPICS",
    "STATE_FIELDS",
    "McapLog",
    "LogWriter",
    "record",
    "read_log",
    "recover",
    "verify_log",
    "describe_log",
    "inspect_log",
    "LOG_STATES",
    "LogIntegrityError",
    "FINISHED_STATUSES",
]

#: ``result.status`` values of a run that ran to its end (``suspect``: it did, but a
#: physical check failed). Others (``error``, ``interrupted``, ``terminated``,
#: ``recovered``) mark a run that stopped early.
FINISHED_STATUSES = ("completed", "fallen", "suspect")


class LogIntegrityError(InputError):
    """A log's bytes are not what its writer wrote (bad CRC, magic, footer or record)."""


STATE_TOPIC = "/sim/state"
EIGEN_TOPIC = "/linear/eigenvalues"
TF_TOPIC = fx.TF_TOPIC
SCENE_TOPICS = fx.SCENE_TOPICS

#: Fields of a ``/sim/state`` message: a subset of :data:`sim.rollout.TRACE_NAMES`, the
#: same for every engine (:mod:`whipple.sim.engines`; the per-message JSON encoding is the
#: main logging cost; the slip speeds are summarised in the ``result`` record instead).
STATE_FIELDS: tuple[str, ...] = (
    "t",
    "roll",
    "steer",
    "roll_rate",
    "steer_rate",
    "yaw",
    "yaw_rate",
    "speed",
    "x",
    "y",
    "steer_torque",
    "pitch",
    "rear_wheel",
    "front_wheel",
    "energy",
)

_STATE_SCHEMA = {
    "title": "whipple.SimState",
    "description": "State of the bicycle (MuJoCo or the exact model) at one record (SI "
    "units, radians; Meijaard 2007 signs: roll, steer, yaw and y positive to the right).",
    "type": "object",
    "properties": {
        name: {"type": "number", "description": f"{name} ({TRACE_UNITS[name]})"}
        for name in STATE_FIELDS
    },
    "required": list(STATE_FIELDS),
}
_EIGEN_SCHEMA = {
    "title": "whipple.LinearEigenvalues",
    "description": "Eigenvalues (1/s) of the linear Whipple model at the run's speed.",
    "type": "object",
    "properties": {
        "speed": {"type": "number", "description": "forward speed (m/s)"},
        "modes": {"type": "array", "items": {"type": "string"}},
        "real": {"type": "array", "items": {"type": "number"}},
        "imag": {"type": "array", "items": {"type": "number"}},
        "weave_real": {"type": "number"},
        "weave_imag": {"type": "number"},
        "capsize": {"type": "number"},
        "castor": {"type": "number"},
    },
    "required": ["speed", "modes", "real", "imag"],
}


# %.17g round-trips every double exactly and is faster than repr (the encoding of the
# numbers is most of the logging cost).
_STATE_TEMPLATE = "{" + ", ".join(f'"{k}": %.17g' for k in STATE_FIELDS) + "}"


class LogWriter:
    """Streaming MCAP writer for one rollout.

    Parameters
    ----------
    path : str or Path
        Output file (overwritten).
    metadata : dict
        Run metadata; values that are not strings are stored as JSON. ``start_time_ns``
        and ``start_time`` (ISO 8601, UTC) are added unless present.
    start_time_ns : int, optional
        Wall-clock time of the start (ns since the Unix epoch) added to every log time;
        default ``metadata["start_time_ns"]`` if given, else now.
    foxglove : bool
        Also write ``/tf`` and the :data:`SCENE_TOPICS` (needs the geometry in
        ``metadata["parameters_used"]`` or ``metadata["parameters"]``; left out without).
    live : sim.live.LiveServer, optional
        Also publish every message to this Foxglove WebSocket server (default: the one
        of an enclosing :func:`sim.live.serving` block, if any).

    Notes
    -----
    Use :meth:`write_eigenvalues`, then :meth:`write_block` for each block of traces
    (each call ends the chunks of the block and flushes), then :meth:`close`.
    """

    def __init__(
        self,
        path: str | Path,
        metadata: dict,
        *,
        start_time_ns: int | None = None,
        foxglove: bool = True,
        live: LiveServer | None = None,
    ):
        self.path = Path(path)
        metadata = dict(metadata)
        if start_time_ns is None:
            start_time_ns = metadata.get("start_time_ns")
        if start_time_ns is None:
            start_time_ns = time.time_ns()
        self.start_time_ns = int(start_time_ns)
        metadata.setdefault("start_time_ns", self.start_time_ns)
        metadata.setdefault(
            "start_time",
            datetime.fromtimestamp(self.start_time_ns // 10**9, UTC)
            .replace(microsecond=(self.start_time_ns % 10**9) // 1000)
            .isoformat(),
        )
        self._meta = metadata
        self._geometry = _geometry(metadata) if foxglove else None
        try:
            raw = open(self.path, "wb")  # closed in close()
        except OSError as exc:
            raise _named(exc, self.path) from None
        self._file = _NamedFile(raw, self.path)
        try:
            with deferred_signals():  # a Ctrl-C here would leave a log that no one closes
                self._start(metadata, live)
        except BaseException as exc:  # closed with the status, as record() closes a run's
            self._abandon(exc)
            raise

    def _start(self, metadata: dict, live: LiveServer | None) -> None:
        """Write the header, the run's metadata, the schemas and channels, the bodies."""
        self._writer = BlockWriter(self._file, library="whipple-rig")
        self._live = live if live is not None else current_live()
        if self._live is not None:
            self._writer = _LiveTee(self._writer, self._live)
        self._writer.add_metadata("run", _stringify(metadata))
        sid = self._writer.register_schema(
            "whipple.SimState", "jsonschema", json.dumps(_STATE_SCHEMA).encode()
        )
        eid = self._writer.register_schema(
            "whipple.LinearEigenvalues", "jsonschema", json.dumps(_EIGEN_SCHEMA).encode()
        )
        self._state = self._writer.register_channel(STATE_TOPIC, "json", sid)
        self._eigen = self._writer.register_channel(EIGEN_TOPIC, "json", eid)
        self._seq = 0
        self._blocks = 0
        self._paths = fx.ContactPaths()
        if self._geometry is not None:
            tid = self._writer.register_schema(
                "foxglove.FrameTransforms", "jsonschema", fx.schema_bytes("FrameTransforms")
            )
            cid = self._writer.register_schema(
                "foxglove.SceneUpdate", "jsonschema", fx.schema_bytes("SceneUpdate")
            )
            self._tf = self._writer.register_channel(TF_TOPIC, "json", tid)
            self._scene = {t: self._writer.register_channel(t, "json", cid) for t in SCENE_TOPICS}
            self._scene_seq = dict.fromkeys(SCENE_TOPICS, 0)
            start = self.start_time_ns
            self._write_scene(fx.BODIES_TOPIC, [start], [fx.scene_bodies(self._geometry, start)])
        self._file.flush()

    def _abandon(self, exc: BaseException) -> None:
        """Close a log whose writer did not open it fully, with ``exc``'s status.

        Where writing fails again (a full disk) the file is closed as it is: a log
        without its closing magic, never renamed from ``NAME.partial``.
        """
        try:
            if hasattr(self, "_writer"):
                self.close_stopped(exc)
        except Exception:
            pass  # the original error is the one to report
        finally:
            self._file.close()

    def close_stopped(self, exc: BaseException) -> None:
        """Close the log of a run that ``exc`` stopped, with its status and the error.

        ``result.status`` is :func:`sim.signals.run_status` of ``exc`` (``interrupted``,
        ``terminated``, ``error``). A write that fails again (``OSError``: a full disk)
        is not raised: the original error is the one to report.

        Parameters
        ----------
        exc : BaseException
            What stopped the run.
        """
        try:
            self.close({"status": run_status(exc), "error": f"{type(exc).__name__}: {exc}"})
        except OSError:
            pass

    def _stamps(self, t) -> np.ndarray:
        sim_ns = np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
        return sim_ns + np.int64(self.start_time_ns)

    def _write_scene(self, topic: str, stamps, payloads: list[bytes]) -> None:
        stamps = np.asarray(stamps, dtype=np.int64)
        self._writer.write_block(self._scene[topic], stamps, payloads, self._scene_seq[topic])
        self._scene_seq[topic] += len(payloads)

    def write_eigenvalues(self, speed: float, eigenvalues: np.ndarray) -> None:
        """Write the linear prediction (eigenvalues in 1/s, order MODE_NAMES) at ``t = 0``.

        Parameters
        ----------
        speed : float
            The forward speed (m/s).
        eigenvalues : ndarray of complex, shape (4,)
            The linear eigenvalues (1/s), in the order of :data:`linear.eigen.MODE_NAMES`.
        """
        lam = np.asarray(eigenvalues, dtype=complex)
        msg = {
            "speed": float(speed),
            "modes": list(MODE_NAMES),
            "real": lam.real.tolist(),
            "imag": lam.imag.tolist(),
            "weave_real": float(lam[0].real),
            "weave_imag": float(lam[0].imag),
            "capsize": float(lam[2].real),
            "castor": float(lam[3].real),
        }
        with deferred_signals():
            self._writer.write_block(self._eigen, self._stamps([0.0]), [json.dumps(msg).encode()])

    def write_block(self, traces: dict[str, np.ndarray]) -> None:
        """Write one block of traces (``/sim/state``, ``/tf``, the scene), and flush.

        Parameters
        ----------
        traces : dict of str to ndarray
            One array per trace of the rollout (units in :data:`sim.rollout.TRACE_UNITS`),
            all of one length, ``t`` (s) among them.
        """
        cols = [np.asarray(traces[k], dtype=float).tolist() for k in STATE_FIELDS]
        stamps = self._stamps(traces["t"])
        template = _STATE_TEMPLATE
        # valid JSON for finite values (rollouts stop on non-finite states)
        payloads = [(template % row).encode() for row in zip(*cols, strict=True)]
        if not payloads:
            return
        with deferred_signals():  # the block's chunks whole, or not begun
            self._writer.write_block(self._state, stamps, payloads, self._seq)
            if self._geometry is not None:
                self._write_foxglove(traces, stamps)
            self._seq += len(payloads)
            self._blocks += 1
            if self._live is not None:
                self._live.flush()

    def _write_foxglove(self, traces: dict[str, np.ndarray], stamps: np.ndarray) -> None:
        g = self._geometry
        pose = fx.poses(g, traces)
        tf = fx.transforms_payloads(pose, traces, stamps)
        self._writer.write_block(self._tf, stamps, tf, self._seq)
        if self._blocks == 0:
            try:
                start = {k: float(np.asarray(traces[k])[0]) for k in STATE_FIELDS}
                speed = float(self._meta.get("speed", start["speed"]))
                duration = float(self._meta.get("duration", 0.0)) or 1.0
                path, lean = fx.linear_ghost(self._values, speed, start, duration)
                if np.isfinite(path).all() and np.isfinite(lean).all():
                    t0 = int(stamps[0])
                    self._write_scene(fx.GHOST_TOPIC, [t0], [fx.scene_ghost(path, lean, t0)])
            except (KeyError, TypeError, ValueError, ImportError):
                pass  # no ghost for a bicycle the linear model cannot take
        rear, front = fx.contact_paths(g, pose)
        history, tails = self._paths.block(rear, front, stamps)
        if history is not None:
            self._write_scene(fx.PATH_TOPIC, stamps[:1], [history])
        self._write_scene(fx.PATH_TAIL_TOPIC, stamps, tails)

    @property
    def _values(self) -> dict:
        return _parameter_values(self._meta) or {}

    def close(self, result: dict | None = None) -> None:
        """Write the ``result`` metadata and the summary, and close the file.

        Parameters
        ----------
        result : dict, optional
            What the run ended with (status, fall time, ...); values that are not
            strings are stored as JSON.
        """
        with deferred_signals():
            try:
                if self._live is not None:
                    self._live.flush()
                if result is not None:
                    self._writer.add_metadata("result", _stringify(result))
                self._writer.finish()
            finally:
                self._file.close()


class _LiveTee:
    """A :class:`~sim.mcapstream.BlockWriter` that also hands every channel and message
    to a live server (:mod:`sim.live`): the live view gets the log's very messages."""

    def __init__(self, writer: BlockWriter, live: LiveServer):
        self._w, self._live = writer, live
        self._schemas: dict[int, tuple[str, bytes]] = {}
        self._topics: dict[int, str] = {}

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = self._w.register_schema(name, encoding, data)
        self._schemas[sid] = (name, data)
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        cid = self._w.register_channel(topic, message_encoding, schema_id)
        self._live.add_channel(topic, *self._schemas[schema_id])
        self._topics[cid] = topic
        return cid

    def write_block(self, channel_id, log_times, payloads, first_sequence: int = 0) -> None:
        self._w.write_block(channel_id, log_times, payloads, first_sequence)
        self._live.publish(self._topics[channel_id], log_times, payloads)

    def __getattr__(self, name: str):
        return getattr(self._w, name)


def _parameter_values(meta: dict) -> dict | None:
    for key in ("parameters_used", "parameters"):
        values = meta.get(key)
        if isinstance(values, str):
            try:
                values = json.loads(values)
            except ValueError:
                values = None
        if isinstance(values, dict) and values:
            return values
    return None


def _geometry(meta: dict) -> fx.BikeGeometry | None:
    """The drawing geometry from run metadata, None if it has no usable parameters."""
    values = _parameter_values(meta)
    if values is None:
        return None
    try:
        g = fx.BikeGeometry.from_values(values)
    except (KeyError, TypeError, ValueError):
        return None
    ok = np.isfinite(np.r_[g.rR, g.rF, g.front_pos, g.anchor, g.axis, g.b_com, g.h_com])
    return g if ok.all() else None


def _named(exc: OSError, path: Path) -> OSError:
    """The same OSError with the file named (a full disk says which file)."""
    if exc.filename is not None:
        return exc
    return type(exc)(exc.errno, exc.strerror or str(exc), str(path))


class _NamedFile:
    """A binary file whose write errors name the file."""

    def __init__(self, f, path: Path):
        self._f, self._path = f, path

    def write(self, data: bytes) -> int:
        try:
            return self._f.write(data)
        except OSError as exc:
            raise _named(exc, self._path) from None

    def flush(self) -> None:
        try:
            self._f.flush()
        except OSError as exc:
            raise _named(exc, self._path) from None

    def tell(self) -> int:
        return self._f.tell()

    def close(self) -> None:
        try:
            self._f.close()
        except OSError as exc:
            raise _named(exc, self._path) from None


def _stringify(meta: dict) -> dict[str, str]:
    return {k: v if isinstance(v, str) else json.dumps(v) for k, v in meta.items()}


def record(
    path: str | Path,
    p: ParameterSet | Simulator,
    speed: float,
    duration: float,
    perturbation: Perturbation | None = None,
    *,
    profile: Profile | str | None = None,
    block_duration: float = 0.5,
    on_block: Callable[[dict[str, np.ndarray]], None] | None = None,
    **run_kwargs,
) -> Rollout:
    """Run one rollout and stream it to an MCAP file.

    Parameters
    ----------
    path : str or Path
        Output ``.mcap`` file.
    p : ParameterSet or Simulator
        The bicycle, or an already built simulator (its profile is used and ``profile``
        is ignored).
    speed, duration : float
        Initial speed (m/s) and simulated time (s).
    perturbation : Perturbation, optional
    profile : Profile, str or None
        Numerical settings: a profile object, a name resolved once by
        :func:`models.profiles.get_profile`, or ``None`` for the one default
        (:data:`models.profiles.DEFAULT_PROFILE`).
    block_duration : float
        Simulated seconds between flushes (s); bounds what a killed run loses.
    on_block : callable, optional
        Also called with each block after it is on disk.
    **run_kwargs
        Passed to :meth:`sim.rollout.Simulator.run`.

    Returns
    -------
    Rollout
    """
    if isinstance(p, Simulator):
        sim, p = p, p.params
    else:
        sim = Simulator(p, profile)
    pert = perturbation or Perturbation()
    sim.plan(speed, duration, block_duration=block_duration, perturbation=pert, **run_kwargs)
    from .rollout import run_metadata

    meta = run_metadata(sim.built, p)
    meta.update(sim.engine_metadata())
    meta.update(
        {
            "speed": float(speed),
            "duration": float(duration),
            "perturbation": pert.as_dict(),
            "record_rate": float(run_kwargs.get("record_rate", 200.0)),
            "steer_torque": describe_input(run_kwargs.get("steer_torque")),
            "control_rate": run_kwargs.get("control_rate") or "every step",
            "rig": "whipple-rig",
        }
    )
    writer = LogWriter(path, meta)
    try:
        writer.write_eigenvalues(speed, linear_eigenvalues(p, speed)[0])

        def block(traces: dict[str, np.ndarray]) -> None:
            writer.write_block(traces)
            if on_block is not None:
                on_block(traces)

        result = sim.run(
            speed, duration, pert, on_block=block, block_duration=block_duration, **run_kwargs
        )
    except BaseException as exc:
        writer.close_stopped(exc)
        raise
    writer.close(
        {
            "status": result.status,
            "warnings": result.warnings,
            "checks": result.metadata.get("checks"),
            "steer_impulse_applied": result.metadata.get("steer_impulse_applied"),
            "fall_time": result.fall_time,
            "n_records": len(result.t),
            "n_steps": result.n_steps,
            "wall_time": result.wall_time,
            "t_end": float(result.t[-1]),
            "speed_start": float(result["speed"][0]),
            "speed_end": float(result["speed"][-1]),
            "energy_start": float(result["energy"][0]),
            "energy_end": float(result["energy"][-1]),
            "max_slip": float(result["slip"].max()),
        }
    )
    return result


@dataclass
class McapLog:
    """Contents of a rollout log.

    Attributes
    ----------
    traces : dict of str to ndarray
        ``/sim/state`` fields, one value per message, in time order.
    eigenvalues : ndarray (4,), complex, or None
        Linear prediction from ``/linear/eigenvalues`` (1/s).
    eigen_speed : float or None
        Its speed (m/s).
    metadata : dict of str to dict
        Metadata records by name (``run``, ``result``), JSON values decoded.
    complete : bool
        True only for an intact file (every CRC checked: ``verified``) whose run ran to
        its end (``result.status`` in :data:`FINISHED_STATUSES`). False for a file that
        ends early (killed writer), a run that stopped (error, Ctrl-C, SIGTERM) and a
        corrupted file.
    verified : bool
        The file passed :func:`verify_log`.
    problem : str or None
        Why it did not (``None`` when verified).
    topics : dict of str to int
        Messages read per topic, in the order the channels appear.
    """

    traces: dict[str, np.ndarray]
    eigenvalues: np.ndarray | None
    eigen_speed: float | None
    metadata: dict[str, dict] = field(default_factory=dict)
    complete: bool = True
    verified: bool = False
    problem: str | None = None
    topics: dict[str, int] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``result.status``, or ``"incomplete"`` / ``"corrupt"`` when there is none to trust."""
        if not self.verified and self.problem and "result" in self.metadata:
            return "corrupt"
        return str(self.metadata.get("result", {}).get("status", "incomplete"))

    @property
    def t(self) -> np.ndarray:
        """Record times (s)."""
        return self.traces.get("t", np.zeros(0))


def _decode(value: str):
    try:
        return json.loads(value)
    except ValueError:
        return value


_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, offsets start, CRC
_DATA_END = struct.Struct("<BQI")  # opcode, length, data-section CRC


def _integrity(data: bytes) -> str | None:
    """Why ``data`` is not an intact log written by :class:`LogWriter` (None if it is)."""
    n = len(data)
    if n < 2 * len(MAGIC) + _FOOTER.size + _DATA_END.size:
        return "not an MCAP file (too short)" if n else "empty file"
    if data[: len(MAGIC)] != MAGIC:
        return "not an MCAP file (bad leading magic)"
    if data[-len(MAGIC) :] != MAGIC:
        return "no footer (the writer did not finish: killed or interrupted?)"
    at = n - len(MAGIC) - _FOOTER.size
    op, length, summary_start, _, summary_crc = _FOOTER.unpack_from(data, at)
    if op != 0x02 or length != 20:
        return "bad footer record"
    end = summary_start - _DATA_END.size
    if not len(MAGIC) <= end < at:
        return "bad summary offset in the footer"
    op, length, data_crc = _DATA_END.unpack_from(data, end)
    if op != 0x0F or length != 4:
        return "bad DataEnd record"
    if data_crc == 0 or zlib.crc32(data[:end]) != data_crc:
        return "data section CRC mismatch (the file was altered after it was written)"
    if summary_crc == 0 or zlib.crc32(data[summary_start : at + 25]) != summary_crc:
        return "summary CRC mismatch (the file was altered after it was written)"
    try:
        records = list(StreamReader(io.BytesIO(data), validate_crcs=True).records)
    except Exception as exc:  # the CRCs matched, so this is a foreign or broken writer
        return f"undecodable record ({type(exc).__name__}: {exc})"
    if not records or type(records[-1]).__name__ != "Footer":
        return "records do not end with a footer"
    return None


def verify_log(path: str | Path) -> bytes:
    """Check every CRC, the magic and the footer of a finished log; return its bytes.

    A log written by :class:`LogWriter` carries CRC-32s over the data section, each
    chunk and the summary, so any change to any byte after it was written is found.

    Parameters
    ----------
    path : str or Path
        The log.

    Raises
    ------
    LogIntegrityError
        Naming the file and what is wrong (a killed writer's file is reported as having
        no footer).
    OSError
        If the file cannot be read.
    """
    data = Path(path).read_bytes()
    problem = _integrity(data)
    if problem is not None:
        raise LogIntegrityError(f"{path}: {problem}")
    return data


def _number(value: object) -> float:
    """A JSON value as a float, NaN where it is not a number (damaged records)."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def read_log(path: str | Path) -> McapLog:
    """Read a log written by :func:`record`, also one whose writer was killed.

    The whole file is checked first (:func:`verify_log`; the result is in
    ``verified``, ``problem`` and ``complete``), then read record by record from the
    start (no index needed), so a file cut short by SIGKILL yields every message up to
    the last complete chunk.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    McapLog
    """
    channels: dict[int, str] = {}
    topics: dict[str, int] = {}
    rows: list[dict] = []
    eigen: dict | None = None
    metadata: dict[str, dict] = {}
    truncated = False
    data = Path(path).read_bytes()
    problem = _integrity(data)
    with io.BytesIO(data) as f:
        reader = StreamReader(f, skip_magic=False)
        try:
            for rec in reader.records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                    topics.setdefault(rec.topic, 0)
                elif isinstance(rec, Message):
                    topic = channels.get(rec.channel_id)
                    if topic is not None:
                        topics[topic] += 1
                    if topic == STATE_TOPIC:
                        rows.append(json.loads(rec.data))
                    elif topic == EIGEN_TOPIC:
                        eigen = json.loads(rec.data)
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = {k: _decode(v) for k, v in rec.metadata.items()}
        except Exception:  # any decoding failure means a truncated tail
            truncated = True
    lam = None
    speed = None
    try:
        traces = {
            k: np.array([r.get(k, math.nan) for r in rows], dtype=float) for k in STATE_FIELDS
        }
        if eigen is not None:
            lam = np.array(eigen["real"], dtype=float) + 1j * np.array(eigen["imag"], dtype=float)
            speed = float(eigen["speed"])
    except (KeyError, TypeError, ValueError, AttributeError):
        # A damaged record whose bytes still parse (the CRC check has said so already):
        # keep what reads and mark the log unverified.
        truncated = True
        traces = {
            k: np.array([_number(r.get(k)) if isinstance(r, dict) else math.nan for r in rows])
            for k in STATE_FIELDS
        }
    verified = problem is None and not truncated
    status = metadata.get("result", {}).get("status")
    complete = verified and status in FINISHED_STATUSES
    return McapLog(traces, lam, speed, metadata, complete, verified, problem, topics)


def recover(src: str | Path, dst: str | Path) -> McapLog:
    """Rewrite a (possibly truncated) log as a complete, indexed MCAP file.

    For viewers that need the summary section (index) of a file whose writer was killed.
    The ``result`` record of the copy has ``status = "recovered"`` unless the source had
    one.

    Parameters
    ----------
    src : str or Path
        Log written by :func:`record`, complete or not.
    dst : str or Path
        Output file.

    Returns
    -------
    McapLog
        What was read from ``src``.

    Raises
    ------
    ValueError
        If ``src`` is empty, not an MCAP file, or holds no run of this rig (message names
        the file); nothing is written then.
    """
    data = Path(src).read_bytes()
    if not data:
        raise InputError(f"{src}: empty file, nothing to recover")
    if data[: len(MAGIC)] != MAGIC:
        raise InputError(f"{src}: not an MCAP file (no MCAP magic at the start)")
    log = read_log(src)
    if "run" not in log.metadata:
        raise InputError(f"{src}: no run metadata: not a rollout log of whipple-rig")
    result = dict(
        log.metadata.get("result")
        or {"status": "recovered", "n_records": int(log.t.size), "source": str(src)}
    )
    if log.problem and "result" in log.metadata:
        result["recovered_from"] = log.problem
    dst = Path(dst)
    tmp = dst.with_name(dst.name + ".tmp")
    try:
        run = log.metadata.get("run", {})
        # the same log times as the source (0: a log from before real-clock times)
        start = run.get("start_time_ns", 0) if isinstance(run, dict) else 0
        writer = LogWriter(tmp, run if isinstance(run, dict) else {}, start_time_ns=int(start))
        if log.eigenvalues is not None:
            writer.write_eigenvalues(log.eigen_speed, log.eigenvalues)
        t = log.t
        if t.size:
            # blocks of 0.5 s as the writer's (the contact path's messages are per block)
            cuts = np.searchsorted(t, np.arange(0.5, t[-1], 0.5), side="right")
            for a, b in itertools.pairwise([0, *cuts.tolist(), t.size]):
                if b > a:
                    writer.write_block({k: v[a:b] for k, v in log.traces.items()})
        writer.close(result)
        os.replace(tmp, dst)
    finally:
        tmp.unlink(missing_ok=True)
    return log


#: What :func:`inspect_log` calls a log: ``complete``, or why it is not.
LOG_STATES: tuple[str, ...] = ("complete", "interrupted", "incomplete", "corrupt")


def describe_log(path: str | Path) -> list[str]:
    """Lines saying what a log holds and whether it is complete, for ``info``.

    Parameters
    ----------
    path : str or Path
        The log.
    """
    return inspect_log(path)[1]


def _plain(value: object) -> str:
    """A result value as ``log info`` prints it: no Python ``repr``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "; ".join(_plain(v) for v in value) if value else "none"
    if isinstance(value, dict):
        inner = ", ".join(f"{k.replace('_', ' ')} {_plain(v)}" for k, v in value.items())
        return f"({inner})" if value else "none"
    return str(value)


def inspect_log(path: str | Path) -> tuple[str, list[str]]:
    """The state of a log (one of :data:`LOG_STATES`) and the lines of :func:`describe_log`.

    Parameters
    ----------
    path : str or Path
        The log.

    Returns
    -------
    state : str
        ``complete``; ``interrupted`` (verified, closed with the status of a run that
        stopped early); ``incomplete`` (no footer: the writer was killed); ``corrupt``
        (anything that does not verify).
    lines : list of str
        What ``whipple log info`` prints.
    """
    log = read_log(path)
    run = log.metadata.get("run", {})
    result = log.metadata.get("result")
    t_end = f"{log.t[-1]:g}" if log.t.size else "-"
    if log.complete:
        word, state = "complete", f"complete ({log.status})"
    elif result is not None and log.verified:
        word = "interrupted"
        state = f"INTERRUPTED: the run stopped early (status {result.get('status')!r})"
    elif log.problem and log.problem.startswith("no footer"):
        word, state = "incomplete", "INCOMPLETE: the file ends early (writer killed?)"
    else:
        word, state = "corrupt", f"CORRUPT or unreadable: {log.problem}"
    lines = [f"{path}: {state}"]
    if isinstance(run, dict) and run:
        prof = run.get("profile", {})
        engine = (
            "engine exact (whipple.nonlinear)"
            if run.get("engine") == "exact"
            else f"MuJoCo {run.get('mujoco_version')}"
        )
        lines.append(
            f"  bike {run.get('bike')}, profile "
            f"{prof.get('name') if isinstance(prof, dict) else prof}, "
            f"speed {run.get('speed')} m/s, {engine}, git {run.get('git_revision')}"
        )
    if isinstance(run, dict) and "start_time" in run:
        lines.append(f"  started {run['start_time']} (log times = start + simulated time)")
    lines.append(f"  {log.t.size} records, t = 0 to {t_end} s")
    if isinstance(result, dict):
        lines.append(
            "  result: "
            + "; ".join(f"{k.replace('_', ' ')} {_plain(v)}" for k, v in result.items())
        )
    else:
        lines.append(f"  result: {_plain(result)}")
    if log.topics:
        lines.append(
            "  topics: "
            + ", ".join(f"{k} ({n} message{'' if n == 1 else 's'})" for k, n in log.topics.items())
        )
    return word, lines
