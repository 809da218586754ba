"""The installable product: what the wheel ships, and an installed wheel run from an empty folder.

The cheap checks (not slow) read pyproject.toml and the source tree: every subpackage and every
config / bound file is covered by the package configuration.  The slow test builds the wheel,
installs it into a fresh virtual environment whose only other packages are this interpreter's
already-installed dependencies (a ``.pth`` file; the source tree is not on ``sys.path``), and runs
the commands a new user would from an empty temporary folder.
"""

from __future__ import annotations

import fnmatch
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from axionml.config import CONF_DIR_ENV, compose_config, conf_dir, packaged_conf_dir, repo_root
from axionml.exceptions import ConfigError
from axionml.physics.limits import LICENCE_FILE, packaged_limits_dir

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = repo_root()
PAPER_BOUNDS = {"SolarCore.txt", "WhiteDwarfs.txt", "NeutronStarCooling.txt", "NeutronStarCooling_Kumamoto.txt",
                "SN1987A.txt", "PlanckBAO.txt"}


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]


def _shipped(package_root: Path, patterns: list[str]) -> set[str]:
    """Files under ``package_root`` matched by setuptools package-data ``patterns`` (relative paths)."""
    files = {p.relative_to(package_root).as_posix() for p in package_root.rglob("*") if p.is_file()}
    # setuptools' glob: '*' does not cross '/'
    return {f for f in files for pat in patterns if fnmatch.fnmatch(f, pat) and f.count("/") == pat.count("/")}


def test_every_subpackage_is_listed_for_the_wheel():
    packages = set(_setuptools()["packages"])
    found = {".".join(p.parent.relative_to(ROOT / "src").parts)
             for p in (ROOT / "src" / "axionml").rglob("__init__.py")}
    assert found <= packages, f"add to pyproject.toml [tool.setuptools] packages: {sorted(found - packages)}"
    assert _setuptools()["package-dir"]["axionml.conf"] == "conf"


def test_every_config_file_and_bound_ships_as_package_data():
    data = _setuptools()["package-data"]
    yaml_files = {p.relative_to(ROOT / "conf").as_posix() for p in (ROOT / "conf").rglob("*.yaml")}
    assert "config.yaml" in yaml_files and len(yaml_files) > 20
    assert _shipped(ROOT / "conf", data["axionml.conf"]) == yaml_files
    physics = _shipped(ROOT / "src" / "axionml" / "physics", data["axionml.physics"])
    assert {f"axionlimits/fa/{name}" for name in PAPER_BOUNDS} <= physics
    assert {"axionlimits/README.md", f"axionlimits/{LICENCE_FILE}"} <= physics


def test_packaged_bounds_and_licence_are_readable_as_resources():
    folder = packaged_limits_dir()
    assert {entry.name for entry in folder.iterdir()} >= PAPER_BOUNDS
    assert "MIT License" in folder.parent.joinpath(LICENCE_FILE).read_text(encoding="utf-8")


def test_nothing_under_src_or_conf_refers_to_the_sibling_shared_folder():
    offenders = [str(p.relative_to(ROOT)) for top in ("src", "conf") for p in (ROOT / top).rglob("*")
                 if p.is_file() and p.suffix in {".py", ".yaml", ".md", ".txt"}
                 and "../shared" in p.read_text(encoding="utf-8", errors="replace")]
    assert offenders == []


