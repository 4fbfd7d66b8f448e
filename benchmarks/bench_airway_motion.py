"""Benchmark of the flow step on the phonating [i:] airway, with a prescribed fold motion.

The shipped [i:] air mesh (~11 000 quads), p_L at the trachea, p = 0 at the lips,
no-slip walls, the fold interface a moving wall. The folds' medial surfaces move by a
prescribed periodic motion close to phonation: each side's displacement
``delta(t, y) = delta_mean + delta_amp sin(2 pi f t + theta(y))`` (the lower margin
leads the upper one by ``--phase-deg``, so the glottis turns convergent, then
divergent), tapered to zero towards the lateral ends of the folds, so the glottal width
goes from ``--min-width-mm`` (below the closure threshold) to ``--max-width-mm``. As
the coupled simulation will do it, the fluid mesh stops following the folds where the
width falls below the case's closure gap (0.15 mm), and the glottal rows there (at
least two) get zero velocity until the folds part again. The mesh follows by the
pseudo-elastic mesh motion (``voxrs.MeshMotion``) every step.

The motion starts after ``--settle`` steps of flow at the rest shape, then runs
``--cycles`` cycles; step statistics are over the cycles. Per step: wall time, its split
(assembly, factorization, solves from the solver's report; mesh motion measured here),
Newton, GMRES and LU counts, sub-steps. Both flow models at the shipped defaults; then
the channel benchmark of ``bench_flow.py`` (compressible, defaults) in the same
invocation, so the two can be compared as a ratio on one host state; optionally
(``--accuracy``) each model again with full Newton at tight tolerance (rtol 1e-12),
and the deviation of the probe pressures and the glottal flow rate over the cycles.

Writes benchmarks/results/bench_airway_motion.json with, at top level,
``compressible_mean_step_s``, ``incompressible_mean_step_s`` and
``channel_compressible_mean_step_s``.

    python benchmarks/bench_airway_motion.py [--cycles 2] [--settle 100] [--accuracy]
"""

import argparse
import json
import math
import os
import platform
import statistics
import time

import numpy as np
import voxrs
from voxrs import flow

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

import bench_flow  # noqa: E402  (same folder: host probes and the channel run)


