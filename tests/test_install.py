"""The package installs as one namespace, ``whipple``, and works beside a user's own modules.

A wheel is built from a copy of the working tree (``pip wheel --no-deps``; the build
dependencies come from the package index, in pip's isolated build environment) and
installed with ``--no-deps`` into a fresh virtual environment made without this
checkout: no editable finder, no ``.pth`` of the project. The third-party dependencies
(NumPy, SciPy, MuJoCo, ...) are borrowed from this interpreter's environment through a
``.pth`` line naming its ``site-packages`` folder; such a line only extends ``sys.path``
(the editable install's own ``.pth`` there is not processed), so ``whipple`` can only
come from the wheel, which the test checks through ``whipple.__file__``.

Then, from a folder holding its own ``models.py``, ``linear.py``, ``sim.py`` and
``compare.py``: the public API (``whipple.load``, ``whipple.stability``,
``whipple.simulate``) and the ``whipple`` console script work, and ``import linear``
gets the user's file; from an empty folder none of the repository's folder names is
importable.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from tests.waiting import HANG_GUARD_S

pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[1]
FOLDERS = ("linear", "design", "sim", "models", "compare", "pictures", "nonlinear")
USER_MODULES = ("models", "linear", "sim", "compare")
# Lines of a build log that come from the project's own configuration.
_CONFIG_WARNING = re.compile(
    r"SetuptoolsDeprecationWarning|_DeprecatedConfig|Package would be ignored|"
    r"project\.license|Installing .* as data is deprecated|warning: (?!.*byte-compiling)",
    re.IGNORECASE,
)


def _sh(*cmd, cwd=None, env=None, timeout=HANG_GUARD_S) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [str(c) for c in cmd],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, f"{cmd}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _copy_tree(dst: Path) -> None:
    """The tracked and untracked, not ignored files of the checkout (no .venv, no build/)."""
    listed = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    for name in filter(None, listed):
        src = ROOT / os.fsdecode(name)
        if src.is_file():
            (dst / os.fsdecode(name)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / os.fsdecode(name))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> tuple[Path, str]:
    """Build the wheel; return its path and the build log."""
    base = tmp_path_factory.mktemp("build")
    src = base / "src"
    _copy_tree(src)
    proc = _sh(
        sys.executable, "-m", "pip", "wheel", "--no-deps", "-v", "-w", base / "dist", src,
        timeout=HANG_GUARD_S,
    )  # fmt: skip
    (whl,) = (base / "dist").glob("whipple_rig-*.whl")
    return whl, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A fresh virtual environment with the wheel installed (dependencies borrowed)."""
    whl, _ = wheel
    env_dir = tmp_path_factory.mktemp("venv") / "env"
    _sh(sys.executable, "-m", "venv", "--without-pip", env_dir)
    py = env_dir / "bin" / "python"
    _sh(sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "-q", whl)
    site = Path(
        _sh(py, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))").stdout.strip()
    )
    (site / "_borrowed_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    return env_dir


def _clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env.setdefault("MUJOCO_GL", "egl")
    return env


def test_wheel_holds_one_top_level_name(wheel):
    whl, _ = wheel
    with zipfile.ZipFile(whl) as z:
        names = z.namelist()
        (top,) = [n for n in names if n.endswith(".dist-info/top_level.txt")]
        assert z.read(top).decode().split() == ["whipple"]
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"whipple"}
    data = ("benchmark", "template", "template17", "typical_design", "designs/skate")
    for name in data:
        assert f"whipple/linear/data/{name}.toml" in names
    assert any(n.startswith("whipple/models/") and n.endswith(".xml") for n in names)
    assert "whipple/cli/__init__.py" in names and not any("tests/" in n for n in names)


def test_build_prints_no_warnings_about_the_project_configuration(wheel):
    _, log = wheel
    bad = [line for line in log.splitlines() if _CONFIG_WARNING.search(line)]
    assert not bad, "\n".join(bad)


def test_installed_package_beside_user_modules(venv, tmp_path):
    user = tmp_path / "notebook"
    user.mkdir()
    for name in USER_MODULES:
        (user / f"{name}.py").write_text(f"WHO = {f'the user own {name}.py'!r}\n")
    py = venv / "bin" / "python"
    code = f"""
import importlib, pathlib, sys
import whipple
here = pathlib.Path(whipple.__file__).resolve()
assert here.is_relative_to(pathlib.Path({str(venv)!r}).resolve()), here
for name in {USER_MODULES!r}:
    mod = importlib.import_module(name)
    assert mod.WHO == f"the user own {{name}}.py", name
    assert pathlib.Path(mod.__file__).parent == pathlib.Path.cwd(), mod.__file__
from whipple.sim.rollout import Simulator  # 'models' is not a package: the old failure
bike = whipple.load("benchmark")
lo, hi = whipple.stability(bike).stable_range
assert abs(lo - 4.2923825363) < 1e-9 and abs(hi - 6.0242620154) < 1e-9
run = whipple.simulate(bike, 5.0, 0.5)
assert abs(run.t[-1] - 0.5) < 1e-9 and abs(run["speed"][-1] - 5.0) < 0.1
print("ok", whipple.__version__)
"""
    out = _sh(py, "-c", code, cwd=user, env=_clean_env()).stdout
    assert out.startswith("ok ")
    script = venv / "bin" / "whipple"
    assert script.read_text().startswith(f"#!{py}")
    proc = _sh(
        script, "simulate", "--speed", "5", "--duration", "0.5", "--out", "run.mcap",
        cwd=user, env=_clean_env(),
    )  # fmt: skip
    assert proc.stdout.startswith("simulate: benchmark at 5 m/s") and (user / "run.mcap").is_file()
    assert _sh(script, "--version", cwd=user, env=_clean_env()).stdout.startswith("whipple ")
    # The packaged designs are built-in names (Papadopoulos 1987 Fig. 3a: 0.5154 m/s to ∞).
    out = _sh(script, "stability", "--bike", "skate", cwd=user, env=_clean_env()).stdout
    assert "0.515386 m/s (limited by RH = 0) to ∞" in out


def test_repository_folders_are_not_importable_after_install(venv, tmp_path):
    py = venv / "bin" / "python"
    code = (
        "import importlib.util\n"
        f"found = [n for n in {FOLDERS!r} if importlib.util.find_spec(n) is not None]\n"
        "assert not found, found\n"
        "import whipple.linear, whipple.sim, whipple.models, whipple.compare\n"
        "import whipple.pictures, whipple.nonlinear, whipple.design, whipple.cli\n"
    )
    _sh(py, "-c", code, cwd=tmp_path, env=_clean_env())
