"""Benchmark of the flow solver on a channel of ~11 000 quads (the paper's fluid mesh size).

For both air models and each way of computing the Newton corrections
(`linear_solver`: "direct" = full Newton, LU factored every iteration;
"modified_newton" = stale LU factors reused across iterations and steps;
"gmres_stale_lu" = current Jacobian, GMRES preconditioned by stale LU factors), times
the steps of a pressure-driven channel flow starting from rest at dt = 1e-4 s:
assembly, factorization, solve, Newton iterations and factorizations per step, and the
whole step. Writes
benchmarks/results/bench_flow.json. Timings are measured inside Rust (StepReport).

    python benchmarks/bench_flow.py [--steps 20] [--warmup 5] [--nx 220 --ny 50]

Statistics (median, mean, max) are over the `--steps` steps after `--warmup` steps
(the start from rest: first factorization, the initial pressure wave); the JSON also
gives the total Newton iterations and LU factorizations of the timed steps, and
`host`: the host's memory speed before and after (`memory_probe`) and the share of CPU
time stolen by the hypervisor during the run, since timings on a shared host move with
both.

Every mode factors the Jacobian on two subdomains and their interface
(`split_factorization`, the default on this mesh with two threads); the defaults of
each model and full Newton run once more with one factorization, as the reference of
the same session. Each reuse mode runs with its LU factors in single precision (the Python default)
and in double precision (`factor_precision`); GMRES also without its initial guess
from the last two step increments (`gmres_guess_steps` 2, the default, or 0). All at
the library's default Newton tolerance (rtol = 1e-9, xtol = 1e-12) and predictor
(constant state). The MEAN step time amortises the refactorizations; the median hides
them. (Earlier studies of rtol = 1e-6, xtol = 1e-8 and the constant-rate predictor:
docs/flow.md.)
"""

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
import voxrs
from voxrs import flow


