"""Sweeps on Dask (voxrs.sweep, voxrs sweep): planning, classification, and a tiny sweep
on a LocalCluster of two workers, one of which is killed mid-run."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import voxrs
from voxrs import sweeps

CASES = os.path.join(os.path.dirname(__file__), "..", "cases")
CASE = os.path.join(CASES, "vowel_i.toml")


# ---------------------------------------------------------------- planning (no Dask)


def test_parse_values_ranges_and_lists():
    assert sweeps.parse_values("200:1000:100") == [str(v) for v in range(200, 1001, 100)]
    assert sweeps.parse_values("0.1:0.3:0.1") == ["0.1", "0.2", "0.3"]
    assert sweeps.parse_values("1:2:0.4") == ["1", "1.4", "1.8"]  # stop not reached
    assert sweeps.parse_values("5:5:1") == ["5"]
    assert sweeps.parse_values("a, b,c") == ["a", "b", "c"]
    for bad in ("1:2", "1:2:0", "2:1:1", "1:x:1", "1:2:-1", "a,,b", "1:nan:1"):
        with pytest.raises(sweeps.SweepError):
            sweeps.parse_values(bad)


def test_plan_runs_grid_and_names():
    runs = sweeps.plan_runs(
        {"boundary.lung_pressure_pa": ["300", "400"], "adduction.lateral_displacement_mm": [0.1]},
        ["compressible", "incompressible"],
    )
    assert [r.name for r in runs] == [
        "lung_pressure_pa=300_lateral_displacement_mm=0.1_compressible",
        "lung_pressure_pa=400_lateral_displacement_mm=0.1_compressible",
        "lung_pressure_pa=300_lateral_displacement_mm=0.1_incompressible",
        "lung_pressure_pa=400_lateral_displacement_mm=0.1_incompressible",
    ]
    assert runs[1].values() == {
        "boundary.lung_pressure_pa": "400",
        "adduction.lateral_displacement_mm": "0.1",
    }
    with pytest.raises(sweeps.SweepError, match="flow"):
        sweeps.plan_runs({"boundary.lung_pressure_pa": [1]}, ["supersonic"])
    with pytest.raises(sweeps.SweepError, match="flow.model"):
        sweeps.plan_runs({"flow.model": ["compressible"]}, ["compressible"])
    with pytest.raises(sweeps.SweepError, match="table.key"):
        sweeps.plan_runs({"lung_pressure_pa": [1]}, ["compressible"])
    with pytest.raises(sweeps.SweepError, match="same values"):
        sweeps.plan_runs({"boundary.lung_pressure_pa": [300, 300.0]}, ["compressible"])


def test_classify_regimes():
    t = np.linspace(0.0, 0.2, 2001)
    assert sweeps.classify(t, np.zeros_like(t)) == "static"
    # decayed to rest within the run: at rest, below threshold too
    assert sweeps.classify(t, 1e-4 * np.exp(-t / 0.01) * np.sin(2 * np.pi * 250 * t)) == "static"
    assert sweeps.classify(t, 1e-4 + 1e-7 * np.sin(2 * np.pi * 250 * t)) == "static"
    decaying = 1e-4 + 1e-4 * np.exp(-t / 0.08) * np.sin(2 * np.pi * 250 * t)
    assert sweeps.classify(t, decaying) == "decaying"
    sustained = 1e-4 + 1e-4 * np.sin(2 * np.pi * 250 * t)
    assert sweeps.classify(t, sustained) == "not settled"
    growing = 1e-4 + 1e-6 * np.exp(t / 0.05) * np.sin(2 * np.pi * 250 * t)
    assert sweeps.classify(t, growing) == "not settled"


def test_threshold_from_rows():
    rows = [
        {"flow": "compressible", "p": "200", "regime": "static"},
        {"flow": "compressible", "p": "300", "regime": "decaying"},
        {"flow": "compressible", "p": "400", "regime": "oscillating"},
        {"flow": "compressible", "p": "500", "regime": "failed"},
        {"flow": "incompressible", "p": "200", "regime": "static"},
        {"flow": "incompressible", "p": "300", "regime": "failed"},
    ]
    res = sweeps.SweepResult("/tmp", {"p": ["200", "300", "400", "500"]}, rows, 1.0, 2)
    assert res.threshold("p", "compressible") == (300.0, 400.0)
    assert res.threshold("p", "incompressible") == (200.0, None)
    # Failed runs inside the interval: the threshold could lie there too.
    assert res.threshold_failures("p", "compressible") == []
    assert res.threshold_failures("p", "incompressible") == [300.0]
    # Every run below the one that oscillates failed: the threshold is at most 500, and
    # the failed runs say where it may be.
    rows = [{"flow": "incompressible", "p": str(v), "regime": "failed"} for v in (200, 300, 400)]
    rows += [
        {"flow": "incompressible", "p": "500", "regime": "not settled"},
        {"flow": "incompressible", "p": "600", "regime": "failed"},
    ]
    res = sweeps.SweepResult("/tmp", {"p": ["200", "300", "400", "500", "600"]}, rows, 1.0, 2)
    assert res.threshold("p", "incompressible") == (None, 500.0)
    assert res.threshold_failures("p", "incompressible") == [200.0, 300.0, 400.0]


def test_sweep_refuses_bad_plans_before_running(tmp_path):
    out = tmp_path / "sw"
    with pytest.raises(sweeps.SweepError, match="no field"):
        voxrs.sweep(
            CASE,
            {"boundary.lung_pressure_pa": "300:400:100"},
            out=str(out),
            fixed=["boundary.no_such_field=1"],
        )
    with pytest.raises(sweeps.SweepError, match="out of range"):
        voxrs.sweep(CASE, {"adduction.lateral_displacement_mm": "0.1,9"}, out=str(out))
    with pytest.raises(sweeps.SweepError, match="duration"):
        voxrs.sweep(CASE, {"boundary.lung_pressure_pa": [300]}, out=str(out), duration=0.0)
    assert not (out / "runs").exists() or not any((out / "runs").iterdir())


def test_cli_sweep_usage_errors(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "voxrs.cli", "sweep", CASE, *args, "--out", str(tmp_path)],
            capture_output=True,
            text=True,
        )

    p = run("--set", "boundary.lung_pressure_pa=300")
    assert p.returncode == 2 and "no swept field" in p.stderr
    p = run("--set", "boundary.lung_pressure_pa=1:2")
    assert p.returncode == 2 and "start:stop:step" in p.stderr
    p = run("--set", "boundary.lung_pressure_pa=300,400", "--checkpoint-every", "0")
    assert p.returncode == 2 and "--checkpoint-every" in p.stderr


# ---------------------------------------------------------------- a tiny sweep on Dask


def _killer(run_dir, done, killed):
    """Kills, with SIGKILL, the worker process of the run in ``run_dir`` once that run
    has written its first checkpoint (so the run taken over must resume from it)."""
    attempts = os.path.join(run_dir, sweeps.ATTEMPTS_FILE)
    ckpt = os.path.join(run_dir, "checkpoint.vxck")
    while not done.is_set():
        if os.path.exists(attempts) and os.path.exists(ckpt):
            with open(attempts) as f:
                pid = json.load(f)[0]["pid"]
            try:
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            except ProcessLookupError:
                pass
            return
        time.sleep(0.02)


# Four points of 5 ms of the shipped case, one of which fails in its pre-adduction.
TINY = dict(
    parameters={"adduction.lateral_displacement_mm": "0.2,0.25,0.3,2"},
    duration=0.005,
    checkpoint_every=5,
)


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    """Three runs of the shipped case (5 ms each) and one that fails in its set-up, on a
    LocalCluster of two worker processes; the worker of one run is killed mid-run."""
    pytest.importorskip("distributed")
    out = str(tmp_path_factory.mktemp("sweep"))
    victim = os.path.join(out, "runs", "lateral_displacement_mm=0.25_compressible")
    done, killed = threading.Event(), []
    th = threading.Thread(target=_killer, args=(victim, done, killed), daemon=True)
    th.start()
    rows = []
    try:
        res = voxrs.sweep(
            CASE,
            out=out,
            n_workers=2,
            progress=rows.append,
            **TINY,
        )
    finally:
        done.set()
        th.join()
    return res, out, victim, killed, rows


def test_sweep_every_run_once_after_a_killed_worker(tiny_sweep):
    res, out, victim, killed, rows = tiny_sweep
    assert killed, "the killer never found the run mid-way"
    names = [r["run"] for r in res.rows]
    assert sorted(names) == sorted(set(names)) and len(names) == 4
    assert sorted(r["run"] for r in rows) == sorted(names)  # reported once each
    by = {r["run"]: r for r in res.rows}
    v = by["lateral_displacement_mm=0.25_compressible"]
    assert v["state"] == "done" and v["attempts"] == 2
    with open(os.path.join(victim, sweeps.LOG_FILE)) as f:
        log = f.read()
    assert "--resume" in log and "resumed at step" in log  # taken over from its checkpoint
    for n in ("0.2", "0.3"):
        r = by[f"lateral_displacement_mm={n}_compressible"]
        assert (
            r["state"] == "done" and r["attempts"] == 1 and r["simulated_s"] == pytest.approx(0.005)
        )
        assert r["regime"] in sweeps.REGIMES
    # The pre-adduction of 2 mm inverts an element: recorded, the sweep went on.
    bad = by["lateral_displacement_mm=2_compressible"]
    assert bad["state"] == "failed" and bad["regime"] == "failed"
    assert "inverted" in bad["error"]


def test_killed_run_is_bit_for_bit_the_uninterrupted_run(tiny_sweep, tmp_path):
    res, out, victim, killed, rows = tiny_sweep
    # The same point without a kill, with the sweep's one thread a run.
    ref_dir = str(tmp_path / "ref")
    env = {**os.environ, "RAYON_NUM_THREADS": "1"}
    p = subprocess.run(
        [sys.executable, "-m", "voxrs.cli", "run", CASE, "--out", ref_dir, "--duration", "0.005",
         "--set", "adduction.lateral_displacement_mm=0.25", "--checkpoint-every", "0"],
        capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    ref = voxrs.open_result(os.path.join(ref_dir, "result.h5")).record
    got = voxrs.open_result(os.path.join(victim, "result.h5")).record
    for k in ("glottal_width_m", "p_s_pa", "p_m_pa", "flow_rate_m2_s"):
        np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(ref[k]), err_msg=k)


def test_sweep_summary_files_and_resume(tiny_sweep):
    res, out, victim, killed, rows = tiny_sweep
    with open(os.path.join(out, sweeps.SUMMARY_CSV)) as f:
        lines = f.read().strip().split("\n")
    assert len(lines) == 5 and lines[0].startswith("run,flow,adduction.lateral_displacement_mm")
    s = json.load(open(os.path.join(out, sweeps.SUMMARY_JSON)))
    t = s["timing"]
    assert t["runs"] == 4 and t["runs_ran"] == 4 and t["workers"] == 2
    assert 0.0 < t["parallel_efficiency"] <= 1.05
    assert t["sum_task_wall_s"] > 0
    # Called again: nothing is run again, the table is the same.
    before = {r["run"]: r["attempts"] for r in res.rows}
    again = voxrs.sweep(CASE, out=out, n_workers=1, **TINY)
    assert {r["run"]: r["attempts"] for r in again.rows} == before
    assert again.timing["runs_ran"] == 0
    assert voxrs.open_sweep(out).rows == again.rows
    # The table rebuilt from the run directories alone is the same.
    assert sweeps.collect(out).rows == again.rows
    # Another duration on the same directory is another sweep: refused.
    with pytest.raises(sweeps.SweepError, match="duration"):
        voxrs.sweep(CASE, {"adduction.lateral_displacement_mm": "0.2"}, out=out, duration=0.01)
    fig = again.plot("adduction.lateral_displacement_mm", os.path.join(out, "sweep.png"))
    assert os.path.getsize(os.path.join(out, "sweep.png")) > 10000
    assert len(fig.axes) == 6
