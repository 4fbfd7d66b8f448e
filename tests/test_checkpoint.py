"""Checkpoints of ``voxrs.Simulation`` (docs/restart.md): a run of the shipped [i:] case
stopped after N/2 steps, written to a file and continued by a new Simulation from it
records the same history, bit for bit, as the run that went straight through N steps
(both air models, explicit and implicit coupling); also when the process that wrote
the checkpoint was killed with SIGKILL and a fresh process continues. Checkpoints of
another case or other options, and damaged or truncated files, are refused with a
message that names the problem.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import voxrs

ROOT = Path(__file__).resolve().parent.parent
VOWEL = ROOT / "cases" / "vowel_i.toml"
PHONATING = ROOT / "cases" / "vowel_i_phonating.toml"
# Wall times differ from run to run; everything else must not.
WALL_TIME_KEYS = {
    "fluid_s",
    "structure_s",
    "mesh_motion_s",
    "transfer_s",
    "closure_s",
    "observe_s",
    "step_s",
}
# (case, options, N). The implicit run is the phonating case (valve closure) while
# its glottis is still closed: 4 to 5 sub-iterations a step, about 1 s each.
RUNS = {
    "incompressible": (VOWEL, {"flow": "incompressible"}, 6),
    "compressible": (VOWEL, {"flow": "compressible"}, 6),
    "implicit": (PHONATING, {"flow": "compressible", "coupling": "implicit"}, 4),
}


def assert_bit_for_bit(expected, got, upto=None):
    assert set(expected) == set(got)
    for k in sorted(set(expected) - WALL_TIME_KEYS):
        a = np.asarray(expected[k], dtype=np.float64)[:upto]
        b = np.asarray(got[k], dtype=np.float64)
        assert a.shape == b.shape, (k, a.shape, b.shape)
        # The bits: NaN and -0.0 included.
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), (k, a, b)


class _Lazy:
    """What a module's tests share, computed on first use."""

    def __init__(self, make):
        self.make, self.done = make, {}

    def __call__(self, name):
        if name not in self.done:
            self.done[name] = self.make(name)
        return self.done[name]


@pytest.fixture(scope="module")
def straight():
    """The history of N steps straight, per run."""

    def make(name):
        case, opts, n = RUNS[name]
        sim = voxrs.Simulation(case, **opts)
        sim.step(n)
        return sim.history()

    return _Lazy(make)


