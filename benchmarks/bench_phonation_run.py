"""Benchmark of the coupled phonation step (voxrs.Simulation) on the shipped [i:] case.

Both air models at the defaults, from the pre-adducted folds at rest: ``--steps``
coupled steps each; per step the wall time of each phase (fluid, structure with
contact, mesh motion, transfer, closure bookkeeping, recording), their means over the
steps after the first ``--skip``, and the extrapolated wall time of 0.1 s and 0.2 s of
phonation. Writes benchmarks/results/bench_phonation_run.json.

    python benchmarks/bench_phonation_run.py [--steps 100] [--skip 5]

Options for other runs than the shipped case at its defaults (written to ``--out``):
``--case``, ``--set key=value`` (repeatable, as ``voxrs run --set``), ``--coupling``,
``--predictor`` and ``--models``. For example the closing oscillation at the paper's
adduction and 700 Pa, its first 10 ms left out:

    python benchmarks/bench_phonation_run.py --case cases/vowel_i_phonating.toml \
        --set adduction.lateral_displacement_mm=0.3 --set boundary.lung_pressure_pa=700 \
        --set flow.mesh_motion=incremental --coupling explicit --predictor linear \
        --models compressible --steps 400 --skip 100 \
        --out benchmarks/results/bench_phonation_run_oscillating.json
"""

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import time

import voxrs
import voxrs.case

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PHASES = (
    "fluid_s",
    "structure_s",
    "mesh_motion_s",
    "transfer_s",
    "closure_s",
    "observe_s",
    "step_s",
)


def run(model, args):
    t0 = time.perf_counter()
    case = voxrs.case.with_overrides(voxrs.load_case(args.case), args.set)
    extra = {k: getattr(args, k) for k in ("coupling", "predictor") if getattr(args, k)}
    sim = voxrs.Simulation(case, flow=model, **extra)
    setup = time.perf_counter() - t0
    t1 = time.perf_counter()
    sim.step(args.steps)
    wall = time.perf_counter() - t1
    h = sim.history()
    sl = slice(1 + args.skip, None)
    out = {"setup_s": setup, "steps": args.steps, "wall_s": wall}
    for p in PHASES:
        v = list(h[p][sl])
        out[p] = {"mean": statistics.fmean(v), "median": statistics.median(v), "max": max(v)}
    for k in ("flow_iterations", "solid_iterations"):
        out[k + "_per_step"] = statistics.fmean(h[k][sl])
    per_step = out["step_s"]["mean"] + out["observe_s"]["mean"]
    out["phonation_0.1s_wall_s"] = per_step * 0.1 / sim.dt
    out["phonation_0.2s_wall_s"] = per_step * 0.2 / sim.dt
    out["final_time_s"] = sim.time
    out["contact_elements_last"] = float(h["contact_elements"][-1])
    out["glottal_width_max_mm"] = float(h["glottal_width_m"].max() * 1e3)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--skip", type=int, default=5)
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "vowel_i.toml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--coupling", default=None, help="explicit or implicit (default: the case's)")
    ap.add_argument("--predictor", default=None)
    ap.add_argument("--models", default="compressible,incompressible")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "bench_phonation_run.json"))
    args = ap.parse_args()
    res = {
        "benchmark": "bench_phonation_run",
        "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "commit": subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip(),
        "host": {
            "machine": platform.machine(),
            "cpus": os.cpu_count(),
            "threads": voxrs.num_threads(),
        },
        "target": "0.2 s of compressible phonation in under 300 s (about 150 ms a step)",
        "case": os.path.relpath(os.path.abspath(args.case), ROOT),
        "set": args.set,
        "coupling": args.coupling,
        "predictor": args.predictor,
        "skip_steps": args.skip,
    }
    for model in args.models.split(","):
        print(f"{model}: {args.steps} steps ...", flush=True)
        res[model] = run(model, args)
        r = res[model]
        print(
            f"  {r['step_s']['mean'] * 1e3:.0f} ms/step (fluid {r['fluid_s']['mean'] * 1e3:.0f}, "
            f"structure {r['structure_s']['mean'] * 1e3:.0f}, "
            f"mesh {r['mesh_motion_s']['mean'] * 1e3:.1f}, "
            f"recording {r['observe_s']['mean'] * 1e3:.0f}); "
            f"0.2 s: {r['phonation_0.2s_wall_s']:.0f} s",
            flush=True,
        )
    res["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"peak RSS {res['peak_rss_mib']:.0f} MiB")


if __name__ == "__main__":
    main()
