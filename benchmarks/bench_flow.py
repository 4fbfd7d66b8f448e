"""Benchmark of the flow solver on a channel of ~11 000 quads (the paper's fluid mesh size).

For both air models (and, for the compressible one, with and without reuse of the LU
factors across Newton iterations and steps), times the steps of a pressure-driven
channel flow starting from rest at dt = 1e-4 s: assembly, factorization, solve,
Newton iterations and factorizations per step, and the whole step. Writes
benchmarks/results/bench_flow.json. Timings are measured inside Rust (StepReport).

    python benchmarks/bench_flow.py [--steps 20] [--warmup 5] [--nx 220 --ny 50]

Statistics (median, mean, max) are over the `--steps` steps after `--warmup` steps
(the start from rest: first factorization, the initial pressure wave); the JSON also
gives the total Newton iterations and LU factorizations of the timed steps.

Configurations: Newton rtol = 1e-9 (the library default) and 1e-6 (residual reduced a
million-fold per step); predictor constant rate (default) or constant state; and a
"flow-scaled" increment test xtol = 1e-8 (update below 1e-8 of the largest velocity /
pressure; with LU reuse the contraction is <= 0.1 per iteration, so the remaining error
is ~1e-9 of the flow's scale, far below the O(dt^2) time error at dt = 1e-4 s).
"""

import argparse
import json
import os
import platform
import statistics
import time

import voxrs
from voxrs import flow


def run(mesh, model, reuse, warmup, steps, dt, rtol, xtol=1e-12, predictor="constant_state"):
    conds = [
        flow.pressure("left", 10.0),
        flow.pressure("right", 0.0),
        flow.no_slip("top"),
        flow.no_slip("bottom"),
    ]
    t0 = time.perf_counter()
    sim = voxrs.FlowSimulation(
        mesh,
        conds,
        model=model,
        dt=dt,
        rho_inf=1.0,
        reuse_factorization=reuse,
        rtol=rtol,
        xtol=xtol,
        predictor=predictor,
    )
    setup_s = time.perf_counter() - t0
    reports = []
    for _ in range(warmup + steps):
        reports.append(sim.step())
    first, rest = reports[0], reports[warmup:]

    def stat(key):
        vals = [r[key] for r in rest]
        return {"median": statistics.median(vals), "mean": statistics.fmean(vals), "max": max(vals)}

    n_fact = sum(r["factorizations"] for r in rest)
    fact_time = sum(r["factorization_s"] for r in rest)
    n_it = sum(r["iterations"] for r in rest)
    return {
        "model": model,
        "reuse_factorization": reuse,
        "newton_rtol": rtol,
        "newton_xtol": xtol,
        "predictor": predictor,
        "warmup_steps": warmup,
        "dt_s": dt,
        "setup_s (pattern, symbolic LU)": setup_s,
        "first_step": {
            k: first[k]
            for k in (
                "iterations",
                "factorizations",
                "assembly_s",
                "factorization_s",
                "solve_s",
                "total_s",
            )
        },
        "steps_timed": len(rest),
        "step_total_s": stat("total_s"),
        "step_assembly_s": stat("assembly_s"),
        "step_factorization_s": stat("factorization_s"),
        "step_solve_s": stat("solve_s"),
        "newton_iterations_per_step": stat("iterations"),
        "factorizations_per_step": stat("factorizations"),
        "newton_iterations_total": n_it,
        "factorizations_total": n_fact,
        "time_per_factorization_s": fact_time / n_fact if n_fact else None,
        "time_per_back_substitution_s": sum(r["solve_s"] for r in rest) / n_it if n_it else None,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--nx", type=int, default=220)
    ap.add_argument("--ny", type=int, default=50)
    ap.add_argument(
        "--out", default=os.path.join(os.path.dirname(__file__), "results", "bench_flow.json")
    )
    args = ap.parse_args()
    mesh = voxrs.Mesh.rectangle(args.nx, args.ny, size=(0.2, 0.02))
    results = []
    configs = [
        (m, True, rtol, 1e-12, pred)
        for m in ("compressible", "incompressible")
        for rtol in (1e-9, 1e-6)
        for pred in ("constant_rate", "constant_state")
    ]
    configs += [(m, True, 1e-9, 1e-8, "constant_state") for m in ("compressible", "incompressible")]
    configs += [
        (m, False, 1e-9, 1e-12, "constant_state") for m in ("compressible", "incompressible")
    ]
    for model, reuse, rtol, xtol, pred in configs:
        r = run(mesh, model, reuse, args.warmup, args.steps, 1e-4, rtol, xtol, pred)
        ms = {k: r[k]["median"] * 1e3 for k in ("step_total_s", "step_assembly_s")}
        ms["lu"] = r["step_factorization_s"]["median"] * 1e3
        ms["solve"] = r["step_solve_s"]["median"] * 1e3
        print(
            f"{model:15s} reuse={reuse!s:5s} rtol={rtol:.0e} xtol={xtol:.0e} {pred:14s}: "
            f"step {ms['step_total_s']:8.1f} ms, "
            f"{r['newton_iterations_per_step']['mean']:.1f} it, "
            f"{r['factorizations_per_step']['mean']:.2f} LU/step, "
            f"assembly {ms['step_assembly_s']:.1f} ms, LU {ms['lu']:.1f} ms, "
            f"solve {ms['solve']:.1f} ms"
        )
        results.append(r)
    out = {
        "benchmark": "bench_flow",
        "mesh": {
            "cells": mesh.n_cells,
            "nodes": mesh.n_nodes,
            "kind": "quad4",
            "size_m": [0.2, 0.02],
        },
        "unknowns": 3 * mesh.n_nodes,
        "threads": voxrs.num_threads(),
        "cpu_count": os.cpu_count(),
        "machine": platform.platform(),
        "target_s": "one compressible step at dt = 1e-4 s under 0.150 s on 2 cores",
        "results": results,
    }
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
