"""The Re 20 cylinder (Schäfer–Turek 2D-1) with scikit-fem: the peer of
benchmarks/bench_cylinder_peer.py. Runs in its own environment (benchmarks/peer/.venv,
``pip install scikit-fem numpy scipy``), never imported by voxrs.

Taylor–Hood P2/P1 on the isoparametric (curved) tri6 mesh that the voxrs example
builds (read from an .npz: nodes, tri6 cells), steady Navier–Stokes by Newton's
method from Stokes, each linear system by scipy's sparse direct solver (SuperLU).
Drag and lift from the consistent reaction (the momentum residual at the cylinder's
velocity dofs), the pressure difference from the P1 pressure at the two nodes.

    python skfem_cylinder.py mesh.npz   ->  one JSON line
"""

import json
import sys
import time

import meshio  # noqa: F401  (skfem.io needs it)
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, LinearForm, asm
from skfem.helpers import ddot, div, dot, grad, mul
from skfem.io.meshio import from_meshio

L, H, CX, CY, R = 2.2, 0.41, 0.2, 0.2, 0.05
UM, NU = 0.3, 1e-3
REF = {"drag": 5.57953523384, "lift": 0.010618948146, "dp": 0.11752016697}


def main(path):
    t0 = time.perf_counter()
    d = np.load(path)
    nodes, cells = d["nodes"], d["cells"]
    m = meshio.Mesh(np.column_stack([nodes, np.zeros(len(nodes))]), [("triangle6", cells)])
    mesh = from_meshio(m)
    ev = ElementVector(ElementTriP2())
    bu = Basis(mesh, ev, intorder=4)
    bp = Basis(mesh, ElementTriP1(), intorder=4)
    nu_, npr = bu.N, bp.N

    @BilinearForm
    def laplace(u, v, w):
        return NU * ddot(grad(u), grad(v))

    @BilinearForm
    def divergence(u, q, w):
        return q * div(u)

    @BilinearForm
    def convection_jac(du, v, w):
        u = w["u"]
        return dot(mul(grad(du), u) + mul(grad(u), du), v)

    @LinearForm
    def convection_res(v, w):
        u = w["u"]
        return dot(mul(grad(u), u), v)

    A = asm(laplace, bu)
    B = asm(divergence, bu, bp)
    # Dirichlet dofs: every boundary facet except the outlet.
    fac = mesh.facets_satisfying(lambda x: x[0] < L - 1e-9, boundaries_only=True)
    dofs = bu.get_dofs(fac)
    fixed = dofs.all()
    x_loc = bu.doflocs
    g = np.zeros(nu_)
    inlet = np.nonzero(x_loc[0] < 1e-9)[0]
    ux = dofs.nodal["u^1"].tolist() + dofs.facet["u^1"].tolist()
    ux = np.array([i for i in ux if i in set(inlet)], dtype=int)
    y = x_loc[1, ux]
    g[ux] = 4 * UM * y * (H - y) / H**2
    cyl_fac = mesh.facets_satisfying(
        lambda x: np.hypot(x[0] - CX, x[1] - CY) < R + 1e-3, boundaries_only=True
    )
    cyl = bu.get_dofs(cyl_fac)
    cyl_x = np.concatenate([cyl.nodal["u^1"], cyl.facet["u^1"]])
    cyl_y = np.concatenate([cyl.nodal["u^2"], cyl.facet["u^2"]])
    n = nu_ + npr
    free = np.setdiff1d(np.arange(n), fixed)
    x = np.zeros(n)
    x[:nu_] = g
    t_setup = time.perf_counter() - t0

    def residual(x):
        u, p = x[:nu_], x[nu_:]
        ru = A @ u + asm(convection_res, bu, u=bu.interpolate(u)) - B.T @ p
        rp = B @ u
        return np.concatenate([ru, rp])

    t1 = time.perf_counter()
    hist = []
    it = 0
    for it in range(30):
        r = residual(x)
        hist.append(float(np.linalg.norm(r[free])))
        if hist[-1] <= 1e-10 * hist[0] or (it > 0 and hist[-1] < 1e-13):
            break
        C = asm(convection_jac, bu, u=bu.interpolate(x[:nu_])) if it > 0 else 0 * A
        J = sp.bmat([[A + C, -B.T], [B, None]], format="csr")
        Jf = J[free][:, free]
        dx = np.zeros(n)
        dx[free] = spl.spsolve(Jf.tocsc(), -r[free])
        x += dx
    t_solve = time.perf_counter() - t1
    r = residual(x)
    # Force of the fluid on the cylinder: minus the momentum residual there.
    fx, fy = -r[cyl_x].sum(), -r[cyl_y].sum()
    scale = 0.5 * (2 * UM / 3) ** 2 * (2 * R)
    p = x[nu_:]
    xp = mesh.p
    front = np.argmin(np.hypot(xp[0] - (CX - R), xp[1] - CY))
    back = np.argmin(np.hypot(xp[0] - (CX + R), xp[1] - CY))
    out = {
        "code": f"scikit-fem {__import__('skfem').__version__} (P2/P1, SuperLU)",
        "n_dofs": int(n),
        "drag": fx / scale,
        "lift": fy / scale,
        "dp": float(p[front] - p[back]),
        "newton_iterations": it,
        "residual_history": hist,
        "setup_s": t_setup,
        "solve_s": t_solve,
    }
    for k, v in REF.items():
        out[k + "_error"] = abs(out[k] - v) / abs(v)
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
