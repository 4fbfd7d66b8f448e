"""Benchmark of the solid solver: one HHT-alpha step and a 10-mode modal analysis of a
~3000-element layered solid (4 regions, soft tissue, nu = 0.49).

Runs the Rust example ``bench_solid`` (timing breakdown: assembly, numeric LU, steps,
modal; see crates/fem/examples/bench_solid.rs) and the same problem through the Python
bindings (``voxrs.SolidModel``), and writes ``benchmarks/results/bench_solid.json``.

    python benchmarks/bench_solid.py
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def rust_breakdown() -> dict:
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "voxrs-fem", "--example", "bench_solid"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def layered_mesh():
    import voxrs

    layers = [(6.45e-3, 55), (1.5e-3, 20), (1.0e-3, 20), (0.05e-3, 5)]
    xs, col_region = [0.0], []
    for r, (w, n) in enumerate(layers):
        x0 = xs[-1]
        xs += [x0 + w * i / n for i in range(1, n + 1)]
        col_region += [r] * n
    xs = np.array(xs)
    ny, nx = 30, len(xs) - 1
    ys = np.linspace(0.0, 11e-3, ny + 1)
    X, Y = np.meshgrid(xs, ys)
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    idx = lambda i, j: j * (nx + 1) + i  # noqa: E731
    cells, regions = [], []
    for j in range(ny):
        for i in range(nx):
            cells.append([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)])
            regions.append(col_region[i])
    mesh = voxrs.Mesh(nodes, np.array(cells, dtype=np.int64), np.array(regions, dtype=np.int64))
    mesh = mesh.with_boundary_tag("lateral", lambda x, y: abs(x) < 1e-12)
    mesh = mesh.with_boundary_tag("medial", lambda x, y: abs(x - 9e-3) < 1e-12)
    return mesh


def python_timings() -> dict:
    import voxrs

    mesh = layered_mesh()

    def mat(e, a, b):
        return {
            "E": e,
            "nu": 0.49,
            "rho": 1040.0,
            "rayleigh_alpha": a,
            "rayleigh_beta": b,
            "model": "svk",
        }

    materials = {
        0: mat(65e3, 116.5279, 4e-4),
        1: mat(8e3, 116.5279, 4e-4),
        2: mat(2e3, 60.3776, 6e-4),
        3: mat(25e3, 116.5279, 4e-4),
    }
    t = time.perf_counter()
    model = voxrs.SolidModel(mesh, materials)
    model.fix("lateral", "xy")
    model.add_pressure("medial", 200.0)
    build = time.perf_counter() - t
    tr = model.transient(dt=1e-4, alpha=-0.1)
    steps, iters = [], []
    for _ in range(20):
        t = time.perf_counter()
        r = tr.step()
        steps.append(time.perf_counter() - t)
        iters.append(r["newton_iterations"])
    t = time.perf_counter()
    freqs, _ = model.modal(10)
    modal = time.perf_counter() - t
    return {
        "n_cells": mesh.n_cells,
        "model_build_s": build,
        "hht_first_step_s": steps[0],
        "hht_step_s_median": float(np.median(steps[1:])),
        "hht_newton_iterations": iters,
        "modal_10_modes_s": modal,
        "modal_freq_hz": [round(float(f), 3) for f in freqs],
    }


def main() -> int:
    result = {
        "benchmark": "bench_solid",
        "problem": "layered block 9 x 11 mm, 100 x 30 quads (F-bar), 4 regions (Table 2 E, "
        "nu 0.49, rho 1040, Rayleigh), clamped lateral side, 200 Pa follower "
        "pressure medially; HHT alpha = -0.1, dt = 1e-4 s",
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": sys.version.split()[0],
        },
        "rust_example": rust_breakdown(),
        "python_bindings": python_timings(),
    }
    out = ROOT / "benchmarks" / "results" / "bench_solid.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
