"""The lung-pressure sweeps at the paper's adduction (issue 16): p_L = 200 to 1000 Pa in
steps of 100 Pa, each one `voxrs sweep` on a LocalCluster.

    python benchmarks/sweep_lung_pressure.py run NAME [--out DIR] [--workers 2]
    python benchmarks/sweep_lung_pressure.py report NAME [--out DIR]

NAME is one of the sweeps in SWEEPS:

- `explicit`: both air models, 0.2 s each, explicit coupling with the linear predictor;
- `iqn`: incompressible air, 0.05 s each, implicit coupling with IQN-ILS (the explicit
  scheme is unstable in incompressible air with these pressed folds).

`run` is the sweep (resumable: run it again to finish an interrupted one). `report`
rebuilds the table from the run directories (`voxrs.sweeps.collect`), copies what is
small from DIR (summary.csv, summary.json, each run's metrics.json and
sweep_status.json) into benchmarks/results/sweep_lung_pressure/NAME/, draws
docs/figures/sweep_lung_pressure_NAME.png and writes the table between the markers
of docs/sweeps.md. The runs' result.h5 and checkpoints stay in DIR.

The case: cases/vowel_i_phonating.toml (plane stress, neo-Hookean, the valve closure)
with the paper's 0.3 mm adduction per side and the incremental air-mesh motion with the
fan rows; one thread a run.
"""

import argparse
import json
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CASE = os.path.join(ROOT, "cases", "vowel_i_phonating.toml")
RESULTS = os.path.join(HERE, "results", "sweep_lung_pressure")
DOC = os.path.join(ROOT, "docs", "sweeps.md")
KEY = "boundary.lung_pressure_pa"
FIXED = ["adduction.lateral_displacement_mm=0.3", "flow.mesh_motion=incremental"]
SWEEPS = {
    "explicit": dict(
        parameters={KEY: "200:1000:100"},
        flows=["compressible", "incompressible"],
        fixed=FIXED,
        coupling="explicit",
        predictor="linear",
        duration=0.2,
    ),
    "iqn": dict(
        parameters={KEY: "200:1000:100"},
        flows=["incompressible"],
        fixed=FIXED + ["time.acceleration=iqn-ils"],
        coupling="implicit",
        predictor="linear",
        duration=0.05,
    ),
}


def run(name: str, out: str, workers: int) -> None:
    import voxrs
    from voxrs import sweeps

    res = voxrs.sweep(
        CASE,
        out=out,
        n_workers=workers,
        threads_per_worker=1,
        progress=sweeps.print_row,
        **SWEEPS[name],
    )
    print(json.dumps(res.timing, indent=1))


def _fmt(v, spec):
    if v is None or v == "":
        return "-"
    try:
        return format(float(v), spec)
    except (TypeError, ValueError):
        return str(v)


def short_error(e) -> str:
    """'at t = 0.0075 s (step 76): coupled step ... failed in the mesh motion: ... cell
    1242 would reach ...' -> '7.5 ms, mesh motion (cell 1242)'."""
    import re

    if not e:
        return ""
    t = re.search(r"at t = ([0-9.eE+-]+) s", e)
    phase = re.search(r"failed in the ([a-z ]+):", e)
    what = ""
    if "would reach quality" in e:
        c = re.search(r"cell (\d+) would", e)
        what = f"cell {c.group(1)} would invert" if c else "a cell would invert"
    elif "not finite" in e:
        what = "non-finite force"
    elif "Newton" in e:
        what = "Newton failed, also in sub-steps"
    elif "interface residual" in e:
        r = re.search(r"interface residual ([0-9.eE+-]+)", e)
        what = f"interface residual {r.group(1)} after the sub-iterations" if r else ""
    head = f"{float(t.group(1)) * 1e3:.1f} ms" if t else ""
    body = phase.group(1) if phase else e[:80]
    return f"{head}, {body}" + (f" ({what})" if what else "")