@pytest.fixture(scope="module")
def half(tmp_path_factory):
    """A run of N/2 steps written to a checkpoint: (path, what saving returned,
    seconds to write, its history)."""
    root = tmp_path_factory.mktemp("checkpoints")

    def make(name):
        case, opts, n = RUNS[name]
        sim = voxrs.Simulation(case, **opts)
        sim.step(n // 2)
        path = root / f"{name}.ckpt"
        t = time.perf_counter()
        info = sim.save_checkpoint(path)
        return path, info, time.perf_counter() - t, sim.history()

    return _Lazy(make)


@pytest.mark.parametrize("name", list(RUNS))
def test_resumed_run_is_the_straight_run_bit_for_bit(name, straight, half):
    case, opts, n = RUNS[name]
    path, info, write_s, at_half = half(name)
    assert info["steps"] == n // 2 and info["bytes"] == path.stat().st_size
    assert info["time_s"] == at_half["t"][-1]
    t = time.perf_counter()
    sim = voxrs.Simulation.resume(case, path, **opts)
    resume_s = time.perf_counter() - t
    assert (sim.steps, sim.time, sim.flow_model) == (n // 2, info["time_s"], opts["flow"])
    # The history so far came back, wall times included.
    h = sim.history()
    for k in at_half:
        assert np.array_equal(at_half[k], h[k]), k
    sim.step(n - n // 2)
    assert_bit_for_bit(straight(name), sim.history())
    with pytest.raises(voxrs.InputError, match="checkpoint_every"):
        sim.run(sim.dt, checkpoint=path, checkpoint_every=0)
    with pytest.raises(voxrs.InputError, match="must be a path"):
        sim.save_checkpoint(3)
    print(
        f"{name}: checkpoint of {info['bytes'] / 1e6:.1f} MB written in {write_s * 1e3:.0f} ms;"
        f" resumed (model built again, state read) in {resume_s:.2f} s"
    )


def _refusal(case, path, **opts):
    with pytest.raises(voxrs.CheckpointError) as e:
        voxrs.Simulation.resume(case, path, **opts)
    return str(e.value)


def test_checkpoint_of_another_case_or_other_options_is_refused(half):
    path = half("incompressible")[0]
    msg = _refusal(VOWEL, path, flow="compressible")
    assert str(path) in msg
    assert "option flow_model is Incompressible in the checkpoint, Compressible here" in msg
    msg = _refusal(VOWEL, path, flow="incompressible", dt=5e-5)
    assert "option dt_s is 0.0001 in the checkpoint, 5e-5 here" in msg
    msg = _refusal(PHONATING, path, flow="incompressible")
    assert "written for another case or other options" in msg
    assert "case field boundary.lung_pressure_pa is 270.0 in the checkpoint, 400.0 here" in msg
    assert issubclass(voxrs.CheckpointError, voxrs.InputError)


def test_damaged_or_truncated_checkpoint_is_refused(half, tmp_path):
    path = half("incompressible")[0]
    data = path.read_bytes()
    bad = tmp_path / "bad.ckpt"
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 1
    cases = [
        (data[: len(data) // 2], "it is truncated"),
        (data[:20], "it is truncated"),
        (bytes(flipped), "checksum does not match"),
        (VOWEL.read_bytes(), "not a voxrs checkpoint"),
    ]
    for content, want in cases:
        bad.write_bytes(content)
        with pytest.raises(voxrs.CheckpointError, match=want):
            voxrs.checkpoint_info(bad)
        assert want in _refusal(VOWEL, bad, flow="incompressible")
    msg = _refusal(VOWEL, tmp_path / "missing.ckpt", flow="incompressible")
    assert "cannot be read" in msg


def test_checkpoint_survives_sigkill_and_a_fresh_process_continues(straight, tmp_path):
    """The writer runs with a checkpoint written after every step (``Simulation.run``
    with ``checkpoint_every=1``) and is killed with SIGKILL soon after its N/2-th
    checkpoint (perhaps while writing a later one). The file is whole, and a fresh
    process continues from it to N steps bit for bit."""
    case, opts, n = RUNS["incompressible"]
    ckpt = tmp_path / "run.ckpt"
    writer = f"""
import time, voxrs
sim = voxrs.Simulation({str(case)!r}, flow="incompressible")
def progress(t, end):
    if sim.steps == {n // 2}:
        print("saved", flush=True)
sim.run({n} * sim.dt, progress, chunk=1, checkpoint={str(ckpt)!r}, checkpoint_every=1)
time.sleep(600)
"""
    p = subprocess.Popen(
        [sys.executable, "-c", writer], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        line = p.stdout.readline()
        assert line == "saved\n", (line, p.stderr.read() if p.poll() is not None else "")
        time.sleep(0.3)
        p.send_signal(signal.SIGKILL)
        assert p.wait(timeout=30) == -signal.SIGKILL
    finally:
        if p.poll() is None:
            p.kill()
    steps = voxrs.checkpoint_info(ckpt)["steps"]
    torn = [f.name for f in tmp_path.iterdir() if f.name.endswith(".tmp")]
    assert n // 2 <= steps <= n
    out = tmp_path / "resumed.npz"
    resume = f"""
import numpy as np, voxrs
sim = voxrs.Simulation.resume({str(case)!r}, {str(ckpt)!r}, flow="incompressible")
sim.step({n} - sim.steps) if sim.steps < {n} else None
np.savez({str(out)!r}, **sim.history())
sim.save_checkpoint({str(ckpt)!r})
"""
    r = subprocess.run([sys.executable, "-c", resume], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    with np.load(out) as z:
        assert_bit_for_bit(straight("incompressible"), {k: z[k] for k in z.files})
    print(
        f"killed after the checkpoint of step {steps} (while writing the next one: "
        f"{bool(torn)}); continued to {n} in a new process"
    )
    # A kill while writing leaves the old checkpoint and a temporary file, which the
    # next checkpoint written there removes.
    assert sorted(f.name for f in tmp_path.iterdir()) == ["resumed.npz", "run.ckpt"]
