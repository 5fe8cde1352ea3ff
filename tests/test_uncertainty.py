"""Uncertainty of measured bicycles: BicycleParameters readers, first order, Monte Carlo."""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from whipple.design.uncertainty import (
    covariance_of,
    critical_speeds,
    draw,
    eigenvalue_gradients,
    uncertainty,
)
from whipple.linear.bicycleparameters import (
    FRONT_KEYS,
    FrontAssemblyWarning,
    MeasuredBicycle,
    combine_front,
    from_mapping,
    read,
)
from whipple.linear.eigen import quartic_roots
from whipple.linear.parameters import PARAMETER_NAMES, InertiaWarning, ParameterSet, load
from whipple.linear.polynomial import coefficients

DATA = Path(__file__).parent / "data" / "bicycleparameters"
# Rigid: the full-precision file of BicycleParameters' data/ (the app-data copy has a
# rounded handlebar mass that disagrees with its own front assembly; tested below).
MEASURED = (
    "Browser", "Browserins", "Crescendo", "Fisher", "Pista", "RigidMeasured", "Silver",
    "Yellow", "Yellowrev",
)  # fmt: skip
# Meijaard et al. (2007): weave and capsize speeds of the benchmark bicycle.
WEAVE, CAPSIZE = 4.29238253634111, 6.02426201538837


def _relative(p: ParameterSet, fraction: float) -> ParameterSet:
    sig = {k: fraction * abs(v) for k, v in p.values.items() if v != 0}
    return ParameterSet(values=p.values, name=p.name, uncertainties=sig)


def _read(name: str, **kw) -> ParameterSet:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        return read(DATA / f"{name}Benchmark.txt", **kw)


# ------------------------------------------------------------------------- readers


@pytest.mark.parametrize("name", MEASURED)
def test_measured_files_read_with_uncertainties(name):
    p = _read(name)
    assert p.name == name
    assert set(p.uncertainties) == set(PARAMETER_NAMES)  # every value carries +/-
    positive = sum(s > 0 for s in p.uncertainties.values())
    # Silver's file (BicycleParameters 1.5.2) gives +/-0.0 for every value.
    assert positive == (0 if name == "Silver" else len(PARAMETER_NAMES))


def test_split_front_reproduces_bicycleparameters_assembly():
    # data/bicycles/Rigid (full precision) lists H and the parts it was combined from.
    p = _read("RigidMeasured", front="parts")
    listed = read(DATA / "RigidMeasuredBenchmark.txt")
    for key in FRONT_KEYS:
        assert p[key] == pytest.approx(listed[key], rel=1e-10, abs=1e-12), key
    assert p["mH"] == pytest.approx(3.35 + 2.05)
    # Masses of independent parts: sigma(mH) = hypot(0.01, 0.01).
    assert p.uncertainties["mH"] == pytest.approx(np.hypot(0.01, 0.01), rel=1e-12)


def test_split_front_disagreeing_file_warns_and_front_parts_combines():
    # Issue 26 item 7: by default the listed H, as BicycleParameters (4.987137 / 6.444040).
    with pytest.warns(FrontAssemblyWarning, match="parameter 'mH'.*5.7.*using the listed"):
        q = read(DATA / "RigidBenchmark.txt")
    assert q["mH"] == 5.4
    with pytest.warns(FrontAssemblyWarning, match="parameter 'mH'.*5.7.*using the combination"):
        p = read(DATA / "RigidBenchmark.txt", front="parts")
    assert p["mH"] == pytest.approx(5.7)
    with pytest.raises(ValueError, match=r"^front: must be"):
        read(DATA / "RigidBenchmark.txt", front="both")


def test_split_front_missing_part_named(tmp_path):
    text = (DATA / "RigidMeasuredBenchmark.txt").read_text()
    f = tmp_path / "CutBenchmark.txt"
    f.write_text("\n".join(line for line in text.splitlines() if not line.startswith("IGxz")))
    with pytest.raises(ValueError, match="'IGxz'"):
        read(f)


def test_combine_front_parallel_axis_by_hand():
    parts = {"mG": 2.0, "xG": 0.0, "zG": 0.0, "mS": 2.0, "xS": 1.0, "zS": -1.0}
    for b in "GS":
        parts |= {f"I{b}xx": 0.1, f"I{b}yy": 0.2, f"I{b}zz": 0.3, f"I{b}xz": 0.01}
    h = combine_front(parts)
    assert (h["mH"], h["xH"], h["zH"]) == (4.0, 0.5, -0.5)
    # Each part 0.5 m from the centre in x and z: m dz^2 = 0.5, m dx dz = -0.5 for both.
    assert h["IHxx"] == pytest.approx(0.2 + 1.0)
    assert h["IHzz"] == pytest.approx(0.6 + 1.0)
    assert h["IHyy"] == pytest.approx(0.4 + 2.0)
    assert h["IHxz"] == pytest.approx(0.02 + 1.0)  # -m dx dz with dx dz = -0.25