class FoldMotion:
    """The prescribed medial motion of both folds and the closure bookkeeping."""

    def __init__(self, mesh, case, args):
        self.xy0 = np.asarray(mesh.nodes)
        self.left = np.asarray(mesh.tag_nodes("left_fold_interface"))
        self.right = np.asarray(mesh.tag_nodes("right_fold_interface"))
        gap = case.config["geometry"]["fold"]["glottal_gap_mm"] * 1e-3
        self.closure_gap = case.config["boundary"]["closure_gap_mm"] * 1e-3
        wmin, wmax = args.min_width_mm * 1e-3, args.max_width_mm * 1e-3
        # Half-width change per side.
        self.delta_mean = 0.25 * (wmin + wmax) - 0.5 * gap
        self.delta_amp = 0.25 * (wmax - wmin)
        self.delta_close = 0.5 * (self.closure_gap - gap)
        self.omega = 2.0 * math.pi * args.frequency_hz
        self.phase = math.radians(args.phase_deg)
        fold = np.concatenate([self.left, self.right])
        y = self.xy0[fold, 1]
        self.y_top = y.max()
        self.medial_thickness = case.config["geometry"]["fold"]["medial_thickness_mm"] * 1e-3
        # Lateral taper: 1 on the medial face, cosine to 0 between 1 and 4 mm from the axis.
        x_axis = 0.5 * (self.xy0[self.left, 0].max() + self.xy0[self.right, 0].min())
        self.x_axis = x_axis

        def taper(nodes):
            d = np.abs(self.xy0[nodes, 0] - x_axis)
            t = np.clip((d - 1e-3) / 3e-3, 0.0, 1.0)
            return 0.5 * (1.0 + np.cos(math.pi * t))

        self.taper_left, self.taper_right = taper(self.left), taper(self.right)
        # Glottal rows: the nodes of the glottis region, by height.
        cells = np.asarray(mesh.cells)
        regions = np.asarray(mesh.regions)
        names = mesh.region_names
        glottis_id = [k for k, v in names.items() if v == "glottis"][0]
        gnodes = np.unique(cells[regions == glottis_id].ravel())
        self.glottis_nodes = gnodes
        self.row_y = np.unique(np.round(self.xy0[gnodes, 1], 9))
        self.closed = np.zeros(0, dtype=np.int64)

    def delta(self, nodes, t):
        """Prescribed change of the half-width at the fold nodes (before clamping)."""
        y = self.xy0[nodes, 1]
        theta = self.phase * np.clip((self.y_top - y) / self.medial_thickness, 0.0, 1.0)
        return self.delta_mean + self.delta_amp * np.sin(self.omega * t + theta)

    def at(self, t, n_nodes):
        """Boundary displacements (n_nodes, 2) and the zero-velocity nodes at time t."""
        u = np.zeros((n_nodes, 2))
        closed_y = []
        for nodes, taper, sign in (
            (self.left, self.taper_left, -1.0),
            (self.right, self.taper_right, 1.0),
        ):
            d = self.delta(nodes, t)
            shut = (d < self.delta_close) & (taper > 0.999)
            closed_y.extend(self.xy0[nodes[shut], 1])
            # The mesh stops following the folds at the closure gap.
            d = np.maximum(d, self.delta_close)
            u[nodes, 0] = sign * d * taper
        if not closed_y:
            return u, np.zeros(0, dtype=np.int64)
        lo, hi = min(closed_y), max(closed_y)
        k0 = int(np.searchsorted(self.row_y, lo - 1e-9))
        k1 = int(np.searchsorted(self.row_y, hi + 1e-9))
        # At least two node rows, so that a linear-element flow is really stopped.
        if k1 - k0 < 2:
            k1 = min(len(self.row_y), k0 + 2)
            k0 = max(0, k1 - 2)
        rows = self.row_y[k0:k1]
        yg = np.round(self.xy0[self.glottis_nodes, 1], 9)
        closed = self.glottis_nodes[np.isin(yg, np.round(rows, 9))]
        return u, closed.astype(np.int64)

    def width(self, xy):
        """Smallest glottal width [m] at node positions xy."""
        return float(xy[self.right, 0].min() - xy[self.left, 0].max())


