"""The command line: subcommands answer and errors go to stderr with exit code 2."""

import json
import subprocess
import sys


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "voxrs.cli", *args], capture_output=True, text=True
    )


def test_info_json():
    r = run("info", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["threads"] >= 1 and "version" in d


def test_unknown_command_fails():
    r = run("nonsense")
    assert r.returncode != 0


def test_figure_writes_the_model_picture(tmp_path):
    from pathlib import Path

    case = Path(__file__).resolve().parent.parent / "cases" / "vowel_i.toml"
    out = tmp_path / "model.png"
    r = run("figure", str(case), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000


def test_figure_of_a_missing_case_is_an_error(tmp_path):
    r = run("figure", str(tmp_path / "nope.toml"))
    assert r.returncode == 2
    assert "nope.toml" in r.stderr