def cpu_times():
    """The aggregate line of /proc/stat (user, nice, system, idle, iowait, irq, softirq,
    steal ...) in clock ticks, or None where there is none."""
    try:
        with open("/proc/stat") as f:
            return [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None


def steal_fraction(before, after):
    """Share of the CPU time between two cpu_times() that the hypervisor gave to
    others (the `st` column of vmstat)."""
    if before is None or after is None or len(before) < 8:
        return None
    d = [a - b for a, b in zip(after, before)]
    total = sum(d[:8])
    return d[7] / total if total > 0 else None


def memory_probe():
    """How fast this host streams memory right now [GB/s], one thread: a sum over
    16 MB (cache-sized, like the factors of the benchmark) and over 256 MB (main memory),
    best of 5. On a shared host both move with the neighbours' load; the flow step,
    which streams ~60 MB per GMRES iteration, moves with them."""
    out = {}
    for label, mb in (("cache_16mb_gbs", 16), ("memory_256mb_gbs", 256)):
        a = np.ones(mb * 1_000_000 // 8)
        best = float("inf")
        for _ in range(5):
            t = time.perf_counter()
            a.sum()
            best = min(best, time.perf_counter() - t)
        out[label] = round(mb / 1e3 / best, 2)
    return out


def channel_conditions():
    return [
        flow.pressure("left", 10.0),
        flow.pressure("right", 0.0),
        flow.no_slip("top"),
        flow.no_slip("bottom"),
    ]


def run(
    mesh,
    conds,
    model,
    linear_solver,
    warmup,
    steps,
    dt,
    rtol=1e-9,
    xtol=1e-12,
    predictor="constant_state",
    factor_precision="single",
    gmres_guess_steps=2,
    split_factorization=True,
    rho_inf=None,
    factorization=None,
):
    t0 = time.perf_counter()
    # rho_inf, factorization and every option not named here at the library's default.
    extra = {} if rho_inf is None else {"rho_inf": rho_inf}
    if factorization is not None:
        extra["factorization"] = factorization
    sim = voxrs.FlowSimulation(
        mesh,
        conds,
        model=model,
        dt=dt,
        linear_solver=linear_solver,
        **extra,
        rtol=rtol,
        xtol=xtol,
        predictor=predictor,
        factor_precision=factor_precision,
        gmres_guess_steps=gmres_guess_steps,
        split_factorization=split_factorization,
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
    n_gmres = sum(r["gmres_iterations"] for r in rest)
    return {
        "model": model,
        "linear_solver": linear_solver,
        # Precision of the reused LU factors ("direct" always factors in double).
        "factor_precision": "double" if linear_solver == "direct" else factor_precision,
        "gmres_guess_steps": gmres_guess_steps if linear_solver == "gmres_stale_lu" else None,
        # Asked for, and whether the factorization really ran on two subdomains.
        "split_factorization": split_factorization,
        "factorization_is_split": sim.factorization_is_split,
        "factorization": sim.factorization,
        "newton_rtol": rtol,
        "newton_xtol": xtol,
        "predictor": predictor,
        "warmup_steps": warmup,
        "dt_s": dt,
        "rho_inf": sim.rho_inf,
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
        "gmres_iterations_per_step": stat("gmres_iterations"),
        "gmres_iterations_total": n_gmres,
        "newton_iterations_total": n_it,
        "factorizations_total": n_fact,
        "time_per_factorization_s": fact_time / n_fact if n_fact else None,
        # Direct and modified Newton: one back-substitution per iteration. GMRES mode:
        # solve_s holds the whole GMRES solves (one back-substitution and one
        # product per GMRES iteration).
        "time_per_back_substitution_s": (
            sum(r["solve_s"] for r in rest) / (n_gmres if n_gmres else n_it) if n_it else None
        ),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--nx", type=int, default=220)
    ap.add_argument("--ny", type=int, default=50)
    ap.add_argument(
        "--case",
        default=None,
        help="instead of the channel: the air mesh of this case file, driven from rest by "
        "its lung pressure at the inlet (p = 0 at the lips, no-slip walls and folds)",
    )
    ap.add_argument(
        "--defaults-only",
        action="store_true",
        help="only GMRES (compressible), modified Newton (incompressible; GMRES is the Python "
        "default of both models since the airway benchmark), single factors, and full Newton",
    )
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    results_dir = os.path.join(os.path.dirname(__file__), "results")
    if args.case:
        case = voxrs.load_case(args.case)
        mesh = case.air_mesh()
        lung = case.config["boundary"]["lung_pressure_pa"]
        lips = case.config["boundary"].get("lips_pressure_pa", 0.0)
        conds = [
            flow.pressure("inlet", lung),
            flow.pressure("outlet", lips),
            flow.no_slip("walls"),
            flow.no_slip("fold_interface"),
        ]
        mesh_info = {
            "case": args.case,
            "cells": mesh.n_cells,
            "nodes": mesh.n_nodes,
            "kind": "quad4",
            "lung_pressure_pa": lung,
        }
        out_path = args.out or os.path.join(results_dir, "bench_flow_airway.json")
    else:
        mesh = voxrs.Mesh.rectangle(args.nx, args.ny, size=(0.2, 0.02))
        conds = channel_conditions()
        mesh_info = {
            "cells": mesh.n_cells,
            "nodes": mesh.n_nodes,
            "kind": "quad4",
            "size_m": [0.2, 0.02],
        }
        out_path = args.out or os.path.join(results_dir, "bench_flow.json")
    host_before = memory_probe()
    ticks_before = cpu_times()
    t_start = time.time()
    results = []
    # Each mode with the reused factors in single precision (the Python default) and,
    # for the two reuse modes, in double precision, in the same session.
    # GMRES also without the initial guess from past increments (gmres_guess_steps = 0).
    # The default factorization on two subdomains (split) in every mode, and the
    # defaults of each model once more with one factorization, as the reference of
    # the same session.
    configs = [
        (m, ls, prec, guess, True)
        for m in ("compressible", "incompressible")
        for ls, prec, guess in (
            ("direct", "double", 0),
            ("modified_newton", "single", 0),
            ("modified_newton", "double", 0),
            ("gmres_stale_lu", "single", 2),
            ("gmres_stale_lu", "single", 0),
            ("gmres_stale_lu", "double", 2),
        )
    ]
    whole = [
        ("compressible", "direct", "double", 0, False),
        ("compressible", "gmres_stale_lu", "single", 2, False),
        ("incompressible", "direct", "double", 0, False),
        ("incompressible", "modified_newton", "single", 0, False),
    ]
    if args.defaults_only:
        configs = [(m, ls, prec, guess, True) for m, ls, prec, guess, _ in whole]
    configs += whole
    for model, ls, prec, guess, split in configs:
        r = run(
            mesh,
            conds,
            model,
            ls,
            args.warmup,
            args.steps,
            1e-4,
            factor_precision=prec,
            gmres_guess_steps=guess,
            split_factorization=split,
        )

        def ms(k, s="mean", r=r):
            return r[k][s] * 1e3

        print(
            f"{model:15s} {ls:16s} {prec:6s} guess {guess} "
            f"{'split' if r['factorization_is_split'] else 'whole'}: "
            f"step mean {ms('step_total_s'):7.1f} ms "
            f"(median {ms('step_total_s', 'median'):7.1f}, max {ms('step_total_s', 'max'):7.1f}), "
            f"{r['newton_iterations_per_step']['mean']:.2f} it, "
            f"{r['gmres_iterations_per_step']['mean']:.2f} GMRES it, "
            f"{r['factorizations_per_step']['mean']:.2f} LU/step; means: "
            f"assembly {ms('step_assembly_s'):.1f} ms, LU {ms('step_factorization_s'):.1f} ms, "
            f"solve {ms('step_solve_s'):.1f} ms"
        )
        results.append(r)
    out = {
        "benchmark": "bench_flow",
        "mesh": mesh_info,
        "unknowns": 3 * mesh.n_nodes,
        "threads": voxrs.num_threads(),
        "cpu_count": os.cpu_count(),
        "machine": platform.platform(),
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "target_s": "one compressible step at dt = 1e-4 s under 0.150 s on 2 cores (mean)",
        "host": {
            "memory_probe_before": host_before,
            "memory_probe_after": memory_probe(),
            "steal_fraction": steal_fraction(ticks_before, cpu_times()),
            "wall_s": round(time.time() - t_start, 1),
        },
        "results": results,
    }
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    with open(out_path, "w") as f:
        json.dump(out, f, indent=2)
    print("host:", out["host"])
    print("wrote", out_path)


if __name__ == "__main__":
    main()