def test_mapping_of_ufloats_with_correlations():
    unc = pytest.importorskip("uncertainties")
    p = load("benchmark")
    values = dict(p.values)  # plain numbers: no uncertainty
    shared = unc.ufloat(0.0, 0.01)  # one tape measure: xB and xH err together
    values["xB"] = p["xB"] + shared
    values["xH"] = p["xH"] + shared
    values["lam"] = values.pop("lambda")
    m = from_mapping(values, name="tape")
    assert isinstance(m, MeasuredBicycle) and m.correlated
    i, j = PARAMETER_NAMES.index("xB"), PARAMETER_NAMES.index("xH")
    assert m.covariance[i, j] == pytest.approx(1e-4)
    u_corr = uncertainty(m, samples=40_000, seed=3)
    indep = ParameterSet(values=p.values, uncertainties={"xB": 0.01, "xH": 0.01})
    u_ind = uncertainty(indep, samples=40_000, seed=3)
    assert u_corr.correlated and not u_ind.correlated
    for u in (u_corr, u_ind):  # first order against Monte Carlo, both ways
        assert u.monte_carlo["weave"].std == pytest.approx(u.first_order["weave"].std, rel=0.03)
    # The correlation matters: the two errors move the weave speed in opposite senses.
    assert abs(u_corr.first_order["weave"].std / u_ind.first_order["weave"].std - 1) > 0.1


def test_mapping_with_parts_matches_file_reader():
    unc = pytest.importorskip("uncertainties")
    raw = {}
    for line in (DATA / "RigidMeasuredBenchmark.txt").read_text().splitlines():
        key, _, val = line.partition("=")
        nominal, _, sigma = val.partition("+/-")
        raw[key.strip()] = unc.ufloat(float(nominal), float(sigma))
    m = from_mapping(raw, name="Rigid")
    p = _read("RigidMeasured", front="parts")
    for key in PARAMETER_NAMES:
        assert m.params[key] == pytest.approx(p[key], rel=1e-12), key
        assert m.params.uncertainties[key] == pytest.approx(p.uncertainties[key], rel=1e-9), key


# ------------------------------------------------------------------ first order, MC


def test_zero_uncertainty_limit_is_meijaard():
    u = uncertainty(load("benchmark"), samples=1000, seed=0)
    for est in (u.first_order, u.monte_carlo):
        assert est["weave"].mean == pytest.approx(WEAVE, abs=1e-12)
        assert est["capsize"].mean == pytest.approx(CAPSIZE, abs=1e-12)
        assert est["weave"].std < 1e-14 and est["capsize"].std < 1e-14
    inside = (u.speeds > WEAVE) & (u.speeds < CAPSIZE)
    assert np.array_equal(u.p_stable, inside.astype(float))
    assert np.array_equal(u.p_stable_first_order, inside.astype(float))


def test_small_uncertainty_first_order_matches_monte_carlo():
    # 0.2 % on every parameter: the response is linear to well within the 2 % tolerance
    # (the standard error of a standard deviation from 40000 draws is 0.35 %).
    u = uncertainty(_relative(load("benchmark"), 0.002), samples=40_000, seed=7)
    for key in ("weave", "capsize"):
        fo, mc = u.first_order[key], u.monte_carlo[key]
        assert fo.std > 0.005
        assert mc.std == pytest.approx(fo.std, rel=0.02), key
        assert mc.mean == pytest.approx(fo.mean, abs=0.05 * fo.std), key
        assert mc.low == pytest.approx(fo.low, abs=0.1 * fo.std)
        assert mc.high == pytest.approx(fo.high, abs=0.1 * fo.std)
        assert mc.defined == 1.0
    # Eigenvalue bands: the Monte Carlo 95 % width against 2 x 1.96 first-order std at
    # 5 m/s (all four columns: weave pair, capsize, castor).
    k = int(np.argmin(np.abs(u.speeds - 5.0)))
    width_mc = (u.band_high[k] - u.band_low[k]).real
    width_fo = 2 * 1.959963984540054 * u.eig_std[k].real
    np.testing.assert_allclose(width_mc[[0, 2, 3]], width_fo[[0, 2, 3]], rtol=0.15)


