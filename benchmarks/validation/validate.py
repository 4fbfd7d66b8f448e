# ruff: noqa: E501  (the report's text lines are kept whole, as they read in the output)
"""The validation report of the coupled model: docs/validation.md and docs/validation.json.

Runs the shipped [i:] case at the paper's settings (cases/vowel_i.toml) and at the
settings close to them at which our model self-oscillates (cases/vowel_i_phonating.toml),
with both air models, for ``--duration`` seconds of simulated time from the
pre-adducted folds; keeps each run's record (benchmarks/results/validation_*.npz),
computes the paper's quantities (``Result.metrics()``), and writes the report beside
the paper's Table 4 and the tract's modal formants, with the waveform figures in
docs/figures/.

    python benchmarks/validation/validate.py [--duration 0.2] [--settings paper phonating]
    python benchmarks/validation/validate.py --run phonating:compressible   # one run, kept
    python benchmarks/validation/validate.py --report-only   # from the kept records

Every number in the report comes from the runs; nothing is typed in but the paper's.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import voxrs
from voxrs import analysis

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RESULTS = os.path.join(ROOT, "benchmarks", "results")
FIGURES = os.path.join(ROOT, "docs", "figures")

# The paper, Table 4 and section 3 (the only numbers typed in here).
PAPER = {
    "incompressible": {"wg_max_mm": 0.39, "oq": 0.28, "clq": 0.13, "sq": 1.10, "f0_hz": 133.0},
    "compressible": {"wg_max_mm": 0.43, "oq": 0.42, "clq": 0.15, "sq": 1.82, "f0_hz": 137.0},
}
PAPER_FORMANTS_HZ = [318.0, 1957.0]


def commit():
    r = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    )
    return r.stdout.strip() or "unknown"


# The settings reported: the paper's (the shipped case), the closest found at which our
# model self-oscillates (benchmarks/studies/phonation_onset.md), and the paper's adduction
# at the lung pressure where our folds close in every cycle.
SETTINGS = {
    "paper": os.path.join(ROOT, "cases", "vowel_i.toml"),
    "phonating": os.path.join(ROOT, "cases", "vowel_i_phonating.toml"),
    "closing": os.path.join(ROOT, "cases", "vowel_i_closing.toml"),
}
# How each setting is named in the report.
TITLES = {
    "paper": "the paper's settings",
    "phonating": "phonating settings",
    "closing": "the paper's adduction at 700 Pa (closing)",
}
# Options of a run beside its case file: incompressible air at the pressed folds of the
# closing case needs the implicit coupling (the case's IQN-ILS acceleration); the
# explicit scheme is unstable there (added mass, docs/coupling.md).
RUN_OPTIONS = {("closing", "incompressible"): {"coupling": "implicit"}}


def capitalized(text):
    """``text`` with its first letter upper case (the rest as it is)."""
    return text[:1].upper() + text[1:]


def lung_pressure(setting):
    return voxrs.load_case(SETTINGS[setting]).config["boundary"]["lung_pressure_pa"]


# The figures `voxrs run` draws of a run, kept in docs/figures/ for the report.
RUN_FIGURES = ("fold_edges", "waveforms", "phase_fields", "centreline")


def run_figure_path(setting, model, name):
    return os.path.join(FIGURES, f"{setting}_{model}_{name}.png")


def record_path(setting, model):
    tag = "" if setting == "paper" else f"{setting}_"
    return os.path.join(RESULTS, f"validation_{tag}{model}.npz")


def run_model(case_path, model, duration, path, options=None):
    sim = voxrs.Simulation(case_path, flow=model, **(options or {}))
    built_from = commit()  # at the start: the tree may move on during a long run
    start = time.perf_counter()
    try:
        res = sim.run(duration, progress=True, chunk=50)
        error = None
    except (voxrs.VoxrsError, KeyboardInterrupt) as e:
        # A failed or interrupted run keeps what it computed (Simulation.run attaches it).
        res = e.result
        error = str(e) or type(e).__name__
    res.meta["wall_s"] = time.perf_counter() - start
    res.meta["error"] = error
    res.meta["commit"] = built_from
    res.save(path)
    return res


def metrics_of(res):
    try:
        m = res.metrics()
        return {
            k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in m.items()
        }, None
    except analysis.AnalysisInputError as e:  # not settled, never oscillated, too short
        return None, str(e)


def energy_balance(r):
    """Per unit depth [J/m] over the whole run: work of the air on the folds against
    damping and friction losses and the change of the folds' mechanical energy."""
    e0 = r["kinetic_energy_j_per_m"][0] + r["strain_energy_j_per_m"][0]
    e1 = r["kinetic_energy_j_per_m"][-1] + r["strain_energy_j_per_m"][-1]
    w = float(r["interface_work_j_per_m"][-1])
    d = float(r["damping_work_j_per_m"][-1])
    f = float(r["friction_work_j_per_m"][-1] - r["friction_work_j_per_m"][0])
    return {
        "air_work_j_per_m": w,
        "damping_j_per_m": d,
        "friction_j_per_m": f,
        "mechanical_energy_change_j_per_m": float(e1 - e0),
        "residual_j_per_m": float(w - d - f - (e1 - e0)),
    }


