"""Benchmark of contact in the fold transient: the mean wall time of an HHT-alpha step
(dt = 1e-4 s, the paper's) of both [i:] folds of the shipped case, with and without the
medial contact pair, from the pre-adducted state under a constant subglottal-like
pressure on the fold surfaces. The steps of the two are timed in turn (one of each),
so that a load drifting over the run weighs on both alike. Writes
``benchmarks/results/bench_contact.json``.

    python benchmarks/bench_contact.py [--steps 40]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("epithelium", "slp", "ligament", "muscle")


def fold_model(case):
    """Both folds with the case's layer materials, lateral ends at the adduction."""
    import voxrs

    cfg = case.config
    mats = {}
    for rid, name in enumerate(LAYERS, start=1):
        m = cfg["materials"][name]
        mats[rid] = {
            "E": m["youngs_modulus_pa"],
            "nu": m["poisson_ratio"],
            "rho": m["density_kg_m3"],
            "rayleigh_alpha": m["rayleigh_alpha_per_s"],
            "rayleigh_beta": m["rayleigh_beta_s"],
            "model": cfg["materials"]["model"],
        }
    mesh = case.fold_mesh()
    model = voxrs.SolidModel(mesh, mats)
    d = cfg["adduction"]["lateral_displacement_mm"] * 1e-3
    x = mesh.nodes[:, 0]
    left_is_negative = x[mesh.node_sets["left_fold"]].mean() < 0
    s = 1.0 if left_is_negative else -1.0
    model.prescribe("left_clamped", "x", s * d)
    model.prescribe("right_clamped", "x", -s * d)
    model.fix("left_clamped", "y")
    model.fix("right_clamped", "y")
    return model, cfg


def timed_interleaved(transients, n):
    """Times ``n`` steps of each transient, one step of each in turn, so that a load
    that drifts over the run (a machine shared with other builds) weighs on all alike."""
    iters = [[] for _ in transients]
    times = [[] for _ in transients]
    for _ in range(n):
        for k, tr in enumerate(transients):
            t0 = time.perf_counter()
            rep = tr.step()
            times[k].append(time.perf_counter() - t0)
            iters[k].append(rep["newton_iterations"])
    return times, iters


def main() -> None:
    import voxrs
    from voxrs import contact

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument(
        "--pair",
        choices=("preadduction", "fresh"),
        default="preadduction",
        help="the pre-adduction's model and pair as handed on (default; the phonation "
        "model's pair: tangential penalty 0.1 of the normal), or a new Python pair "
        "(tangential penalty = normal) settled on the pre-adducted state by a static "
        "solve, the setup of the first runs",
    )
    args = ap.parse_args()
    case = voxrs.load_case(str(ROOT / "cases" / "vowel_i.toml"))
    t0 = time.perf_counter()
    pre = case.preadduction()
    t_pre = time.perf_counter() - t0
    cfg = case.config
    if args.pair == "preadduction":
        model, pair = pre["model"], pre["pair"]
        model.add_pressure("fold_surface", cfg["boundary"]["lung_pressure_pa"])
    else:
        model, cfg = fold_model(case)
        model.displacement = pre["displacement_m"]
        model.add_pressure("fold_surface", cfg["boundary"]["lung_pressure_pa"])
        # the pair of the pre-adduction: the fold surfaces within 2 mm of each other
        pair = voxrs.ContactPair(
            model,
            "left_fold_surface",
            "right_fold_surface",
            friction=cfg["boundary"]["contact_friction"],
            reach=2e-3,
        )
        # settle the pair on the pre-adducted state (its multipliers and friction
        # history; the multipliers of this static solve stay in the first time step)
        contact.static_solve(model, [pair])
    dt = cfg["time"]["step_s"]
    cases = (("without_contact", []), ("with_contact", [pair]))
    transients = []
    for _, pairs in cases:
        tr = (
            contact.transient(model, pairs, dt=dt, alpha=-0.05)
            if pairs
            else model.transient(dt=dt, alpha=-0.05)
        )
        tr.step()  # the first step pays the symbolic factorization
        transients.append(tr)
    all_times, all_iters = timed_interleaved(transients, args.steps)
    results = {}
    for (label, pairs), tr, times, iters in zip(cases, transients, all_times, all_iters):
        entry = {
            "mean_step_s": float(np.mean(times)),
            "median_step_s": float(np.median(times)),
            "mean_newton_iterations": float(np.mean(iters)),
            "mean_time_per_newton_iteration_s": float(np.sum(times) / max(1, np.sum(iters))),
        }
        if pairs:
            r = contact.transient_results(tr)
            entry["fold_surface_elements_in_contact_at_end"] = r["surfaces"][0]["contact_elements"]
            entry["max_penetration_m"] = r["max_penetration_m"]
        results[label] = entry
    ratios = np.asarray(all_times[1]) / np.asarray(all_times[0])
    w, c = results["without_contact"], results["with_contact"]
    out = {
        "benchmark": "fold transient step with/without medial contact (HHT alpha -0.05)",
        "case": case.name,
        "pair": args.pair,
        "dt_s": dt,
        "steps_timed": args.steps,
        "n_dofs": model.n_dofs,
        "preadduction_s": t_pre,
        "preadduction_newton_iterations": pre["newton_iterations"],
        **results,
        "extra_step_time_fraction": c["mean_step_s"] / w["mean_step_s"] - 1.0,
        "extra_step_time_fraction_median": c["median_step_s"] / w["median_step_s"] - 1.0,
        "step_time_ratio_of_neighbouring_steps_median": float(np.median(ratios)),
        "extra_time_per_newton_iteration_fraction": c["mean_time_per_newton_iteration_s"]
        / w["mean_time_per_newton_iteration_s"]
        - 1.0,
        "threads": voxrs.num_threads(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    path = ROOT / "benchmarks" / "results" / "bench_contact.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
