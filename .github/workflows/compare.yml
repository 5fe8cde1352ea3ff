# Nonlinear-vs-linear comparison of the built-in bicycles. The report's summary becomes
# the job summary; the whole report directory (Markdown, JSON, PNG plots, MCAP logs) is
# uploaded as an artifact. `whipple compare` exits non-zero when any compared eigenvalue
# is outside the tolerance, which fails the job.
name: compare

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

jobs:
  tests:
    runs-on: ubuntu-latest
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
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
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Set up
        run: make setup
      - name: Compare MuJoCo with linear theory
        run: |
          .venv/bin/whipple compare --bike ${{ matrix.bike }} --speeds 3,4,5,6,7 \
            --profile accurate --out report-${{ matrix.bike }}
      - name: Job summary
        if: always()
        run: |
          if [ -f report-${{ matrix.bike }}/report.md ]; then
            cat report-${{ matrix.bike }}/report.md >> "$GITHUB_STEP_SUMMARY"
          fi
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: report-${{ matrix.bike }}
          path: report-${{ matrix.bike }}
