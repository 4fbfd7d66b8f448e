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
from .plotting import corner_triangles

__all__ = ["plot_fold_edges", "write_report", "compare", "metrics_table", "TABLE_KEYS"]

# The figures write_report draws of a run, and their formats.
FIGURES = ("fold_edges", "waveforms", "phase_fields", "centreline")
FIGURE_FORMATS = ("png", "pdf")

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


def write_report(
    result,
    directory: str,
    formats: Sequence[str] = FIGURE_FORMATS,
    phases_path: Optional[str] = None,
) -> Dict[str, Any]:
    """Writes the figures of ``result`` into ``directory``: ``fold_edges.*`` (Fig. 3),
    ``waveforms.*`` (Fig. 4 panels), and from ``phases_path`` (default: ``phases.h5``
    in ``directory``, written by ``voxrs run``) ``phase_fields.*`` (Fig. 5) and
    ``centreline.*`` (Fig. 6); the mouth pressure as ``sound.wav`` (settled part,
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
    phases_path = os.path.join(directory, PHASE_FILE) if phases_path is None else phases_path
    if os.path.exists(phases_path):
        phases = read_phases(phases_path)
        if any(p in phases for p in PHASES):
            fig = plot_phase_fields(phases)
            written += _save_both(fig, os.path.join(directory, "phase_fields"), formats)
            plt.close(fig)
            fig = plot_centreline(phases)
            written += _save_both(fig, os.path.join(directory, "centreline"), formats)
            plt.close(fig)
    else:
        notes.append(
            "no phase fields (Figs. 5 and 6): the run found no settled cycle to take them from"
        )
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


def compare(results: Dict[str, Any], path_stem: Optional[str] = None, formats=FIGURE_FORMATS):
    """Two (or more) runs side by side: the metrics table (as the paper's Table 4) and a
    figure with the fold edges, two aligned settled periods, and the PSDs of the mouth
    pressure (over the settled cycles, or the second half of a run whose settled cycles
    are shorter than the window; the legend says which). Returns ``(table_lines,
    metrics_by_name, written)``."""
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
                window = int(res.meta.get("psd_window") or 512)
                part = "settled cycles"
                try:
                    s = analysis.settled_periods(r["t"], r["glottal_width_m"]).settled_samples
                except analysis.AnalysisInputError:
                    s = slice(0, 0)
                if s.stop - s.start < window:  # too few settled samples: the second half
                    s, part = slice(len(r["t"]) // 2, len(r["t"])), "second half"
                t, x = np.asarray(r["t"])[s], np.asarray(r["p_m_pa"])[s]
                if len(t) < window:
                    raise analysis.AnalysisInputError("the run is shorter than the window")
                f, db = analysis.psd(*analysis._uniform(t, x), window=window)
                a.plot(f, db, lw=0.9, label=f"{name} ({part})")
            except analysis.AnalysisInputError as e:
                a.plot([], [], label=f"{name}: no spectrum ({e})")
        a.set_xlim(0, 5000)
        a.set_xlabel("f [Hz]")
        a.set_ylabel("PSD of $p_m$ [dB/Hz]")
        a.legend(loc="upper right", fontsize=8)
        written += _save_both(fig, path_stem + "_psd", formats)
        plt.close(fig)
    return table, metrics, written


# -- the flow at the convergent, parallel and divergent phases (Figs. 5 and 6) --------

PHASES = ("convergent", "parallel", "divergent")
PHASE_FILE = "phases.h5"


class PhaseCapture:
    """Keeps the air and fold fields of every step of the last ``window_s`` seconds of
    a run (float32, in memory), so that after the run the convergent, parallel and
    divergent instants of its last settled cycle (:func:`voxrs.analysis.phase_instants`)
    can be looked up: :meth:`select` and :meth:`write` (``phases.h5``). The window must
    hold one cycle: 25 ms by default (f0 above 40 Hz). Memory: about 0.3 MB a step on
    the [i:] mesh."""

    def __init__(self, sim, end_time_s: float, window_s: float = 0.025):
        self.sim = sim
        self.start_s = end_time_s - window_s - 0.5 * sim.dt
        self.levels: list = []
        self.air, self.folds = sim._sim.meshes()

    @property
    def active(self) -> bool:
        return self.sim.time >= self.start_s

    def after_step(self) -> None:
        if not self.active:
            return
        f = self.sim.fields()
        self.levels.append(
            (
                float(self.sim.time),
                np.asarray(f["air_nodes"], dtype=np.float32),
                np.asarray(f["velocity"], dtype=np.float32),
                np.asarray(f["pressure"], dtype=np.float32),
                np.asarray(f["fold_nodes"], dtype=np.float32),
            )
        )

    def select(self, record) -> Dict[str, Any]:
        """The captured level nearest to each phase instant: ``{phase: {"t", "air_nodes",
        "velocity", "pressure", "fold_nodes"}}`` (phases the cycle lacks are left out).
        Raises ``AnalysisInputError`` when there is no settled cycle with both widths."""
        if not self.levels:
            raise analysis.AnalysisInputError("no fields captured (the run ended early)")
        inst = analysis.phase_instants(
            record["t"],
            record["width_inferior_m"],
            record["width_superior_m"],
            glottal_width_m=record["glottal_width_m"],
        )
        times = np.array([lv[0] for lv in self.levels])
        out = {}
        for name in PHASES:
            when = getattr(inst, f"{name}_s")
            if not math.isfinite(when):
                continue
            k = int(np.argmin(np.abs(times - when)))
            if abs(times[k] - when) > self.sim.dt:  # before the window: not captured
                continue
            t, x, v, p, fx = self.levels[k]
            out[name] = {"t": t, "air_nodes": x, "velocity": v, "pressure": p, "fold_nodes": fx}
        if not out:
            raise analysis.AnalysisInputError(
                "the last settled cycle has no convergent, parallel or divergent instant "
                "inside the captured window"
            )
        return out

    def write(self, path: str, selected: Dict[str, Any]) -> str:
        """``phases.h5``: the meshes' connectivity and each phase's fields."""
        from .results import _h5py

        h5py = _h5py()
        tmp = path + ".part"
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = "voxrs-phases"
            for name, mesh in (("air", self.air), ("folds", self.folds)):
                f.create_dataset(f"{name}_cells", data=np.asarray(mesh.cells, dtype=np.int64))
                f.create_dataset(f"{name}_cell_types", data=np.asarray(mesh.cell_types))
            for phase, d in selected.items():
                g = f.create_group(phase)
                g.attrs["t"] = d["t"]
                for k in ("air_nodes", "velocity", "pressure", "fold_nodes"):
                    g.create_dataset(k, data=d[k])
        os.replace(tmp, path)
        return path


def read_phases(path: str) -> Dict[str, Any]:
    """What :meth:`PhaseCapture.write` wrote: ``{"air_cells", "folds_cells", phase:
    {...}}``."""
    from .results import _h5py

    h5py = _h5py()
    out: Dict[str, Any] = {}
    with h5py.File(path, "r") as f:
        for name in ("air", "folds"):
            out[f"{name}_cells"] = f[f"{name}_cells"][()]
            out[f"{name}_cell_types"] = f[f"{name}_cell_types"][()]
        for phase in PHASES:
            if phase in f:
                g = f[phase]
                out[phase] = {k: g[k][()].astype(float) for k in g}
                out[phase]["t"] = float(g.attrs["t"])
    return out


def _fold_outline(ax, nodes, cells, cell_types, scale=1e3):
    from matplotlib.collections import PolyCollection

    from voxrs.plotting import _CORNERS

    polys = [nodes[c[: _CORNERS[int(t)]]] * scale for c, t in zip(cells, cell_types)]
    ax.add_collection(PolyCollection(polys, facecolor="0.75", edgecolor="none", zorder=3))


def plot_phase_fields(
    phases: Dict[str, Any], path: Optional[str] = None, box_mm=(-2.5, 2.5, -5.0, 8.0)
):
    """The paper's Fig. 5: the air speed [m/s] around the glottis at the convergent,
    parallel and divergent phases, with velocity arrows and the folds in grey."""
    import matplotlib.tri as mtri

    from voxrs.plotting import _pyplot

    plt = _pyplot()
    names = [p for p in PHASES if p in phases]
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 5.0), layout="constrained")
    axes = np.atleast_1d(axes)
    tris = corner_triangles(phases["air_cells"], phases["air_cell_types"])
    vmax = max(float(np.linalg.norm(phases[p]["velocity"], axis=1).max()) for p in names)
    for a, name in zip(axes, names):
        d = phases[name]
        x = d["air_nodes"] * 1e3
        speed = np.linalg.norm(d["velocity"], axis=1)
        tri = mtri.Triangulation(x[:, 0], x[:, 1], tris)
        im = a.tripcolor(tri, speed, shading="gouraud", cmap="viridis", vmin=0, vmax=vmax)
        x0, x1, y0, y1 = box_mm
        m = (x[:, 0] > x0) & (x[:, 0] < x1) & (x[:, 1] > y0) & (x[:, 1] < y1)
        idx = np.flatnonzero(m)[:: max(1, int(m.sum() // 600))]
        a.quiver(x[idx, 0], x[idx, 1], d["velocity"][idx, 0], d["velocity"][idx, 1],
                 color="w", scale=vmax * 25, width=0.004)  # fmt: skip
        _fold_outline(a, d["fold_nodes"], phases["folds_cells"], phases["folds_cell_types"])
        a.set_xlim(x0, x1)
        a.set_ylim(y0, y1)
        a.set_aspect("equal")
        a.set_title(f"{name}, t = {d['t'] * 1e3:.2f} ms")
        a.set_xlabel("x [mm]")
    axes[0].set_ylabel("y [mm]")
    fig.colorbar(im, ax=list(axes), label="air speed [m/s]", shrink=0.8)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig


def centreline_profiles(phases: Dict[str, Any], y_mm=(-20.0, 40.0), n: int = 400):
    """Pressure [Pa] and axial velocity [m/s] along the airway's centreline (x = 0)
    at each phase, linearly interpolated on the air mesh: ``{phase: (y_m, p, v_y)}``."""
    import matplotlib.tri as mtri

    tris = corner_triangles(phases["air_cells"], phases["air_cell_types"])
    y = np.linspace(y_mm[0], y_mm[1], n) * 1e-3
    out = {}
    for name in PHASES:
        if name not in phases:
            continue
        d = phases[name]
        tri = mtri.Triangulation(d["air_nodes"][:, 0], d["air_nodes"][:, 1], tris)
        p = mtri.LinearTriInterpolator(tri, d["pressure"])(np.zeros_like(y), y)
        v = mtri.LinearTriInterpolator(tri, d["velocity"][:, 1])(np.zeros_like(y), y)
        out[name] = (y, np.ma.filled(p, np.nan), np.ma.filled(v, np.nan))
    return out


def plot_centreline(phases: Dict[str, Any], path: Optional[str] = None):
    """The paper's Fig. 6: pressure and axial velocity along the centreline at the three
    phases (NaN, not drawn, where the closed glottis leaves no air on the line)."""
    from voxrs.plotting import _pyplot

    plt = _pyplot()
    prof = centreline_profiles(phases)
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True, layout="constrained")
    colours = {"convergent": "tab:blue", "parallel": "tab:red", "divergent": "tab:green"}
    for name, (y, p, v) in prof.items():
        lab = f"{name} ({phases[name]['t'] * 1e3:.2f} ms)"
        a.plot(y * 1e3, p, color=colours[name], label=lab)
        b.plot(y * 1e3, v, color=colours[name], label=lab)
    a.set_ylabel("p [Pa]")
    b.set_ylabel("$v_y$ [m/s]")
    b.set_xlabel("y along the centreline [mm] (glottis near 0)")
    a.legend(fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
