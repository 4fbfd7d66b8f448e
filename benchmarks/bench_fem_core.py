"""Benchmark of the FE core on the paper's fluid-mesh size.

A channel of 220 x 50 = 11 000 quads with 3 unknowns per node (33 813 dofs): the
times of the pattern build, one parallel assembly, the symbolic LU, one numeric LU
refactorization and one solve (faer, through voxrs), and, on the same matrix in the
same run, scipy's SuperLU (``splu``: ordering + factorization) and its solve.

    python benchmarks/bench_fem_core.py [--nx 220 --ny 50 --repeats 3]

Writes ``benchmarks/results/bench_fem_core.json``; the key ``speedup_vs_superlu`` is
(SuperLU factor + solve) / (faer refactor + solve).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=220)
    ap.add_argument("--ny", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_fem_core.json"))
    args = ap.parse_args()

    import scipy
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    import voxrs
    from voxrs import _core

    timings, col_ptr, row_idx, values, rhs = _core.bench_fem_core(args.nx, args.ny, args.repeats)
    n = len(rhs)
    a = sp.csc_matrix((values, row_idx, col_ptr), shape=(n, n))

    best_factor = best_solve = float("inf")
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        lu = spla.splu(a)  # default: COLAMD column ordering, as faer's LU
        t1 = time.perf_counter()
        x = lu.solve(rhs)
        t2 = time.perf_counter()
        best_factor = min(best_factor, t1 - t0)
        best_solve = min(best_solve, t2 - t1)
    superlu_residual = float(np.linalg.norm(a @ x - rhs) / np.linalg.norm(rhs))

    faer_total = timings["refactor_lu_s"] + timings["solve_s"]
    superlu_total = best_factor + best_solve
    result = {
        "benchmark": "fem_core_fluid_like_system",
        "description": "11 000-quad channel, 3 unknowns per node; best of repeats",
        **timings,
        "superlu_factor_s": best_factor,
        "superlu_solve_s": best_solve,
        "superlu_relative_residual": superlu_residual,
        "speedup_vs_superlu": superlu_total / faer_total,
        "repeats": args.repeats,
        "voxrs_version": voxrs.__version__,
        "scipy_version": scipy.__version__,
        "numpy_version": np.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
