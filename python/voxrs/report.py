"""Figures and tables of finished runs: what ``voxrs report`` and ``voxrs compare`` write.

* :func:`plot_fold_edges`: the paper's Fig. 3 for one run or two (the x of the most
  medial point of each fold against time, and two settled periods aligned at their
  opening, as its panel c).
* :func:`write_report`: a run's figures (Fig. 3, Fig. 4 panels) as PNG and PDF, its
  metrics table, and the sound.
* :func:`compare`: two runs side by side (the paper's Table 4 and Fig. 3c / Fig. 4m-n).
"""

from __future__ import annotations

import math
import os
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import analysis

__all__ = ["plot_fold_edges", "write_report", "compare", "metrics_table", "TABLE_KEYS"]

# The paper's Table 4 columns, then the flow and spectrum.
TABLE_KEYS = (
    ("wg_max_mm", "Wg_max [mm]", "{:.3f}"),
    ("oq", "OQ [-]", "{:.2f}"),
    ("clq", "ClQ [-]", "{:.2f}"),
    ("sq", "SQ [-]", "{:.2f}"),
    ("f0_hz", "f0 [Hz]", "{:.1f}"),
    ("max_glottal_velocity_m_s", "v_g max [m/s]", "{:.1f}"),
    ("max_mach", "Mach max [-]", "{:.3f}"),
    ("settled_cycles", "settled cycles", "{:d}"),
    ("psd_peaks_hz", "PSD peaks of p_m [Hz]", None),
)


def _fmt(value, spec) -> str:
    if value is None:
        return "-"
    if isinstance(value, (list, tuple, np.ndarray)):
        return ", ".join(f"{float(v):.0f}" for v in value) if len(value) else "none"
    if isinstance(value, float) and not math.isfinite(value):
        return "-"
    try:
        return spec.format(int(value) if spec == "{:d}" else float(value))
    except (TypeError, ValueError):
        return str(value)


def run_metrics(result) -> Dict[str, Any]:
    """``result.metrics()``, or ``{"error": why}`` when nothing settled can be measured."""
    try:
        return result.metrics()
    except analysis.AnalysisInputError as e:
        return {"error": str(e)}


