"""voxrs.analysis on synthetic signals with known answers (pure numpy: no extension).

The glottal waveforms are piecewise linear, so the quotients are known exactly; the
errors allowed are those of the sampling (one sample per instant). The spectrum test
filters a pulse train through two digital resonators at known frequencies.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import voxrs
from voxrs import analysis as va


def phase(t, f0, drift=0.0, tau=0.01):
    """Cycles elapsed at t for a frequency f0 (1 - drift exp(-t / tau)) (a transient)."""
    return f0 * t - f0 * drift * tau * (1.0 - np.exp(-t / tau))


def glottal_wave(t, f0, opening, closing, amp=0.4e-3, growth_tau=0.0, drift=0.0):
    """Width [m]: rises linearly over `opening` (fraction of the period) to `amp`, falls
    over `closing` to 0, then stays closed. Optional onset: the amplitude grows as
    1 - 0.7 exp(-t / growth_tau), the frequency settles as in `phase`."""
    ph = phase(t, f0, drift) % 1.0
    w = np.where(
        ph < opening,
        ph / opening,
        np.where(ph < opening + closing, 1.0 - (ph - opening) / closing, 0.0),
    )
    env = 1.0 - 0.7 * np.exp(-t / growth_tau) if growth_tau > 0 else 1.0
    return amp * env * w


def resonator(x, f_hz, bandwidth_hz, dt):
    """Two-pole digital resonator (poles at exp(-pi B dt +- 2 pi i F dt))."""
    r = math.exp(-math.pi * bandwidth_hz * dt)
    a1, a2 = 2.0 * r * math.cos(2.0 * math.pi * f_hz * dt), -r * r
    y = np.zeros_like(x)
    y1 = y2 = 0.0
    for i, xi in enumerate(x):
        y0 = xi + a1 * y1 + a2 * y2
        y[i] = y0
        y2, y1 = y1, y0
    return y


def vowel(f0, dt, duration, formants=((318.0, 80.0), (1957.0, 100.0))):
    n = int(round(duration / dt))
    x = np.zeros(n)
    x[np.round(np.arange(0.0, duration, 1.0 / f0) / dt).astype(int) % n] = 1.0
    for f, b in formants:
        x = resonator(x, f, b, dt)
    return x


# ---------------------------------------------------------------- glottal quotients


# The paper's Table 4 (incompressible, compressible): OQ = ClQ (1 + SQ).
@pytest.mark.parametrize("opening, closing", [(0.15, 0.13), (0.27, 0.15)])
def test_quotients_of_piecewise_waveform_after_a_transient(opening, closing):
    dt, f0 = 1e-5, 133.0
    t = np.arange(0.0, 0.3, dt)
    w = glottal_wave(t, f0, opening, closing, growth_tau=0.03, drift=0.2)
    q = va.glottal_quotients(t, w)
    period = 1.0 / f0
    assert q.closes
    # The crossings are exact for ramps meeting a flat closed phase; the maximum is a
    # sample, less than dt from the apex.
    assert q.oq == pytest.approx(opening + closing, abs=1e-4)
    assert q.clq == pytest.approx(closing, abs=dt / period)
    assert q.sq == pytest.approx(opening / closing, rel=dt / period * (1 / opening + 1 / closing))
    assert q.f0_hz == pytest.approx(f0, rel=1e-4)
    assert q.wg_max_mm == pytest.approx(0.4, rel=0.05)
    # The amplitude is within 5% of its final value from t = 0.03 ln(0.7 / 0.05) = 79 ms:
    # the settled cycles start there (within a cycle), the earlier ones are excluded.
    c = q.cycles
    onset = 0.03 * math.log(0.7 / 0.05)
    assert onset - period < c.settled_from_s < onset + period
    assert c.n_settled >= 25 and c.period_cv < 1e-3
    pc = q.per_cycle
    s = c.settled
    np.testing.assert_allclose(pc["oq"][s], pc["clq"][s] * (1.0 + pc["sq"][s]), rtol=1e-12)
    # Cycles start at the openings: the analytic opening instants are whole cycles.
    ph = phase(c.start_time_s[s], f0, 0.2)
    assert np.max(np.abs(ph - np.round(ph))) < 1.01 * dt * f0


def test_quotients_at_the_paper_time_step():
    """dt = 1e-4 s (the paper's): 73 samples a period. OQ stays exact; ClQ and SQ are
    off by the time from the apex to the highest sample (under one sample)."""
    dt, f0, opening, closing = 1e-4, 137.0, 0.27, 0.15
    t = np.arange(0.0, 0.25, dt)
    q = va.glottal_quotients(t, glottal_wave(t, f0, opening, closing))
    assert q.oq == pytest.approx(0.42, abs=1e-4)
    assert q.clq == pytest.approx(0.15, abs=dt * f0)
    assert q.sq == pytest.approx(1.8, rel=dt * f0 * (1 / opening + 1 / closing))
    assert q.f0_hz == pytest.approx(f0, rel=1e-4)


def test_glottis_that_never_closes():
    """Offset triangle: OQ = 1, the minimum stands for closure: ClQ = fall / period,
    SQ = rise / fall."""
    dt, f0, rise = 1e-5, 120.0, 0.6
    t = np.arange(0.0, 0.1, dt)
    ph = (f0 * t) % 1.0
    w = 0.1e-3 + 0.3e-3 * np.where(ph < rise, ph / rise, 1.0 - (ph - rise) / (1.0 - rise))
    q = va.glottal_quotients(t, w)
    assert not q.closes
    assert q.oq == 1.0
    assert q.clq == pytest.approx(1.0 - rise, abs=2 * dt * f0)
    assert q.sq == pytest.approx(rise / (1.0 - rise), rel=0.01)
    assert q.f0_hz == pytest.approx(f0, rel=1e-4)
    assert q.wg_max_mm == pytest.approx(0.4, rel=1e-3)


def test_noise_does_not_split_cycles_and_moves_quotients_little():
    """Noise of 1% of the amplitude on every sample (widths clipped at 0), closure
    threshold at 3%: the quotients are those of the threshold crossings of the ramps,
    OQ = (a + b)(1 - r), ClQ = b (1 - r), SQ = a / b with r = 0.03."""
    dt, f0, a, b, amp = 1e-5, 133.0, 0.15, 0.13, 0.4e-3
    t = np.arange(0.0, 0.2, dt)
    clean = glottal_wave(t, f0, a, b, amp)
    rng = np.random.default_rng(1)
    noisy = np.maximum(clean + 0.01 * amp * rng.standard_normal(t.shape), 0.0)
    r = 0.03
    q = va.glottal_quotients(t, noisy, closure_threshold_m=r * amp)
    expected_cycles = math.floor(0.2 * f0) - 1
    assert q.cycles.n_cycles in (expected_cycles, expected_cycles + 1)
    assert q.cycles.n_settled >= expected_cycles - 1
    assert q.oq == pytest.approx((a + b) * (1 - r), abs=0.01)
    assert q.clq == pytest.approx(b * (1 - r), abs=0.01)
    assert q.sq == pytest.approx(a / b, rel=0.05)
    assert q.f0_hz == pytest.approx(f0, rel=1e-3)


# ---------------------------------------------------------------- settled cycles


def test_settled_periods_of_a_decaying_transient():
    """Sine with amplitude 1 + 2 exp(-t / 0.05): cycle amplitudes within 5% of the
    last ones from about t = 0.05 ln(2 / 0.05) = 184 ms."""
    dt, f0 = 1e-4, 100.0
    t = np.arange(0.0, 0.5, dt)
    x = (1.0 + 2.0 * np.exp(-t / 0.05)) * np.sin(2 * np.pi * f0 * t) + 3.0
    c = va.settled_periods(t, x)
    assert c.start_time_s.shape == (c.n_cycles + 1,)
    assert c.start_index.shape == (c.n_cycles + 1,)
    np.testing.assert_allclose(np.diff(c.start_time_s), c.period_s)
    assert 0.17 < c.settled_from_s < 0.20
    assert c.f0_hz == pytest.approx(f0, rel=1e-3)
    amp_ref = np.median(c.amplitude[-3:])
    assert np.all(np.abs(c.amplitude[c.settled] - amp_ref) <= 0.05 * amp_ref)
    assert abs(c.amplitude[c.first_settled - 1] - amp_ref) > 0.05 * amp_ref
    sl = c.settled_samples
    assert t[sl.start] >= c.settled_from_s and t[sl.stop - 1] < c.settled_to_s


def test_period_doubling_is_not_settled():
    dt, f0 = 1e-4, 100.0
    t = np.arange(0.0, 0.3, dt)
    x = np.sin(2 * np.pi * f0 * t) * np.where(np.floor(f0 * t) % 2 == 0, 1.0, 0.7)
    with pytest.raises(va.NotSettledError, match="rel_tol"):
        va.settled_periods(t, x)
    # ... but it settles with a tolerance that admits both amplitudes.
    assert va.settled_periods(t, x, rel_tol=0.5).n_settled >= 20


def test_too_short_and_constant_signals_are_refused():
    t = np.arange(0.0, 0.02, 1e-4)  # two cycles at 100 Hz
    with pytest.raises(va.AnalysisInputError, match="complete cycle"):
        va.settled_periods(t, np.sin(2 * np.pi * 100.0 * t))
    with pytest.raises(ValueError, match="constant"):
        va.settled_periods(t, np.ones_like(t))
    with pytest.raises(ValueError, match="at least 8"):
        va.settled_periods(t[:5], t[:5])


# ---------------------------------------------------------------- spectrum


@pytest.mark.parametrize("f0", [110.0, 133.0, 137.0, 160.0])
def test_psd_peaks_find_the_resonances(f0):
    """F1 = 318 Hz lies between harmonics of f0, where a line spectrum has no power;
    the envelope places it within 7% (6.2% at 137 Hz, whose harmonics 274 and 411 Hz
    are 14% and 29% away), always closer than the nearest harmonic. F2 within 2%."""
    dt = 1e-4
    p_m = vowel(f0, dt, 0.4)
    f, db = va.psd(p_m, dt, window=512)
    assert f.shape == (257,) and f[-1] == pytest.approx(5000.0)
    peaks = va.psd_peaks(f, db, max_peaks=4)
    assert peaks.shape == (2,), peaks
    assert peaks[0] == pytest.approx(318.0, rel=0.07)
    nearest_harmonic = f0 * round(318.0 / f0)
    assert abs(peaks[0] - 318.0) < abs(nearest_harmonic - 318.0)
    assert peaks[1] == pytest.approx(1957.0, rel=0.02)
    assert np.all(np.diff(peaks) > 0)
    assert va.psd_peaks(f, db, max_peaks=1).shape == (1,)
    assert va.psd_peaks(f, db, fmin_hz=1000.0)[0] == pytest.approx(1957.0, rel=0.02)


def test_psd_integrates_to_the_variance_and_matches_a_sine_level():
    dt = 1e-4
    rng = np.random.default_rng(2)
    x = 0.5 * rng.standard_normal(40000)  # white: flat at 2 var dt
    f, db = va.psd(x, dt)
    p = va.P_REF_PA**2 * 10 ** (db / 10)
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(0.25, rel=0.02)
    assert np.mean(p[5:-5]) == pytest.approx(2 * 0.25 * dt, rel=0.02)
    # the envelope of white noise is flat at the same level
    env = va.spectral_envelope(f, db)
    assert np.max(np.abs(env - 10 * np.log10(2 * 0.25 * dt / va.P_REF_PA**2))) < 1.0
    # a sine of amplitude A at a bin frequency: its power A^2/2 is all in the peak lobe
    t = np.arange(40000) * dt
    f, db = va.psd(2.0 * np.sin(2 * np.pi * 1000.0 * t), dt)
    p = va.P_REF_PA**2 * 10 ** (db / 10)
    assert f[np.argmax(p)] == pytest.approx(1000.0, abs=20.0)
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(2.0, rel=0.01)


def test_psd_matches_scipy_welch():
    signal = pytest.importorskip("scipy.signal")
    dt = 1e-4
    x = np.random.default_rng(3).standard_normal(5000)
    f, db = va.psd(x, dt)
    fs, p = signal.welch(x, fs=1 / dt, window=signal.windows.hamming(512, sym=True), nperseg=512)
    np.testing.assert_allclose(f, fs)
    np.testing.assert_allclose(db, 10 * np.log10(p / va.P_REF_PA**2), atol=1e-9)


# ---------------------------------------------------------------- phases, metrics


def test_phase_instants_of_lagging_margins():
    """Sinusoidal margins, the superior lagging by delta: d = wi - ws is largest at
    t = delta/2 (mod T, convergent), smallest half a period later (divergent) and 0
    in between (parallel)."""
    dt, f0, delta = 1e-5, 125.0, 1.2e-3
    period = 1 / f0
    t = np.arange(0.0, 0.1, dt)
    wi = 0.25e-3 + 0.2e-3 * np.sin(2 * np.pi * f0 * t)
    ws = 0.25e-3 + 0.2e-3 * np.sin(2 * np.pi * f0 * (t - delta))
    ph = va.phase_instants(t, wi, ws)

    def off(x, target):
        return abs((x - target + period / 2) % period - period / 2)

    assert ph.cycle_start_s <= ph.convergent_s < ph.cycle_end_s
    assert off(ph.convergent_s, delta / 2) < 1.5 * dt
    assert off(ph.divergent_s, delta / 2 + period / 2) < 1.5 * dt
    quarter = period / 4
    zeros = (delta / 2 + quarter, delta / 2 - quarter)
    assert min(off(ph.parallel_s, z) for z in zeros) < 1.5 * dt
    lo, hi = sorted((ph.convergent_s, ph.divergent_s))
    assert lo < ph.parallel_s < hi
    # identical margins are never convergent or divergent
    same = va.phase_instants(t, wi, wi)
    assert math.isnan(same.convergent_s) and math.isnan(same.divergent_s)


def synthetic_record(dt=1e-4, duration=0.4, f0=133.0):
    t = np.arange(int(round(duration / dt))) * dt
    w = glottal_wave(t, f0, 0.15, 0.13, growth_tau=0.02)
    v = 30.0 * w / 0.4e-3
    return {
        "t": t,
        "glottal_width_m": w,
        "flow_rate_m2_s": v * w,
        "glottal_velocity_m_s": v,
        "p_m_pa": vowel(f0, dt, duration),
        "mach": v / 353.0,
        "p_s_pa": 270.0 + 5.0 * np.sin(2 * np.pi * f0 * t),
        "p_e_pa": 2.0 * np.sin(2 * np.pi * f0 * t),
        "width_inferior_m": glottal_wave(t + 0.3e-3, f0, 0.15, 0.13, growth_tau=0.02),
        "width_superior_m": w,
    }


def test_metrics_of_a_synthetic_run():
    rec = synthetic_record()
    m = va.metrics(rec)
    assert m["oq"] == pytest.approx(0.28, abs=0.02)
    assert m["clq"] == pytest.approx(0.13, abs=0.02)
    assert m["f0_hz"] == pytest.approx(133.0, rel=2e-3)
    assert m["wg_max_mm"] == pytest.approx(0.4, rel=0.03)
    assert m["closes"] is True
    assert m["psd_peaks_hz"][0] == pytest.approx(318.0, rel=0.05)
    assert m["psd_peaks_hz"][1] == pytest.approx(1957.0, rel=0.02)
    assert m["psd_peaks_hz"] == sorted(m["psd_peaks_hz"])
    assert m["max_glottal_velocity_m_s"] == pytest.approx(30.0, rel=0.03)
    assert m["max_mach"] == pytest.approx(30.0 / 353.0, rel=0.03)
    assert m["mean_p_s_pa"] == pytest.approx(270.0, abs=0.5)
    assert abs(m["mean_p_e_pa"]) < 0.5
    assert m["settled_cycles"] >= 40 and m["settled_from_s"] > 0.03
    assert m["settled_cycles"] < m["n_cycles"]
    assert m["period_cv"] < 0.01
    ph = m["phase_instants_s"]
    assert ph["convergent"] < ph["parallel"] < ph["divergent"]
    # without the optional keys
    bare = va.metrics({"t": rec["t"], "glottal_width_m": rec["glottal_width_m"]})
    assert math.isnan(bare["max_mach"]) and bare["psd_peaks_hz"] == []
    assert "mean_p_s_pa" not in bare and bare["oq"] == m["oq"]


def test_metrics_with_cut_steps_and_a_large_transient():
    """Steps halved over part of the settled run (the solver cutting steps): the PSD
    resamples, the means weigh by time. An onset 30 times the settled amplitude does not
    widen the hysteresis past the settled oscillation."""
    rec = synthetic_record(dt=1e-4, duration=0.4)
    t = rec["t"]
    fine = (t > 0.2) & (t < 0.25)
    t_cut = np.sort(np.concatenate([t, t[fine] + 0.5e-4]))
    cut = {"t": t_cut}
    cut["glottal_width_m"] = glottal_wave(t_cut, 133.0, 0.15, 0.13, growth_tau=0.02)
    cut["p_m_pa"] = np.interp(t_cut, t, rec["p_m_pa"])
    cut["p_s_pa"] = np.where((t_cut > 0.2) & (t_cut < 0.25), 370.0, 270.0)
    m = va.metrics(cut)
    ref = va.metrics({k: rec[k] for k in ("t", "glottal_width_m", "p_m_pa")})
    np.testing.assert_allclose(m["psd_peaks_hz"], ref["psd_peaks_hz"], rtol=0.01)
    span = m["settled_to_s"] - m["settled_from_s"]
    assert m["mean_p_s_pa"] == pytest.approx(270.0 + 100.0 * 0.05 / span, rel=1e-3)
    assert m["oq"] == pytest.approx(ref["oq"], abs=1e-3)

    w = rec["glottal_width_m"] * np.where(t < 0.05, 30.0, 1.0)
    q = va.glottal_quotients(t, w)
    assert q.cycles.n_settled >= 40 and q.oq == pytest.approx(0.28, abs=1e-3)


def test_plot_waveforms_draws_nine_panels(tmp_path):
    import matplotlib.pyplot as plt

    path = tmp_path / "waveforms.png"
    fig = va.plot_waveforms(synthetic_record(duration=0.2), path=str(path))
    assert len(fig.axes) == 9 and path.stat().st_size > 10_000
    plt.close(fig)


# ---------------------------------------------------------------- bad input


def test_bad_inputs_name_the_argument():
    t = np.arange(0.0, 0.1, 1e-4)
    w = glottal_wave(t, 133.0, 0.15, 0.13)
    with pytest.raises(ValueError, match="glottal_width_m: got length 999; allowed: length 1000"):
        va.glottal_quotients(t, w[:-1])
    bad = w.copy()
    bad[7] = np.nan
    with pytest.raises(ValueError, match="nan at index 7"):
        va.glottal_quotients(t, bad)
    t2 = t.copy()
    t2[10] = t2[9]
    with pytest.raises(ValueError, match="strictly increasing"):
        va.settled_periods(t2, w)
    with pytest.raises(ValueError, match="t: got an array of shape"):
        va.settled_periods(np.c_[t, t], w)
    for dt in (0.0, -1e-4, math.inf, "1e-4"):
        with pytest.raises(ValueError, match="psd: dt"):
            va.psd(w, dt)
    with pytest.raises(ValueError, match="window = 512"):
        va.psd(w[:300], 1e-4)
    with pytest.raises(ValueError, match="even"):
        va.psd(w, 1e-4, window=511)
    f, db = va.psd(np.sin(t * 3000.0), 1e-4)
    with pytest.raises(ValueError, match="freq_hz"):
        va.psd_peaks(f[10:], db[10:])
    with pytest.raises(ValueError, match="psd_db"):
        va.psd_peaks(f, db[:-1])
    with pytest.raises(ValueError, match="'glottal_width_m'"):
        va.metrics({"t": t})
    with pytest.raises(ValueError, match=r"record\['p_m_pa'\]: got length"):
        va.metrics({"t": t, "glottal_width_m": w, "p_m_pa": w[:10]})
    with pytest.raises(ValueError, match="rel_tol"):
        va.settled_periods(t, w, rel_tol=-1)
    with pytest.raises(ValueError, match="hysteresis: got 'x'"):
        va.settled_periods(t, w, hysteresis="x")
    with pytest.raises(ValueError, match="closure_threshold_m: got nan"):
        va.glottal_quotients(t, w, closure_threshold_m=math.nan)
    with pytest.raises(va.AnalysisInputError, match="0 complete cycle"):
        va.settled_periods(t, w, level=1.0)  # never above the level


def test_imports_without_the_extension():
    """analysis needs numpy only: with voxrs._core unavailable its errors are
    ValueErrors, and it works."""
    package_root = os.path.dirname(os.path.dirname(va.__file__))
    code = (
        "import sys; sys.modules['voxrs._core'] = None\n"
        "import numpy as np, voxrs.analysis as va\n"
        "assert va.AnalysisInputError.__bases__ == (ValueError,)\n"
        "t = np.arange(0, 0.1, 1e-4)\n"
        "print(round(va.settled_periods(t, np.sin(2 * np.pi * 100 * t)).f0_hz))\n"
    )
    env = dict(os.environ, PYTHONPATH=package_root)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "100"


def test_at_alpha_levels_recovers_the_levels_where_the_scheme_holds():
    # End-of-step values of a generalized-alpha step, p_{n+1} = (a_n - (1 - af) p_n) / af,
    # for a smooth alpha-level signal a_n and an inconsistent start: the end values
    # carry the two-step mode (-rho_inf)^n, the alpha levels do not.
    rho_inf, dt = 0.8, 1e-4
    af = 1.0 / (1.0 + rho_inf)
    n = 400
    t = dt * np.arange(n + 1)
    t_alpha = t[:-1] + af * dt
    a = 300.0 + 200.0 * np.sin(2 * np.pi * 137.0 * t_alpha)
    p = np.empty(n + 1)
    p[0] = 800.0  # far from the alpha-level signal: a strong mode
    for k in range(n):
        p[k + 1] = (a[k] - (1.0 - af) * p[k]) / af
    res = voxrs.Result({"t": t, "p_g_pa": p}, {"options": {"rho_inf": rho_inf}})
    ta, pa = res.at_alpha_levels("p_g_pa")
    np.testing.assert_allclose(ta, t_alpha, rtol=0, atol=1e-15)
    np.testing.assert_allclose(pa, a, rtol=0, atol=1e-9)

    def mode(x):
        return np.abs(x[2:] - 2 * x[1:-1] + x[:-2]).max() / 4

    assert mode(p[:20]) > 100 * mode(pa[:20])

    with pytest.raises(voxrs.InputError, match="no 'p_x_pa'"):
        res.at_alpha_levels("p_x_pa")
    for bad in ({}, {"options": {"rho_inf": 1.5}}, {"options": {"rho_inf": "0.8"}}):
        with pytest.raises(voxrs.InputError, match="rho_inf"):
            voxrs.Result({"t": t, "p_g_pa": p}, bad).at_alpha_levels("p_g_pa")
