"""The coupled phonation Simulation from the shipped [i:] case: a few steps of each air
model (the full runs are in benchmarks/ and docs/validation.md), its recorded signals,
determinism, bad input."""

import os

import numpy as np
import pytest
import voxrs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASE = os.path.join(ROOT, "cases", "vowel_i.toml")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for model in ("incompressible", "compressible"):
        sim = voxrs.Simulation(CASE, flow=model)
        res = sim.run(8 * sim.dt)
        out[model] = (sim, res)
    return out


@pytest.mark.parametrize("model", ["incompressible", "compressible"])
def test_short_run_records_the_signals(runs, model):
    sim, res = runs[model]
    assert sim.flow_model == model
    assert sim.steps == 8
    assert sim.time == pytest.approx(8e-4)
    r = res.record
    assert len(r["t"]) == 9  # the initial state, then one entry per step
    np.testing.assert_allclose(np.diff(r["t"]), 1e-4, rtol=1e-9)
    # Pre-adducted: the folds touch over the whole medial wall (24 of 24 elements).
    pre = sim.preadduction()
    assert pre["contact_elements"] == 24 and pre["medial_elements"] == 24
    assert r["contact_elements"][0] == 24
    assert r["glottal_width_m"][0] == 0.0
    # Closed glottis: no flow through it, and a seal of two rows.
    assert np.all(r["closed_rows"] >= 2)
    assert np.all(np.abs(r["flow_rate_m2_s"]) < 1e-6)
    # The lung pressure reaches the subglottal probe; no fluid cell is near inversion.
    assert 100.0 < r["p_s_pa"][-1] < 600.0
    assert np.all(r["worst_cell_quality"] > 0.1)
    # Energy bookkeeping is recorded and finite.
    for k in ("interface_work_j_per_m", "damping_work_j_per_m", "kinetic_energy_j_per_m"):
        assert np.all(np.isfinite(r[k]))
    assert r["damping_work_j_per_m"][-1] >= 0.0
    assert set(sim.probes()) == {"s", "g", "e", "m"}
    assert sim.fold_edges()[0] >= sim.fold_edges()[1] - 1e-12  # touching (or pressed)
    f = sim.fields()
    assert f["air_nodes"].shape[1] == 2 and f["pressure"].shape == (f["air_nodes"].shape[0],)
    assert len(f["zero_velocity_nodes"]) > 0
    times = sim.phase_times()
    assert times["fluid_s"] > 0 and times["structure_s"] > 0


def test_run_is_deterministic(runs):
    _, a = runs["compressible"]
    sim = voxrs.Simulation(CASE, flow="compressible")
    b = sim.run(8 * sim.dt)
    for k in (
        "glottal_width_m",
        "p_s_pa",
        "p_m_pa",
        "right_superior_ux_m",
        "interface_work_j_per_m",
    ):
        assert np.array_equal(a.record[k], b.record[k]), k


def test_result_roundtrip(runs, tmp_path):
    _, res = runs["incompressible"]
    p = tmp_path / "run.npz"
    res.save(str(p))
    back = voxrs.load_result(str(p))
    assert back.meta["options"]["flow"] == "incompressible"
    np.testing.assert_array_equal(back.record["p_s_pa"], res.record["p_s_pa"])


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"flow": "water"}, ["model", "water"]),
        ({"coupling": "loose"}, ["coupling", "explicit"]),
        ({"predictor": "quadratic"}, ["predictor"]),
        ({"seal": "tight"}, ["seal"]),
        ({"dt": 0.0}, ["dt"]),
        ({"dt": -1e-4}, ["dt"]),
        ({"tolerance": 0.0}, ["tolerance"]),
        ({"max_subiterations": 0}, ["max_subiterations"]),
        ({"acceleration": "broyden"}, ["acceleration", "iqn-ils"]),
    ],
)
def test_bad_options_are_refused(kw, words):
    with pytest.raises(voxrs.InputError) as e:
        voxrs.Simulation(CASE, **kw)
    for w in words:
        assert w in str(e.value)


def test_bad_run_duration():
    sim = voxrs.Simulation(CASE, flow="incompressible")
    with pytest.raises(voxrs.InputError, match="duration"):
        sim.run(0.0)
    with pytest.raises(voxrs.InputError):
        voxrs.Simulation(12)


def test_implicit_coupling_agrees_with_explicit_over_a_few_steps(runs):
    _, ex = runs["incompressible"]
    sim = voxrs.Simulation(CASE, flow="incompressible", coupling="implicit")
    im = sim.run(8 * sim.dt)
    assert np.all(im.record["subiterations"][1:] >= 1)
    # The same closed glottis, pressures and fold motion (explicit lags the interface by
    # one step; over 8 steps of a pressure start the two stay within a few percent).
    for k in ("p_s_pa", "right_superior_ux_m"):
        a, b = ex.record[k], im.record[k]
        assert np.abs(a - b).max() <= 0.1 * np.ptp(a) + 1e-12, k