def test_conf_is_the_packaged_tree_else_the_checkout_and_the_env_variable_replaces_it(tmp_path, monkeypatch):
    monkeypatch.delenv(CONF_DIR_ENV, raising=False)
    expected = packaged_conf_dir() or (ROOT / "conf").resolve()
    assert conf_dir() == expected
    own = tmp_path / "conf"
    own.mkdir()
    (own / "config.yaml").write_text("seed: 7\n")
    monkeypatch.setenv(CONF_DIR_ENV, str(own))
    assert conf_dir() == own.resolve() and compose_config([]).seed == 7
    (own / "config.yaml").write_text("seed: 8\n")  # same size, maybe the same mtime: still recomposed
    cfg = compose_config([])
    assert cfg.seed == 8
    cfg.seed = 9  # every call returns its own copy
    assert compose_config([]).seed == 8
    monkeypatch.setenv(CONF_DIR_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(ConfigError, match=CONF_DIR_ENV):
        conf_dir()


def test_config_dir_option_adds_a_users_own_options(tmp_path, capsys):
    from axionml.cli import main

    (tmp_path / "mine" / "physics").mkdir(parents=True)
    (tmp_path / "mine" / "physics" / "mine.yaml").write_text("defaults:\n  - default\n  - _self_\nconvention: paper\n")
    assert compose_config(["physics=mine"], config_dirs=[tmp_path / "mine"]).physics.convention == "paper"
    out = tmp_path / "figs"
    assert main(["--config-dir", str(tmp_path / "mine"), "figure", "peak", "physics=mine",
                 "+figure.peak.resolution_hz=1e8", f"paths.figures_dir={out}"]) == 0
    assert (out / "peak.png").is_file()
    assert main(["--config-dir", str(tmp_path / "none"), "figure", "peak"]) == 2
    assert "--config-dir" in capsys.readouterr().err
    assert main(["--config-dir"]) == 2


def _copy_sources(dst: Path) -> Path:
    """What the wheel is built from (so the build's ``build/`` folder stays out of the checkout)."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("src", "conf"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, dst / name)
    return dst


def _run(args: list, cwd: Path, env: dict, timeout: int = 600) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{args} exited {proc.returncode}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _build_wheel(tmp_path: Path) -> tuple[dict[str, str], Path, Path]:
    """A wheel of a copy of the sources, built offline: ``(environment without PYTHONPATH/AXIONML_*, the
    copied source folder, the wheel)``."""
    pytest.importorskip("setuptools")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH" and not k.startswith("AXIONML_")}
    env["OMP_NUM_THREADS"] = "1"
    source = _copy_sources(tmp_path / "source")
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q",
          "-w", dist, source], tmp_path, env)
    (wheel,) = dist.glob("axionml-*.whl")
    return env, source, wheel


@pytest.mark.slow
def test_installed_wheel_runs_from_an_empty_folder(tmp_path):
    env, source, wheel = _build_wheel(tmp_path)

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp_path, env)
    python = venv / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path,
                     env).stdout.strip())
    # the heavy dependencies (torch, PINT, ...) come from this interpreter's site-packages; a .pth line
    # adds that folder to sys.path without running its .pth files (so no editable axionml from there)
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "_axionml_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    _run([python, "-m", "pip", "install", "--no-deps", "--no-index", "-q", wheel], tmp_path, env)

    work = tmp_path / "empty"
    work.mkdir()
    where = _run([python, "-c", "import axionml, axionml.config as c; print(axionml.__file__); print(c.conf_dir())"],
                 work, env).stdout.split()
    assert all(Path(p).is_relative_to(site) for p in where), where
    axionml = venv / "bin" / "axionml"
    assert "usage: axionml" in _run([axionml, "--help"], work, env).stdout

    out = _run([axionml, "figure", "sensitivity"], work, env).stdout.strip()
    png = work / "outputs" / "figures" / "sensitivity.png"
    assert Path(out) == Path("outputs/figures/sensitivity.png") and png.is_file()
    from PIL import Image

    assert set(Image.open(png).text["Bounds"].split(",")) == PAPER_BOUNDS

    out = _run([axionml, "build-data", "simulator=analytic", "data.which=high", "data.n_per_tier=200"], work, env)
    (curves,) = (work / "data" / "curves").glob("high-*.h5")
    assert out.stdout.strip().endswith(curves.name)
    import h5py

    with h5py.File(curves) as h5:
        assert h5["x"].shape[0] == 200


@pytest.mark.slow
@pytest.mark.timeout(3600)
def test_wheel_installs_with_its_dependencies_from_the_index(tmp_path):
    """A fresh virtual environment, the wheel, and every dependency resolved from the package index
    (under constraints.txt, as the Makefile installs): ``pip check`` is clean and the command runs.

    Downloads torch and the rest (several GB): minutes to an hour, depending on the network.
    """
    env, source, wheel = _build_wheel(tmp_path)
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], tmp_path, env)
    python = venv / "bin" / "python"
    _run([python, "-m", "pip", "install", "-q", "-c", ROOT / "constraints.txt", wheel], tmp_path, env, timeout=3600)
    _run([python, "-m", "pip", "check"], tmp_path, env)
    work = tmp_path / "empty"
    work.mkdir()
    assert "usage: axionml" in _run([venv / "bin" / "axionml", "--help"], work, env).stdout
    out = _run([venv / "bin" / "axionml", "figure", "peak"], work, env).stdout.strip()
    assert (work / out).is_file()
