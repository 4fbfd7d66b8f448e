"""Analysis of a phonation run: vibration cycles, glottal quotients, the mouth-pressure
spectrum and its formant peaks, and one dict of metrics to compare with the paper.

The quantities are those of Hájek et al. (``docs/references.md`` R1), section 2.6 and
Table 4: maximum glottal width ``Wg_max``, open quotient ``OQ``, closing quotient ``ClQ``,
speed quotient ``SQ`` and fundamental frequency ``f0``, defined as in the paper's ref. [44]
(Lohscheller, Švec & Döllinger 2013, kymographic data of normal subjects). A cycle starts
when the glottis opens (its width rises above the closure threshold) and ends when it
opens again; within it, the width rises to its maximum (opening phase) and falls back to
closure (closing phase), then stays closed:

    T    = t_open[k+1] - t_open[k]            period
    T_op = t_max - t_open                     opening phase
    T_cl = t_closure - t_max                  closing phase
    T_o  = t_closure - t_open = T_op + T_cl   open phase
    OQ = T_o / T,   ClQ = T_cl / T,   SQ = T_op / T_cl,   f0 = 1 / mean(T)

so ``OQ = ClQ (1 + SQ)`` (Table 4 satisfies it: 0.13 x 2.10 = 0.27, 0.15 x 2.82 = 0.42).
Only the settled cycles count: the cycles at the end of the run whose period and
peak-to-peak amplitude stay within a relative tolerance of those of the last cycles.
The spectrum is Welch's average of Hamming-windowed periodograms (512 samples, as in the
paper's Fig. 4m,n); the formant peaks are the maxima of an all-pole (LPC) envelope fitted
to it, which bridges the harmonics of f0. ``docs/analysis.md`` explains each choice.

Everything here is a pure function of numpy arrays in SI units (matplotlib is imported
only by the plotting function), so it runs without the compiled extension. Bad input
raises :class:`AnalysisInputError`, a ``ValueError``; when the extension is installed it
is also a ``voxrs.InputError``, like every other input error of voxrs.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

try:  # the extension's error hierarchy when it is there; plain ValueError otherwise
    from voxrs._core import InputError as _InputError

    _ERROR_BASES: Tuple[type, ...] = (_InputError, ValueError)
except (ImportError, OSError):  # pragma: no cover - depends on the installation
    _ERROR_BASES = (ValueError,)


class AnalysisInputError(*_ERROR_BASES):
    """Bad input to an analysis function (the message names the argument, the value and
    what is allowed). A ``ValueError``; also a ``voxrs.InputError`` when the compiled
    extension is installed."""


class NotSettledError(AnalysisInputError):
    """The signal has cycles but none that settle within the tolerance: the run is
    too short, still in its transient, or not periodic (e.g. period doubling)."""


# Reference pressure of the PSD in dB: the threshold of hearing in air, 20 uPa.
P_REF_PA = 20e-6

__all__ = [
    "AnalysisInputError",
    "NotSettledError",
    "P_REF_PA",
    "Cycles",
    "GlottalQuotients",
    "PhaseInstants",
    "settled_periods",
    "glottal_quotients",
    "psd",
    "spectral_envelope",
    "psd_peaks",
    "phase_instants",
    "metrics",
    "plot_waveforms",
]


# --------------------------------------------------------------------------- checks


def _error(func: str, what: str, got: str, allowed: str) -> AnalysisInputError:
    return AnalysisInputError(f"{func}: {what}: got {got}; allowed: {allowed}")


def _series(func: str, name: str, x, n: Optional[int] = None) -> np.ndarray:
    """``x`` as a finite 1-D float array (of length ``n`` if given)."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise _error(func, name, f"{type(x).__name__}", "a 1-D array of real numbers") from None
    if a.ndim != 1:
        raise _error(func, name, f"an array of shape {a.shape}", "a 1-D array")
    if n is not None and a.shape[0] != n:
        raise _error(func, name, f"length {a.shape[0]}", f"length {n} (the length of t)")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise _error(
            func,
            name,
            f"{a[bad[0]]} at index {bad[0]} ({bad.size} non-finite values)",
            "finite values",
        )
    return a


def _time(func: str, t, min_samples: int = 8) -> np.ndarray:
    a = _series(func, "t", t)
    if a.shape[0] < min_samples:
        raise _error(func, "t", f"{a.shape[0]} samples", f"at least {min_samples}")
    steps = np.diff(a)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = bad[0] + 1
        raise _error(
            func,
            "t",
            f"t[{i - 1}] = {a[i - 1]!r}, t[{i}] = {a[i]!r}",
            "strictly increasing times [s]",
        )
    return a


def _positive(func: str, name: str, value, integer: bool = False, minimum=None) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if ok and integer and not float(value).is_integer():
        ok = False
    if not ok or not math.isfinite(float(value)) or float(value) <= 0.0:
        kind = "a positive integer" if integer else "a positive finite number"
        raise _error(func, name, repr(value), kind)
    if minimum is not None and value < minimum:
        raise _error(func, name, repr(value), f"at least {minimum}")
    return int(value) if integer else float(value)


def _finite(func: str, name: str, value) -> float:
    number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, bool
    )
    if not number or not math.isfinite(float(value)):
        raise _error(func, name, repr(value), "a finite number")
    return float(value)


def _uniform(t: np.ndarray, x: np.ndarray) -> Tuple[np.ndarray, float]:
    """``x`` on a uniform grid at the median step of ``t`` (as it is when the steps are
    uniform to 0.1%; linearly interpolated where the solver cut steps)."""
    steps = np.diff(t)
    dt = float(np.median(steps))
    if float(np.max(np.abs(steps - dt))) <= 1e-3 * dt:
        return x, dt
    grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt)) + 1)
    return np.interp(grid, t, x), dt


