"""Cost of the Foxglove topics in the MCAP writer, per record, and of the alternatives.

Usage::

    python benchmarks/bench_foxglove.py                 # this tree
    python benchmarks/bench_foxglove.py --tree OLD      # another revision's code, e.g.
        # mkdir /tmp/old && git archive 0ca0210 | tar -x -C /tmp/old
        # python benchmarks/bench_foxglove.py --tree /tmp/old

(a) The writer (``LogWriter``: ``write_eigenvalues``, ``write_block`` for each block,
``close``) on the blocks of one recorded 8 s run at 100 Hz (the CLI's rate) and 200 Hz,
blocks of 0.5 s, with and without the Foxglove topics: CPU time (``time.process_time``,
least of ``--repeat``) per record, messages and bytes of the file. ``--tree`` imports the
``whipple`` package from another checkout (its folders mapped as pyproject.toml maps
them), so the same measurement runs on the code before a change.

(b) ``/tf`` payloads of one block built two ways: our JSON templates (what the log
holds) and ``foxglove-sdk``'s schema classes (``foxglove.messages.FrameTransforms`` ...
``.encode()``, protobuf), per record; skipped without the SDK.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

MAPPED = ("linear", "design", "nonlinear", "models", "sim", "compare", "pictures")


def use_tree(tree: Path) -> None:
    """Import ``whipple`` from ``tree`` (a checkout), folders mapped as in pyproject.toml."""
    root = Path(tempfile.mkdtemp(prefix="whipple-tree-")) / "whipple"
    root.mkdir()
    for item in (tree / "whipple").iterdir():
        (root / item.name).symlink_to(item)
    for name in MAPPED:
        if (tree / name).is_dir():
            (root / name).symlink_to(tree / name)
    sys.path.insert(0, str(root.parent))


def writer_cost(repeat: int) -> None:
    import numpy as np

    import whipple.sim.mcaplog as mcaplog
    from whipple.linear.parameters import load
    from whipple.sim.mcaplog import LogWriter, read_log
    from whipple.sim.rollout import Simulator, run_metadata
    from whipple.sim.state import Perturbation
    from whipple.sim.theory import linear_eigenvalues

    print(f"whipple.sim.mcaplog from {Path(mcaplog.__file__).resolve().parent}")
    p = load("benchmark")
    sim = Simulator(p, "fast")
    eig = linear_eigenvalues(p, 5.0)[0]
    for rate in (100.0, 200.0):
        r = sim.run(5.0, 8.0, Perturbation.kick(0.3), record_rate=rate)
        meta = run_metadata(sim.built, p) | {"speed": 5.0, "duration": 8.0}
        n = len(r.t)
        per = round(0.5 * rate)
        blocks = [{k: np.asarray(v)[i : i + per] for k, v in r.traces.items()}
                  for i in range(0, n, per)]  # fmt: skip
        print(f"\n8 s at {rate:g} Hz: {n} records, {len(blocks)} blocks; least of {repeat}")
        base = None
        with tempfile.TemporaryDirectory() as tmp:
            for fox in (False, True):
                best = float("inf")
                out = Path(tmp) / "w.mcap"
                for _ in range(repeat):
                    t0 = time.process_time()
                    w = LogWriter(out, meta, foxglove=fox)
                    w.write_eigenvalues(5.0, eig)
                    for b in blocks:
                        w.write_block(b)
                    w.close({"status": "completed"})
                    best = min(best, time.process_time() - t0)
                topics = read_log(out).topics
                size = out.stat().st_size
                what = "with the Foxglove topics" if fox else "/sim/state only"
                extra = "" if base is None else f", Foxglove part {(best - base) / n * 1e6:.1f} us"
                print(
                    f"  {what:<26} {best / n * 1e6:6.1f} us per record{extra}; "
                    f"{sum(topics.values())} messages, {size / 1e3:.0f} kB "
                    f"({size / n:.0f} B per record)"
                )
                if not fox:
                    base = best
                else:
                    print("    topics: " + ", ".join(f"{k} {v}" for k, v in topics.items()))


def tf_build_cost(repeat: int) -> None:
    try:
        from foxglove import messages as fm
    except ImportError:
        print("\n(no foxglove-sdk: schema classes not timed)")
        return
    import numpy as np

    from whipple.linear.parameters import load
    from whipple.sim import foxglove as fx
    from whipple.sim.rollout import Simulator
    from whipple.sim.state import Perturbation

    p = load("benchmark")
    sim = Simulator(p, "fast")
    r = sim.run(5.0, 0.5, Perturbation.kick(0.3), record_rate=200.0)
    traces = {k: np.asarray(v) for k, v in r.traces.items()}
    g = fx.BikeGeometry.from_values(sim.built.values)
    stamps = (1_700_000_000 * 10**9 + np.rint(traces["t"] * 1e9)).astype(np.int64)
    n = len(stamps)

    def ours():
        pose = fx.poses(g, traces)
        return fx.transforms_payloads(pose, traces, stamps)

    def sdk():
        pose = fx.poses(g, traces)
        out = []
        parents = fx.TF_PARENTS
        half_r = -0.5 * traces["rear_wheel"]
        half_f = -0.5 * traces["front_wheel"]
        sin_cos = {n: (np.sin(h), np.cos(h)) for n, h in (("rear_wheel", half_r),
                                                          ("front_wheel", half_f))}  # fmt: skip
        ground = np.round(pose["rear_frame"][0][:, :2])
        for i in range(n):
            ts = fm.Timestamp(sec=int(stamps[i] // 10**9), nsec=int(stamps[i] % 10**9))
            tfs = []
            for name in ("rear_frame", "front_frame"):
                pos, q = pose[name][0][i], pose[name][1][i]
                tfs.append(fm.FrameTransform(
                    timestamp=ts, parent_frame_id=parents[name], child_frame_id=name,
                    translation=fm.Vector3(x=pos[0], y=pos[1], z=pos[2]),
                    rotation=fm.Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])))  # fmt: skip
            for name, (sin, cos) in sin_cos.items():
                tfs.append(fm.FrameTransform(
                    timestamp=ts, parent_frame_id=parents[name], child_frame_id=name,
                    translation=fm.Vector3(x=0, y=0, z=0),
                    rotation=fm.Quaternion(x=0, y=sin[i], z=0, w=cos[i])))  # fmt: skip
            tfs.append(fm.FrameTransform(
                timestamp=ts, parent_frame_id="world", child_frame_id=fx.GROUND,
                translation=fm.Vector3(x=ground[i, 0], y=ground[i, 1], z=0),
                rotation=fm.Quaternion(x=0, y=0, z=0, w=1)))  # fmt: skip
            out.append(fm.FrameTransforms(transforms=tfs).encode())
        return out

    print(f"\n/tf payloads of one block ({n} records), least of {repeat}")
    for name, fn in (("JSON templates (the log's)", ours), ("foxglove-sdk classes, protobuf", sdk)):
        best = float("inf")
        for _ in range(repeat):
            t0 = time.process_time()
            payloads = fn()
            best = min(best, time.process_time() - t0)
        size = sum(map(len, payloads)) / n
        print(f"  {name:<32} {best / n * 1e6:6.1f} us per record, {size:.0f} B per record")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, help="import whipple from this checkout")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    if args.tree is not None:
        use_tree(args.tree.resolve())
    writer_cost(args.repeat)
    if args.tree is None:
        tf_build_cost(args.repeat)


if __name__ == "__main__":
    main()
