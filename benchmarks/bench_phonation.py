"""Benchmark of the phonation domain: meshing the whole model and the modal analysis
of the shipped [i:] case (fold natural frequencies and tract formants), as
``voxrs modal`` runs them. Writes benchmarks/results/bench_phonation.json.

Usage: python benchmarks/bench_phonation.py [--threads 2] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def timed(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--case", default=str(ROOT / "cases" / "vowel_i.toml"))
    ap.add_argument(
        "--build",
        default="dev",
        help="how the extension was built, recorded in the JSON (dev: maturin develop; release)",
    )
    args = ap.parse_args()
    import voxrs
    from voxrs import _core

    voxrs.set_num_threads(args.threads)
    data = _core.CaseData.load(args.case)
    mesh_med, mesh_min, meshes = timed(lambda: _core.build_phonation_meshes(data), args.repeat)
    nf, nt = data.modal_counts
    fold_med, fold_min, fold_hz = timed(
        lambda: _core.fold_frequencies(meshes["left_fold"], data, nf), args.repeat
    )
    tract_med, tract_min, tract_hz = timed(
        lambda: _core.tract_formants(meshes["air"], data, nt), args.repeat
    )

    def cli():
        env = dict(os.environ, RAYON_NUM_THREADS=str(args.threads))
        subprocess.run(
            [sys.executable, "-m", "voxrs.cli", "modal", args.case, "--json"],
            check=True,
            capture_output=True,
            env=env,
        )

    cli_med, cli_min, _ = timed(cli, max(1, args.repeat // 2))
    result = {
        "benchmark": "bench_phonation",
        "case": pathlib.Path(args.case).name,
        "threads": voxrs.num_threads(),
        "build_profile": args.build,
        "machine": {"python": platform.python_version(), "cpu_count": os.cpu_count()},
        "cells": {
            "folds": meshes["folds"].n_cells,
            "fold_one": meshes["left_fold"].n_cells,
            "air": meshes["air"].n_cells,
        },
        "mesh_generation_s": {"median": mesh_med, "min": mesh_min},
        "fold_modal_s": {"median": fold_med, "min": fold_min},
        "tract_modal_s": {"median": tract_med, "min": tract_min},
        "modal_total_s": {"median": fold_med + tract_med},
        "voxrs_modal_cli_s": {"median": cli_med, "min": cli_min},
        "fold_hz": list(fold_hz),
        "tract_hz": list(tract_hz),
        "target_s": 2.0,
    }
    out = ROOT / "benchmarks" / "results" / "bench_phonation.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
