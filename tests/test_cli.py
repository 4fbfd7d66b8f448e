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


def test_run_writes_record_metrics_and_waveforms(tmp_path):
    from pathlib import Path

    case = Path(__file__).resolve().parent.parent / "cases" / "vowel_i.toml"
    r = run(
        "run",
        str(case),
        "--flow",
        "incompressible",
        "--duration",
        "0.0008",
        "--out",
        str(tmp_path),
        "--set",
        "boundary.lung_pressure_pa=300",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["flow"] == "incompressible" and summary["steps"] == 8
    assert abs(summary["simulated_s"] - 8e-4) < 1e-12
    # Eight steps of closed folds: nothing periodic to measure, and it says why.
    assert "error" in summary["metrics"]
    import voxrs

    rec = voxrs.open_result(tmp_path).record
    assert len(rec["t"]) == 9 and "p_m_pa" in rec
    assert (tmp_path / "waveforms.png").stat().st_size > 10_000
    assert "voxrs run: vowel_i" in r.stderr
    # The --set value reached the run: the inlet pressure is 300 Pa, not the case's 270.
    assert abs(rec["p_s_pa"][1] - 300.0) < 60.0 and abs(rec["p_s_pa"][1] - 270.0) > 5.0
    import wave

    with wave.open(str(tmp_path / "sound.wav")) as w:
        assert w.getframerate() == 44100 and w.getnframes() >= 35  # 0.8 ms at 44.1 kHz


def test_run_refuses_a_bad_duration(tmp_path):
    from pathlib import Path

    case = Path(__file__).resolve().parent.parent / "cases" / "vowel_i.toml"
    r = run("run", str(case), "--duration", "-1", "--out", str(tmp_path))
    assert r.returncode == 2
    assert "--duration" in r.stderr


def test_run_refuses_a_bad_set(tmp_path):
    from pathlib import Path

    case = Path(__file__).resolve().parent.parent / "cases" / "vowel_i.toml"
    for bad, words in (("boundary.lung=1", "no field 'lung'"), ("nokey", "key=value")):
        r = run("run", str(case), "--duration", "0.001", "--out", str(tmp_path), "--set", bad)
        assert r.returncode == 2, r.stderr
        assert words in r.stderr