def run_model(model, case, args, **options):
    mesh = case.air_mesh()
    lung = case.config["boundary"]["lung_pressure_pa"]
    conds = [
        flow.pressure("inlet", lung),
        flow.pressure("outlet", case.config["boundary"].get("lips_pressure_pa", 0.0)),
        flow.no_slip("walls"),
        flow.moving_wall("fold_interface"),
    ]
    t0 = time.perf_counter()
    sim = voxrs.FlowSimulation(mesh, conds, model=model, **options)
    motion = voxrs.MeshMotion(mesh)
    setup_s = time.perf_counter() - t0
    fm = FoldMotion(mesh, case, args)
    dt = sim.dt
    n = mesh.n_nodes
    period_steps = 1.0 / (args.frequency_hz * dt)
    moving_steps = int(round(args.cycles * period_steps))
    probes = case.probes
    rows = []
    closed_now = np.zeros(0, dtype=np.int64)
    for k in range(args.settle + moving_steps):
        tm = time.perf_counter()
        t_next = (k + 1 - args.settle) * dt
        if k >= args.settle:
            u, closed = fm.at(t_next, n)
            xy = motion.positions(u)
            sim.set_next_coordinates(xy)
            if not np.array_equal(closed, closed_now):
                sim.set_zero_velocity_nodes(closed)
                closed_now = closed
        motion_s = time.perf_counter() - tm
        ts = time.perf_counter()
        r = sim.step()
        wall = time.perf_counter() - ts
        xy_now = np.asarray(sim.coordinates)
        rows.append(
            {
                "t": sim.time,
                "moving": k >= args.settle,
                "step_s": wall,
                "mesh_motion_s": motion_s,
                "assembly_s": r["assembly_s"],
                "factorization_s": r["factorization_s"],
                "solve_s": r["solve_s"],
                "iterations": r["iterations"],
                "gmres_iterations": r["gmres_iterations"],
                "factorizations": r["factorizations"],
                "substeps": r["substeps"],
                "closed_nodes": int(len(closed_now)),
                "glottal_width_m": fm.width(xy_now),
                "probes_pa": {name: sim.probe(*p)[2] for name, p in probes.items()},
                "glottal_flow_m2_s": -sim.flow_rate("inlet"),
            }
        )
        if (k + 1) % 25 == 0:
            print(
                f"  {model} step {k + 1}/{args.settle + moving_steps}: "
                f"t = {sim.time * 1e3:.2f} ms, "
                f"width {rows[-1]['glottal_width_m'] * 1e3:.3f} mm, closed {len(closed_now)}, "
                f"{wall * 1e3:.0f} ms, {r['iterations']} it, {r['gmres_iterations']} GMRES",
                flush=True,
            )
    cyc = [r for r in rows if r["moving"]]

    def stat(key):
        v = [r[key] for r in cyc]
        return {"mean": statistics.fmean(v), "median": statistics.median(v), "max": max(v)}

    return {
        "model": model,
        "options": {k: v for k, v in options.items()},
        "rho_inf": sim.rho_inf,
        # The reused factors in use ("auto" resolved; "general" after a breakdown).
        "factorization": sim.factorization,
        "factorization_is_split": sim.factorization_is_split,
        "dt_s": dt,
        "setup_s": setup_s,
        "settle_steps": args.settle,
        "moving_steps": moving_steps,
        "step_s": stat("step_s"),
        "assembly_s": stat("assembly_s"),
        "factorization_s": stat("factorization_s"),
        "solve_s": stat("solve_s"),
        "mesh_motion_s": stat("mesh_motion_s"),
        "newton_iterations_per_step": stat("iterations"),
        "gmres_iterations_per_step": stat("gmres_iterations"),
        "factorizations_per_step": stat("factorizations"),
        "substeps_total": sum(r["substeps"] for r in cyc),
        "steps_with_closure": sum(1 for r in cyc if r["closed_nodes"] > 0),
        "glottal_width_range_mm": [
            min(r["glottal_width_m"] for r in cyc) * 1e3,
            max(r["glottal_width_m"] for r in cyc) * 1e3,
        ],
        "series": rows,
    }