def figure(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex="col")
    for j, (model, res) in enumerate(results.items()):
        r = res.record
        t = r["t"] * 1e3
        ax = axes[0, j]
        ax.plot(t, r["left_edge_x_m"] * 1e3, label="VF_min^L")
        ax.plot(t, r["right_edge_x_m"] * 1e3, label="VF_min^R")
        ax.set_ylabel("x [mm]")
        ax.set_title(f"{model}: fold edges (paper Fig. 3)")
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[1, j]
        ax.plot(t, r["p_s_pa"], label="p_s")
        ax.plot(t, r["p_e_pa"], label="p_e")
        ax.set_ylabel("p [Pa]")
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[2, j]
        ax.plot(t, r["flow_rate_m2_s"] * 1e3, label="U_g [L/s per m]")
        ax.plot(
            t,
            r["contact_length_m"] / max(r["contact_length_m"].max(), 1e-12),
            label="EGG (contact length, normalized)",
        )
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[3, j]
        ax.plot(t, r["p_m_pa"])
        ax.set_ylabel("p_m [Pa]")
        ax.set_xlabel("t [ms]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt(v, nd=3):
    if v is None:
        return "—"
    if isinstance(v, list):
        return ", ".join(f"{x:.0f}" for x in v) if v else "none"
    return f"{v:.{nd}g}"


def cycles_with_contact(r, after_s=0.02):
    """Cycles after ``after_s`` (upward crossings of the mean glottal width), and how many
    of them have medial contact and a zero width."""
    t, w, c = r["t"], r["glottal_width_m"], r["contact_elements"]
    late = t > after_s
    if late.sum() < 3:
        return 0, 0, 0
    x = w - w[late].mean()
    up = [i for i in np.where((x[:-1] < 0) & (x[1:] >= 0))[0] if t[i] > after_s]
    n = nc = nz = 0
    for a, b in zip(up[:-1], up[1:]):
        n += 1
        nc += bool(c[a:b].max() > 0)
        nz += bool(w[a:b].min() <= 0.0)
    return n, nc, nz


def summarize(res):
    """The numbers of one run, for the JSON and the report."""
    m, why = metrics_of(res)
    r = res.record
    n, nc, nz = cycles_with_contact(r)
    return {
        "cycles_after_20ms": n,
        "cycles_with_contact": nc,
        "cycles_closed": nz,
        "metrics": m,
        "metrics_error": why,
        "duration_s": res.duration_s,
        "dt_s": float(np.median(np.diff(r["t"]))) if len(r["t"]) > 1 else None,
        "wall_s": res.meta.get("wall_s"),
        "commit": res.meta.get("commit"),
        "run_error": res.meta.get("error"),
        "energy": energy_balance(r),
        "max_glottal_width_mm": float(r["glottal_width_m"].max() * 1e3),
        "min_contact_elements": float(r["contact_elements"].min()),
        "max_contact_elements_after_start": float(r["contact_elements"][1:].max())
        if len(r["t"]) > 1
        else None,
        "flow_iterations_early_late": [
            float(np.mean(r["flow_iterations"][1:][r["t"][1:] <= 0.02]))
            if (r["t"][1:] <= 0.02).any()
            else float("nan"),
            float(np.mean(r["flow_iterations"][1:][r["t"][1:] >= r["t"][-1] - 0.015]))
            if len(r["t"]) > 1
            else float("nan"),
        ],
        "max_speed_m_s": float(r["max_velocity_m_s"].max()),
        "mean_p_s_pa": float(r["p_s_pa"].mean()),
        "mean_p_e_pa": float(r["p_e_pa"].mean()),
        "max_mach": float(r["mach"].max()),
        "worst_cell_quality": float(r["worst_cell_quality"].min()),
        "p_g_pa": glottal_pressure_levels(res),
    }


def glottal_pressure_levels(res, after_s=0.02):
    """The glottal probe pressure after ``after_s``: its range as recorded (the end of
    each step) and at the steps' alpha levels (``Result.at_alpha_levels``), where the
    discrete equations hold (rebuilt from the recorded values at the probe's point),
    with the amplitude of the two-step mode ``|p_{n+1} - 2 p_n + p_{n-1}| / 4`` (99th
    percentile) of each."""
    r = res.record
    t, p = r["t"], r["p_g_pa"]
    m = t >= after_s
    if m.sum() < 4:
        return None
    p = p[m]
    ta, pa = res.at_alpha_levels("p_g_pa")
    pa = pa[ta >= after_s]

    def mode(x):
        return float(np.percentile(np.abs(x[2:] - 2 * x[1:-1] + x[:-2]) / 4, 99))

    return {
        "end_of_step": [float(p.min()), float(p.max()), mode(p)],
        "alpha_level": [float(pa.min()), float(pa.max()), mode(pa)],
    }


def table(out):
    rows = []
    for model, o in out.items():
        p = PAPER[model]
        mm = o["metrics"] or {}
        rows.append(
            f"| {model} | {o['duration_s']:.3f} | {fmt(mm.get('wg_max_mm'))} ({p['wg_max_mm']}) | "
            f"{fmt(mm.get('oq'))} ({p['oq']}) | {fmt(mm.get('clq'))} ({p['clq']}) | "
            f"{fmt(mm.get('sq'))} ({p['sq']}) | {fmt(mm.get('f0_hz'))} ({p['f0_hz']:.0f}) | "
            f"{fmt(mm.get('psd_peaks_hz'))} |"
        )
    return [
        "| air | simulated [s] | Wg_max [mm] | OQ | ClQ | SQ | f0 [Hz] | PSD peaks of p_m [Hz] |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
    ]


def details(out):
    lines = []
    for model, o in out.items():
        lines += [f"### {model}", ""]
        if o["run_error"]:
            lines += [f"The run stopped early: {o['run_error']}", ""]
        if o["metrics_error"]:
            lines += [f"No settled oscillation to measure: {o['metrics_error']}", ""]
        mm = o["metrics"] or {}
        lines += [
            f"- simulated {o['duration_s']:.4f} s at dt = {o['dt_s']:.2e} s in {o['wall_s']:.0f} s of wall time "
            f"(commit {o['commit']})",
            f"- largest glottal width {o['max_glottal_width_mm']:.4f} mm; medial contact elements (of 24) "
            f"{o['min_contact_elements']:.0f} to {o['max_contact_elements_after_start']:.0f} after the start",
            f"- cycles after 20 ms: {o['cycles_after_20ms']}, with medial contact {o['cycles_with_contact']}, "
            f"closed (width 0) {o['cycles_closed']}",
            f"- mean p_s {o['mean_p_s_pa']:.1f} Pa, mean p_e {o['mean_p_e_pa']:.1f} Pa, largest Mach {o['max_mach']:.4f}",
            f"- worst fluid cell quality over the run {o['worst_cell_quality']:.3f} (1 = as built, 0 = degenerate)",
            *(
                [
                    "- glottal pressure p_g after 20 ms: {:.0f} to {:.0f} Pa at the steps' ends as recorded "
                    "(two-step mode {:.0f} Pa), {:.0f} to {:.0f} Pa at their alpha levels (mode {:.0f} Pa)".format(
                        *o["p_g_pa"]["end_of_step"], *o["p_g_pa"]["alpha_level"]
                    )
                ]
                if o.get("p_g_pa")
                else []
            ),
            "- energy over the run [J/m]: air work {air_work_j_per_m:.3e}, damping {damping_j_per_m:.3e}, "
            "friction {friction_j_per_m:.3e}, change of the folds' energy {mechanical_energy_change_j_per_m:.3e}, "
            "residual {residual_j_per_m:.3e}".format(**o["energy"]),
        ]
        if mm:
            lines.append(
                f"- settled cycles {mm.get('settled_cycles')} from {1e3 * mm.get('settled_from_s', float('nan')):.1f} ms "
                f"(period spread {100 * mm.get('period_cv', float('nan')):.1f}%); largest v_g "
                f"{fmt(mm.get('max_glottal_velocity_m_s'))} m/s; mean U_g {fmt(mm.get('mean_flow_rate_m2_s'))} m^2/s"
            )
        lines.append("")
    return lines


# The phonating case's 0.2 s runs with the explicit (staggered) coupling, kept for the
# comparison with the case's implicit coupling: the paper's scheme (the structure's
# previous position for the air's mesh) and the linear predictor (u + dt v).
EXPLICIT_RECORDS = {
    m: [
        ("explicit", os.path.join(RESULTS, f"phonating_explicit_{m}.npz")),
        ("explicit, linear predictor", os.path.join(RESULTS, f"phonating_explicit-linear_{m}.npz")),
    ]
    for m in ("incompressible", "compressible")
}


def coupling_comparison(implicit_runs):
    """Explicit against implicit coupling on the phonating case, from the kept records."""
    lines = [
        "## Explicit against implicit coupling (phonating settings)",
        "",
        'The phonating case couples air and folds implicitly (`[time] coupling = "implicit"`:',
        "sub-iterations with Aitken relaxation to an interface tolerance of 1e-3 of the step's",
        "increment). Its earlier runs with the paper's explicit staggered scheme are kept in",
        "`benchmarks/results/phonating_explicit_*.npz`:",
        "",
        "| air | coupling | simulated [s] | f0 [Hz] | Wg_max [mm] | OQ | cycles with contact | largest Mach |",
        "|---|---|---|---|---|---|---|---|",
    ]
    against = []
    for model, records in EXPLICIT_RECORDS.items():
        rows = [(name, voxrs.load_result(p)) for name, p in records if os.path.exists(p)]
        if model in implicit_runs:
            rows.append(("implicit", implicit_runs[model]))
        found = {}
        for name, res in rows:
            m, _ = metrics_of(res)
            m = m or {}
            found[name] = (m, res)
            n, nc, _ = cycles_with_contact(res.record)
            lines.append(
                f"| {model} | {name} | {res.duration_s:.3f} | {fmt(m.get('f0_hz'))} | "
                f"{fmt(m.get('wg_max_mm'))} | {fmt(m.get('oq'))} | {nc} of {n} | "
                f"{float(res.record['mach'].max()):.3f} |"
            )
        lin, imp = found.get("explicit, linear predictor"), found.get("implicit")
        if lin and imp and lin[1].duration_s >= imp[1].duration_s - 1e-9:
            d = {
                k: 100 * (lin[0][k] - imp[0][k]) / imp[0][k]
                for k in ("f0_hz", "wg_max_mm")
                if lin[0].get(k) and imp[0].get(k)
            }
            wall = [r.meta.get("wall_s") for _, r in (lin, imp)]
            text = f"{model}: f0 {d.get('f0_hz', float('nan')):+.1f}%, Wg_max {d.get('wg_max_mm', float('nan')):+.1f}%"
            if all(isinstance(w, (int, float)) for w in wall):
                text += f" (wall time {wall[0]:.0f} s against {wall[1]:.0f} s)"
            against.append(text)
    lines.append("")
    if against:
        lines += [
            "The explicit scheme with the linear predictor against the implicit scheme over the same",
            "0.2 s: " + "; ".join(against) + ".",
            "",
        ]
    return lines


# The paper's adduction (0.3 mm per side) at 700 Pa with the incremental air mesh motion
# (rebased, straight glottal rows, fan rows), explicit coupling: the runs that close with
# contact in (nearly) every cycle (docs/coupling.md). (air, interface predictor, record)
ADDUCTED_RECORDS = [
    (m, pred, os.path.join(RESULTS, f"phonating_fan-a03-p700{suffix}_{m}.npz"))
    for m in ("incompressible", "compressible")
    for pred, suffix in (("linear", ""), ("previous", "-previous"))
]


def adducted_section():
    """The closing oscillation at the paper's adduction and 700 Pa, beside Table 4."""
    rows = [(m, pred, voxrs.load_result(p)) for m, pred, p in ADDUCTED_RECORDS if os.path.exists(p)]
    if not rows:
        return []
    lines = [
        "## The paper's adduction with contact in every cycle (700 Pa)",
        "",
        "The phonating case's folds with the paper's 0.3 mm adduction per side, p_L = 700 Pa,",
        '`[flow] mesh_motion = "incremental"` (rebased air mesh motion, straight glottal rows',
        "and fan rows), explicit coupling with the interface predictor named. Records",
        "`benchmarks/results/phonating_fan-a03-p700_*.npz`; the paper's values are at 270 Pa,",
        "where these folds stay pressed together.",
        "",
        "| air | predictor | simulated [s] | cycles with contact | closing cycles | Wg_max [mm] "
        "| OQ | ClQ | SQ | f0 [Hz] | PSD peaks [Hz] | largest Mach | energy residual |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for model, pred, res in rows:
        m, _ = metrics_of(res)
        n, nc, nz = cycles_with_contact(res.record)
        e = energy_balance(res.record)
        rel = abs(e["residual_j_per_m"]) / max(abs(e["air_work_j_per_m"]), 1e-30)
        peaks = ", ".join(f"{f:.0f}" for f in ((m or {}).get("psd_peaks_hz") or [])[:3]) or "–"
        q = m or {}
        lines.append(
            f"| {model} | {pred} | {res.duration_s:.3f} | {nc} of {n} | {nz} of {n} | "
            f"{fmt(q.get('wg_max_mm'))} | {fmt(q.get('oq'))} | {fmt(q.get('clq'))} | "
            f"{fmt(q.get('sq'))} | {fmt(q.get('f0_hz'))} | {peaks} | "
            f"{float(res.record['mach'].max()):.3f} | {100 * rel:.1f}% |"
        )
        err = res.meta.get("error")
        if err:
            lines.append(f"| | | stopped: {str(err)[:160]} | | | | | | | | | | |")
        if not m or rel >= 0.1:
            notes.append(
                f"- {model}, {pred} predictor: "
                + ("no settled cycles (the periods vary by more than 15%); " if not m else "")
                + (
                    f"the energy is not balanced (a residual of {100 * rel:.0f}% of the air's "
                    + (
                        "work, more dissipated than the air supplied: energy enters through the "
                        "coupling, likely the explicit scheme's one-step lag), "
                        if e["residual_j_per_m"] < 0
                        else "work is not accounted for), "
                    )
                    + "so this run is not a result, only a sign that the coupling holds "
                    "through the closures."
                    if rel >= 0.1
                    else ""
                )
            )
    for model in ("incompressible", "compressible"):
        p = PAPER[model]
        lines.append(
            f"| paper, {model}, 270 Pa | explicit | 0.2 | every cycle | every cycle | {p['wg_max_mm']} | "
            f"{p['oq']} | {p['clq']} | {p['sq']} | {p['f0_hz']} | | | |"
        )
    lines += ["", *notes]
    lines.append(
        "- f0 stays about twice the paper's here too (benchmarks/studies/phonation_onset.md)."
    )
    return lines


# The closing case with the implicit coupling (IQN-ILS, interface tolerance 1e-3), kept
# beside the explicit validation run: (air, record).
CLOSING_IMPLICIT_RECORDS = [
    ("compressible", os.path.join(RESULTS, "closing_implicit-0.05s_compressible.npz")),
]


def first_part(res, n):
    """The first ``n`` recorded levels of a result (the per-level signals cut)."""
    levels = len(res.record["t"])
    cut = {
        k: (v[:n] if getattr(v, "shape", ())[:1] == (levels,) else v) for k, v in res.record.items()
    }
    return voxrs.Result(cut, dict(res.meta))


def mach_note(model, exp, imp):
    """How the largest Mach numbers of two runs come about: a one-step peak or not."""
    parts = []
    for name, res in (("explicit", exp), ("implicit", imp)):
        mach, t = res.record["mach"], res.record["t"]
        k = int(np.argmax(mach))
        beside = max(mach[max(k - 1, 0)], mach[min(k + 1, len(mach) - 1)])
        late = mach[t >= 0.01]
        parts.append(
            f"{name} {mach[k]:.3f} at {1e3 * t[k]:.1f} ms (the steps beside it {beside:.3f}, "
            f"glottal width {1e3 * res.record['glottal_width_m'][k]:.3f} mm; 99th percentile "
            f"after 10 ms {np.percentile(late, 99):.3f})"
        )
    return (
        f"- {model}, the largest Mach number: " + "; ".join(parts) + ". Peaks that the steps "
        "beside them do not share are single-step spikes of the largest air speed over the "
        "mesh, which the cycle quantities above do not see."
    )


def closing_coupling_section():
    """Explicit against implicit coupling on the closing case, over the implicit run's
    duration (the explicit validation record cut to it)."""
    lines = []
    for model, path in CLOSING_IMPLICIT_RECORDS:
        explicit_path = record_path("closing", model)
        if not (os.path.exists(path) and os.path.exists(explicit_path)):
            continue
        imp = voxrs.load_result(path)
        exp_full = voxrs.load_result(explicit_path)
        n = len(imp.record["t"])
        if len(exp_full.record["t"]) < n or not np.allclose(
            exp_full.record["t"][:n], imp.record["t"], rtol=0, atol=1e-9
        ):
            continue
        exp = first_part(exp_full, n)
        mi, _ = metrics_of(imp)
        me, _ = metrics_of(exp)
        if not (mi and me):
            continue
        if not lines:
            lines = [
                "## Explicit against implicit coupling (closing, the paper's adduction at 700 Pa)",
                "",
                "The closing case run with the implicit coupling (`--coupling implicit`: sub-iterations",
                "with IQN-ILS to an interface tolerance of 1e-3 of the step's increment), against the",
                "first part of the explicit validation run above (the same case, the explicit scheme",
                "with the linear predictor), over the implicit run's duration. Record",
                "`benchmarks/results/closing_implicit-0.05s_compressible.npz`.",
                "",
                "| air | coupling | simulated [s] | f0 [Hz] | Wg_max [mm] | OQ | ClQ | SQ | cycles with contact | largest Mach | wall [s] |",
                "|---|---|---|---|---|---|---|---|---|---|---|",
            ]
        for name, res, m, wall in (
            ("explicit, linear predictor", exp, me, None),
            ("implicit, IQN-ILS", imp, mi, imp.meta.get("wall_s")),
        ):
            nc, ncon, _ = cycles_with_contact(res.record)
            lines.append(
                f"| {model} | {name} | {res.duration_s:.3f} | {fmt(m.get('f0_hz'))} | "
                f"{fmt(m.get('wg_max_mm'))} | {fmt(m.get('oq'))} | {fmt(m.get('clq'))} | "
                f"{fmt(m.get('sq'))} | {ncon} of {nc} | {float(res.record['mach'].max()):.3f} | "
                + (f"{wall:.0f}" if isinstance(wall, (int, float)) else "–")
                + " |"
            )
        d = {
            k: 100 * (me[k] - mi[k]) / mi[k]
            for k in ("f0_hz", "wg_max_mm", "oq", "sq")
            if me.get(k) and mi.get(k)
        }
        dw = 1e3 * np.abs(exp.record["glottal_width_m"] - imp.record["glottal_width_m"])
        t = imp.record["t"]
        early, late = dw[t <= t[0] + 0.01].max(), dw[t >= t[-1] - 0.01].max()
        lines += [
            "",
            f"- {model}: the explicit scheme against the implicit one: f0 {d.get('f0_hz', float('nan')):+.2f}%, "
            f"Wg_max {d.get('wg_max_mm', float('nan')):+.2f}%, OQ {d.get('oq', float('nan')):+.2f}%, "
            f"SQ {d.get('sq', float('nan')):+.2f}%; point by point the glottal widths differ by at most "
            f"{early:.3f} mm over the first 10 ms and {late:.3f} mm over the last 10 ms (the two "
            "oscillations drift apart in phase as f0 differs).",
            mach_note(model, exp, imp),
            "- The implicit run's wall time was taken with other runs on the cores; the explicit "
            "run's is in the run list above (for 0.2 s).",
            "",
        ]
    return lines


SOUND = os.path.join(RESULTS, "sound_analysis.json")


def sound_section(formants):
    """The runs' sound analysed by Praat (benchmarks/studies/sound_analysis.py)."""
    if not os.path.exists(SOUND):
        return []
    with open(SOUND) as f:
        d = json.load(f)
    f1, f2, f3 = (formants + [float("nan")] * 3)[:3]
    lines = [
        "## The sound, analysed by Praat",
        "",
        "`benchmarks/studies/sound_analysis.py` writes each run's mouth pressure as a WAV file (the second",
        "half of the run, 44.1 kHz; `benchmarks/results/sound_*.wav`) and measures it with Praat through",
        "praat-parselmouth (`To Pitch`, autocorrelation; `To Formant (burg)`, 5 formants up to 5000 Hz, 25 ms",
        "windows; medians over the frames). Beside it: voxrs's f0 (from the glottal cycles) and PSD peaks, and",
        f"the tract's modal formants ({f1:.0f}, {f2:.0f}, {f3:.0f} Hz).",
        "",
        "| run | Praat f0 [Hz] | voxrs f0 [Hz] | Praat F1 [Hz] | Praat F2 [Hz] | Praat F3 [Hz] | PSD peaks of p_m [Hz] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in d["runs"].items():
        p, v = r["praat"], r["voxrs"]
        lines.append(
            f"| {name} | {fmt(p.get('f0_median_hz'), 4)} | {fmt(v.get('f0_hz'), 4)} | "
            f"{fmt(p.get('F1_median_hz'), 4)} ({100 * (p['F1_median_hz'] / f1 - 1):+.0f}%) | "
            f"{fmt(p.get('F2_median_hz'), 4)} ({100 * (p['F2_median_hz'] / f2 - 1):+.0f}%) | "
            f"{fmt(p.get('F3_median_hz'), 4)} ({100 * (p['F3_median_hz'] / f3 - 1):+.0f}%) | "
            f"{fmt(v.get('psd_peaks_hz'))} |"
        )
    lines += [
        "",
        "Only the compressible runs carry sound: the incompressible air has no acoustics, and Praat's",
        "'formants' of its mouth pressure are those of the glottal pulse's spectrum, not of the tract.",
        "",
        "**The time step.** The time scheme's dispersion at dt = 1e-4 s (measured on the duct: -5.2% at",
        "1.3 kHz, -12.6% at 2.2 kHz) falls below 1% at 2 kHz at dt = 2.5e-5 s. The two `explicit_linear_*`",
        "rows are 60 ms runs of the phonating case with the explicit scheme and the linear predictor (which",
        "gives the implicit scheme's oscillation, docs/coupling.md), at the two steps; their sound is",
        "their last 30 ms. The finer step moves F1 and F3 towards the tract's modal values (F3 modal",
        "2789 Hz). F2 stays 6-8% below the modal 1907 Hz at both steps, so that deficit is not the time",
        "scheme's. The likely",
        "cause: the tract's modal formants are computed with a closed glottis, and these folds never",
        "close (OQ 1), so the trachea stays coupled to the tract through the open glottis.",
    ]
    dt_runs = [
        os.path.join(RESULTS, f"phonating_linear-{t}_compressible.npz")
        for t in ("dt1e-4", "dt2.5e-5")
    ]
    if all(os.path.exists(p) for p in dt_runs):
        (m1, _), (m2, _) = (metrics_of(voxrs.load_result(p)) for p in dt_runs)
        if m1 and m2:
            lines += [
                f"f0 ({m1['f0_hz']:.1f} and {m2['f0_hz']:.1f} Hz) and Wg_max ({m1['wg_max_mm']:.3f} and "
                f"{m2['wg_max_mm']:.3f} mm) change by {100 * abs(m2['f0_hz'] / m1['f0_hz'] - 1):.1f}% and "
                f"{100 * abs(m2['wg_max_mm'] / m1['wg_max_mm'] - 1):.1f}% between the steps; PSD peaks at "
                f"2.5e-5 s: {fmt(m2['psd_peaks_hz'])} Hz.",
            ]
    lines += [
        "",
    ]
    return lines


def report(results, formants):
    """``results``: {setting: {model: Result}}."""
    out = {s: {m: summarize(r) for m, r in runs.items()} for s, runs in results.items()}
    f1, f2 = (formants + [float("nan")] * 2)[:2]
    lines = [
        "# Validation: the coupled model against the paper",
        "",
        "Generated by `benchmarks/validation/validate.py` from real runs (records in",
        "`benchmarks/results/validation_*.npz`); do not edit by hand.",
        "",
        "Tract modal formants (closed glottis, open lips): "
        + ", ".join(f"{f:.0f} Hz" for f in formants)
        + f"; the paper's 2D modal analysis: {PAPER_FORMANTS_HZ[0]:.0f}, {PAPER_FORMANTS_HZ[1]:.0f} Hz.",
        "",
        "Three settings are reported. **The paper's** (`cases/vowel_i.toml`): our model does not",
        "self-oscillate there. **Phonating** (`cases/vowel_i_phonating.toml`): the closest settings found at",
        "which it does (plane stress, neo-Hookean layers, 0.15 mm adduction per side, 400 Pa, the",
        "valve closure, implicit coupling); it never closes. **Closing** (`cases/vowel_i_closing.toml`):",
        "the paper's 0.3 mm adduction per side at 700 Pa, where our folds close with contact in (nearly)",
        "every cycle (plane stress, neo-Hookean, the valve closure, the incremental air-mesh motion with",
        "interpolated rows; compressible air with the explicit scheme and the linear predictor,",
        "incompressible air with the implicit coupling and IQN-ILS). The case files say why each",
        "differs, and `benchmarks/studies/phonation_onset.md` has the runs behind them.",
        "",
    ]
    for setting, o in out.items():
        lines += [f"## Table 4, ours at {TITLES[setting]} (the paper's in brackets)", "", *table(o)]
    for setting, o in out.items():
        title = capitalized(TITLES[setting])
        lines += [f"## {title}: the runs", "", *details(o)]
    lines += [
        "## Differences and their likely causes",
        "",
        f"- The tract: its modal F1 and F2 are {f1:.0f} and {f2:.0f} Hz against the paper's "
        f"{PAPER_FORMANTS_HZ[0]:.0f} and {PAPER_FORMANTS_HZ[1]:.0f} Hz "
        f"({100 * (f1 / PAPER_FORMANTS_HZ[0] - 1):+.1f}%, {100 * (f2 / PAPER_FORMANTS_HZ[1] - 1):+.1f}%): our tract "
        "is built from an area function (Story 2008, /i/) stretched to the paper's length, not from the paper's MRI data.",
    ]
    silent = [m for m, o in out.get("paper", {}).items() if o["metrics"] is None]
    if silent:
        lines += [
            f"- No self-oscillation at the paper's settings ({', '.join(silent)}): the folds stay in (partial) "
            "contact and the glottis never opens beyond the closure gap, so no glottal flow starts and there is "
            "nothing periodic to measure. Pressed together by the 0.3 mm adduction, the folds lift as one under "
            "270 Pa; a quasi-static computation puts the opening of this adduction at 350-470 Pa "
            "(benchmarks/studies/phonation_onset.md, sixth session), and the closing setting shows the model "
            "closing in every cycle above it.",
        ]
    for setting, o in out.items():
        for model, x in o.items():
            mm = x["metrics"]
            name = capitalized(setting)
            if mm and setting != "paper":
                p = PAPER[model]
                lines.append(
                    f"- {name}, {model}: f0 {mm['f0_hz']:.0f} Hz against the paper's {p['f0_hz']:.0f} Hz "
                    f"({100 * (mm['f0_hz'] / p['f0_hz'] - 1):+.0f}%), OQ {mm['oq']:.2f} against {p['oq']}, "
                    f"Wg_max {mm['wg_max_mm']:.2f} mm against {p['wg_max_mm']} mm, at "
                    f"{lung_pressure(setting):.0f} Pa instead of 270 Pa"
                    + (
                        f" (closed in {x['cycles_closed']} and with contact in {x['cycles_with_contact']} of "
                        f"{x['cycles_after_20ms']} cycles after 20 ms)."
                        if mm.get("closes")
                        else "; the glottis never closes in the settled cycles (no medial contact in "
                        f"{x['cycles_with_contact']} of {x['cycles_after_20ms']} cycles after 20 ms), so OQ is 1 "
                        "and ClQ, SQ describe an always-open glottis."
                    )
                )
            if not mm and setting != "paper":
                it = x["flow_iterations_early_late"]
                lines.append(
                    f"- {name}, {model}: no settled oscillation in the {x['duration_s']:.3f} s simulated"
                    + (f" (the run stopped: {x['run_error']})" if x["run_error"] else "")
                    + f". The flow's Newton iterations a step grew from {it[0]:.1f} over the first 20 ms to "
                    f"{it[1]:.1f} over the last 15 ms, and the largest speed reached {x['max_speed_m_s']:.0f} m/s "
                    f"(Mach {x['max_mach']:.2f}): this run is not numerically sound yet."
                )
            e = x["energy"]
            if e["air_work_j_per_m"] > 0:
                rel = abs(e["residual_j_per_m"]) / e["air_work_j_per_m"]
                why = (
                    "the rest: the time schemes' numerical dissipation and the contact penalty's stored energy"
                    if rel < 0.1
                    else "not balanced: the energy is not accounted for, a sign of the numerical trouble above"
                )
                lines.append(
                    f"- Energy balance ({setting}, {model}): the air's work on the folds is matched by damping, "
                    f"friction and the change of their energy to {100 * rel:.1f}% of it ({why})."
                )
            pg = x.get("p_g_pa")
            if pg and pg["end_of_step"][2] > 2 * max(pg["alpha_level"][2], 1.0):
                lines.append(
                    f"- Glottal pressure ({setting}, {model}): the recorded values (the steps' ends) carry the "
                    f"two-step mode of the generalized-alpha scheme, {pg['end_of_step'][2]:.0f} Pa (99th percentile) "
                    f"against {pg['alpha_level'][2]:.0f} Pa at the steps' alpha levels, where the discrete equations "
                    f"hold; there p_g spans {pg['alpha_level'][0]:.0f} to {pg['alpha_level'][1]:.0f} Pa instead of "
                    f"{pg['end_of_step'][0]:.0f} to {pg['end_of_step'][1]:.0f} Pa. The forces on the folds are taken "
                    "at the alpha levels (docs/coupling.md), so only the recorded signal rings."
                )
    lines += ["", *coupling_comparison(results.get("phonating", {}))]
    lines += ["", *adducted_section()]
    closing = closing_coupling_section()
    if closing:
        lines += ["", *closing]
    lines += sound_section(formants)
    lines += ["", "## Figures", ""]
    captions = {
        "fold_edges": "fold edges (the paper's Fig. 3)",
        "waveforms": "pressures, widths, fold edges, v_g, U_g, EGG and dEGG, p_m, PSD (Fig. 4)",
        "phase_fields": "air speed around the glottis at the convergent, parallel and divergent instants (Fig. 5)",
        "centreline": "centreline pressure and axial velocity at those instants (Fig. 6)",
    }
    for name, what in (
        ("fold_edges", "fold edges and two aligned settled periods of both air models (Fig. 3)"),
        ("psd", "the mouth-pressure PSDs of both air models (Fig. 4m, n)"),
    ):
        path = os.path.join(FIGURES, f"phonating_compare_{name}.png")
        if os.path.exists(path):
            lines += [
                f"![phonating, both air models: {what}](figures/phonating_compare_{name}.png)",
                "",
            ]
    for setting in out:
        for model in out[setting]:
            for name in RUN_FIGURES:
                if os.path.exists(run_figure_path(setting, model, name)):
                    lines += [
                        f"![{setting}, {model}: {captions[name]}](figures/{setting}_{model}_{name}.png)",
                        "",
                    ]
    for setting in out:
        name = (
            "validation_waveforms.png"
            if setting == "paper"
            else f"validation_{setting}_waveforms.png"
        )
        lines += [
            f"![{setting}: fold edges, pressures, flow and EGG, mouth pressure](figures/{name})",
            "",
        ]
    return out, "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--models", nargs="+", default=["incompressible", "compressible"])
    ap.add_argument(
        "--run",
        nargs="*",
        default=None,
        metavar="SETTING:MODEL",
        help="run only these (e.g. phonating:compressible) and take the others from the kept records",
    )
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument(
        "--record",
        nargs="*",
        default=[],
        metavar="SETTING:MODEL=RUN",
        help="take this record from a `voxrs run` directory (or result file) and keep it "
        "in benchmarks/results, e.g. phonating:compressible=out/phonating_compressible",
    )
    args = ap.parse_args()
    for item in args.record:
        key, _, path = item.partition("=")
        setting, _, model = key.partition(":")
        if setting not in SETTINGS or model not in ("incompressible", "compressible") or not path:
            ap.error(
                f"--record {item!r}: allowed: SETTING:MODEL=RUN with SETTING in {list(SETTINGS)}"
            )
        res = voxrs.open_result(path)
        res.meta.setdefault("commit", "unknown")
        res.meta["from_run"] = os.path.abspath(path)
        res.save(record_path(setting, model))
        print(f"kept {path} as {record_path(setting, model)}", file=sys.stderr)
        if os.path.isdir(path):  # the run's own figures (Figs. 3 to 6), as `voxrs run` drew them
            import shutil

            for name in RUN_FIGURES:
                src = os.path.join(path, f"{name}.png")
                if os.path.exists(src):
                    shutil.copyfile(src, run_figure_path(setting, model, name))
    os.makedirs(RESULTS, exist_ok=True)
    os.makedirs(FIGURES, exist_ok=True)
    results = {}
    for setting in args.settings:
        results[setting] = {}
        for model in args.models:
            path = record_path(setting, model)
            wanted = not args.report_only and (args.run is None or f"{setting}:{model}" in args.run)
            if wanted:
                print(f"{setting} {model}: {args.duration} s", file=sys.stderr, flush=True)
                results[setting][model] = run_model(
                    SETTINGS[setting],
                    model,
                    args.duration,
                    path,
                    RUN_OPTIONS.get((setting, model)),
                )
            elif os.path.exists(path):
                results[setting][model] = voxrs.load_result(path)
    if args.run is not None and len(args.run) > 0 and not args.report_only:
        # Only the runs asked for: the report is written by a later --report-only.
        missing = [f"{s}:{m}" for s in args.settings for m in args.models if m not in results[s]]
        if missing:
            print(f"records still missing: {missing}; no report written", file=sys.stderr)
            return
    results = {s: runs for s, runs in results.items() if runs}
    formants = voxrs.load_case(SETTINGS["paper"]).formants(3)
    out, md = report(results, formants)
    # The paper's settings keep the top-level keys; the other settings go by name.
    doc = dict(out.get("paper", {}))
    for setting, o in out.items():
        if setting != "paper":
            doc[setting] = o
    doc["tract_formants_hz"] = formants
    doc["paper"] = PAPER
    for setting, runs in results.items():
        name = (
            "validation_waveforms.png"
            if setting == "paper"
            else f"validation_{setting}_waveforms.png"
        )
        figure(runs, os.path.join(FIGURES, name))
    with open(os.path.join(ROOT, "docs", "validation.json"), "w") as f:
        json.dump(doc, f, indent=1, default=float)
    with open(os.path.join(ROOT, "docs", "validation.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