def test_iqn_ils_agrees_with_aitken_and_resumes_bit_for_bit(tmp_path):
    """The implicit coupling with IQN-ILS: the same converged steps as Aitken (both to
    the interface tolerance), and, since its model keeps columns of earlier steps, a
    run resumed from a checkpoint continues bit for bit."""
    kw = dict(flow="incompressible", coupling="implicit", predictor="linear")
    ait = voxrs.Simulation(CASE, **kw).run(8e-4)
    sim = voxrs.Simulation(CASE, acceleration="iqn-ils", **kw)
    assert sim.options["acceleration"] == "iqn-ils"
    sim.step(4)
    ck = str(tmp_path / "iqn.vxck")
    sim.save_checkpoint(ck)
    sim.step(4)
    iqn = sim.result()
    for k in ("p_s_pa", "right_superior_ux_m"):
        a, b = ait.record[k], iqn.record[k]
        assert np.abs(a - b).max() <= 0.02 * np.ptp(a) + 1e-12, k
    again = voxrs.Simulation.resume(CASE, ck, acceleration="iqn-ils", **kw)
    again.step(4)
    for k in ("p_s_pa", "right_superior_ux_m", "subiterations"):
        np.testing.assert_array_equal(again.result().record[k], iqn.record[k], err_msg=k)
    # A checkpoint of one acceleration does not resume the other.
    with pytest.raises(voxrs.CheckpointError, match="acceleration"):
        voxrs.Simulation.resume(CASE, ck, **kw)


def test_result_to_wav_resamples_a_tone_without_images(tmp_path):
    import wave

    from voxrs.simulation import Result

    dt, f0 = 1e-4, 440.0
    t = np.arange(4000) * dt
    rec = {
        "t": t,
        "glottal_width_m": np.zeros_like(t),
        "p_m_pa": 20.0 * np.sin(2 * np.pi * f0 * t) + 5.0 * np.sin(2 * np.pi * 3000.0 * t),
    }
    info = Result(rec, {}).to_wav(str(tmp_path / "tone.wav"), settled=False)
    assert info["rate_hz"] == 44100 and info["from_s"] == pytest.approx(0.2)
    with wave.open(str(tmp_path / "tone.wav")) as w:
        assert w.getframerate() == 44100 and w.getnchannels() == 1 and w.getsampwidth() == 2
        x = np.frombuffer(w.readframes(w.getnframes()), "<i2").astype(float)
    assert np.abs(x).max() == pytest.approx(0.9 * 32767, rel=1e-3)
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    freq = np.fft.rfftfreq(len(x), 1 / 44100)
    assert freq[np.argmax(spec)] == pytest.approx(f0, abs=5.0)
    # The 3 kHz component is kept, and nothing appears above the original Nyquist (5 kHz).
    band = lambda lo, hi: spec[(freq > lo) & (freq < hi)].max()  # noqa: E731
    assert band(2900, 3100) > 0.1 * spec.max()
    assert band(5200, 22000) < 1e-3 * spec.max()


def test_a_nearly_silent_run_stays_quiet(tmp_path):
    import wave

    from voxrs.simulation import Result

    t = np.arange(2000) * 1e-4
    rec = {"t": t, "glottal_width_m": np.zeros_like(t), "p_m_pa": 1e-3 * np.sin(900.0 * t)}
    info = Result(rec, {}).to_wav(str(tmp_path / "quiet.wav"), settled=False)
    assert info["scale_pa"] == 1.0
    with wave.open(str(tmp_path / "quiet.wav")) as w:
        x = np.frombuffer(w.readframes(w.getnframes()), "<i2")
    assert np.abs(x).max() <= 40  # 1e-3 Pa of a 1 Pa full scale


def test_to_wav_refuses_bad_input(tmp_path):
    from voxrs.simulation import Result

    rec = {"t": np.arange(100) * 1e-4, "glottal_width_m": np.zeros(100), "p_m_pa": np.zeros(100)}
    with pytest.raises(voxrs.InputError, match="rate_hz"):
        Result(rec, {}).to_wav(str(tmp_path / "a.wav"), rate_hz=100)
    with pytest.raises(voxrs.InputError, match="signal"):
        Result(rec, {}).to_wav(str(tmp_path / "a.wav"), signal="p_x_pa")


