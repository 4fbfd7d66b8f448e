"""The command line: subcommands answer and errors go to stderr with exit code 2."""

import json
import subprocess
import sys


def run(*args):
    return subprocess.run([sys.executable, "-m", "voxrs.cli", *args], capture_output=True, text=True)


def test_info_json():
    r = run("info", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["threads"] >= 1 and "version" in d


def test_unknown_command_fails():
    r = run("nonsense")
    assert r.returncode != 0
