"""`voxrs run` end to end on short runs: every output file opened and its contents
checked (HDF5, XDMF through meshio, WAV, PNG, JSON), `voxrs report`, `voxrs compare`,
`voxrs cases`; and the failures of a run (an inverted fold element, Ctrl-C, kill -9, an
earlier run in the output directory, a bad --set) each leave readable data on disk."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest
import voxrs

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "vowel_i.toml"
# A coarse model (fewer fold and air cells) for the runs that must fail or be stopped.
COARSE = [
    "--set",
    "geometry.fold.mesh_density=0.5",
    "--set",
    "geometry.airway.air_cells=3000",
]

h5py = pytest.importorskip("h5py")


def voxrs_cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "voxrs.cli", *map(str, args)],
        capture_output=True,
        text=True,
        **kw,
    )


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "incompressible"
    r = voxrs_cli(
        "run",
        CASE,
        "--flow",
        "incompressible",
        "--duration",
        "0.0012",
        "--out",
        out,
        "--snapshot-every",
        "4",
        "--save-every",
        "5",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    return out, r


def test_the_result_file_holds_every_series_the_metrics_and_the_case(short_run):
    out, r = short_run
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["steps"] == 12 and summary["flow"] == "incompressible"
    with h5py.File(out / "result.h5", "r") as f:
        assert f.attrs["format"] == "voxrs-result" and f.attrs["format_version"] == 1
        assert f.attrs["voxrs_version"] == voxrs.__version__
        assert len(str(f.attrs["commit"])) >= 7
        rec = f["record"]
        for key in (
            "t",
            "glottal_width_m",
            "left_edge_x_m",
            "right_edge_x_m",
            "p_s_pa",
            "p_g_pa",
            "p_e_pa",
            "p_m_pa",
            "flow_rate_m2_s",
            "glottal_velocity_m_s",
            "contact_elements",
            "contact_length_m",
        ):
            assert rec[key].shape == (13,), key
        assert rec["p_s_pa"].attrs["unit"] == "Pa" and rec["t"].attrs["unit"] == "s"
        np.testing.assert_allclose(rec["t"][()], np.arange(13) * 1e-4, atol=1e-15)
        # The folds start pressed together (24 elements in contact): U_g is a leak.
        assert rec["contact_elements"][0] > 0 and np.all(np.abs(rec["flow_rate_m2_s"][()]) < 1e-3)
        # Twelve steps of closed folds: no oscillation, and the file says why.
        assert (
            "oscillation" in f["metrics"].attrs["error"] or "samples" in f["metrics"].attrs["error"]
        )
        case = f["case"][()].decode()
        assert 'name = "vowel_i"' in case and "lung_pressure_pa" in case
        meta = json.loads(f.attrs["meta"])
        assert meta["steps"] == 12 and meta["options"]["flow"] == "incompressible"
    back = voxrs.open_result(out)  # the directory, as a user would pass it
    assert back.time == pytest.approx(1.2e-3) and back.steps == 12
    assert back.glottal_width() == back.record["glottal_width_m"][-1]
    assert set(back.probes()) == {"s", "g", "e", "m"}
    assert back.probes()["s"]["p_pa"] == back.record["p_s_pa"][-1]
    assert back.fold_edges().shape == (2,) and back.contact_elements() >= 0
    assert back.glottal_flow() == back.record["flow_rate_m2_s"][-1]
    assert back.case_toml == (out / "case.toml").read_text()
    # Saved again (HDF5 and .npz), it reads back the same.
    for name in ("again.h5", "again.npz"):
        back.save(str(out.parent / name))
        again = voxrs.open_result(str(out.parent / name))
        np.testing.assert_array_equal(again.record["p_s_pa"], back.record["p_s_pa"])
        assert again.meta["steps"] == 12
    assert json.loads((out / "metrics.json").read_text())["steps"] == 12


def test_field_snapshots_open_in_meshio_on_the_deformed_configuration(short_run):
    meshio = pytest.importorskip("meshio")
    out, _ = short_run
    with meshio.xdmf.TimeSeriesReader(str(out / "fields_air.xdmf")) as r:
        points, cells = r.read_points_cells()
        assert r.num_steps == 4  # t = 0, 0.4, 0.8, 1.2 ms
        n_cells = sum(len(c.data) for c in cells)
        times, p_probe = [], []
        for k in range(r.num_steps):
            t, pd, _ = r.read_data(k)
            times.append(t)
            assert pd["velocity"].shape == (len(points), 2)
            assert np.all(np.isfinite(pd["pressure"]))
            p_probe.append(float(pd["pressure"].max()))
    assert n_cells > 2000
    np.testing.assert_allclose(times, [0.0, 4e-4, 8e-4, 1.2e-3], atol=1e-12)
    # The lung pressure (270 Pa) is the largest pressure once the air has started.
    assert 200.0 < p_probe[-1] < 400.0
    with meshio.xdmf.TimeSeriesReader(str(out / "fields_folds.xdmf")) as r:
        points, _ = r.read_points_cells()
        t, pd, _ = r.read_data(r.num_steps - 1)
        # The pre-adducted folds: displaced by up to about the 0.3 mm adduction.
        d = np.abs(pd["displacement"]).max()
        assert 1e-4 < d < 1e-3
    with h5py.File(out / "fields.h5", "r") as f:
        ref = f["folds/reference_nodes"][()]
        last = f["folds/000003/nodes"][()]
        np.testing.assert_allclose(last - ref, f["folds/000003/displacement"][()])


def test_the_sound_and_the_figures_are_written(short_run):
    import matplotlib.image as mpimg

    out, _ = short_run
    with wave.open(str(out / "sound.wav")) as w:
        assert w.getframerate() == 44100 and w.getnchannels() == 1 and w.getsampwidth() == 2
        assert w.getnframes() >= 20  # the second half of 1.2 ms at 44.1 kHz
    for name in ("fold_edges", "waveforms"):
        img = mpimg.imread(str(out / f"{name}.png"))
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300
        assert img[..., :3].std() > 0.01  # not blank
        assert (out / f"{name}.pdf").read_bytes()[:5] == b"%PDF-"
    assert "Run report: vowel_i" in (out / "report.md").read_text()


def test_report_and_compare_read_the_run_back(short_run, tmp_path):
    out, _ = short_run
    rep = tmp_path / "rep"
    r = voxrs_cli("report", out, "--out", rep, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert "error" in d["metrics"] and (rep / "waveforms.png").exists()
    other = tmp_path / "copy"
    shutil.copytree(out, other)
    r = voxrs_cli("compare", out, other, "--out", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    assert "Wg_max [mm]" in r.stdout and "f0 [Hz]" in r.stdout
    assert (tmp_path / "cmp" / "compare_fold_edges.png").stat().st_size > 10_000
    assert (tmp_path / "cmp" / "compare_psd.pdf").exists()
    r = voxrs_cli("report", tmp_path / "nothing-here")
    assert r.returncode == 2 and "nothing-here" in r.stderr


def test_cases_lists_the_shipped_cases():
    r = voxrs_cli("cases", "--json", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    names = {c["name"] for c in json.loads(r.stdout)}
    assert {"vowel_i", "vowel_i_phonating"} <= names
    r = voxrs_cli("cases", cwd=ROOT)
    assert "vowel_i.toml" in r.stdout and "p_L 270 Pa" in r.stdout


def test_an_earlier_run_is_never_overwritten_silently(short_run, tmp_path):
    out, _ = short_run
    target = tmp_path / "again"
    shutil.copytree(out, target)
    before = (target / "result.h5").read_bytes()
    r = voxrs_cli("run", CASE, "--duration", "0.0002", "--out", target)
    assert r.returncode == 2 and "earlier run" in r.stderr and "--overwrite" in r.stderr
    assert (target / "result.h5").read_bytes() == before
    r = voxrs_cli(
        "run",
        CASE,
        "--flow",
        "incompressible",
        "--duration",
        "0.0002",
        "--out",
        target,
        "--overwrite",
    )
    assert r.returncode == 0, r.stderr
    assert voxrs.open_result(target).steps == 2
    assert not (target / "fields.h5").exists()  # the earlier run's snapshots went too


def test_a_bad_set_value_is_refused_before_any_work(tmp_path):
    for bad, words in (
        ("boundary.lung_pressure_pa=abc", "lung_pressure_pa"),
        ("boundary.lung_pressure_pa=1e9", "lung_pressure_pa"),
        ("time.coupling=loose", "time.coupling"),
        ("boundary.lung_pressure_pa=nan", "lung_pressure_pa"),
        ("materials.slp.youngs_modulus_pa=-5", "youngs_modulus_pa"),
        ("time.step_s=0", "step_s"),
    ):
        r = voxrs_cli("run", CASE, "--out", tmp_path / "bad", "--set", bad)
        assert r.returncode == 2, r.stderr
        assert words in r.stderr, r.stderr
        assert not (tmp_path / "bad" / "result.h5").exists()


def stopped_run(out, flow, duration, *sets):
    """A coarse run on free plane-stress folds that must stop with an error (exit 2):
    the last line of its stderr and the result it left on disk."""
    r = voxrs_cli(
        "run", CASE, "--flow", flow, "--duration", duration, "--out", out, *COARSE,
        *[a for s in sets for a in ("--set", s)],
        "--set", "adduction.lateral_displacement_mm=0",
        "--set", "materials.plane=plane_stress",
    )  # fmt: skip
    assert r.returncode == 2
    return r.stderr.strip().splitlines()[-1], voxrs.open_result(out)


def test_an_inverted_fold_element_stops_the_run_with_its_data_on_disk(tmp_path):
    # 20 kPa on free plane-stress folds crushes a fold element within two steps.
    out = tmp_path / "crushed"
    last, res = stopped_run(out, "incompressible", "0.005", "boundary.lung_pressure_pa=20000")
    assert last.startswith("voxrs: error: the run stopped at t = ")
    assert "inverted" in last and "element" in last and "result.h5" in last
    assert "inverted" in res.meta["error"]
    assert res.steps >= 1 and len(res.record["t"]) == res.steps + 1
    assert np.all(np.isfinite(res.record["p_s_pa"]))


def _start_run(out, duration="0.05"):
    return subprocess.Popen(
        [
            sys.executable, "-m", "voxrs.cli", "run", str(CASE), "--flow", "incompressible",
            "--duration", duration, "--out", str(out), "--save-every", "2",
            "--checkpoint-every", "4", *COARSE,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip


def _wait_for(path, p, timeout=120.0):
    end = time.monotonic() + timeout
    while not path.exists():
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < end, "no result file appeared"
        time.sleep(0.1)


def _stop_run(out, sig):
    """Starts a run, sends ``sig`` once it has a checkpoint, and returns its stderr, the
    seconds it took to exit and the result it left."""
    p = _start_run(out)
    _wait_for(out / "checkpoint.vxck", p)
    time.sleep(0.5)
    p.send_signal(sig)
    sent = time.monotonic()
    _, err = p.communicate(timeout=60)
    waited = time.monotonic() - sent
    return p.returncode, err, waited, voxrs.open_result(out)


# Ctrl-C, and SIGTERM (kill, timeout, batch schedulers): the run writes what it computed,
# says so and which step --resume continues from, and exits 130 or 143 (128 + 15).
@pytest.mark.parametrize(
    "sig, status, last_line, said",
    [
        (signal.SIGINT, 130, "voxrs: interrupted", "interrupted at t = "),
        (signal.SIGTERM, 143, "voxrs: terminated", "terminated (SIGTERM) at t = "),
    ],
    ids=["ctrl-c", "sigterm"],
)
def test_a_stopped_run_ends_within_a_second_keeps_the_data_and_resumes(
    tmp_path, sig, status, last_line, said
):
    out = tmp_path / "stopped"
    code, err, waited, res = _stop_run(out, sig)
    assert code == status, err
    assert err.strip().splitlines()[-1] == last_line, err
    assert said in err and "--resume" in err
    assert waited < 5.0  # measured well under a second; loose for a busy machine
    assert res.meta["error"].startswith(said)
    assert res.steps >= 2 and len(res.record["t"]) == res.steps + 1
    at = voxrs.checkpoint_info(out / "checkpoint.vxck")["steps"]
    r = voxrs_cli("run", "--resume", out, "--duration", f"{(at + 2) * 1e-4:.6g}")
    assert r.returncode == 0, r.stderr
    assert voxrs.open_result(out).steps == at + 2
    print(f"{last_line}: exited {waited:.2f} s later, after {res.steps} steps; resumed at {at}")


def test_sigterm_handler_is_the_main_threads_alone_and_restored():
    import threading

    from voxrs import cli

    before = signal.getsignal(signal.SIGTERM)
    with cli._SigtermAsInterrupt():
        assert signal.getsignal(signal.SIGTERM) is cli._on_sigterm
        seen = []

        def in_worker():
            with cli._SigtermAsInterrupt() as c:
                seen.append(c.previous)

        t = threading.Thread(target=in_worker)
        t.start()
        t.join()
        assert seen == [None]  # a sweep's worker thread leaves the handler alone
        assert signal.getsignal(signal.SIGTERM) is cli._on_sigterm
    assert signal.getsignal(signal.SIGTERM) is before


def test_kill_9_mid_run_leaves_the_last_saved_result_readable(tmp_path):
    out = tmp_path / "killed"
    p = _start_run(out)
    _wait_for(out / "result.h5", p)
    time.sleep(1.5)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    res = voxrs.open_result(out)  # the last complete save, never a torn file
    assert res.steps >= 2 and len(res.record["t"]) == res.steps + 1


def test_phase_fields_are_taken_at_the_instants_of_the_last_settled_cycle(tmp_path):
    import matplotlib.image as mpimg
    from voxrs import report

    sim = voxrs.Simulation(CASE, flow="incompressible")
    cap = report.PhaseCapture(sim, end_time_s=3 * sim.dt, window_s=1.0)
    for _ in range(3):
        sim.step()
        cap.after_step()
    assert len(cap.levels) == 3
    # A synthetic record of 20 cycles at 125 Hz whose inferior width leads the superior
    # one (convergent on opening, divergent on closing); the captured fields are given
    # times in its last cycle, so each phase must pick the level nearest its instant.
    t = np.arange(0, 0.16, 1e-5)
    wi = np.maximum(0.0, 3e-4 * np.sin(2 * np.pi * 125 * t + 0.6))
    ws = np.maximum(0.0, 3e-4 * np.sin(2 * np.pi * 125 * t))
    rec = {"t": t, "width_inferior_m": wi, "width_superior_m": ws,
           "glottal_width_m": np.minimum(wi, ws)}  # fmt: skip
    from voxrs import analysis

    inst = analysis.phase_instants(t, wi, ws, glottal_width_m=rec["glottal_width_m"])
    when = [inst.convergent_s, inst.parallel_s, inst.divergent_s]
    assert all(np.isfinite(when)) and when[0] < when[1] < when[2]
    cap.levels = [(w + 1e-5, *lv[1:]) for w, lv in zip(when, cap.levels)]
    sel = cap.select(rec)
    assert [sel[p]["t"] for p in report.PHASES] == pytest.approx([w + 1e-5 for w in when])
    path = cap.write(str(tmp_path / "phases.h5"), sel)
    back = report.read_phases(path)
    np.testing.assert_array_equal(back["parallel"]["pressure"], sel["parallel"]["pressure"])
    prof = report.centreline_profiles(back)
    y, p, v = prof["convergent"]
    # The folds are pressed together and the glottis sealed: the lung pressure below
    # it, about 0 above it, the whole drop inside the glottis (y from -3 to 0.5 mm).
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v))
    assert p[y < -0.01] == pytest.approx(270.0, abs=40.0)
    assert np.all(np.abs(p[y > 0.002]) < 30.0)
    inside = (y > -0.003) & (y < 0.0005)
    assert p[inside].max() > 240.0 and p[inside].min() < 30.0
    report.plot_phase_fields(back, str(tmp_path / "fig5.png"))
    report.plot_centreline(back, str(tmp_path / "fig6.png"))
    for name in ("fig5", "fig6"):
        img = mpimg.imread(str(tmp_path / f"{name}.png"))
        assert img.shape[0] > 300 and img[..., :3].std() > 0.01


def test_a_killed_run_resumes_to_the_uninterrupted_result_bit_for_bit(tmp_path):
    common = ["--flow", "compressible", "--duration", "0.003", *COARSE]
    straight = tmp_path / "straight"
    r = voxrs_cli("run", CASE, *common, "--out", straight, "--checkpoint-every", "0")
    assert r.returncode == 0, r.stderr
    assert not (straight / "checkpoint.vxck").exists()
    killed = tmp_path / "killed"
    p = subprocess.Popen(
        [sys.executable, "-m", "voxrs.cli", "run", str(CASE), *common, "--out", str(killed),
         "--checkpoint-every", "5", "--save-every", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    ckpt = killed / "checkpoint.vxck"
    end = time.monotonic() + 180
    while not (ckpt.exists() and voxrs.checkpoint_info(str(ckpt))["steps"] >= 10):
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < end
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    assert voxrs.open_result(killed).steps < 30  # it was killed mid-run
    r = voxrs_cli("run", "--resume", killed)
    assert r.returncode == 0, r.stderr
    assert "resumed at step" in r.stderr
    a, b = voxrs.open_result(straight), voxrs.open_result(killed)
    assert a.steps == b.steps == 30
    for key, x in a.record.items():
        if key in ("fluid_s", "structure_s", "mesh_motion_s", "transfer_s", "closure_s",
                   "observe_s", "step_s"):  # fmt: skip
            continue  # wall times
        assert np.array_equal(x.view(np.uint64), b.record[key].view(np.uint64)), key
    # A resumed run keeps its settings: other options are refused, naming them.
    r = voxrs_cli("run", "--resume", killed, "--flow", "incompressible")
    assert r.returncode == 2 and "--flow" in r.stderr
    r = voxrs_cli("run", "--resume", tmp_path / "nothing")
    assert r.returncode == 2 and "run.json" in r.stderr


@pytest.mark.slow
def test_a_diverging_flow_stops_the_run_with_its_data_on_disk(tmp_path):
    # Free folds and a 5 ms time step: the compressible air's Newton iteration diverges
    # within ten steps, also when the step is cut to dt/16 (about 50 s on 2 busy cores).
    out = tmp_path / "diverged"
    last, res = stopped_run(out, "compressible", "0.05", "time.step_s=0.005")
    assert "failed in the fluid" in last and "residual history" in last
    assert "smaller dt" in last  # what to try
    assert "failed in the fluid" in res.meta["error"]
    assert res.steps >= 2 and np.all(np.isfinite(res.record["p_s_pa"]))
    summary = json.loads((out / "metrics.json").read_text())
    assert summary["run_error"] == res.meta["error"] and summary["steps"] == res.steps


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 kB file system (tmpfs); skipped where this machine may not mount one."""
    where = tmp_path / "tiny"
    where.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(where)],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {r.stderr.strip()}")
    yield where
    subprocess.run(["umount", str(where)], capture_output=True)


def test_a_full_disk_is_reported_and_the_last_save_stays_readable(tiny_disk):
    out = tiny_disk / "run"
    r = voxrs_cli(
        "run", CASE, "--flow", "incompressible", "--duration", "0.002", "--out", out,
        "--save-every", "5", "--checkpoint-every", "0", *COARSE,
    )  # fmt: skip
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("voxrs: error: writing the run's files in ") and "internal" not in last
    assert "No space left on device" in last and "holds the run to step" in last
    res = voxrs.open_result(out)  # the last complete save
    assert 5 <= res.steps < 20 and len(res.record["t"]) == res.steps + 1
    assert not any(p.name.endswith(".part") for p in out.iterdir())
