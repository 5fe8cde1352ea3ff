"""Wall time of a full nonlinear report from scratch (issue 12: under 2 minutes here).

``python benchmarks/bench_nonlinear_report.py [OUT]`` does what
``whipple compare --bike benchmark --speeds 4,5,6 --reference exact --out OUT`` does, in
an empty folder (a temporary one by default): the eigenvalue comparison at 4, 5, 6 m/s
(accurate profile, 8 s per speed) and the nonlinear study (3 speeds x 5 kicks of 5 s,
each with the exact model, MuJoCo accurate and MuJoCo at twice the friction time constant;
IFToMM M1-M3; one fall at 2.5 m/s; one 10 s steady turn), then the report. Prints the
wall time of each part.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from whipple.compare.nonlinear import run_nonlinear_study
from whipple.compare.nonlinear_report import add_to_report
from whipple.compare.pipeline import run_comparison
from whipple.compare.report import write_report
from whipple.linear.parameters import load

SPEEDS = (4.0, 5.0, 6.0)


def main(argv: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(argv[0]) if argv else Path(tmp) / "report"
        if out.exists() and any(out.iterdir()):
            raise SystemExit(f"{out}: must be empty (the benchmark is from scratch)")
        p = load("benchmark")
        t0 = time.perf_counter()
        comp = run_comparison(p, SPEEDS, out, profile="accurate", progress=False)
        t1 = time.perf_counter()
        study = run_nonlinear_study(p, SPEEDS, out, profile="accurate")
        t2 = time.perf_counter()
        write_report(comp, out)
        add_to_report(out, study)
        t3 = time.perf_counter()
        n = len(study.cases) + (study.turn is not None)
        print("| part | wall s |")
        print("|---|---|")
        print(f"| eigenvalue comparison, {len(SPEEDS)} speeds | {t1 - t0:.1f} |")
        print(f"| nonlinear study, {n} cases (x2 engines, +MuJoCo at 2 tau) | {t2 - t1:.1f} |")
        print(f"| report files | {t3 - t2:.1f} |")
        print(f"| **total** (target 120 s) | **{t3 - t0:.1f}** |")
        print(f"passed: eigenvalues {comp.passed}, trajectories {study.passed}")


if __name__ == "__main__":
    main(sys.argv[1:])
