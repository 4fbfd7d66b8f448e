"""Where and how the air mesh is refused: runs a case from rest until the air-mesh motion
is refused (or for at most N steps), keeps the last accepted air mesh, and draws it beside
the reference mesh around the refused cell.

    python benchmarks/studies/mesh_refusal.py CASE OUT.png [--flow compressible]
        [--set table.key=value ...] [--steps 2000] [--coupling explicit]
        [--predictor linear] [--radius-mm 1.5]

With --record PATH.npz the reference and last accepted node positions, the cells and the
refused cell are kept. Boundary nodes are drawn blue, the refused cell red.
Used in benchmarks/studies/phonation_onset.md (seventh session).
"""

import argparse
import re
import time
from collections import Counter

import numpy as np
import voxrs
from voxrs.case import load_case, with_overrides


def boundary_nodes(cells):
    """Nodes on edges that belong to one cell only."""
    edges = Counter()
    for c in cells:
        c = c[c >= 0]
        for i in range(len(c)):
            edges[tuple(sorted((c[i], c[(i + 1) % len(c)])))] += 1
    return {n for e, k in edges.items() if k == 1 for n in e}


def draw(ref, last, cells, cell, radius, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bnd = boundary_nodes(cells)
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax, x, name in ((axes[0], ref, "reference"), (axes[1], last, "last accepted")):
        centre = x[cells[cell][cells[cell] >= 0]].mean(0)
        for i, c in enumerate(cells):
            p = x[c[c >= 0]]
            if np.abs(p.mean(0) - centre).max() > radius:
                continue
            p = np.vstack([p, p[:1]]) * 1e3
            ax.plot(
                p[:, 0], p[:, 1], "-", lw=1.2 if i == cell else 0.4, color="r" if i == cell else "k"
            )
        b = np.array([x[n] for n in bnd if np.abs(x[n] - centre).max() < radius])
        if len(b):
            ax.plot(b[:, 0] * 1e3, b[:, 1] * 1e3, "b.", ms=2)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_title(f"{name} (cell {cell} red)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("out", help="figure path (.png)")
    ap.add_argument("--record", default=None, metavar="PATH.npz")
    ap.add_argument("--flow", default="compressible")
    ap.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--coupling", default="explicit")
    ap.add_argument("--predictor", default="linear")
    ap.add_argument("--radius-mm", type=float, default=1.5)
    args = ap.parse_args()
    case = with_overrides(load_case(args.case), args.set)
    sim = voxrs.Simulation(case, flow=args.flow, coupling=args.coupling, predictor=args.predictor)
    air, _ = sim._sim.meshes()
    ref, cells = np.asarray(air.nodes), np.asarray(air.cells)
    last = sim._sim.fields()["air_nodes"].copy()
    start, error, cell = time.time(), None, None
    for k in range(args.steps):
        try:
            sim.step(1)
        except voxrs.MeshError as e:
            error = str(e)
            m = re.search(r"cell (\d+) would reach quality", error)
            cell = int(m.group(1)) if m else None
            break
        last = sim._sim.fields()["air_nodes"].copy()
        if k % 50 == 0:
            print(
                f"step {k}: t = {sim.time * 1e3:.2f} ms, glottal width "
                f"{sim._last('glottal_width_m') * 1e3:.3f} mm, rebases {sim.mesh_rebases}, "
                f"{time.time() - start:.0f} s",
                flush=True,
            )
    print(error or f"not refused in {args.steps} steps")
    if args.record:
        np.savez(args.record, ref=ref, last=last, cells=cells, cell=-1 if cell is None else cell)
    if cell is not None:
        title = (
            f"{case.name} {' '.join(args.set)}, {args.flow}: refused at t = {sim.time * 1e3:.2f} ms"
        )
        draw(ref, last, cells, cell, args.radius_mm * 1e-3, args.out, title)


if __name__ == "__main__":
    main()
