"""The tutorial in examples/ runs as written (it asserts its own results) and the
licence files that pyproject.toml and Cargo.toml declare ship with the package."""

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest
import voxrs

ROOT = Path(__file__).resolve().parent.parent


def test_tutorial_runs_and_writes_its_figures(tmp_path):
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "tutorial.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.rstrip().endswith("done")
    for name in ("model.png", "left_fold.png", "beam.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_licence_files_are_at_the_root():
    for name in ("LICENSE-MIT", "LICENSE-APACHE"):
        assert (ROOT / name).is_file()
    assert "Apache License" in (ROOT / "LICENSE-APACHE").read_text()
    assert importlib.metadata.metadata("voxrs")["License"] == "MIT OR Apache-2.0"


def test_installed_wheel_ships_the_licence_files():
    if "site-packages" not in voxrs.__file__:
        pytest.skip("voxrs is not installed from a wheel here (maturin develop)")
    files = [str(f) for f in importlib.metadata.files("voxrs") or []]
    for name in ("LICENSE-MIT", "LICENSE-APACHE"):
        assert any(f.endswith(name) for f in files), files
