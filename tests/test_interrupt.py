"""Ctrl-C (SIGINT) at several moments of a long command ends it cleanly: exit status 130
and the one line ``voxrs: interrupted``, never a traceback or a Rust panic; from Python
it is a ``KeyboardInterrupt``, after which the next computation runs normally.

The case is the shipped [i:] with ``mesh_density = 8`` (about 175 000 fold cells; 12 s
of meshing and modal analysis on 2 cores), so every signal lands inside work: the
imports, the Rust mesher, the assembly, the sparse factorization or the Lanczos steps.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _default_sigint():
    # A shell without job control starts background jobs (and so this test run, when it
    # is one) with SIGINT ignored, and Python keeps an ignored SIGINT ignored: give the
    # child the default disposition, as a terminal's foreground command has.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def dense_case(tmp_path_factory):
    src = (ROOT / "cases" / "vowel_i.toml").read_text()
    line = next(ln for ln in src.splitlines() if ln.startswith("mesh_density"))
    path = tmp_path_factory.mktemp("dense") / "dense.toml"
    path.write_text(src.replace(line, "mesh_density = 8.0", 1))
    return path


@pytest.mark.parametrize("delay_s", [0.3, 0.8, 1.5, 3.0])
def test_sigint_ends_the_command_with_130_and_one_line(dense_case, delay_s):
    p = subprocess.Popen(
        [sys.executable, "-m", "voxrs.cli", "modal", str(dense_case)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    time.sleep(delay_s)
    p.send_signal(signal.SIGINT)
    sent = time.monotonic()
    # A bound far above the measured < 1 s, only so that a hang fails instead of blocking.
    out, err = p.communicate(timeout=30)
    waited = time.monotonic() - sent
    assert p.returncode == 130, (p.returncode, err)
    assert err == "voxrs: interrupted\n", err
    assert out == "", out
    print(f"SIGINT after {delay_s} s: exited {waited:.2f} s later")


def test_keyboard_interrupt_from_python_and_the_next_call_works(dense_case):
    code = f"""
import os, signal, threading, time
import voxrs
case = voxrs.load_case({str(dense_case)!r})
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    case.fold_frequencies()
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted")
small = voxrs.load_case({str(ROOT / "cases" / "vowel_i.toml")!r})
print("after:", ["%.2f" % f for f in small.fold_frequencies()])
"""
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_default_sigint,
    )
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "Panic" not in r.stderr, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "interrupted", r.stdout
    assert lines[1] == "after: ['70.19', '147.16']", r.stdout


def test_keyboard_interrupt_stops_flow_and_solid_time_stepping():
    # Both loops would run for minutes; each Newton iteration's assembly checks the flag.
    code = """
import os, signal, threading, time
import voxrs
from voxrs import flow

def interrupt_in(s):
    threading.Timer(s, lambda: os.kill(os.getpid(), signal.SIGINT)).start()

mesh = voxrs.Mesh.rectangle(60, 15, size=(4e-2, 1e-2))
conds = [flow.pressure("left", 10.0), flow.pressure("right", 0.0),
         flow.no_slip("top"), flow.no_slip("bottom")]
sim = voxrs.FlowSimulation(mesh, conds, dt=1e-5)
interrupt_in(0.5)
try:
    sim.step(1_000_000)
    print("flow not interrupted")
except KeyboardInterrupt:
    done = sim.steps
    sim.step(1)
    print("flow interrupted", sim.steps == done + 1)
solid = voxrs.SolidModel(voxrs.Mesh.rectangle(40, 8, size=(0.05, 0.01)),
                         {0: {"E": 1e5, "nu": 0.3, "rho": 1000.0}})
solid.fix("left")
stepper = solid.transient(dt=1e-4)
interrupt_in(0.5)
try:
    stepper.run(10_000_000)
    print("solid not interrupted")
except KeyboardInterrupt:
    print("solid interrupted", len(stepper.run(2)) == 2)
"""
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_default_sigint,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["flow interrupted True", "solid interrupted True"], r.stdout
