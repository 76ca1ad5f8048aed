"""pcosim as a user gets it: a wheel built from this tree, installed into a fresh virtual
environment (its dependencies from the package index, nothing of this checkout on its path),
run from an empty folder. Nothing may be written into the installation: the FMUs go to the
cache that ``PCOSIM_CACHE`` names, the results to the working folder."""
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.helpers import REPO_ROOT
from tests.test_layers import PACKAGES as LAYER_PACKAGES

PACKAGES = tuple(LAYER_PACKAGES)


def _tree_packages() -> set[str]:
    """Every package folder of the tree by its import name (fmus/ is pcosim_fmus)."""
    out = set()
    for name, folder in LAYER_PACKAGES.items():
        for init in (REPO_ROOT / folder).rglob("__init__.py"):
            out.add(".".join((name,) + init.parent.relative_to(REPO_ROOT / folder).parts))
    return out


def test_the_project_lists_every_package_of_the_tree():
    config = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert set(config["packages"]) == _tree_packages()
    assert config["package-dir"] == {"pcosim_fmus": "fmus"}


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A fresh venv with the wheel of this tree installed; (its pcosim, its site-packages)."""
    tmp = tmp_path_factory.mktemp("install")
    wheels, source = tmp / "wheels", tmp / "source"
    # a copy of the tree: the wheel's build files go there, not into the checkout
    shutil.copytree(REPO_ROOT, source, ignore=shutil.ignore_patterns(
        ".git", "build", "dist", "*.egg-info", "__pycache__", "results", ".venv", ".pytest_cache"))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    wheel = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(source)],
                           capture_output=True, text=True, env=env)
    assert wheel.returncode == 0, wheel.stderr
    (wheel,) = wheels.glob("pcosim-*.whl")
    venv = tmp / "venv"
    # installed by this Python's pip into the venv (which then needs none of its own), without
    # byte-compiling the dependencies (half the installation's time; they compile as they are
    # imported); pcosim's own packages are compiled after, as pip would, so that running it
    # writes nothing into them
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, capture_output=True,
                   env=env)
    python = str(venv / "bin" / "python")
    pip = subprocess.run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-compile",
                          str(wheel)], capture_output=True, text=True, env=env)
    assert pip.returncode == 0, pip.stderr
    where = "import sysconfig; print(sysconfig.get_path('purelib'))"
    site = Path(subprocess.run([python, "-c", where], check=True, capture_output=True, text=True).stdout.strip())
    subprocess.run([python, "-m", "compileall", "-q", *(str(site / pkg) for pkg in PACKAGES)], check=True,
                   capture_output=True, env=env)
    return venv / "bin" / "pcosim", site


def _snapshot(site: Path) -> dict:
    """{file: (size, mtime)} of pcosim's installed packages."""
    return {p: (p.stat().st_size, p.stat().st_mtime_ns) for pkg in PACKAGES for p in (site / pkg).rglob("*")}


def _pcosim(venv, cwd: Path, *args, cache: Path | None = None, timeout=900):
    pcosim, _ = venv
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PCOSIM_CACHE"] = str(cache if cache is not None else cwd.parent / "cache")
    env["MPLBACKEND"] = "Agg"
    return subprocess.run([str(pcosim), *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=timeout)


def test_the_installed_demo_runs_from_an_empty_folder_and_writes_nothing_into_the_install(venv, tmp_path):
    pcosim, site = venv
    work = tmp_path / "empty"
    work.mkdir()
    assert all((site / pkg / "__init__.py").is_file() for pkg in PACKAGES)
    assert not (site / "fmus").exists() and not (site / "scenarios").exists()
    before = _snapshot(site)
    out = _pcosim(venv, work, "demo", "--no-progress")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "completed" in out.stdout and "closed form" in out.stdout
    assert {"summary.json", "results.npz", "contact_force.png", "closed_form.png"} <= {
        p.name for p in (work / "results" / "demo").iterdir()}
    assert sorted(p.name for p in work.iterdir()) == ["results"]  # nothing else in the working folder
    assert _snapshot(site) == before  # nothing written into the installation
    assert len(list((tmp_path / "cache" / "fmus").glob("*/*.fmu"))) == 2  # the scenario's FMUs, in the cache
    assert "Traceback" not in out.stderr


def test_shipped_names_and_their_errors_from_the_install(venv, tmp_path):
    work = tmp_path / "empty"
    work.mkdir()
    out = _pcosim(venv, work, "list")
    assert out.returncode == 0
    for name in ("asm2_single", "asm2_speed_sweep", "seed", "en50318_2002"):
        assert f"  {name} " in out.stdout
    bad = _pcosim(venv, work, "run", "asm2_singel", "--out", "x")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "unknown shipped scenario 'asm2_singel'" in bad.stderr and "asm2_single" in bad.stderr
    (work / "afile").write_text("")
    ro = _pcosim(venv, work, "build", cache=work / "afile" / "cache")
    assert ro.returncode == 2 and ro.stderr.count("\n") == 1
    assert str(work / "afile" / "cache") in ro.stderr and "PCOSIM_CACHE" in ro.stderr
    assert sorted(p.name for p in work.iterdir()) == ["afile"]


@pytest.mark.slow
def test_every_command_works_from_the_install(venv, tmp_path):
    """The commands a user starts with, from an empty folder, each exit 0."""
    _, site = venv
    work = tmp_path / "empty"
    work.mkdir()
    before = _snapshot(site)
    commands = [("build",), ("build", "--native"), ("run", "asm2_single", "--out", "run", "--no-progress"),
                ("check", "run"), ("run", "asm2_single", "--out", "run_native", "--native", "--stop-time", "12",
                                   "--no-progress", "--no-error-estimate"),
                ("export", "asm2_double", "--out", "double.ssp"), ("export", "asm2_single", "--out", "native.ssp",
                                                                    "--native"),
                ("run", "double.ssp", "--out", "from_ssp", "--stop-time", "12", "--no-progress"),
                ("study", "asm2_speed_sweep", "--out", "study", "--no-progress"),
                ("fe", "static", "--design", "seed", "--out", "fe"),
                ("paper", "--parts", "static", "--out", "paper", "--no-progress"), ("cache",)]
    for argv in commands:
        out = _pcosim(venv, work, *argv, timeout=1800)
        assert out.returncode == 0, (argv, out.stdout[-2000:], out.stderr[-2000:])
    assert _snapshot(site) == before