def test_eigenvalue_std_first_order_against_monte_carlo_draws():
    p = _relative(load("benchmark"), 0.002)
    u = uncertainty(p, samples=2, seed=0, speeds=[2.0, 5.0, 8.0])
    x = draw(p, 40_000, seed=11)
    c = coefficients(x)
    cc = type(c)(**{k: a[:, None] for k, a in c.as_dict().items()})
    roots = quartic_roots(cc.quartic(np.array([2.0, 5.0, 8.0])))
    np.testing.assert_allclose(roots.real.std(axis=0), u.eig_std.real, rtol=0.03)
    np.testing.assert_allclose(roots.imag.std(axis=0)[:, :2], u.eig_std.imag[:, :2], rtol=0.03)


def test_eigenvalue_gradients_against_central_differences():
    p = _read("Browser")
    v = np.array([1.0, 4.0, 7.0])
    _, grad = eigenvalue_gradients(p, v)
    from whipple.linear.eigen import eigenvalues

    for j in (0, 2, 10, 17, 25):  # w, lambda, mB, mH, IFyy
        k = PARAMETER_NAMES[j]
        h = 1e-6 * abs(p[k])
        up, dn = dict(p.values), dict(p.values)
        up[k] += h
        dn[k] -= h
        fd = (eigenvalues(up, v) - eigenvalues(dn, v)) / (2 * h)
        np.testing.assert_allclose(grad[..., j], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_reproducible_and_seed_dependent():
    p = _read("Browser")
    a = uncertainty(p, samples=5000, seed=4)
    b = uncertainty(p, samples=5000, seed=4)
    c = uncertainty(p, samples=5000, seed=5)
    assert json.dumps(a.as_dict()) == json.dumps(b.as_dict())
    assert a.monte_carlo["weave"].mean != c.monte_carlo["weave"].mean


def test_narrow_range_bicycle_counts_draws_without_a_range():
    # Browser: weave 4.21 m/s, capsize 4.34 m/s, both uncertain by ~0.07 m/s.
    u = uncertainty(_read("Browser"), samples=50_000, seed=0)
    assert 0.005 < u.nowhere_stable < 0.05
    assert u.monte_carlo["weave"].defined == pytest.approx(1 - u.nowhere_stable, abs=1e-3)
    assert u.p_stable.max() < 0.7


def test_critical_speeds_vectorised_match_scalar():
    from whipple.linear.stability import summary

    p = _relative(_read("Fisher"), 0.02)
    x = draw(p, 20, seed=2)
    weave, capsize, _ = critical_speeds(x)
    for i in range(20):
        s = summary({k: float(a[i]) for k, a in x.items()})
        assert weave[i] == pytest.approx(s.weave_speed, rel=1e-12)
        assert capsize[i] == pytest.approx(s.capsize_speed, rel=1e-12)


def test_bad_inputs_name_the_parameter():
    p = load("benchmark")
    with pytest.raises(ValueError, match=r"^samples:"):
        uncertainty(p, samples=1)
    with pytest.raises(ValueError, match=r"^seed:"):
        uncertainty(p, samples=10, seed=-1)
    with pytest.raises(ValueError, match=r"^speeds:"):
        uncertainty(p, samples=10, speeds=[-1.0])
    with pytest.raises(ValueError, match=r"^covariance: must have shape"):
        uncertainty(p, samples=10, covariance=np.eye(3))
    bad = ParameterSet(values=p.values, uncertainties={"mB": -1.0})
    with pytest.raises(ValueError, match=r"^parameter 'mB'"):
        covariance_of(bad)


def test_hundred_thousand_draws_fast(monkeypatch):
    # What makes 10^5 draws fast (about 0.4 s alone: benchmarks/bench_uncertainty.py) is
    # that every stage runs once on the whole batch, never once per draw; asserted here
    # by counting calls, not with a wall-clock bound that a busy machine would fail.
    import whipple.design.uncertainty as mod

    calls: dict[str, list[int]] = {"coefficients": [], "critical_speeds": []}
    for name in calls:
        real = getattr(mod, name)

        def spy(x, *args, _real=real, _name=name, **kwargs):
            calls[_name].append(np.size(next(iter(x.values()))) if _name == "coefficients" else 1)
            return _real(x, *args, **kwargs)

        monkeypatch.setattr(mod, name, spy)
    u = uncertainty(_read("Browser"), samples=100_000, seed=1)
    assert u.samples == 100_000
    assert calls["coefficients"] == [100_000]
    assert calls["critical_speeds"] == [1]


def test_plots_draw_on_given_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from whipple.pictures.uncertainty_plots import (
        plot_bands,
        plot_speed_histograms,
        plot_stability_probability,
    )

    u = uncertainty(_read("Pista"), samples=2000, seed=0)
    fig, axes = plt.subplots(3)
    assert plot_bands(u, axes[0]) is axes[0]
    assert plot_stability_probability(u, axes[1]) is axes[1]
    assert plot_speed_histograms(u, axes[2]) is axes[2]
    assert len(axes[0].collections) >= 4  # the shaded bands
    plt.close(fig)


# --------------------------------------------------------------------------- CLI


def _cli(argv: list[str], capsys) -> tuple[int, str, str]:
    from whipple.cli import build_parser, main

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if "uncertainty" in sub.choices:
        code = main(argv)
    else:  # not wired into the main parser yet: the same conventions by hand
        from whipple.cli.common import Parser
        from whipple.cli.uncertainty import add_uncertainty_parser

        mini = Parser(prog="whipple")
        add_uncertainty_parser(mini.add_subparsers(dest="command", parser_class=Parser))
        try:
            args = mini.parse_args(argv)
            code = args.func(args)
        except ValueError as exc:
            print(f"whipple: {exc}", file=__import__("sys").stderr)
            code = 2
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_and_plot(tmp_path, capsys):
    plot = tmp_path / "u.png"
    code, out, err = _cli(
        ["uncertainty", "--bike", str(DATA / "RigidMeasuredBenchmark.txt"), "--samples",
         "20000", "--json", "--plot", str(plot), "--speeds", "0:10:21"],
        capsys,
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out)
    assert doc["errors"] == "independent normal"
    assert doc["nominal"]["weave"] == pytest.approx(5.0084, abs=1e-4)
    # The listed H and its sigmas (BicycleParameters' own; 0.0366 from the parts combined
    # as independent errors, --front parts).
    assert doc["first_order"]["weave"]["std"] == pytest.approx(0.0376, abs=5e-4)
    assert len(doc["p_stable"]) == 21
    assert plot.stat().st_size > 10_000


def test_cli_text_and_bad_input(capsys):
    code, out, _ = _cli(["uncertainty", "--bike", "benchmark", "--samples", "100"], capsys)
    assert code == 0 and "weave" in out and "4.2924" in out
    code, _, err = _cli(["uncertainty", "--bike", "benchmark", "--samples", "1"], capsys)
    assert code == 2 and err.startswith("whipple: --samples:")
    code, _, err = _cli(
        ["uncertainty", "--bike", "benchmark", "--relative-uncertainty", "2"], capsys
    )
    assert code == 2 and err.startswith("whipple: --relative-uncertainty:")


# ------------------------------------------------- issue 26 items 6, 7: split files

#: BicycleParameters 1.5.2, ``Bicycle('Rigid')`` from its app-data RigidBenchmark.txt.
RIGID_WEAVE, RIGID_CAPSIZE = 4.987137, 6.444040


def test_uncertainty_default_front_agrees_with_bicycleparameters(capsys):
    from tests.cli_helpers import run

    code, out, err = run(capsys, "uncertainty", "--bike", DATA / "RigidBenchmark.txt",
                         "--samples", "200", "--json")  # fmt: skip
    assert code == 0, err
    nominal = json.loads(out)["nominal"]
    assert nominal["weave"] == pytest.approx(RIGID_WEAVE, abs=5e-7)
    assert nominal["capsize"] == pytest.approx(RIGID_CAPSIZE, abs=5e-7)
    # The warning names the command-line option, not the library's keyword.
    assert "'whipple uncertainty --front parts' uses the combination" in err
    assert "front='" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["stability"],
        ["eig", "--speeds", "5"],
        ["matrices"],
        ["params"],
        ["plot", "eig", "--out", "{tmp}/e.svg"],
        ["simulate", "--speed", "5", "--duration", "0.05", "--out", "{tmp}/r.mcap"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_every_bike_option_takes_split_bicycleparameters_files(capsys, tmp_path, argv):
    from tests.cli_helpers import run

    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, _, err = run(capsys, *argv, "--bike", DATA / "RigidBenchmark.txt")
    assert code == 0, err
    assert "unknown 'IGxx'" not in err


def test_stability_of_a_split_file_is_bicycleparameters(capsys):
    from tests.cli_helpers import run

    code, out, err = run(capsys, "stability", "--bike", DATA / "RigidBenchmark.txt", "--json")
    assert code == 0, err
    got = json.loads(out)
    assert got["weave_speed"] == pytest.approx(RIGID_WEAVE, abs=5e-7)
    assert got["capsize_speed"] == pytest.approx(RIGID_CAPSIZE, abs=5e-7)


def test_readme_browser_share_is_the_commands():
    # Issue 26 item 8: the README quoted 98.4 % where the command gives 98.21 %.
    import re

    text = (Path(__file__).parents[1] / "README.md").read_text()
    (quoted,) = re.findall(r"Browser is self-stable in only (\d+\.\d+) %", text)
    u = uncertainty(_read("Browser"), samples=100_000, seed=0)  # the command's defaults
    assert quoted == f"{100 * (1 - u.nowhere_stable):.{len(quoted.split('.')[1])}f}"
