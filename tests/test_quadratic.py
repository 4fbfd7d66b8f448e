"""Quadratic meshes from Python: to_quadratic, plotting, and Poiseuille flow on a
distorted quad9/tri6 channel (round-off exact in Rust, tests/quadratic.rs)."""

import numpy as np
import pytest
import voxrs
from voxrs import flow
from voxrs.plotting import plot_mesh

L, H, DP = 4e-3, 1e-3, 0.01
MU = 1.81351e-5


def distorted_channel(kind, nx=8, ny=4, fraction=0.25, seed=7):
    """A linear channel with random interior distortion, made quadratic."""
    lin = voxrs.Mesh.rectangle(nx, ny, size=(L, H), kind=kind)
    xy = np.array(lin.nodes)
    interior = np.ones(lin.n_nodes, bool)
    for t in ("left", "right", "bottom", "top"):
        interior[lin.tag_nodes(t)] = False
    rng = np.random.default_rng(seed)
    h = min(L / nx, H / ny)
    xy[interior] += fraction * h * rng.uniform(-1, 1, (interior.sum(), 2))
    moved = voxrs.Mesh(xy, np.array(lin.cells))
    sides = {
        "left": lambda x, y: abs(x) < 1e-12,
        "right": lambda x, y: abs(x - L) < 1e-12,
        "bottom": lambda x, y: abs(y) < 1e-12,
        "top": lambda x, y: abs(y - H) < 1e-12,
    }
    for t, pred in sides.items():
        moved = moved.with_boundary_tag(t, pred)
    return moved.to_quadratic()


@pytest.mark.parametrize("kind,vtk,corners", [("quad", 28, 4), ("tri", 22, 3)])
def test_to_quadratic_adds_shared_mid_nodes_and_keeps_tags(kind, vtk, corners):
    lin = voxrs.Mesh.rectangle(4, 3, size=(2.0, 1.0), kind=kind)
    q = lin.to_quadratic()
    assert set(np.asarray(q.cell_types)) == {vtk}
    assert np.array_equal(np.asarray(q.nodes)[: lin.n_nodes], np.asarray(lin.nodes))
    assert np.array_equal(np.asarray(q.cells)[:, :corners], np.asarray(lin.cells)[:, :corners])
    assert q.area() == pytest.approx(2.0, abs=1e-13)
    # Tags keep their corner edges; their nodes now include one mid node per edge.
    for t in ("left", "right", "bottom", "top"):
        assert np.array_equal(q.tags[t], lin.tags[t])
        assert len(q.tag_nodes(t)) == 2 * len(lin.tags[t]) + 1
    r = voxrs.Mesh.rectangle(4, 3, size=(2.0, 1.0), kind=kind + ("9" if kind == "quad" else "6"))
    assert np.array_equal(np.asarray(r.cells), np.asarray(q.cells))
    with pytest.raises(voxrs.MeshError, match="already quadratic"):
        q.to_quadratic()
    # Round trip through the constructor (6 or 9 columns).
    again = voxrs.Mesh(np.asarray(q.nodes), np.asarray(q.cells))
    assert again.area() == pytest.approx(q.area(), abs=1e-14)


def test_plot_mesh_draws_quadratic_cells_by_their_corners(tmp_path):
    q = voxrs.Mesh.rectangle(3, 2, kind="tri").to_quadratic()
    out = tmp_path / "mesh.png"
    plot_mesh(q, path=str(out))
    assert out.exists() and out.stat().st_size > 1000


@pytest.mark.parametrize("kind", ["quad", "tri"])
def test_poiseuille_on_a_distorted_quadratic_channel_is_exact(kind):
    mesh = distorted_channel(kind)
    conds = [
        flow.pressure("left", DP),
        flow.pressure("right", 0.0),
        flow.no_slip("top"),
        flow.no_slip("bottom"),
    ]
    # atol = 0: the residual of this flow is of order dp H = 1e-5 N/m, and the default
    # absolute tolerance 1e-14 stops Newton at 1.7e-9 of u_max (measured).
    sim = voxrs.FlowSimulation(mesh, conds, model="incompressible", dt=1.0, rho_inf=0.0, atol=0.0)
    sim.step(12)
    g = DP / L
    umax = g * H * H / (8 * MU)
    xy = np.asarray(mesh.nodes)
    u = g / (2 * MU) * xy[:, 1] * (H - xy[:, 1])
    v = np.asarray(sim.velocity)
    p = np.asarray(sim.pressure)
    ev = max(np.abs(v[:, 0] - u).max(), np.abs(v[:, 1]).max()) / umax
    ep = np.abs(p - DP * (1 - xy[:, 0] / L)).max() / DP
    assert ev < 1e-12 and ep < 1e-12, (ev, ep)
    vx, _, pp = sim.probe(0.37 * L, 0.61 * H)
    y = 0.61 * H
    assert vx == pytest.approx(g / (2 * MU) * y * (H - y), rel=1e-12)
    assert pp == pytest.approx(DP * (1 - 0.37), rel=1e-12)
    with pytest.raises(voxrs.InputError, match="atol"):
        voxrs.FlowSimulation(mesh, conds, atol=-1.0)
