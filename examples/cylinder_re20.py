"""Steady flow past a cylinder at Re 20: the Schäfer–Turek benchmark 2D-1 from Python.

Channel 2.2 x 0.41 m, cylinder of diameter D = 0.1 m centred at (0.2, 0.2), parabolic
inflow of peak Um = 0.3 m/s (mean U = 0.2 m/s), rho = 1 kg/m^3, nu = 1e-3 m^2/s, so
Re = U D / nu = 20; no-slip walls and cylinder, zero traction at the outlet.
Reference values (Schäfer & Turek 1996; the digits of Nabh 1998 / John 2004):
drag coefficient 5.57953523384, lift coefficient 0.010618948146, pressure
difference p(0.15, 0.2) - p(0.25, 0.2) = 0.11752016697 Pa.

The mesh is built here with numpy: an O-grid of quads around the cylinder (graded
towards it) inside the square [0.05, 0.35]^2, and eight rectangular blocks filling
the rest of the channel. ``Mesh.to_quadratic(curved={"cylinder": project})`` then
puts the mid nodes on the circle; ``FlowSimulation.solve_steady()`` solves the steady
equations; the drag and lift come from the consistent wall forces
(``boundary_forces``), the pressure difference from two probes.

    python examples/cylinder_re20.py            # the coarse mesh (a few seconds)
    python examples/cylinder_re20.py --fine     # the mesh sequence of docs/cfd.md
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import voxrs
from voxrs.flow import no_slip, pressure, velocity

L, H = 2.2, 0.41
CENTER = (0.2, 0.2)
R = 0.05
UM, NU, RHO = 0.3, 1e-3, 1.0
U_MEAN = 2.0 * UM / 3.0
REFERENCE = {"drag": 5.57953523384, "lift": 0.010618948146, "dp": 0.11752016697}


def _graded(n: int, ratio: float) -> np.ndarray:
    """n + 1 points on [0, 1], each cell `ratio` times the one before it."""
    if abs(ratio - 1.0) < 1e-12:
        return np.linspace(0.0, 1.0, n + 1)
    w = ratio ** np.arange(n)
    return np.concatenate([[0.0], np.cumsum(w) / w.sum()])


def build_mesh(level: int = 1, kind: str = "quad9", curved: bool = True) -> voxrs.Mesh:
    """The channel mesh at refinement ``level`` (1, 2, 3, ...: the cell size is
    proportional to 1/level), ``kind`` "quad9" or "tri6" (each quad split into two
    triangles), with the mid nodes of the cylinder on the circle (``curved``) or on
    the straight chords. Tags: inlet, outlet, walls, cylinder."""
    nt = 4 * level  # cells along each side of the square around the cylinder
    nr = 4 * level  # cells from the cylinder to the square
    a = 0.15  # half side of the square
    cx, cy = CENTER
    # Points along the square's sides, uniform; the matching circle points at the
    # same angle parameter (45 degrees per half side).
    s = np.linspace(-1.0, 1.0, nt + 1)
    rad = _graded(nr, 1.15 ** (1.0 / level))
    pts: list[tuple[float, float]] = []
    quads: list[list[int]] = []

    def add(x: float, y: float) -> int:
        pts.append((x, y))
        return len(pts) - 1

    # O-grid: four sides, each a structured block (nt x nr).
    for side in range(4):
        ang0 = np.pi + side * np.pi / 2  # left side first (angle 180 deg), then bottom...
        idx = np.zeros((nt + 1, nr + 1), dtype=int)
        n = np.array([np.cos(ang0), np.sin(ang0)])  # outward normal of the side
        tg = np.array([-n[1], n[0]])  # counter-clockwise tangent
        for i, si in enumerate(s):
            th = ang0 + si * np.pi / 4
            sq = a * (n + si * tg)  # uniform along the side
            ci = R * np.array([np.cos(th), np.sin(th)])  # uniform in angle
            for j, t in enumerate(rad):
                p = ci + t * (sq - ci)
                idx[i, j] = add(cx + p[0], cy + p[1])
        for i in range(nt):
            for j in range(nr):
                # counter-clockwise: increasing angle is i, increasing radius j
                quads.append([idx[i, j], idx[i, j + 1], idx[i + 1, j + 1], idx[i + 1, j]])
    # Outer blocks: x columns [0, 0.05], [0.05, 0.35], [0.35, 2.2]; y rows [0, 0.05],
    # [0.05, 0.35], [0.35, 0.41].
    h_sq = 2 * a / nt
    nx_left = max(1, round(0.05 / h_sq))
    ny_bottom = max(1, round(0.05 / h_sq))
    ny_top = max(1, round(0.06 / h_sq))
    nx_right = 12 * level
    xs = [
        np.linspace(0.0, 0.05, nx_left + 1),
        np.linspace(0.05, 0.35, nt + 1),
        0.35 + (L - 0.35) * _graded(nx_right, 1.08 ** (1.0 / level)),
    ]
    ys = [
        np.linspace(0.0, 0.05, ny_bottom + 1),
        np.linspace(0.05, 0.35, nt + 1),
        np.linspace(0.35, H, ny_top + 1),
    ]
    for bi in range(3):
        for bj in range(3):
            if bi == 1 and bj == 1:
                continue
            X, Y = xs[bi], ys[bj]
            idx = np.array([[add(x, y) for y in Y] for x in X])
            for i in range(len(X) - 1):
                for j in range(len(Y) - 1):
                    quads.append([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]])
    # Merge coincident nodes (block interfaces).
    xy = np.array(pts)
    key = np.round(xy / 1e-9).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    nodes = xy[first]
    cells = inverse.reshape(-1)[np.array(quads)]
    if kind == "tri6":
        cells = np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]]])
    elif kind != "quad9":
        raise voxrs.InputError(f"build_mesh: kind {kind!r}; allowed: 'quad9', 'tri6'")
    mesh = voxrs.Mesh(nodes, cells)
    eps = 1e-9
    mesh = mesh.with_boundary_tag("inlet", lambda x, y: x < eps)
    mesh = mesh.with_boundary_tag("outlet", lambda x, y: x > L - eps)
    mesh = mesh.with_boundary_tag("walls", lambda x, y: y < eps or y > H - eps)
    mesh = mesh.with_boundary_tag("cylinder", lambda x, y: np.hypot(x - cx, y - cy) < R + 0.01)

    def on_circle(x: float, y: float) -> tuple[float, float]:
        d = np.hypot(x - cx, y - cy)
        return cx + R * (x - cx) / d, cy + R * (y - cy) / d

    return mesh.to_quadratic(curved={"cylinder": on_circle} if curved else None)


def run(level: int = 1, kind: str = "quad9", curved: bool = True, **options) -> dict:
    """Solves the benchmark on ``build_mesh(level, kind, curved)``; returns the drag
    and lift coefficients, the pressure difference, their relative errors, the
    unknowns, the Newton iterations and the wall times [s]. ``options`` go to
    ``FlowSimulation`` (e.g. ``lsic=0.0`` for a study)."""
    t0 = time.perf_counter()
    mesh = build_mesh(level, kind, curved)
    t_mesh = time.perf_counter() - t0
    conditions = [
        velocity("inlet", UM, 0.0, profile="parabolic"),
        no_slip("walls"),
        no_slip("cylinder"),
        pressure("outlet", 0.0),
    ]
    sim = voxrs.FlowSimulation(
        mesh,
        conditions,
        model="incompressible",
        air={"density_kg_m3": RHO, "viscosity_pa_s": RHO * NU},
        reuse_factorization=False,
        **options,
    )
    t1 = time.perf_counter()
    rep = sim.solve_steady()
    t_solve = time.perf_counter() - t1
    f = np.asarray(sim.boundary_forces("cylinder")).sum(axis=0)
    scale = 0.5 * RHO * U_MEAN**2 * (2 * R)
    drag, lift = f[0] / scale, f[1] / scale
    dp = sim.probe(CENTER[0] - R, CENTER[1])[2] - sim.probe(CENTER[0] + R, CENTER[1])[2]
    out = {
        "kind": kind,
        "level": level,
        "n_dofs": sim.n_dofs,
        "drag": drag,
        "lift": lift,
        "dp": dp,
        "iterations": rep["iterations"],
        "residual_history": rep["residual_history"],
        "mesh_s": t_mesh,
        "solve_s": t_solve,
    }
    for k, ref in REFERENCE.items():
        out[f"{k}_error"] = abs(out[k] - ref) / abs(ref)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fine", action="store_true", help="the mesh sequence of docs/cfd.md")
    ap.add_argument("--kind", default=None, help="quad9 or tri6 (default: both)")
    args = ap.parse_args()
    levels = [1, 2, 3, 4] if args.fine else [1]
    kinds = [args.kind] if args.kind else ["quad9", "tri6"]
    print(
        "kind   level  unknowns  drag           lift           dp             "
        "err drag  err lift  err dp    Newton  solve [s]"
    )
    for kind in kinds:
        for level in levels:
            r = run(level, kind)
            print(
                f"{kind:6s} {level:5d} {r['n_dofs']:9d}  {r['drag']:.10f}  {r['lift']:.10f}  "
                f"{r['dp']:.10f}  {r['drag_error']:.2e}  {r['lift_error']:.2e}  "
                f"{r['dp_error']:.2e}  {r['iterations']:6d}  {r['solve_s']:.2f}"
            )


if __name__ == "__main__":
    main()
