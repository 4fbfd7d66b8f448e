"""Benchmark of the coupled phonation step (voxrs.Simulation) on the shipped [i:] case.

Both air models at the defaults, from the pre-adducted folds at rest: ``--steps``
coupled steps each; per step the wall time of each phase (fluid, structure with
contact, mesh motion, transfer, closure bookkeeping, recording), their means over the
steps after the first ``--skip``, and the extrapolated wall time of 0.1 s and 0.2 s of
phonation. Writes benchmarks/results/bench_phonation_run.json.

    python benchmarks/bench_phonation_run.py [--steps 100] [--skip 5]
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
    sim = voxrs.Simulation(os.path.join(ROOT, "cases", "vowel_i.toml"), flow=model)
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
    }
    for model in ("compressible", "incompressible"):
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
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "bench_phonation_run.json"), "w") as f:
        json.dump(res, f, indent=1)
    print(f"peak RSS {res['peak_rss_mib']:.0f} MiB")


if __name__ == "__main__":
    main()
