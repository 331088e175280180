"""`pip install .` from a clone records the clone's commit: in the version (setuptools-scm) and in every file.

The clone is installed into a fresh virtual environment outside it (with the system site-packages for the
dependencies, no build isolation: nothing is downloaded), and the installed command writes files from a folder
outside both, so that no git checkout is in reach of the installed package: the commit must come from the build.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, str, str]:
    """(the installed venv's bin folder, the clone's HEAD, the version setuptools-scm derives for the clone)."""
    if subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True).returncode != 0:
        pytest.skip("not a git checkout")
    base = tmp_path_factory.mktemp("install")
    clone, venv = base / "clone", base / "venv"
    _run(["git", "clone", "--quiet", str(ROOT), str(clone)], base)
    head = _run(["git", "rev-parse", "HEAD"], clone).stdout.strip()
    version = _run([sys.executable, "-m", "setuptools_scm"], clone).stdout.strip().splitlines()[-1]
    _run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], base)
    _run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "--quiet", "--no-deps",
          "--no-build-isolation", str(clone)], base)
    return venv / "bin", head, version


def test_installed_version_names_the_commit(installed, tmp_path):
    bin_dir, head, version = installed
    assert head[:9] in version, f"setuptools-scm's version {version!r} does not name the commit {head}"
    out = _run([str(bin_dir / "flaptaichi"), "--version"], tmp_path).stdout.strip()
    assert out == f"flaptaichi {version}"
    where = _run([str(bin_dir / "python"), "-c", "import flaptaichi; print(flaptaichi.__file__)"], tmp_path)
    assert str(bin_dir.parent) in where.stdout, f"the test imported {where.stdout.strip()}, not the installed copy"


def test_files_written_by_the_installed_package_record_the_commit(installed, tmp_path):
    bin_dir, head, version = installed
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    nominal, mc = tmp_path / "nominal.h5", tmp_path / "mc.h5"
    _run([str(bin_dir / "flaptaichi"), "mc", "--nominal", "--steps", "40", "--out", str(nominal)], tmp_path, env)
    _run([str(bin_dir / "flaptaichi"), "mc", "--samples", "64", "--chunk", "64", "--steps", "40", "--only",
          "limit-states", "--store", "none", "--quiet", "--out", str(mc)], tmp_path, env)
    for path in (nominal, mc):
        with h5py.File(path, "r") as f:
            assert f.attrs["git_commit"] == head, f"{path.name}: git_commit {f.attrs['git_commit']!r}, HEAD {head}"
            assert f.attrs["flaptaichi_version"] == version