def test_the_case_chooses_the_coupling_and_the_argument_overrides_it():
    from voxrs.case import with_overrides

    base = voxrs.load_case(CASE)
    assert voxrs.Simulation(base, flow="incompressible").coupling == "explicit"
    implicit = with_overrides(base, ["time.coupling=implicit"])
    assert voxrs.Simulation(implicit, flow="incompressible").coupling == "implicit"
    sim = voxrs.Simulation(implicit, flow="incompressible", coupling="explicit")
    assert sim.coupling == "explicit" and sim.options["coupling"] == "explicit"
    with pytest.raises(voxrs.CaseError) as e:
        with_overrides(base, ["time.coupling=loose"])
    assert "time.coupling" in str(e.value) and "implicit" in str(e.value)
    # The predictor likewise: [time] predictor, overridden by the argument.
    assert voxrs.Simulation(base, flow="incompressible").predictor == "previous"
    linear = with_overrides(base, ["time.predictor=linear"])
    sim = voxrs.Simulation(linear, flow="incompressible")
    assert sim.predictor == "linear" and sim.options["predictor"] == "linear"
    sim = voxrs.Simulation(linear, flow="incompressible", predictor="previous")
    assert sim.predictor == "previous"
    with pytest.raises(voxrs.CaseError) as e:
        with_overrides(base, ["time.predictor=quadratic"])
    assert "time.predictor" in str(e.value) and "linear" in str(e.value)


def test_valve_seal_closes_by_drag_not_by_zero_velocity():
    sim = voxrs.Simulation(CASE, flow="incompressible", seal="valve")
    res = sim.run(5 * sim.dt)
    r = res.record
    # The folds are pressed together: every glottal row is clamped, none has zero
    # velocity, and the drag of the real gap lets through a leak far below an open
    # glottis (about 5e-3 m^2/s at 270 Pa).
    assert np.all(r["closed_rows"][1:] >= 20)
    assert sim.seal == "valve"
    assert len(sim.fields()["zero_velocity_nodes"]) == 0
    assert np.all(np.abs(r["flow_rate_m2_s"]) < 2e-5)
    assert np.all(np.isfinite(r["p_g_pa"])) and 100.0 < r["p_s_pa"][-1] < 600.0


def test_phonating_case_opens_and_lets_the_air_through():
    # cases/vowel_i_phonating.toml (plane stress, 400 Pa, valve): from the pressed
    # folds the lung pressure parts them within a few milliseconds and the glottal
    # flow starts (the full 0.2 s runs are in docs/validation.md).
    case = os.path.join(ROOT, "cases", "vowel_i_phonating.toml")
    sim = voxrs.Simulation(case, flow="incompressible")
    assert sim.seal == "valve" and sim.coupling == "implicit"
    assert sim.preadduction()["contact_elements"] == 24
    r = sim.run(40 * sim.dt).record
    assert r["contact_elements"][0] == 24 and r["contact_elements"][-1] < 24
    assert r["glottal_width_m"].max() > 0.05e-3
    assert r["flow_rate_m2_s"].max() > 1e-3
    assert np.all(r["worst_cell_quality"] > 0.1)


def test_incremental_mesh_motion_from_the_case():
    # The phonating case with the incremental air-mesh motion, rebased whenever a
    # cell has lost 0.5% of its shape: rebases happen, are counted in the result's
    # meta, and the run's glottal width follows the reference motion's closely
    # (the interior nodes differ, the boundary does not).
    from voxrs.case import with_overrides

    base = voxrs.load_case(os.path.join(ROOT, "cases", "vowel_i_phonating.toml"))
    case = with_overrides(base, ["flow.mesh_motion=incremental", "flow.mesh_rebase_quality=0.995"])
    kw = dict(flow="incompressible", coupling="explicit", predictor="linear")
    inc = voxrs.Simulation(case, **kw)
    ref = voxrs.Simulation(base, **kw)
    assert ref.mesh_rebases == 0
    inc.step(6)
    ref.step(6)
    assert inc.mesh_rebases >= 2
    assert ref.mesh_rebases == 0
    assert inc.result().meta["mesh_rebases"] == inc.mesh_rebases
    w_inc, w_ref = inc.history()["glottal_width_m"], ref.history()["glottal_width_m"]
    assert np.allclose(w_inc, w_ref, rtol=0, atol=1e-3 * np.abs(w_ref).max() + 1e-12)
    with pytest.raises(voxrs.CaseError, match="flow.mesh_motion"):
        with_overrides(base, ["flow.mesh_motion=bogus"])


def test_closing_case_starts_pressed_and_runs_both_air_models():
    # cases/vowel_i_closing.toml (the paper's 0.3 mm adduction at 700 Pa, incremental
    # mesh motion): the folds start pressed over all 24 medial elements, the first air
    # mesh is valid, and a few steps run in both air models
    # with the couplings the case file names (docs/validation.md has the 0.2 s runs).
    case = os.path.join(ROOT, "cases", "vowel_i_closing.toml")
    comp = voxrs.Simulation(case)
    assert (comp.flow_model, comp.coupling, comp.predictor) == (
        "compressible",
        "explicit",
        "linear",
    )
    assert comp.preadduction()["contact_elements"] == 24
    inc = voxrs.Simulation(case, flow="incompressible", coupling="implicit")
    assert inc.options["acceleration"] == "iqn-ils"
    for sim in (comp, inc):
        r = sim.run(5 * sim.dt).record
        assert r["contact_elements"][0] == 24
        assert np.all(np.isfinite(r["p_s_pa"])) and abs(r["p_s_pa"][-1] - 700) < 700
        assert np.all(r["worst_cell_quality"] > 0.1)
