"""The lid-driven cavity at Re 100, steady, from Python.

Unit square, lid velocity (1, 0) on the top side (the two lid corners belong to the
no-slip side walls), density 1, viscosity 0.01, so Re = 100; an enclosed flow, so the
pressure is fixed at the bottom-left corner (``fix_pressure``). Solved by
``FlowSimulation.solve_steady()`` from rest on structured quad9 or tri6 meshes, and
compared with the u-velocity along the vertical centre line of Ghia, Ghia & Shin
(J. Comput. Phys. 48 (1982) 387, Table I, Re = 100; their values carry 5 digits and
come from a 129 x 129 finite-difference grid, so differences below about 1e-3 are
within their accuracy).

    python examples/cavity_re100.py            # the coarse mesh (about a second)
    python examples/cavity_re100.py --fine     # the mesh sequence of docs/cfd.md
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import voxrs
from voxrs.flow import no_slip, velocity

# Ghia et al. (1982), Table I: u along x = 0.5 at Re = 100.
GHIA_Y = np.array(
    [1.0, 0.9766, 0.9688, 0.9609, 0.9531, 0.8516, 0.7344, 0.6172, 0.5, 0.4531,
     0.2813, 0.1719, 0.1016, 0.0703, 0.0625, 0.0547, 0.0]
)  # fmt: skip
GHIA_U = np.array(
    [1.0, 0.84123, 0.78871, 0.73722, 0.68717, 0.23151, 0.00332, -0.13641, -0.20581,
     -0.21090, -0.15662, -0.10150, -0.06434, -0.04775, -0.04192, -0.03717, 0.0]
)  # fmt: skip


def run(n: int = 8, kind: str = "quad9") -> dict:
    """The cavity on n x n cells of ``kind`` ("quad9" or "tri6"); returns the Newton
    iterations, the largest difference from Ghia's centre-line u (interior points),
    the centre-line minimum of u, the unknowns and the wall time [s]."""
    mesh = voxrs.Mesh.rectangle(n, n, kind=kind)
    sim = voxrs.FlowSimulation(
        mesh,
        [velocity("top", 1.0, 0.0), no_slip("left"), no_slip("right"), no_slip("bottom")],
        model="incompressible",
        air={"density_kg_m3": 1.0, "viscosity_pa_s": 0.01},
        reuse_factorization=False,
        fix_pressure=((0.0, 0.0), 0.0),
    )
    t0 = time.perf_counter()
    rep = sim.solve_steady()
    wall = time.perf_counter() - t0
    u = np.array([sim.probe(0.5, y)[0] for y in GHIA_Y[1:-1]])
    ys = np.linspace(0.0, 1.0, 401)
    line = np.array([sim.probe(0.5, y)[0] for y in ys])
    return {
        "kind": kind,
        "n": n,
        "n_dofs": sim.n_dofs,
        "iterations": rep["iterations"],
        "residual_history": rep["residual_history"],
        "max_diff_ghia": float(np.max(np.abs(u - GHIA_U[1:-1]))),
        "u_min": float(line.min()),
        "y_u_min": float(ys[line.argmin()]),
        "solve_s": wall,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fine", action="store_true", help="the mesh sequence of docs/cfd.md")
    args = ap.parse_args()
    sizes = [8, 16, 32, 64] if args.fine else [8]
    print("kind   cells  unknowns  Newton  max |u - Ghia|  u_min      at y    solve [s]")
    for kind in ("quad9", "tri6"):
        for n in sizes:
            r = run(n, kind)
            print(
                f"{kind:6s} {n:5d} {r['n_dofs']:9d}  {r['iterations']:6d}  "
                f"{r['max_diff_ghia']:.2e}        {r['u_min']:.6f}  {r['y_u_min']:.4f}  "
                f"{r['solve_s']:.2f}"
            )


if __name__ == "__main__":
    main()