def table(rows) -> list:
    lines = [
        "| p_L [Pa] | air | regime | f0 [Hz] | W_g^max [mm] | OQ | ClQ | SQ | mouth SPL [dB] "
        "| mean U_g [L/s per m] | Mach | simulated [s] | wall [s] | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        note = short_error(r.get("error")).replace("|", "/")
        if r.get("state") not in ("done", "failed"):
            note = f"{r.get('state')}: stopped before its end"
        failed = r.get("regime") == "failed"
        u = None if failed else r.get("mean_glottal_flow_m2_s")
        spl = None if failed else r.get("mouth_spl_db")
        lines.append(
            f"| {_fmt(r[KEY], '.0f')} | {r['flow']} | {r.get('regime') or '-'} "
            f"| {_fmt(r.get('f0_hz'), '.1f')} | {_fmt(r.get('wg_max_mm'), '.3f')} "
            f"| {_fmt(r.get('oq'), '.2f')} | {_fmt(r.get('clq'), '.2f')} "
            f"| {_fmt(r.get('sq'), '.2f')} | {_fmt(spl, '.1f')} "
            f"| {_fmt(None if u in (None, '') else float(u) * 1e3, '.2f')} "
            f"| {_fmt(r.get('max_mach'), '.3f')} | {_fmt(r.get('simulated_s'), '.4f')} "
            f"| {_fmt(r.get('task_wall_s'), '.0f')} | {note} |"
        )
    return lines


def report(name: str, out: str) -> None:
    from voxrs import sweeps

    res = sweeps.collect(out)  # as the run directories are (a stopped sweep too)
    results = os.path.join(RESULTS, name)
    figure = os.path.join(ROOT, "docs", "figures", f"sweep_lung_pressure_{name}.png")
    marker = f"<!-- sweep_lung_pressure {name}"
    begin, end = f"{marker}: begin -->", f"{marker}: end -->"
    spec = SWEEPS[name]
    os.makedirs(results, exist_ok=True)
    for f in (sweeps.SUMMARY_CSV, sweeps.SUMMARY_JSON, sweeps.PLAN_FILE):
        shutil.copy(os.path.join(out, f), os.path.join(results, f))
    for r in res.rows:
        src = os.path.join(out, "runs", r["run"])
        dst = os.path.join(results, "runs", r["run"])
        os.makedirs(dst, exist_ok=True)
        for f in ("metrics.json", sweeps.STATUS_FILE, sweeps.ATTEMPTS_FILE):
            if os.path.exists(os.path.join(src, f)):
                shutil.copy(os.path.join(src, f), os.path.join(dst, f))
    res.plot(KEY, figure)
    t = res.timing
    th = {f: res.threshold(KEY, f) for f in spec["flows"]}
    body = [
        begin,
        "",
        f"Generated by `benchmarks/sweep_lung_pressure.py report {name}` from "
        f"`benchmarks/results/sweep_lung_pressure/{name}/`: {', '.join(spec['flows'])} air, "
        f"{spec['coupling']} coupling, {spec['duration']} s a run, fixed "
        f"{', '.join(spec['fixed'])} (commit "
        f"{json.load(open(os.path.join(out, sweeps.SUMMARY_JSON))).get('commit')}).",
        "",
        *table(res.rows),
        "",
        "Thresholds (highest p_L below, lowest that oscillates): "
        + "; ".join(f"{f}: {v}" for f, v in th.items())
        + ".",
        "",
        f"Engine: {t.get('runs')} runs on {t.get('workers')} workers; the last call that "
        f"finished ran {t.get('runs_ran')} of them in {_fmt(t.get('sweep_wall_s'), '.0f')} s, "
        f"their tasks summing {_fmt(t.get('sum_task_wall_s'), '.0f')} s (parallel efficiency "
        f"{_fmt(t.get('parallel_efficiency'), '.2f')}).",
        "",
        f"![The lung-pressure sweep, {name}](figures/sweep_lung_pressure_{name}.png)",
        "",
        end,
    ]
    doc = open(DOC).read()
    if begin in doc and end in doc:
        a, b = doc.index(begin), doc.index(end) + len(end)
        doc = doc[:a] + "\n".join(body) + doc[b:]
    else:
        doc = doc.rstrip("\n") + "\n\n" + "\n".join(body) + "\n"
    with open(DOC, "w") as f:
        f.write(doc)
    print("\n".join(table(res.rows)))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=["run", "report"])
    p.add_argument("name", choices=sorted(SWEEPS))
    p.add_argument("--out", default=None, help="default: out/sweep_lung_pressure_NAME")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    out = a.out or os.path.join(ROOT, "out", f"sweep_lung_pressure_{a.name}")
    if a.what == "run":
        run(a.name, out, a.workers)
    else:
        report(a.name, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
