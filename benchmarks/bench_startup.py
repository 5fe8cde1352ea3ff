"""Start-up cost of the ``whipple`` command, per command; prints one table.

Run with ``make bench`` (or ``python benchmarks/bench_startup.py [REPEAT]``). Each row
starts a fresh interpreter (the installed ``whipple`` script, as a user types it) and
reports, over ``REPEAT`` runs (default 7):

* wall: the best wall time of the whole process (s);
* CPU: the best user + system CPU time of the process (s), less sensitive than the wall
  time to other load on the machine;
* modules: how many modules the process imported (``python -X importtime``), and whether
  numpy, scipy, matplotlib or mujoco were among them.

The first row, ``python -c pass``, is the interpreter's own floor on the same machine.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import time

#: (label, arguments after ``whipple``).
COMMANDS: list[tuple[str, list[str]]] = [
    ("--version", ["--version"]),
    ("--help", ["--help"]),
    ("stability --help", ["stability", "--help"]),
    ("eig --help", ["eig", "--help"]),
    ("matrices --help", ["matrices", "--help"]),
    ("params --help", ["params", "--help"]),
    ("plot --help", ["plot", "--help"]),
    ("uncertainty --help", ["uncertainty", "--help"]),
    ("simulate --help", ["simulate", "--help"]),
    ("compare --help", ["compare", "--help"]),
    ("render --help", ["render", "--help"]),
    ("design --help", ["design", "--help"]),
    ("log --help", ["log", "--help"]),
    ("sweep --help", ["sweep", "--help"]),
    ("stability --bike benchmark", ["stability", "--bike", "benchmark"]),
    ("params --template", ["params", "--template"]),
]

HEAVY = ("numpy", "scipy", "matplotlib", "mujoco")


def _whipple() -> list[str]:
    script = shutil.which("whipple", path=os.path.dirname(sys.executable))
    if script is None:  # pragma: no cover - not installed in this interpreter's env
        return [sys.executable, "-m", "whipple"]
    return [sys.executable, script]


def _run(argv: list[str]) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _modules(argv: list[str]) -> tuple[int, str]:
    env = dict(os.environ, PYTHONPROFILEIMPORTTIME="1")
    res = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
    names = [
        line.split("|")[-1].strip()
        for line in res.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    ]
    names = [n for n in names if n and n != "package"]
    heavy = sorted({h for h in HEAVY for n in names if n.strip() == h})
    return len(names), ",".join(heavy) or "-"


def main(repeat: int = 7) -> None:
    exe = _whipple()
    rows = [("python -c pass", [sys.executable, "-c", "pass"])]
    rows += [(label, [*exe, *args]) for label, args in COMMANDS]
    print(f"{'command':<30} {'wall (s)':>9} {'CPU (s)':>9} {'modules':>8}  heavy imports")
    for label, argv in rows:
        runs = [_run(argv) for _ in range(repeat)]
        wall = min(w for w, _ in runs)
        cpu = min(c for _, c in runs)
        n, heavy = _modules(argv)
        print(f"{label:<30} {wall:9.3f} {cpu:9.3f} {n:8d}  {heavy}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
