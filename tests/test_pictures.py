"""Figures of the linear theory and the geometry drawing, checked against numbers.

Matplotlib Agg only; every figure is drawn on a small ``Figure`` and inspected through
its artists (``gid``), not by pixels.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

from whipple.linear.eigen import eigenvalues
from whipple.linear.parameters import load
from whipple.linear.stability import summary
from whipple.pictures.geometry import body_ellipses, inertia_ellipse, plot_geometry
from whipple.pictures.linear_plots import (
    data_ylim,
    plot_eigenvalue_figure,
    plot_eigenvalues,
    plot_locus,
    real_root_breaks,
)

REF = json.loads((Path(__file__).parent / "reference" / "benchmark_meijaard2007.json").read_text())
V_B = REF["speeds"]["bifurcation"]


@pytest.fixture(scope="module")
def bench():
    return load("benchmark")


def _by_gid(ax, gid):
    arts = [a for a in (*ax.lines, *ax.patches, *ax.collections) if a.get_gid() == gid]
    assert arts, gid
    return arts


# --- eigenvalue plot -----------------------------------------------------------------------


def test_real_root_break_is_the_bifurcation(bench):
    b = real_root_breaks(bench, 0.0, 10.0)
    assert b.shape == (1,)
    assert b[0] == pytest.approx(V_B, abs=1e-9)
    assert real_root_breaks(bench, 1.0, 10.0).size == 0


def test_eigenvalue_plot_breaks_and_limits(bench):
    v = np.linspace(0.0, 10.0, 1001)
    ax = plot_eigenvalue_figure(bench, v)
    lam = eigenvalues(bench, v)
    # The break: an open marker at the double root, at the bifurcation speed.
    (mark,) = _by_gid(ax, "break")
    (xb,), (yb,) = mark.get_data()
    assert xb == pytest.approx(V_B, abs=1e-9)
    assert yb == pytest.approx(eigenvalues(bench, V_B + 1e-7)[0, 0].real, abs=2e-3)
    # The weave columns are gapped around it, the others (always real) are not.
    re0 = _by_gid(ax, "re_0")[0].get_ydata()
    gap = np.abs(v - V_B)
    assert np.all(np.isnan(re0[gap < 0.07])) and np.all(np.isfinite(re0[gap > 0.09]))
    assert np.all(np.isfinite(_by_gid(ax, "re_2")[0].get_ydata()))
    # No vertical line at the break (a vertical line would look like a jump).
    for line in ax.lines:
        x = np.asarray(line.get_xdata(), dtype=float)
        if x.size == 2 and x[0] == x[1]:
            assert abs(x[0] - V_B) > 1e-3 or line.get_transform() != ax.transData
    # The weave |Im| is drawn only where it is not zero.
    im0 = _by_gid(ax, "im_0")[0].get_ydata()
    assert np.all(np.isnan(im0[v < V_B]))
    # Limits from the data: weave and capsize whole, castor leaves and the legend says so.
    lo, hi = ax.get_ylim()
    assert lo < lam[:, 2].real.min() and hi > np.abs(lam[:, 0].imag).max()
    assert hi < 13.0 and lo > -8.0
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("castor (Re) leaves the plot: -24.6") for t in texts)
    ax2 = plot_eigenvalue_figure(bench, v, ylim=(-10.0, 10.0))
    assert ax2.get_ylim() == (-10.0, 10.0)


def test_labels_are_crossed_by_no_curve(bench):
    v = np.linspace(0.0, 10.0, 501)
    ax = plot_eigenvalue_figure(bench, v)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(ax.figure)
    canvas.draw()
    r = canvas.get_renderer()
    labels = [t for t in ax.texts if t.get_gid() == "speed_label"]
    assert sorted(t.get_text().split("= ")[1] for t in labels) == ["0.6843", "4.2924", "6.0243"]
    boxes = [t.get_window_extent(r) for t in labels] + [ax.get_legend().get_window_extent(r)]
    frame = ax.get_window_extent(r)
    for line in ax.lines:
        if line.get_transform() != ax.transData:
            continue
        xy = line.get_transform().transform(np.column_stack(line.get_data()).astype(float))
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        # only what is drawn: inside the axes
        xy = xy[(xy[:, 1] >= frame.y0) & (xy[:, 1] <= frame.y1)]
        for b in boxes:
            inside = (xy[:, 0] > b.x0) & (xy[:, 0] < b.x1) & (xy[:, 1] > b.y0) & (xy[:, 1] < b.y1)
            assert not np.any(inside), line.get_gid()


def test_breaks_found_without_a_summary(bench):
    v = np.linspace(0.0, 3.0, 301)
    ax = Figure().add_subplot()
    plot_eigenvalues(ax, v, eigenvalues(bench, v))
    (mark,) = _by_gid(ax, "break")
    assert mark.get_xdata()[0] == pytest.approx(V_B, abs=0.006)  # between samples


def test_data_ylim_holds_a_tame_castor():
    v = np.linspace(0, 1, 5)
    lam = np.tile(np.array([1.0 + 2j, 1.0 - 2j, -1.0, -2.5]), (5, 1))
    lo, hi = data_ylim(v, lam)
    assert lo < -2.5 and hi > 2.0


def test_locus_points_are_the_eigenvalues(bench):
    v = np.linspace(0.0, 10.0, 51)
    ax = plot_locus(bench, v)
    lam = eigenvalues(bench, v)
    for name, cols in (("weave", [0, 1]), ("capsize", [2]), ("castor", [3])):
        (sc,) = _by_gid(ax, f"locus_{name}")
        z = lam[:, cols].T.ravel()
        np.testing.assert_allclose(sc.get_offsets(), np.column_stack([z.real, z.imag]))
        np.testing.assert_allclose(sc.get_array(), np.tile(v, len(cols)))
    (b,) = _by_gid(ax, "locus_break")
    assert b.get_ydata()[0] == pytest.approx(0.0, abs=1e-3)
    st = summary(bench)
    assert st.weave_speed is not None
    assert ax.get_aspect() == 1.0


def test_locus_marks_the_modes_at_whole_speeds_and_leaves_no_blank_margin(bench):
    # Issue 26 item 20: the locus had a blank top margin (18 % of the figure) and its mode
    # markers merged into lines (201 speeds, 14-point markers without edges).
    import io

    ax = plot_locus(bench, np.linspace(0.0, 10.0, 201))
    ax.figure.savefig(io.BytesIO(), format="png")
    assert 1.0 - ax.get_position().y1 < 0.1  # only the title above the axes
    whole = [c for c in ax.collections if c.get_label().endswith("(markers at whole m/s)")]
    assert [c.get_label().split()[0] for c in whole] == ["weave", "capsize", "castor"]
    for c in whole:
        assert np.allclose(c.get_edgecolor()[0][:3], 0.0)  # black edges
        assert len(c.get_offsets()) == 11 * (2 if c.get_label().startswith("weave") else 1)
    assert {t.get_text() for t in ax.texts} >= {"weave", "capsize", "castor"}


# --- geometry --------------------------------------------------------------------------------


def test_geometry_drawing_has_the_parameters(bench):
    q = bench.values
    ax = plot_geometry(bench)
    (trail,) = _by_gid(ax, "trail")
    x, y = trail.get_data()
    assert x[1] - x[0] == pytest.approx(q["c"], abs=1e-12)
    assert x[0] == pytest.approx(q["w"]) and list(y) == [0.0, 0.0]
    (axis,) = _by_gid(ax, "steer_axis")
    x, y = (np.asarray(u, float) for u in axis.get_data())
    tilt = math.atan2(-(x[1] - x[0]), y[1] - y[0])  # from the vertical, leaning back
    assert tilt == pytest.approx(q["lambda"], abs=1e-12)
    # the axis meets the ground at w + c
    assert x[0] + (x[1] - x[0]) * (0 - y[0]) / (y[1] - y[0]) == pytest.approx(q["w"] + q["c"])
    for gid, r, cx in (("rear_wheel", q["rR"], 0.0), ("front_wheel", q["rF"], q["w"])):
        (c,) = _by_gid(ax, gid)
        assert c.get_radius() == pytest.approx(r) and c.center == pytest.approx((cx, r))
    for body, cx, cz in (("B", q["xB"], -q["zB"]), ("H", q["xH"], -q["zH"])):
        (e,) = _by_gid(ax, f"ellipse_{body}")
        assert e.center == pytest.approx((cx, cz))


def test_inertia_ellipse_is_the_equivalent_uniform_ellipsoid(bench):
    q = bench.values
    m, ixx, iyy, izz, ixz = q["mB"], q["IBxx"], q["IByy"], q["IBzz"], q["IBxz"]
    (a1, a2), ang = inertia_ellipse(m, ixx, iyy, izz, ixz)
    # The uniform ellipsoid with semi-axes a1, a2 (in the plane) and a3 (along y) has the
    # moments m (a2^2 + a3^2) / 5 about its first axis, m (a1^2 + a3^2) / 5 about the
    # second and m (a1^2 + a2^2) / 5 about y: those of the body.
    a3sq = (5.0 / (2 * m)) * (ixx + izz - iyy)
    assert a3sq > 0
    assert m * (a1**2 + a2**2) / 5 == pytest.approx(iyy)
    tensor = np.array([[ixx, ixz], [ixz, izz]])
    e1 = np.array([math.cos(ang), -math.sin(ang)])  # back to (x, z down)
    e2 = np.array([e1[1], -e1[0]])
    assert e1 @ tensor @ e1 == pytest.approx(m * (a2**2 + a3sq) / 5)
    assert e2 @ tensor @ e2 == pytest.approx(m * (a1**2 + a3sq) / 5)
    assert abs(e1 @ tensor @ e2) < 1e-12
    # A wheel: a circle of radius sqrt(5 Iyy / (2 m)).
    wheel = next(b for b in body_ellipses(bench) if b.body == "R")
    r = math.sqrt(5 * q["IRyy"] / (2 * q["mR"]))
    assert wheel.semi_axes == pytest.approx((r, r))
    # No ellipsoid for a tensor that breaks the triangle inequality.
    assert inertia_ellipse(1.0, 1.0, 0.1, 5.0, 0.0)[0] is None


# --- traces ----------------------------------------------------------------------------------


def test_trace_panels_scaled_by_the_fit_window():
    from whipple.pictures.report_plots import plot_trace_fit

    t = np.linspace(0.0, 8.0, 801)
    roll = 1e-3 * np.sin(3 * t) * np.exp(0.1 * t)
    roll[t > 5.5] = -0.5 * (t[t > 5.5] - 5.5)  # falls over after the window
    steer = 0.5 * roll
    inside = t <= 5.5
    res = SimpleNamespace(
        speed=3.0,
        refused=None,
        window=(0.0, 5.5),
        traces={"t": t, "roll": roll, "steer": steer},
        fit_curves={"t": t[inside], "y": np.stack([roll[inside], steer[inside]]) * 1.001},
    )
    fig = Figure()
    a, b = fig.subplots(2, 1)
    plot_trace_fit(a, b, res)
    from whipple.pictures.report_plots import LEGEND_ROOM

    lo, hi = a.get_ylim()
    hi = lo + (hi - lo) / (1.0 + LEGEND_ROOM)  # the data's band, below the legend's
    big = np.abs(roll[inside]).max()
    assert hi < 1.3 * big and lo > -1.3 * big
    texts = [x.get_text() for x in a.get_legend().get_texts()]
    assert "fit window 0.00-5.50 s" in texts
    assert any(x.startswith("(off scale: to") for x in texts)
    # Issue 26 item 20: the legend covers no trace point inside the window.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    box = a.get_legend().get_window_extent()
    for y in (roll, steer):
        pts = a.transData.transform(np.column_stack([t[inside], y[inside]]))
        covered = (
            (pts[:, 0] > box.x0)
            & (pts[:, 0] < box.x1)
            & (pts[:, 1] > box.y0)
            & (pts[:, 1] < box.y1)
        )
        assert not covered.any()


# --- mode-shape curves and path panels ---------------------------------------------------------


def test_shape_curves_break_at_the_bifurcation(bench):
    from whipple.pictures.figures import figure_shape_curves

    fig = figure_shape_curves(bench, np.linspace(0.0, 10.0, 201), [0, 1, 2, 4, 5, 6, 7, 10])
    ratio_ax, phase_ax = fig.axes[:2]
    for ax in (ratio_ax, phase_ax):
        (mark,) = _by_gid(ax, "break")
        assert mark.get_xdata()[0] == pytest.approx(V_B, abs=1e-9)
    # Ratio marker: the double root's shape, reached from both sides.
    from whipple.pictures.modeshapes import mode_shape

    r = mode_shape(bench, V_B + 1e-9, "weave").ratio
    assert _by_gid(ratio_ax, "break")[0].get_ydata()[0] == pytest.approx(r)
    # The weave phase line has no vertical segment (wraps and the switch are gaps).
    (line,) = _by_gid(phase_ax, "weave")
    y = np.asarray(line.get_ydata(), dtype=float)
    steps = np.abs(np.diff(y))
    assert np.nanmax(steps) < 30.0


def test_path_panel_has_equal_scales_and_no_warning(bench, caplog):
    import logging

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from whipple.pictures.draw import draw_paths
    from whipple.pictures.modeshapes import complete_eigenmotion, mode_shape

    m = complete_eigenmotion(bench, mode_shape(bench, 4.0, "weave"))
    fig = Figure(figsize=(2.0, 5.0))
    ax = fig.add_subplot()
    with caplog.at_level(logging.WARNING, logger="matplotlib"):
        draw_paths(ax, bench, m)
        FigureCanvasAgg(fig).draw()
    assert not caplog.records
    assert ax.get_aspect() == 1.0
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    box = ax.get_window_extent()
    # metres per pixel equal on both axes
    assert (x1 - x0) / box.width == pytest.approx((y1 - y0) / box.height, rel=1e-6)
    assert y0 <= m.x.min() and y1 >= m.x.max() + bench.values["w"]


def test_trace_legend_is_crossed_by_no_drawn_line_and_the_title_is_short():
    # docs/compare/assignment at 3 m/s with the current rollout checks: the run leaves
    # the scale upwards after its window (roll to +17 rad by 8 s) and crossed the legend
    # band; its refusal ("rollout suspect: slip speed 8.23 m/s above ...", 250
    # characters) ran across the neighbouring panels as the title.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from whipple.pictures.report_plots import plot_trace_fit

    t = np.linspace(0.0, 8.0, 801)
    roll = 1e-3 * np.sin(3 * t) * np.exp(0.1 * t)
    roll[t > 5.5] = 2.0 * (t[t > 5.5] - 5.5) ** 2  # rises through the band after the window
    steer = -0.5 * roll
    inside = t <= 5.5
    why = "rollout suspect: slip speed 8.23 m/s above the limit 0.03 m/s (from t = 7.4 s)"
    res = SimpleNamespace(
        speed=3.0,
        refused=why,
        window=(0.0, 5.5),
        traces={"t": t, "roll": roll, "steer": steer},
        fit_curves={"t": t[inside], "y": np.stack([roll[inside], steer[inside]])},
    )
    fig = Figure(figsize=(3.2, 5))
    a, b = fig.subplots(2, 1)
    plot_trace_fit(a, b, res)
    assert a.get_title() == "v = 3 m/s (refused: rollout suspect)"
    FigureCanvasAgg(fig).draw()
    box = a.get_legend().get_window_extent()
    for line in a.get_lines():
        x, y = (np.asarray(d, dtype=float) for d in line.get_data())
        ok = np.isfinite(y)
        if not ok.any():
            continue
        pts = a.transData.transform(np.column_stack([x[ok], y[ok]]))
        covered = (
            (pts[:, 0] > box.x0)
            & (pts[:, 0] < box.x1)
            & (pts[:, 1] > box.y0)
            & (pts[:, 1] < box.y1)
        )
        assert not covered.any(), line.get_label()


def test_error_plot_has_a_title_and_only_the_real_gate():
    # Issue 26 item 20: no title, and a red "tolerance" line (the absolute part alone)
    # under which a passing castor error looked failed.
    from whipple.pictures.report_plots import plot_errors

    mode = SimpleNamespace(name="castor", error=complex(2.2e-3, 0.0), linear=complex(-14.0, 0.0))
    comp = SimpleNamespace(
        speeds=[SimpleNamespace(speed=5.0, modes=[mode], passed=True)], tolerance=2e-3, rtol=1e-4
    )
    ax = Figure().subplots()
    plot_errors(ax, comp)
    assert ax.get_title().startswith("Fitted minus linear eigenvalues: 1 of 1 speeds")
    labels = [line.get_label() for line in ax.get_lines()]
    assert not any("tolerance" in lab for lab in labels)
    (gate,) = [line for line in ax.get_lines() if line.get_label().startswith("gate")]
    assert gate.get_ydata()[0] == pytest.approx(2e-3 + 1e-4 * 14.0)  # above the error


def test_error_plot_puts_each_point_under_its_own_gate():
    # docs/compare/benchmark_nonlinear at 5 m/s: castor error 2.18e-3 (gate 2e-3 + 1e-4 *
    # 14.08 = 3.41e-3) and capsize gate 2e-3 + 1e-4 * 0.323 = 2.03e-3, both at x = 5: the
    # red capsize bar lay just under the passing castor point. Each mode now has its own x.
    from whipple.pictures.report_plots import ERROR_OFFSETS, plot_errors

    modes = [
        SimpleNamespace(name="capsize", error=complex(1.4e-5, 0.0), linear=complex(-0.323, 0)),
        SimpleNamespace(name="castor", error=complex(-2.18e-3, 0.0), linear=complex(-14.08, 0)),
    ]
    comp = SimpleNamespace(
        speeds=[SimpleNamespace(speed=v, modes=modes, passed=True) for v in (4.0, 5.0, 6.0)],
        tolerance=2e-3,
        rtol=1e-4,
    )
    ax = Figure().subplots()
    plot_errors(ax, comp)
    gates = {ln.get_gid(): ln for ln in ax.get_lines() if (ln.get_gid() or "").startswith("gate")}
    assert len(gates) == 2  # one gid per mode (the last bar of each)
    for line in ax.get_lines():
        if line.get_label().startswith("castor"):
            x = np.asarray(line.get_xdata(), float)
            np.testing.assert_allclose(x, [4.06, 5.06, 6.06])  # 0.03 of the 2 m/s span
            assert gates["gate-castor"].get_xdata()[0] == pytest.approx(6.0 + 0.06)
            assert gates["gate-capsize"].get_xdata()[0] == pytest.approx(6.0)
    assert ERROR_OFFSETS["castor"] - ERROR_OFFSETS["capsize"] == pytest.approx(0.03)


def test_iftomm_plot_shows_mujoco_on_top_and_the_error():
    # Issue 26 item 20: MuJoCo's dashed lines were hidden under the exact ones, and
    # there was no error panel.
    from whipple.pictures.report_plots import plot_iftomm

    t = np.linspace(0.0, 5.0, 501)
    exact = {"t": t, "roll": 0.1 * np.sin(2 * t), "steer": 0.12 * np.sin(2 * t + 0.3)}
    mujoco = {"t": t, "roll": exact["roll"] + 1e-4 * t, "steer": exact["steer"] - 2e-4 * t}
    case = SimpleNamespace(kind="iftomm", label="M1", speed=4.0, kick=0.05,
                           traces={"exact": exact, "mujoco": mujoco})  # fmt: skip
    fig = Figure()
    axes = fig.subplots(2, 1)
    plot_iftomm([axes[0]], SimpleNamespace(cases=[case]), [axes[1]])
    lines = {line.get_label(): line for line in axes[0].get_lines()}
    assert lines["roll (MuJoCo)"].get_zorder() > lines["roll (exact)"].get_zorder()
    assert lines["roll (MuJoCo)"].get_color() != lines["roll (exact)"].get_color()
    err = {line.get_label(): line.get_ydata() for line in axes[1].get_lines()}
    np.testing.assert_allclose(err["roll"], 1e-4 * t, atol=1e-15)
    np.testing.assert_allclose(err["steer"], -2e-4 * t, atol=1e-15)
