# Nonlinear-vs-linear comparison of the built-in bicycles. The report's summary becomes
# the job summary; the whole report directory (Markdown, JSON, PNG plots, MCAP logs) is
# uploaded as an artifact. `whipple compare` exits non-zero when any compared eigenvalue
# is outside the tolerance, which fails the job.
#
# Hardened for `zizmor --offline` (tests/test_faults.py runs it, and check-jsonschema's
# workflow schema): actions pinned to commit SHAs (the tag in the comment), read-only
# token, checkout credentials not persisted (the report directory is uploaded), matrix
# values passed through the environment rather than expanded into scripts.
name: compare

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  tests:
    runs-on: ubuntu-latest
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@11bd71901bbe5b1630ceea73d27597364c9af683 # v4.2.2
        with:
          persist-credentials: false
      - uses: actions/setup-python@a26af69be951a213d495a4c3e4e4022e16d87065 # v5
        with:
          python-version: "3.11"
      - name: Tests (make test installs everything itself; system-deps uses sudo for apt)
        run: make test

  compare:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    strategy:
      fail-fast: false
      matrix:
        bike: [benchmark, assignment]
    env:
      BIKE: ${{ matrix.bike }}
    steps:
      - uses: actions/checkout@11bd71901bbe5b1630ceea73d27597364c9af683 # v4.2.2
        with:
          persist-credentials: false
      - uses: actions/setup-python@a26af69be951a213d495a4c3e4e4022e16d87065 # v5
        with:
          python-version: "3.11"
      - name: Set up
        run: make setup
      - name: Compare MuJoCo with linear theory
        run: |
          .venv/bin/whipple compare --bike "$BIKE" --speeds 3,4,5,6,7 \
            --profile accurate --out "report-$BIKE"
      - name: Job summary
        if: always()
        run: |
          if [ -f "report-$BIKE/report.md" ]; then
            cat "report-$BIKE/report.md" >> "$GITHUB_STEP_SUMMARY"
          fi
      - uses: actions/upload-artifact@ea165f8d65b6e75b540449e92b4886f43607fa02 # v4.6.2
        if: always()
        with:
          name: report-${{ matrix.bike }}
          path: report-${{ matrix.bike }}

  nonlinear:
    # MuJoCo against the exact nonlinear Whipple model (trajectories, error split, IFToMM
    # M1-M3, a steady turn) beside the eigenvalue comparison; exits non-zero when an
    # eigenvalue or a trajectory is outside its tolerance.
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@11bd71901bbe5b1630ceea73d27597364c9af683 # v4.2.2
        with:
          persist-credentials: false
      - uses: actions/setup-python@a26af69be951a213d495a4c3e4e4022e16d87065 # v5
        with:
          python-version: "3.11"
      - name: Set up
        run: make setup
      - name: Compare MuJoCo with the exact nonlinear model
        run: |
          .venv/bin/whipple compare --bike benchmark --speeds 4,5,6 --profile accurate \
            --reference exact --out report-nonlinear
      - name: Job summary
        if: always()
        run: |
          if [ -f report-nonlinear/report.md ]; then
            cat report-nonlinear/report.md >> "$GITHUB_STEP_SUMMARY"
          fi
      - uses: actions/upload-artifact@ea165f8d65b6e75b540449e92b4886f43607fa02 # v4.6.2
        if: always()
        with:
          name: report-nonlinear
          path: report-nonlinear