def _time_mean(t: np.ndarray, x: np.ndarray) -> float:
    """Mean over time (trapezoidal rule), so cut steps do not weigh more."""
    return float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)) / (t[-1] - t[0]))


# --------------------------------------------------------------------------- cycles


@dataclass(frozen=True)
class Cycles:
    """Cycles of a periodic signal and the settled part of them.

    Cycle ``k`` runs from boundary ``k`` to boundary ``k + 1``; the arrays of boundaries
    have ``n_cycles + 1`` entries (the signal after the last boundary, an incomplete
    cycle, is not a cycle).

    Attributes:
        start_time_s: boundary instants [s], linearly interpolated crossings of ``level``.
        start_index: the first sample of each cycle (the first sample above ``level``).
        period_s: period of each cycle [s].
        amplitude: peak-to-peak amplitude of each cycle (units of the signal).
        first_settled: index of the first settled cycle; cycles ``first_settled`` to
            ``n_cycles - 1`` are settled.
        level: the crossing level (units of the signal).
        rel_tol: the relative tolerance the settled cycles satisfy.
    """

    start_time_s: np.ndarray
    start_index: np.ndarray
    period_s: np.ndarray
    amplitude: np.ndarray
    first_settled: int
    level: float
    rel_tol: float

    @property
    def n_cycles(self) -> int:
        return int(self.period_s.shape[0])

    @property
    def settled(self) -> slice:
        """Cycle indices of the settled cycles."""
        return slice(self.first_settled, self.n_cycles)

    @property
    def n_settled(self) -> int:
        return self.n_cycles - self.first_settled

    @property
    def settled_samples(self) -> slice:
        """Sample indices of the settled cycles (from the first settled boundary to the
        last boundary, exclusive)."""
        return slice(int(self.start_index[self.first_settled]), int(self.start_index[-1]))

    @property
    def settled_from_s(self) -> float:
        return float(self.start_time_s[self.first_settled])

    @property
    def settled_to_s(self) -> float:
        return float(self.start_time_s[-1])

    @property
    def mean_period_s(self) -> float:
        return float(np.mean(self.period_s[self.settled]))

    @property
    def f0_hz(self) -> float:
        """``1 / mean(period)`` over the settled cycles [Hz]."""
        return 1.0 / self.mean_period_s

    @property
    def period_cv(self) -> float:
        """Coefficient of variation of the settled periods (std / mean, population std)."""
        p = self.period_s[self.settled]
        return float(np.std(p) / np.mean(p))


def _crossing_times(t, x, level, before, after):
    """Instants at which ``x`` crosses ``level`` between samples ``before`` and ``after``
    (arrays of indices, ``after = before +- 1``): linear interpolation, except where the
    sample on the low side sits on a plateau (its neighbour's slope below a tenth of the
    slope on the far side, e.g. the folds in contact): there the interpolation would put
    the instant at the plateau's edge, a bias of up to a sample, so the slope of the two
    samples beyond the crossing is extrapolated back to the level (within the interval).
    ``before`` and ``after`` are the adjacent samples either side of each crossing, in
    time order; the crossing may be upward or downward."""
    lo = np.where(x[before] <= level, before, after)
    hi = np.where(x[before] <= level, after, before)
    x_lo, x_hi = x[lo], x[hi]
    times = t[lo] + (level - x_lo) / (x_hi - x_lo) * (t[hi] - t[lo])
    step = hi - lo  # +1 for an upward crossing, -1 for a downward one
    n = x.shape[0]
    far = hi + step
    near = lo - step
    ok = (far >= 0) & (far < n) & (near >= 0) & (near < n)
    far, near = np.where(ok, far, hi), np.where(ok, near, lo)
    slope_far = (x[far] - x[hi]) / np.where(ok, t[far] - t[hi], 1.0)
    slope_near = (x[lo] - x[near]) / np.where(ok, t[lo] - t[near], 1.0)
    rising = slope_far * step > 0.0
    plateau = ok & rising & (np.abs(slope_near) <= 0.1 * np.abs(slope_far))
    safe = np.where(plateau, slope_far, 1.0)
    extrap = t[hi] + (level - x_hi) / safe
    a, b = np.minimum(t[lo], t[hi]), np.maximum(t[lo], t[hi])
    return np.where(plateau, np.clip(extrap, a, b), times)


def _upward_crossings(t, x, level, low, high):
    """Schmitt-trigger upward crossings: the trigger is armed where ``x <= low`` and fires
    at the next sample with ``x > high``; the crossing reported is the last upward
    crossing of ``level`` before it. Returns (times [s], index of the first sample above
    ``level``)."""
    state = np.zeros(x.shape[0], dtype=np.int8)
    state[x <= low] = -1
    state[x > high] = 1
    idx = np.flatnonzero(state)
    s = state[idx]
    fire = idx[1:][(s[:-1] == -1) & (s[1:] == 1)]
    below = np.flatnonzero(x <= level)
    j = below[np.searchsorted(below, fire) - 1]  # every fire has an armed sample before it
    return _crossing_times(t, x, level, j, j + 1), j + 1