def deviation(fast, ref):
    """Deviations over the cycles of each probe pressure and of the glottal flow from a
    reference run: the largest point-by-point difference, and the differences of the
    mean and of the standard deviation over the cycles, each relative to the reference
    signal's range over the cycles (so a pressure near 0 is not divided by 0). The
    point-by-point one has a floor of a few percent at the probes by the glottal exit
    for any two correct solvers (benchmarks/studies/airway_speed.md); the cycle
    statistics are what the speed levers must not change."""
    a = [r for r in fast["series"] if r["moving"]]
    b = [r for r in ref["series"] if r["moving"]]
    signals = {
        f"p_{name}": (
            np.array([r["probes_pa"][name] for r in a]),
            np.array([r["probes_pa"][name] for r in b]),
        )
        for name in a[0]["probes_pa"]
    }
    signals["glottal_flow"] = (
        np.array([r["glottal_flow_m2_s"] for r in a]),
        np.array([r["glottal_flow_m2_s"] for r in b]),
    )
    out, cycle_mean, cycle_std = {}, {}, {}
    for key, (x, y) in signals.items():
        span = max(np.ptp(y), 1e-30)
        out[key] = float(np.abs(x - y).max() / span)
        cycle_mean[key] = float(abs(x.mean() - y.mean()) / span)
        cycle_std[key] = float(abs(x.std() - y.std()) / span)
    out["cycle_mean"] = cycle_mean
    out["cycle_std"] = cycle_std
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "vowel_i.toml"))
    ap.add_argument("--settle", type=int, default=100, help="steps at rest shape first")
    ap.add_argument("--cycles", type=float, default=2.0)
    ap.add_argument("--frequency-hz", type=float, default=130.0)
    ap.add_argument("--min-width-mm", type=float, default=0.10)
    ap.add_argument("--max-width-mm", type=float, default=0.40)
    ap.add_argument("--phase-deg", type=float, default=60.0)
    ap.add_argument(
        "--accuracy",
        action="store_true",
        help="also full Newton at rtol 1e-12 per model, and the deviations",
    )
    ap.add_argument("--models", default="compressible,incompressible")
    ap.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a FlowSimulation option for the runs at the defaults (a study; repeatable), "
        "e.g. linear_solver=gmres_stale_lu or gmres_refactor_iterations=30",
    )
    ap.add_argument("--out", default=os.path.join(HERE, "results", "bench_airway_motion.json"))
    args = ap.parse_args()
    case = voxrs.load_case(args.case)
    options = {}
    for item in args.option:
        key, _, value = item.partition("=")
        try:
            options[key] = json.loads(value)
        except json.JSONDecodeError:
            options[key] = value
    host_before = bench_flow.memory_probe()
    ticks_before = bench_flow.cpu_times()
    t_start = time.time()
    results, accuracy = {}, {}
    for model in args.models.split(","):
        print(f"{model}: shipped defaults {options or ''}", flush=True)
        results[model] = run_model(model, case, args, **options)
        r = results[model]
        print(
            f"{model}: mean step {r['step_s']['mean'] * 1e3:.1f} ms (median "
            f"{r['step_s']['median'] * 1e3:.1f}), assembly {r['assembly_s']['mean'] * 1e3:.1f}, "
            f"LU {r['factorization_s']['mean'] * 1e3:.1f}, "
            f"solves {r['solve_s']['mean'] * 1e3:.1f}, "
            f"mesh motion {r['mesh_motion_s']['mean'] * 1e3:.1f} ms; "
            f"{r['newton_iterations_per_step']['mean']:.2f} Newton, "
            f"{r['gmres_iterations_per_step']['mean']:.1f} GMRES, "
            f"{r['factorizations_per_step']['mean']:.2f} LU per step",
            flush=True,
        )
        if args.accuracy:
            print(f"{model}: full Newton, rtol 1e-12 (reference)", flush=True)
            ref = run_model(model, case, args, linear_solver="direct", rtol=1e-12, xtol=1e-14)
            accuracy[model] = deviation(results[model], ref)
            print(f"{model}: deviation from the reference {accuracy[model]}", flush=True)
    print("channel (bench_flow, compressible, defaults)", flush=True)
    channel_mesh = voxrs.Mesh.rectangle(220, 50, size=(0.2, 0.02))
    channel = bench_flow.run(
        channel_mesh, bench_flow.channel_conditions(), "compressible", "gmres_stale_lu", 5, 20, 1e-4
    )
    host_after = bench_flow.memory_probe()
    steal = bench_flow.steal_fraction(ticks_before, bench_flow.cpu_times())
    out = {
        "benchmark": "bench_airway_motion",
        "compressible_mean_step_s": results.get("compressible", {}).get("step_s", {}).get("mean"),
        "incompressible_mean_step_s": results.get("incompressible", {})
        .get("step_s", {})
        .get("mean"),
        "channel_compressible_mean_step_s": channel["step_total_s"]["mean"],
        "targets_s": {"compressible": 0.120, "incompressible": 0.080},
        "case": os.path.relpath(args.case, ROOT),
        "motion": {
            "frequency_hz": args.frequency_hz,
            "width_mm": [args.min_width_mm, args.max_width_mm],
            "phase_lower_leads_deg": args.phase_deg,
            "settle_steps": args.settle,
            "cycles": args.cycles,
        },
        "options": options,
        "accuracy_vs_full_newton_rtol_1e-12": accuracy or None,
        "threads": voxrs.num_threads(),
        "cpu_count": os.cpu_count(),
        "machine": platform.platform(),
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "host": {
            "memory_probe_before": host_before,
            "memory_probe_after": host_after,
            "steal_fraction": steal,
            "wall_s": round(time.time() - t_start, 1),
        },
        "results": results,
        "channel": channel,
    }
    ratio = None
    if out["compressible_mean_step_s"]:
        ratio = out["compressible_mean_step_s"] / out["channel_compressible_mean_step_s"]
    out["airway_over_channel_compressible"] = ratio
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(
        f"wrote {args.out}: compressible {out['compressible_mean_step_s']}, incompressible "
        f"{out['incompressible_mean_step_s']}, channel {out['channel_compressible_mean_step_s']} s "
        f"per step; steal {steal}"
    )


if __name__ == "__main__":
    main()