def metrics_table(columns: Dict[str, Dict[str, Any]]) -> List[str]:
    """A Markdown table: one row per quantity, one column per run (name -> metrics)."""
    names = list(columns)
    lines = ["| quantity | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for key, label, spec in TABLE_KEYS:
        cells = []
        for n in names:
            m = columns[n]
            cells.append("-" if "error" in m and key not in m else _fmt(m.get(key), spec))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def _aligned_periods(result, n_periods: int = 2):
    """Time from the opening of the settled cycles' last ``n_periods`` and the edges."""
    r = result.record
    t = np.asarray(r["t"])
    c = analysis.settled_periods(t, r["glottal_width_m"])
    starts = c.start_time_s[c.first_settled :]
    k = min(n_periods, len(starts) - 1)
    t0, t1 = starts[-1 - k], starts[-1]
    m = (t >= t0) & (t <= t1)
    return t[m] - t[m][0], r["left_edge_x_m"][m], r["right_edge_x_m"][m]


def plot_fold_edges(results: Dict[str, Any], path: Optional[str] = None):
    """The paper's Fig. 3: for each run (name -> Result) the x of the most medial point
    of the left and right fold [mm] against time [ms], and, below, two settled periods
    of every run aligned at their start (Fig. 3c). Returns the figure."""
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    n = len(results)
    fig, axes = plt.subplots(n + 1, 1, figsize=(8.0, 2.6 * (n + 1)), layout="constrained")
    axes = np.atleast_1d(axes)
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    for k, (name, res) in enumerate(results.items()):
        r = res.record
        t = np.asarray(r["t"]) * 1e3
        a = axes[k]
        a.plot(t, np.asarray(r["left_edge_x_m"]) * 1e3, lw=0.8, label="$VF_{min}^L$")
        a.plot(t, np.asarray(r["right_edge_x_m"]) * 1e3, lw=0.8, label="$VF_{min}^R$")
        a.set_title(f"({chr(97 + k)}) {name}: fold edges")
        a.set_xlabel("t [ms]")
        a.set_ylabel("x [mm]")
        a.legend(loc="upper right", fontsize=8)
    a = axes[n]
    drawn = False
    for k, (name, res) in enumerate(results.items()):
        try:
            tt, xl, xr = _aligned_periods(res)
        except analysis.AnalysisInputError:
            continue
        col = colours[k % len(colours)]
        a.plot(tt * 1e3, xl * 1e3, color=col, lw=1.0, label=f"{name}, left")
        a.plot(tt * 1e3, xr * 1e3, color=col, lw=1.0, ls="--", label=f"{name}, right")
        drawn = True
    if not drawn:
        a.text(0.5, 0.5, "no settled periods", transform=a.transAxes, ha="center")
    else:
        a.legend(loc="upper right", fontsize=8)
    a.set_title(f"({chr(97 + n)}) two settled periods, aligned")
    a.set_xlabel("t from the start of the periods [ms]")
    a.set_ylabel("x [mm]")
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig


def _save_both(fig, stem: str, formats: Sequence[str]) -> List[str]:
    out = []
    for ext in formats:
        p = f"{stem}.{ext}"
        fig.savefig(p, dpi=150)
        out.append(p)
    return out


def write_report(result, directory: str, formats: Sequence[str] = ("png", "pdf")) -> Dict[str, Any]:
    """Writes the figures of ``result`` into ``directory``: ``fold_edges.*`` (Fig. 3),
    ``waveforms.*`` (Fig. 4 panels); the mouth pressure as ``sound.wav`` (settled part,
    44.1 kHz); and ``report.md`` with the metrics table. Returns the metrics and the
    paths written. A run too short for a figure or the sound gets a note instead."""
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    os.makedirs(directory, exist_ok=True)
    metrics = run_metrics(result)
    written: List[str] = []
    notes: List[str] = []
    name = (result.meta.get("options") or {}).get("flow") or "run"
    fig = plot_fold_edges({name: result})
    written += _save_both(fig, os.path.join(directory, "fold_edges"), formats)
    plt.close(fig)
    try:
        fig = result.plot_waveforms()
        written += _save_both(fig, os.path.join(directory, "waveforms"), formats)
        plt.close(fig)
    except analysis.AnalysisInputError as e:
        notes.append(f"no waveform figure: {e}")
    from . import _core

    try:
        wav = result.to_wav(os.path.join(directory, "sound.wav"))
        written.append(wav["path"])
    except _core.InputError as e:
        notes.append(f"no sound file: {e}")
    lines = [
        f"# Run report: {result.meta.get('case_name')}, {name} air",
        "",
        f"Simulated {result.duration_s:.4f} s in {result.steps} steps"
        + (f", {result.meta['wall_s']:.0f} s of wall time" if result.meta.get("wall_s") else "")
        + f"; voxrs {result.meta.get('version')}, commit {result.meta.get('commit')}.",
        "",
    ]
    if result.meta.get("error"):
        lines += [f"The run stopped early: {result.meta['error']}", ""]
    if "error" in metrics:
        lines += [f"No settled oscillation to measure: {metrics['error']}", ""]
    lines += metrics_table({name: metrics}) + [""]
    lines += [f"- {n}" for n in notes]
    lines += [
        "",
        *[
            f"![{os.path.basename(p)}]({os.path.basename(p)})"
            for p in written
            if p.endswith(".png")
        ],
    ]
    with open(os.path.join(directory, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    written.append(os.path.join(directory, "report.md"))
    return {"metrics": metrics, "written": written, "notes": notes}


def compare(results: Dict[str, Any], path_stem: Optional[str] = None, formats=("png", "pdf")):
    """Two (or more) runs side by side: the metrics table (as the paper's Table 4) and a
    figure with the fold edges, two aligned settled periods, and the PSDs of the mouth
    pressure. Returns ``(table_lines, metrics_by_name, written)``."""
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    metrics = {n: run_metrics(r) for n, r in results.items()}
    table = metrics_table(metrics)
    written: List[str] = []
    if path_stem is not None:
        fig = plot_fold_edges(results)
        written += _save_both(fig, path_stem + "_fold_edges", formats)
        plt.close(fig)
        fig, a = plt.subplots(1, 1, figsize=(8.0, 3.5), layout="constrained")
        for name, res in results.items():
            r = res.record
            try:
                c = analysis.settled_periods(r["t"], r["glottal_width_m"])
                s = c.settled_samples
                t, x = np.asarray(r["t"])[s], np.asarray(r["p_m_pa"])[s]
                window = int(res.meta.get("psd_window") or 512)
                if len(t) < window:
                    raise analysis.AnalysisInputError("settled part shorter than the window")
                f, db = analysis.psd(*analysis._uniform(t, x), window=window)
                a.plot(f, db, lw=0.9, label=name)
            except analysis.AnalysisInputError as e:
                a.plot([], [], label=f"{name}: no spectrum ({e})")
        a.set_xlim(0, 5000)
        a.set_xlabel("f [Hz]")
        a.set_ylabel("PSD of $p_m$ [dB/Hz]")
        a.legend(loc="upper right", fontsize=8)
        written += _save_both(fig, path_stem + "_psd", formats)
        plt.close(fig)
    return table, metrics, written