def _detect(func, t, x, level, symmetric, hysteresis, rel_tol, n_last, min_settled):
    # The range of the second half, where the oscillation should have settled: a large
    # transient must not set a hysteresis wider than the settled oscillation.
    tail = x[x.shape[0] // 2 :]
    spread = float(np.percentile(tail, 99) - np.percentile(tail, 1))
    if spread <= 0.0:
        raise AnalysisInputError(
            f"{func}: signal: constant (no oscillation) over the second half of the run "
            f"({t[x.shape[0] // 2]:.6g} to {t[-1]:.6g} s); "
            "allowed: a periodic signal"
        )
    h = hysteresis * spread
    low = level - h if symmetric else level
    times, first = _upward_crossings(t, x, level, low, level + h)
    n_cycles = max(times.shape[0] - 1, 0)
    if n_cycles < n_last:
        raise AnalysisInputError(
            f"{func}: signal: {n_cycles} complete cycle(s) in {t[-1] - t[0]:.6g} s "
            f"(upward crossings of {level:.6g}, hysteresis {h:.3g}); allowed: at least "
            f"n_last = {n_last} complete cycles (a longer run, or a lower n_last)"
        )
    period = np.diff(times)
    amplitude = np.array([np.ptp(x[first[k] : first[k + 1]]) for k in range(n_cycles)], dtype=float)
    ref_p = float(np.median(period[-n_last:]))
    ref_a = float(np.median(amplitude[-n_last:]))
    ok = (np.abs(period - ref_p) <= rel_tol * ref_p) & (
        np.abs(amplitude - ref_a) <= rel_tol * abs(ref_a)
    )
    k = n_cycles
    while k > 0 and ok[k - 1]:
        k -= 1
    if n_cycles - k < min_settled:
        tail = ", ".join(
            f"{p * 1e3:.4g} ms/{a:.4g}" for p, a in zip(period[-n_last:], amplitude[-n_last:])
        )
        raise NotSettledError(
            f"{func}: signal: {n_cycles - k} settled cycle(s) at the end of the run, "
            f"need min_settled = {min_settled}; the last cycles (period/amplitude) are "
            f"{tail}, and a settled cycle is within rel_tol = {rel_tol} of their median "
            "(a longer run, or a larger rel_tol)"
        )
    return Cycles(
        start_time_s=times,
        start_index=first,
        period_s=period,
        amplitude=amplitude,
        first_settled=k,
        level=float(level),
        rel_tol=float(rel_tol),
    )


def settled_periods(
    t,
    signal,
    *,
    level: Optional[float] = None,
    hysteresis: float = 0.05,
    rel_tol: float = 0.05,
    n_last: int = 3,
    min_settled: int = 3,
) -> Cycles:
    """Cycles of a periodic ``signal`` sampled at times ``t`` [s], and the settled ones.

    Boundaries: upward crossings of ``level`` through a Schmitt trigger, so that noise
    near the level does not split a cycle. With ``level`` given (a glottal closure
    threshold), the trigger is armed where ``signal <= level`` and fires where ``signal >
    level + h``: a cycle starts when the glottis opens. With ``level=None`` it is the mean
    of the signal (first over the whole run, then over the settled part, and the detection
    is repeated once), armed below ``mean - h`` and fired above ``mean + h``: this works for
    a glottis that never closes. ``h = hysteresis x`` (99th - 1st percentile of the
    second half of the signal, where it should have settled); the instant reported is
    the last crossing of ``level`` itself before the trigger fires, interpolated
    linearly between samples (extrapolated from the far side when the near side is a
    plateau, such as the closed glottis: see ``docs/analysis.md``).

    Settled cycles: the reference period and peak-to-peak amplitude are the medians over
    the last ``n_last`` complete cycles; a cycle is within tolerance when both differ from
    the reference by at most ``rel_tol`` (relative); the settled part is the longest run of
    cycles within tolerance that ends with the last complete cycle. The initial transient
    (and any cycle before a departure from the tolerance) is excluded.

    Raises :class:`AnalysisInputError` (a ``ValueError``) for arrays of different
    lengths, non-finite values, times not strictly increasing, fewer than ``n_last``
    complete cycles or a constant signal, and :class:`NotSettledError` when fewer than
    ``min_settled`` cycles settle.
    """
    func = "settled_periods"
    t = _time(func, t)
    x = _series(func, "signal", signal, t.shape[0])
    ok = isinstance(hysteresis, (int, float, np.integer, np.floating))
    if not ok or not (0.0 <= float(hysteresis) < 0.5):
        raise _error(func, "hysteresis", repr(hysteresis), "a number in [0, 0.5)")
    hysteresis = float(hysteresis)
    rel_tol = _positive(func, "rel_tol", rel_tol)
    n_last = _positive(func, "n_last", n_last, integer=True)
    min_settled = _positive(func, "min_settled", min_settled, integer=True)
    if level is not None:
        number = isinstance(level, (int, float, np.integer, np.floating))
        if not number or not math.isfinite(float(level)):
            raise _error(func, "level", repr(level), "a finite number or None")
        level = float(level)
        return _detect(func, t, x, level, False, hysteresis, rel_tol, n_last, min_settled)
    first = _detect(func, t, x, float(np.mean(x)), True, hysteresis, rel_tol, n_last, min_settled)
    settled_mean = float(np.mean(x[first.settled_samples]))
    if abs(settled_mean - first.level) <= 1e-9 * max(abs(first.level), 1e-300):
        return first
    try:
        return _detect(func, t, x, settled_mean, True, hysteresis, rel_tol, n_last, min_settled)
    except AnalysisInputError:
        return first


# --------------------------------------------------------------------------- quotients


@dataclass(frozen=True)
class GlottalQuotients:
    """Glottal vibration characteristics, averaged over the settled cycles.

    Attributes:
        wg_max_mm: mean over the settled cycles of each cycle's maximum width [mm].
        oq, clq, sq: mean over the settled cycles of each cycle's quotient [-].
        f0_hz: ``1 / mean(period)`` over the settled cycles [Hz].
        closes: whether every settled cycle reaches the closure threshold (cycles then
            start at openings); if not, cycles start at upward crossings of the mean
            width and the minimum width plays the role of closure.
        cycles: the :class:`Cycles` the values come from.
        per_cycle: arrays over all cycles (NaN where undefined): ``wg_max_m``,
            ``opening_start_s``, ``max_s``, ``closure_s``, ``period_s``, ``opening_s``,
            ``closing_s``, ``open_s``, ``oq``, ``clq``, ``sq``.
    """

    wg_max_mm: float
    oq: float
    clq: float
    sq: float
    f0_hz: float
    closes: bool
    cycles: Cycles
    per_cycle: Dict[str, np.ndarray] = field(repr=False)


def glottal_quotients(
    t,
    glottal_width_m,
    closure_threshold_m: float = 0.0,
    **settle_options,
) -> GlottalQuotients:
    """Wg_max, OQ, ClQ, SQ and f0 of the glottal width ``glottal_width_m`` [m] (the
    minimal distance between the fold edges) sampled at ``t`` [s].

    The glottis is closed where ``width <= closure_threshold_m``. Definitions (paper
    section 2.6, its ref. [44]: Lohscheller, Švec & Döllinger 2013), per cycle ``k``:

    - ``t_open``: the opening instant (upward crossing of the threshold); the cycle
      runs to the next one, period ``T``.
    - ``t_max``: the sample of maximum width in the cycle; ``Wg_max`` is that width.
    - ``t_closure``: the first downward crossing of the threshold after ``t_max``.
    - opening phase ``T_op = t_max - t_open``, closing phase ``T_cl = t_closure - t_max``,
      open phase ``T_o = T_op + T_cl``.
    - ``OQ = T_o / T``, ``ClQ = T_cl / T``, ``SQ = T_op / T_cl``; ``f0 = 1 / mean(T)``.

    A glottis that does not close in every settled cycle: cycles are delimited by upward
    crossings of the mean width, the minimum width after ``t_max`` stands for closure
    (``T_cl`` = from maximum to minimum, ``T_op`` = from the previous cycle's minimum to
    the maximum) and ``OQ`` is the fraction of the period with ``width >
    closure_threshold_m``: 1 for a glottis that never closes.

    ``t_max`` is resolved to a sample; the crossings are interpolated between samples,
    or extrapolated from the ramp where the closed side is a plateau, which makes them
    exact for a linear ramp that meets a flat closed phase between samples. The
    averages are means of the per-cycle values over the settled cycles.
    ``settle_options`` go to :func:`settled_periods` (``hysteresis``, ``rel_tol``,
    ``n_last``, ``min_settled``); its errors propagate.
    """
    func = "glottal_quotients"
    t = _time(func, t)
    w = _series(func, "glottal_width_m", glottal_width_m, t.shape[0])
    thr = _finite(func, "closure_threshold_m", closure_threshold_m)
    if "level" in settle_options:
        raise _error(func, "level", "an option", "none: the level follows from the closure")
    by_mean = settled_periods(t, w, **settle_options)
    mins = [
        np.min(w[by_mean.start_index[k] : by_mean.start_index[k + 1]])
        for k in range(by_mean.first_settled, by_mean.n_cycles)
    ]
    closes = bool(np.all(np.asarray(mins) <= thr))
    cycles = settled_periods(t, w, level=thr, **settle_options) if closes else by_mean

    n = cycles.n_cycles
    idx = cycles.start_index
    out = {
        key: np.full(n, np.nan)
        for key in ("wg_max_m", "opening_start_s", "max_s", "closure_s", "oq", "open_s")
    }
    trough_s = np.full(n, np.nan)
    for k in range(n):
        a, b = int(idx[k]), int(idx[k + 1])
        m = a + int(np.argmax(w[a:b]))
        out["wg_max_m"][k] = w[m]
        out["max_s"][k] = t[m]
        if closes:
            c = m + int(np.flatnonzero(w[m : b + 1] <= thr)[0])  # exists: see _upward_crossings
            out["closure_s"][k] = _crossing_times(t, w, thr, np.array([c - 1]), np.array([c]))[0]
            out["opening_start_s"][k] = cycles.start_time_s[k]
        else:
            c = m + int(np.argmin(w[m:b]))
            out["closure_s"][k] = trough_s[k] = t[c]
            if k > 0:
                out["opening_start_s"][k] = trough_s[k - 1]
            seg = w[a:b]
            out["oq"][k] = 1.0 if seg.min() > thr else float(np.mean(seg > thr))
    period = cycles.period_s
    opening = out["max_s"] - out["opening_start_s"]
    closing = out["closure_s"] - out["max_s"]
    if closes:
        out["open_s"] = out["closure_s"] - out["opening_start_s"]
        out["oq"] = out["open_s"] / period
    else:
        out["open_s"] = out["oq"] * period
    with np.errstate(divide="ignore", invalid="ignore"):
        out.update(
            period_s=period.copy(),
            opening_s=opening,
            closing_s=closing,
            clq=closing / period,
            sq=np.where(closing > 0.0, opening / closing, np.nan),
        )
    s = cycles.settled

    def mean(key):
        v = out[key][s]
        return float(np.nanmean(v)) if np.any(np.isfinite(v)) else math.nan

    return GlottalQuotients(
        wg_max_mm=mean("wg_max_m") * 1e3,
        oq=mean("oq"),
        clq=mean("clq"),
        sq=mean("sq"),
        f0_hz=cycles.f0_hz,
        closes=closes,
        cycles=cycles,
        per_cycle=out,
    )


# --------------------------------------------------------------------------- spectrum


def psd(
    signal,
    dt: float,
    window: int = 512,
    overlap: float = 0.5,
    reference_pa: float = P_REF_PA,
) -> Tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of ``signal`` (a pressure [Pa]) sampled every
    ``dt`` [s], by Welch's method as in the paper's Fig. 4m,n.

    Segments of ``window`` samples (512 in the paper) overlapping by ``overlap`` (0.5:
    a hop of ``window / 2``; samples after the last full segment are not used), each with
    its mean removed and multiplied by a symmetric Hamming window ``w`` (MATLAB's and
    ``numpy.hamming``'s); the periodograms ``2 |FFT(w x)|^2 dt / sum(w^2)`` (not doubled at
    0 Hz and the Nyquist frequency) are averaged. Parseval: the PSD integrates to the
    variance of the signal (up to the window's leakage).

    Returns ``(freq_hz, psd_db)``: frequencies 0 to ``1 / (2 dt)`` [Hz] (``window / 2 +
    1`` of them) and ``10 log10(PSD / reference_pa^2)`` [dB re (20 uPa)^2/Hz by default];
    bins with no power are -inf. Pass the settled part of the signal (``metrics`` does).
    """
    func = "psd"
    dt = _positive(func, "dt", dt)
    window = _positive(func, "window", window, integer=True, minimum=16)
    if window % 2:
        raise _error(func, "window", repr(window), "an even number of samples")
    overlap = float(overlap)
    if not (0.0 <= overlap < 1.0):
        raise _error(func, "overlap", repr(overlap), "a fraction in [0, 1)")
    reference_pa = _positive(func, "reference_pa", reference_pa)
    x = _series(func, "signal", signal)
    if x.shape[0] < window:
        raise _error(
            func,
            "signal",
            f"{x.shape[0]} samples ({x.shape[0] * dt:.4g} s)",
            f"at least window = {window} samples (a longer settled part, or a smaller window)",
        )
    hop = max(1, window - int(round(overlap * window)))
    starts = np.arange(0, x.shape[0] - window + 1, hop)
    segs = x[starts[:, None] + np.arange(window)[None, :]]
    segs = segs - segs.mean(axis=1, keepdims=True)
    w = np.hamming(window)
    spec = np.abs(np.fft.rfft(segs * w, axis=1)) ** 2
    p = spec.mean(axis=0) * dt / np.sum(w**2)
    p[1:-1] *= 2.0
    with np.errstate(divide="ignore"):
        db = 10.0 * np.log10(p / reference_pa**2)
    return np.fft.rfftfreq(window, dt), db


def _lpc_from_psd(func, freq_hz, psd_db, order):
    f = _series(func, "freq_hz", freq_hz)
    d = np.asarray(psd_db, dtype=float)
    if d.ndim != 1 or d.shape[0] != f.shape[0]:
        raise _error(func, "psd_db", f"shape {d.shape}", f"shape ({f.shape[0]},) like freq_hz")
    if np.any(np.isnan(d)) or np.any(d == np.inf):
        raise _error(func, "psd_db", "NaN or +inf values", "finite values or -inf (no power)")
    if f.shape[0] < 4:
        raise _error(func, "freq_hz", f"{f.shape[0]} frequencies", "at least 4")
    df = f[1] - f[0]
    if f[0] != 0.0 or df <= 0.0 or np.max(np.abs(np.diff(f) - df)) > 1e-6 * df:
        raise _error(
            func,
            "freq_hz",
            f"{f[0]:.6g} to {f[-1]:.6g} Hz, not uniform from 0",
            "the uniform grid from 0 Hz to the Nyquist frequency that psd() returns",
        )
    fs = 2.0 * f[-1]
    if order is None:
        order = int(round(fs / 1000.0)) + 2
    order = _positive(func, "order", order, integer=True)
    if order > f.shape[0] - 2:
        raise _error(func, "order", repr(order), f"at most {f.shape[0] - 2} for this grid")
    # Two-sided density on the FFT grid -> autocorrelation (Wiener-Khinchin).
    s2 = np.power(10.0, d / 10.0)
    s2[1:-1] *= 0.5
    r = np.fft.irfft(s2)[: order + 1]
    if not r[0] > 0.0:
        raise _error(func, "psd_db", "no power", "a spectrum with power")
    a = np.zeros(order + 1)
    a[0] = 1.0
    err = r[0]
    for i in range(1, order + 1):  # Levinson-Durbin
        k = -(r[i] + np.dot(a[1:i], r[i - 1 : 0 : -1])) / err
        a[1 : i + 1] += k * np.concatenate([a[i - 1 : 0 : -1], [1.0]])
        err *= 1.0 - k * k
        if err <= 0.0:  # an exactly predictable signal: stop at this order
            break
    return a, max(err, np.finfo(float).tiny), fs, df


def _envelope_db(a, err, fs, df, freq_out):
    # With r from irfft, the two-sided AR density is err / |A|^2 in the units of the
    # PSD; the one-sided is twice that (psd_db is one-sided).
    z = np.exp(-2j * np.pi * np.outer(freq_out / fs, np.arange(a.shape[0])))
    return 10.0 * np.log10(2.0 * err / np.abs(z @ a) ** 2)


def spectral_envelope(freq_hz, psd_db, order: Optional[int] = None, freq_out=None) -> np.ndarray:
    """All-pole (LPC) envelope [dB, same reference as ``psd_db``] of a PSD from
    :func:`psd`, at ``freq_out`` [Hz] (default ``freq_hz``).

    The autocorrelation is the inverse FFT of the PSD (Wiener-Khinchin); the Levinson-
    Durbin recursion gives the predictor ``A(z)`` of ``order`` coefficients (default
    ``round(fs / 1 kHz) + 2``, 12 at 10 kHz: two poles per formant below the Nyquist
    frequency plus two for the source's spectral tilt), and the envelope is ``err /
    |A|^2`` in the units of the PSD. It passes over the harmonics of f0 and peaks at the
    resonances.
    """
    a, err, fs, df = _lpc_from_psd("spectral_envelope", freq_hz, psd_db, order)
    f = np.asarray(freq_hz, dtype=float) if freq_out is None else np.asarray(freq_out, float)
    return _envelope_db(a, err, fs, df, f)


def _prominences(y, peaks):
    """Topographic prominence of each local maximum of ``y`` (as scipy.signal does)."""
    out = np.empty(peaks.shape[0])
    for n, p in enumerate(peaks):
        left = p
        lmin = y[p]
        while left > 0 and y[left - 1] <= y[p]:
            left -= 1
            lmin = min(lmin, y[left])
        right = p
        rmin = y[p]
        while right < y.shape[0] - 1 and y[right + 1] <= y[p]:
            right += 1
            rmin = min(rmin, y[right])
        out[n] = y[p] - max(lmin, rmin)
    return out


def psd_peaks(
    freq_hz,
    psd_db,
    max_peaks: int = 4,
    order: Optional[int] = None,
    min_prominence_db: float = 3.0,
    fmin_hz: float = 0.0,
    fmax_hz: Optional[float] = None,
) -> np.ndarray:
    """Formant peaks [Hz], ascending: the local maxima of the all-pole envelope of the
    PSD (:func:`spectral_envelope`, ``order``) between ``fmin_hz`` and ``fmax_hz``
    (default: the Nyquist frequency) whose prominence (height above the higher of the
    lowest points between the peak and a higher part of the envelope on either side) is
    at least ``min_prominence_db``; the ``max_peaks`` most prominent.

    The raw PSD of a voiced signal is a row of harmonics of f0, so its own local maxima
    are harmonics; the envelope bridges them. A formant lying between two harmonics is
    pulled towards the stronger one: for F1 = 318 Hz and f0 from 100 to 170 Hz the
    estimate is within 6.2% with a flat source (a pulse train; 305 Hz at f0 = 133 Hz),
    F2 = 1957 Hz within 1.2%; with a steep source spectrum a low F1 can fall on a
    harmonic (266 Hz at f0 = 133 Hz). The envelope is evaluated on a grid 16 times
    finer than ``freq_hz`` and each peak refined by a parabola through three points.
    """
    func = "psd_peaks"
    max_peaks = _positive(func, "max_peaks", max_peaks, integer=True)
    a, err, fs, df = _lpc_from_psd(func, freq_hz, psd_db, order)
    fine = np.linspace(0.0, fs / 2.0, 16 * (np.asarray(freq_hz).shape[0] - 1) + 1)
    env = _envelope_db(a, err, fs, df, fine)
    i = np.flatnonzero((env[1:-1] > env[:-2]) & (env[1:-1] >= env[2:])) + 1
    prom = _prominences(env, i)
    fmax = fs / 2.0 if fmax_hz is None else float(fmax_hz)
    keep = (prom >= float(min_prominence_db)) & (fine[i] >= float(fmin_hz)) & (fine[i] <= fmax)
    i, prom = i[keep], prom[keep]
    i = i[np.argsort(-prom, kind="stable")[:max_peaks]]
    y0, y1, y2 = env[i - 1], env[i], env[i + 1]
    denom = y0 - 2.0 * y1 + y2
    shift = np.where(denom < 0.0, 0.5 * (y0 - y2) / np.where(denom < 0, denom, -1.0), 0.0)
    return np.sort(fine[i] + shift * (fine[1] - fine[0]))


# --------------------------------------------------------------------------- phases


@dataclass(frozen=True)
class PhaseInstants:
    """Instants [s] in one cycle at which the glottis is most clearly convergent
    (inferior width > superior width), parallel (the two closest to equal while open)
    and divergent (superior > inferior); NaN where the cycle has no such shape."""

    convergent_s: float
    parallel_s: float
    divergent_s: float
    cycle_start_s: float
    cycle_end_s: float


def phase_instants(
    t,
    width_inferior_m,
    width_superior_m,
    *,
    closure_threshold_m: float = 0.0,
    glottal_width_m=None,
    min_difference_m: Optional[float] = None,
    **settle_options,
) -> PhaseInstants:
    """Convergent, parallel and divergent instants in the last settled cycle (for
    centreline profiles like the paper's Figs. 5 and 6).

    ``width_inferior_m`` and ``width_superior_m`` [m] are the glottal widths at the
    entrance (lower margin) and exit (upper margin) of the glottis; ``glottal_width_m``
    (default: their minimum) sets the cycles (:func:`glottal_quotients`). Over the open
    samples of the last settled cycle (both widths above ``closure_threshold_m``), with
    ``d = inferior - superior``: convergent = the sample of largest ``d`` if ``d >
    min_difference_m``, divergent = the sample of smallest ``d`` if ``d <
    -min_difference_m``, parallel = the sample of smallest ``|d|`` between those two (over
    the whole open phase when one is missing). ``min_difference_m`` defaults to 5% of the
    cycle's largest open width.
    """
    func = "phase_instants"
    t = _time(func, t)
    wi = _series(func, "width_inferior_m", width_inferior_m, t.shape[0])
    ws = _series(func, "width_superior_m", width_superior_m, t.shape[0])
    wg = (
        np.minimum(wi, ws)
        if glottal_width_m is None
        else _series(func, "glottal_width_m", glottal_width_m, t.shape[0])
    )
    q = glottal_quotients(t, wg, closure_threshold_m, **settle_options)
    c = q.cycles
    a, b = int(c.start_index[-2]), int(c.start_index[-1])
    thr = _finite(func, "closure_threshold_m", closure_threshold_m)
    open_idx = a + np.flatnonzero((wi[a:b] > thr) & (ws[a:b] > thr))
    nan = math.nan
    if open_idx.size == 0:
        return PhaseInstants(nan, nan, nan, float(c.start_time_s[-2]), float(c.start_time_s[-1]))
    d = wi[open_idx] - ws[open_idx]
    tol = (
        0.05 * float(np.max(np.maximum(wi[open_idx], ws[open_idx])))
        if min_difference_m is None
        else float(min_difference_m)
    )
    kc, kd = int(np.argmax(d)), int(np.argmin(d))
    conv = kc if d[kc] > tol else None
    div = kd if d[kd] < -tol else None
    if conv is not None and div is not None:
        lo, hi = min(conv, div), max(conv, div)
        kp = lo + int(np.argmin(np.abs(d[lo : hi + 1])))
    else:
        kp = int(np.argmin(np.abs(d)))
    return PhaseInstants(
        convergent_s=float(t[open_idx[conv]]) if conv is not None else nan,
        parallel_s=float(t[open_idx[kp]]),
        divergent_s=float(t[open_idx[div]]) if div is not None else nan,
        cycle_start_s=float(c.start_time_s[-2]),
        cycle_end_s=float(c.start_time_s[-1]),
    )


# --------------------------------------------------------------------------- metrics


_RECORD_KEYS = {
    "t": "s",
    "glottal_width_m": "m",
    "flow_rate_m2_s": "m^2/s",
    "glottal_velocity_m_s": "m/s",
    "p_m_pa": "Pa",
    "mach": "-",
    "p_s_pa": "Pa",
    "p_e_pa": "Pa",
    "width_inferior_m": "m",
    "width_superior_m": "m",
    "left_edge_x_m": "m",
    "right_edge_x_m": "m",
    "contact_length_m": "m",
}


def _record(func, record) -> Dict[str, np.ndarray]:
    if not hasattr(record, "keys"):
        raise _error(func, "record", type(record).__name__, "a dict of arrays")
    for key in ("t", "glottal_width_m"):
        if key not in record:
            raise _error(func, "record", f"keys {sorted(record.keys())}", f"a key {key!r}")
    t = _time(func, record["t"])
    out = {"t": t}
    for key in _RECORD_KEYS:
        if key != "t" and key in record and record[key] is not None:
            out[key] = _series(func, f"record[{key!r}]", record[key], t.shape[0])
    return out


def metrics(
    record,
    closure_threshold_m: float = 0.0,
    *,
    psd_window: int = 512,
    max_peaks: int = 4,
    **settle_options,
) -> dict:
    """Vibration, flow and spectral metrics of a phonation run over its settled cycles.

    ``record`` is a dict of 1-D arrays of equal length: ``t`` [s] and ``glottal_width_m``
    [m] (required); ``flow_rate_m2_s`` (U_g per unit depth) [m^2/s],
    ``glottal_velocity_m_s`` (v_g) [m/s], ``p_m_pa`` (mouth probe) [Pa], ``mach`` (max Mach
    number per step), ``p_s_pa``, ``p_e_pa`` (subglottal, epilaryngeal probes) [Pa],
    ``width_inferior_m``, ``width_superior_m`` [m] (optional: the values that need them are
    NaN, or an empty peak list, when absent). Other keys are ignored.

    Returns a dict:

    - ``wg_max_mm``, ``oq``, ``clq``, ``sq``, ``f0_hz``, ``closes``: see
      :func:`glottal_quotients` (closure where ``width <= closure_threshold_m``).
    - ``n_cycles``, ``settled_cycles``, ``settled_from_s``, ``settled_to_s``,
      ``period_cv`` (std / mean of the settled periods).
    - ``psd_peaks_hz``: list of formant peaks [Hz], ascending (:func:`psd_peaks` of
      :func:`psd` of ``p_m_pa`` over the settled samples, ``psd_window`` samples; empty
      with a warning when the settled part is shorter than the window; steps cut by the
      solver are resampled at the median step by linear interpolation).
    - ``max_glottal_velocity_m_s``: max |v_g|; ``max_flow_rate_m2_s``,
      ``mean_flow_rate_m2_s``: max and mean of U_g; ``max_mach``: max of ``mach``.
    - ``mean_p_s_pa``, ``mean_p_e_pa``: means of the probe pressures, when present.
      Means are over time (trapezoidal rule), maxima over the samples.
    - ``phase_instants_s``: dict ``convergent``/``parallel``/``divergent`` [s] in the last
      settled cycle, when both widths are present (:func:`phase_instants`).

    All values are over the settled samples only. ``settle_options`` go to
    :func:`settled_periods`.
    """
    func = "metrics"
    rec = _record(func, record)
    t = rec["t"]
    q = glottal_quotients(t, rec["glottal_width_m"], closure_threshold_m, **settle_options)
    c = q.cycles
    s = c.settled_samples
    nan = math.nan

    ts = t[s]

    def over(key, reduce):
        return float(reduce(rec[key][s])) if key in rec else nan

    def mean(key):
        return _time_mean(ts, rec[key][s]) if key in rec else nan

    out = {
        "wg_max_mm": q.wg_max_mm,
        "oq": q.oq,
        "clq": q.clq,
        "sq": q.sq,
        "f0_hz": q.f0_hz,
        "closes": q.closes,
        "n_cycles": c.n_cycles,
        "settled_cycles": c.n_settled,
        "settled_from_s": c.settled_from_s,
        "settled_to_s": c.settled_to_s,
        "period_cv": c.period_cv,
        "psd_peaks_hz": [],
        "max_glottal_velocity_m_s": over("glottal_velocity_m_s", lambda v: np.max(np.abs(v))),
        "max_flow_rate_m2_s": over("flow_rate_m2_s", np.max),
        "mean_flow_rate_m2_s": mean("flow_rate_m2_s"),
        "max_mach": over("mach", np.max),
    }
    for key, name in (("p_s_pa", "mean_p_s_pa"), ("p_e_pa", "mean_p_e_pa")):
        if key in rec:
            out[name] = mean(key)
    if "p_m_pa" in rec:
        n = s.stop - s.start
        if n < psd_window:
            warnings.warn(
                f"metrics: the settled part has {n} samples, fewer than psd_window = "
                f"{psd_window}: no PSD peaks",
                stacklevel=2,
            )
        else:
            f, db = psd(*_uniform(ts, rec["p_m_pa"][s]), window=psd_window)
            out["psd_peaks_hz"] = [float(v) for v in psd_peaks(f, db, max_peaks=max_peaks)]
    if "width_inferior_m" in rec and "width_superior_m" in rec:
        ph = phase_instants(
            t,
            rec["width_inferior_m"],
            rec["width_superior_m"],
            closure_threshold_m=closure_threshold_m,
            glottal_width_m=rec["glottal_width_m"],
            **settle_options,
        )
        out["phase_instants_s"] = {
            "convergent": ph.convergent_s,
            "parallel": ph.parallel_s,
            "divergent": ph.divergent_s,
        }
    return out


# --------------------------------------------------------------------------- figures


def plot_waveforms(
    record,
    ax=None,
    closure_threshold_m: float = 0.0,
    psd_window: int = 512,
    path: Optional[str] = None,
    **settle_options,
):
    """Panels like the paper's Fig. 4 for one run, against time [ms]: (a) p_s and p_e
    [Pa], (b) glottal, inferior and superior widths [mm], (c) the x of the most medial
    point of each fold [mm], (d) v_g [m/s], (e) U_g [cm^2/s], (f) the EGG (the folds'
    contact length, normalized to its largest value over the second half of the run)
    and (g) its time derivative [1/ms],
    (h) p_m [Pa], and (i) the PSD of p_m over the settled cycles [dB re (20 uPa)^2/Hz]
    with its all-pole envelope and formant peaks.

    ``record`` as for :func:`metrics` (also ``left_edge_x_m``, ``right_edge_x_m``,
    ``contact_length_m``); missing keys leave their panel saying "no data". ``ax``: nine
    matplotlib axes to draw into (default: a new 3 x 3 figure). Dashed grey: the start of
    the settled cycles; blue, red, green: the convergent, parallel and divergent instants
    when both widths are present. Returns the figure; writes ``path`` if given.
    """
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    func = "plot_waveforms"
    rec = _record(func, record)
    if ax is None:
        fig, axes = plt.subplots(3, 3, figsize=(14.0, 9.5), layout="constrained")
        axes = list(np.ravel(axes))
    else:
        axes = list(np.ravel(ax)) if not hasattr(ax, "plot") else [ax]
        if len(axes) != 9:
            raise _error(func, "ax", f"{len(axes)} axes", "9 axes (or None)")
        fig = axes[0].figure
    rec = dict(rec)
    if "contact_length_m" in rec:
        # Normalized over the second half of the run: the pre-adducted start's contact
        # would dwarf the cycles' (its first samples then exceed 1).
        egg = rec["contact_length_m"]
        top = float(np.max(egg[len(egg) // 2 :])) or float(np.max(egg))
        rec["egg"] = egg / top if top > 0 else egg * 0.0
        rec["degg"] = np.gradient(rec["egg"], rec["t"] * 1e3)
    t_ms = rec["t"] * 1e3
    try:
        c = glottal_quotients(
            rec["t"], rec["glottal_width_m"], closure_threshold_m, **settle_options
        ).cycles
    except AnalysisInputError:
        c = None
    panels: Sequence[Tuple[Sequence[Tuple[str, str, float]], str]] = [
        ((("p_s_pa", "$p_s$", 1.0), ("p_e_pa", "$p_e$", 1.0)), "pressure [Pa]"),
        (
            (
                ("glottal_width_m", "$W_g$", 1e3),
                ("width_inferior_m", "inferior", 1e3),
                ("width_superior_m", "superior", 1e3),
            ),
            "width [mm]",
        ),
        (
            (("left_edge_x_m", "$VF_{min}^L$", 1e3), ("right_edge_x_m", "$VF_{min}^R$", 1e3)),
            "fold edge x [mm]",
        ),
        ((("glottal_velocity_m_s", "$v_g$", 1.0),), "$v_g$ [m/s]"),
        ((("flow_rate_m2_s", "$U_g$", 1e4),), "$U_g$ [cm$^2$/s]"),
        ((("egg", "EGG", 1.0),), "EGG (contact length, norm.)"),
        ((("degg", "dEGG/dt", 1.0),), "dEGG/dt [1/ms]"),
        ((("p_m_pa", "$p_m$", 1.0),), "$p_m$ [Pa]"),
    ]
    instants = None
    if c is not None and "width_inferior_m" in rec and "width_superior_m" in rec:
        try:
            instants = phase_instants(
                rec["t"],
                rec["width_inferior_m"],
                rec["width_superior_m"],
                closure_threshold_m=closure_threshold_m,
                glottal_width_m=rec["glottal_width_m"],
                **settle_options,
            )
        except AnalysisInputError:
            instants = None
    for a, (series, ylabel) in zip(axes[:8], panels):
        drawn = False
        for key, label, scale in series:
            if key in rec:
                a.plot(t_ms, rec[key] * scale, lw=0.9, label=label)
                drawn = True
        if not drawn:
            a.text(0.5, 0.5, "no data", transform=a.transAxes, ha="center", va="center")
        elif len([k for k, _, _ in series if k in rec]) > 1:
            a.legend(loc="upper right", fontsize=8)
        if c is not None:
            a.axvline(c.settled_from_s * 1e3, color="0.5", ls="--", lw=0.8)
        if instants is not None:
            for when, colour in (
                (instants.convergent_s, "tab:blue"),
                (instants.parallel_s, "tab:red"),
                (instants.divergent_s, "tab:green"),
            ):
                if math.isfinite(when):
                    a.axvline(when * 1e3, color=colour, lw=0.8)
        a.set_ylabel(ylabel)
        a.set_xlabel("t [ms]")
    a = axes[8]
    s = c.settled_samples if c is not None else slice(0, 0)
    if "p_m_pa" in rec and s.stop - s.start >= psd_window:
        f, db = psd(*_uniform(rec["t"][s], rec["p_m_pa"][s]), window=psd_window)
        a.plot(f, db, lw=0.8, label="PSD")
        a.plot(f, spectral_envelope(f, db), lw=1.2, label="envelope")
        for fp in psd_peaks(f, db):
            a.axvline(fp, color="tab:green", lw=0.8, ls=":")
        a.legend(loc="upper right", fontsize=8)
    else:
        a.text(0.5, 0.5, "no spectrum", transform=a.transAxes, ha="center", va="center")
    a.set_xlabel("f [Hz]")
    a.set_ylabel("PSD [dB/Hz]")
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
