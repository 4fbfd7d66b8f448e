"""The flow solver as a CFD tool (issue 14): steady solves, Newton at the round-off
floor, a fixed pressure level, curved quadratic boundaries, node moves, Gmsh
second-order meshes, and the two benchmark examples at their coarse sizes."""

import sys
from pathlib import Path

import numpy as np
import pytest
import voxrs
from voxrs.flow import no_slip, velocity

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "examples"))

import cavity_re100  # noqa: E402
import cylinder_re20  # noqa: E402


def cavity(n=8, kind="quad9", **kw):
    mesh = voxrs.Mesh.rectangle(n, n, kind=kind)
    bcs = [velocity("top", 1.0, 0.0), no_slip("left"), no_slip("right"), no_slip("bottom")]
    kw.setdefault("reuse_factorization", False)
    return mesh, voxrs.FlowSimulation(
        mesh,
        bcs,
        model="incompressible",
        air={"density_kg_m3": 1.0, "viscosity_pa_s": 0.01},
        **kw,
    )


def test_cavity_with_atol_zero_from_a_converged_state_takes_one_iteration():
    # The issue's case: enclosed (pressure level free), atol = 0, steps of 1000 s.
    _, sim = cavity(dt=1e3, rho_inf=0.0, atol=0.0, max_iterations=30, max_step_cuts=0)
    first = sim.step()["residual_history"][0]
    for _ in range(40):
        rep = sim.step()
        if rep["residual_history"][0] < 1e-8 * first:
            break
    else:
        pytest.fail("no steady state in 40 steps")
    rep = sim.step()
    print(rep["iterations"], rep["residual_history"], rep["residual_floor"])
    assert rep["iterations"] <= 1
    assert rep["residual_floor"] > 0.0
    # with the floor test off the same march fails once the steps start near the
    # floor (the control: measured at t = 1.6e4 s, 16 steps in)
    _, off = cavity(
        dt=1e3, rho_inf=0.0, atol=0.0, max_iterations=30, max_step_cuts=0, round_off_factor=0.0
    )
    with pytest.raises(voxrs.ConvergenceError, match="no convergence in 30"):
        for _ in range(42):
            off.step()


def test_steady_solve_reports_quadratic_convergence_and_matches_the_time_march():
    mesh, sim = cavity(fix_pressure=((0.0, 0.0), 0.0))
    rep = sim.solve_steady()
    h = np.array(rep["residual_history"]) / rep["residual_history"][0]
    print(rep["iterations"], h)
    assert rep["iterations"] <= 10 and len(h) == rep["iterations"] + 1
    assert set(rep) >= {"iterations", "residual_history", "backtracks", "total_s"}
    _, march = cavity(fix_pressure=(0, 0.0), dt=1e4, rho_inf=0.0, atol=0.0, max_iterations=30)
    for _ in range(60):
        if march.step()["residual_history"][0] < 1e-11:
            break
    v, w = np.asarray(sim.velocity), np.asarray(march.velocity)
    assert np.abs(v - w).max() < 1e-6 * np.abs(v).max()
    assert sim.pressure[0] == 0.0


def test_fix_pressure_sets_the_level_and_rejects_bad_input():
    mesh, sim = cavity(fix_pressure=(5, 2.5))
    sim.solve_steady()
    assert sim.pressure[5] == 2.5
    sim.fix_pressure((1.0, 1.0), -1.0)  # the node at the top-right corner
    sim.solve_steady()
    corner = int(np.argmin(np.hypot(mesh.nodes[:, 0] - 1, mesh.nodes[:, 1] - 1)))
    assert sim.pressure[corner] == -1.0
    for bad in [(mesh.n_nodes, 0.0), ("a", 0.0), (0, float("nan")), 3]:
        with pytest.raises(voxrs.InputError, match="fix_pressure"):
            cavity(fix_pressure=bad)
    with pytest.raises(voxrs.InputError):
        sim.fix_pressure(0, "high")
    with pytest.raises(voxrs.InputError, match="fix_pressure"):
        sim.fix_pressure(-1, 0.0)
    sim.fix_pressure(None)  # removed: the level is free again (a time step still runs)
    sim.step()


def test_steady_solve_failure_raises_and_keeps_the_state():
    _, sim = cavity(fix_pressure=(0, 0.0))
    with pytest.raises(voxrs.ConvergenceError, match="steady solve"):
        sim.solve_steady(max_iterations=1, rtol=1e-12)
    assert np.abs(np.asarray(sim.velocity)).max() == 0.0
    with pytest.raises(voxrs.InputError, match="rtol"):
        sim.solve_steady(rtol=-1.0)


def test_curved_to_quadratic_puts_the_mid_nodes_on_the_circle():
    mesh = cylinder_re20.build_mesh(1, "quad9")
    cx, cy = cylinder_re20.CENTER
    nodes = mesh.tag_nodes("cylinder")
    d = np.hypot(mesh.nodes[nodes, 0] - cx, mesh.nodes[nodes, 1] - cy)
    assert np.abs(d - cylinder_re20.R).max() < 1e-15
    # straight chords: the mid nodes lie inside the circle
    straight = cylinder_re20.build_mesh(1, "quad9", curved=False)
    d = np.hypot(straight.nodes[nodes, 0] - cx, straight.nodes[nodes, 1] - cy)
    assert d.min() < cylinder_re20.R * (1 - 1e-3)
    # the quad9 centres of the cells on the cylinder moved with them (Gordon-Hall)
    # the area of the fluid (isoparametric det J): the hole's area error falls as h^4
    # when curved, h^2 on chords (measured 4.9e-5, 3.1e-6, 1.9e-7 at levels 1, 2, 4
    # against 2.6e-2, 6.4e-3, 1.6e-3)
    hole = np.pi * cylinder_re20.R**2
    exact = cylinder_re20.L * cylinder_re20.H - hole
    e1 = abs(mesh.area() - exact) / hole
    e2 = abs(cylinder_re20.build_mesh(2, "quad9").area() - exact) / hole
    assert e2 < e1 / 12 and e1 < 1e-4
    assert abs(straight.area() - exact) / hole > 1e-2


def test_curving_refuses_folded_cells_and_bad_projections():
    m = voxrs.Mesh.rectangle(2, 2, kind="quad").to_quadratic()
    with pytest.raises(voxrs.MeshError, match="cell"):
        m.curve_boundary("top", lambda x, y: (x, y - 0.9))
    with pytest.raises(voxrs.InputError, match="two numbers"):
        m.curve_boundary("top", lambda x, y: "up")
    with pytest.raises(voxrs.InputError, match="callable"):
        m.curve_boundary("top", 3.0)
    with pytest.raises(voxrs.MeshError, match="quadratic"):
        voxrs.Mesh.rectangle(2, 2).curve_boundary("top", lambda x, y: (x, y))
    bent = m.curve_boundary("top", lambda x, y: (x, 1.0 + 0.05 * np.sin(2 * np.pi * x)))
    top = bent.tag_nodes("top")
    xy = bent.nodes[top]
    assert np.allclose(xy[:, 1], 1.0 + 0.05 * np.sin(2 * np.pi * xy[:, 0]), atol=1e-15)


def test_with_nodes_moves_nodes_and_refuses_inverted_cells():
    m = voxrs.Mesh.rectangle(2, 2)
    xy = np.array(m.nodes)
    xy[:, 0] *= 2.0
    assert np.allclose(m.with_nodes(xy).nodes, xy)
    xy = np.array(m.nodes)
    centre = int(np.argmin(np.hypot(xy[:, 0] - 0.5, xy[:, 1] - 0.5)))
    xy[centre] = (1.4, 0.5)
    with pytest.raises(voxrs.MeshError, match="cell"):
        m.with_nodes(xy)
    with pytest.raises(voxrs.InputError, match="n_nodes, 2"):
        m.with_nodes(xy[:, :1])


@pytest.mark.parametrize("kind", ["quad9", "tri6"])
def test_read_gmsh_second_order_cells(tmp_path, kind):
    meshio = pytest.importorskip("meshio")
    src = voxrs.Mesh.rectangle(2, 2, kind=kind)
    # bend the top edge's mid nodes so that the file holds a curved boundary
    src = src.curve_boundary("top", lambda x, y: (x, 1.0 + 0.1 * np.sin(2 * np.pi * x)))
    width = 9 if kind == "quad9" else 6
    cells = np.asarray(src.cells)[:, :width]
    # the top edge as line3 cells: corners, then the mid node
    top = []
    for c in cells:
        edges = (
            [(0, 1, 4), (1, 2, 5), (2, 3, 6), (3, 0, 7)]
            if width == 9
            else [(0, 1, 3), (1, 2, 4), (2, 0, 5)]
        )
        for a, b, m in edges:
            if src.nodes[c[a], 1] == 1.0 and src.nodes[c[b], 1] == 1.0:
                top.append([c[a], c[b], c[m]])
    pts = np.column_stack([src.nodes, np.zeros(src.n_nodes)])
    name = "quad9" if kind == "quad9" else "triangle6"
    out = meshio.Mesh(
        pts,
        [(name, cells), ("line3", np.array(top))],
        cell_data={
            "gmsh:physical": [np.full(len(cells), 1), np.full(len(top), 2)],
            "gmsh:geometrical": [np.full(len(cells), 1), np.full(len(top), 2)],
        },
        field_data={"air": np.array([1, 2]), "lid": np.array([2, 1])},
    )
    path = tmp_path / "m.msh"
    meshio.write(path, out, file_format="gmsh22", binary=False)
    m = voxrs.read_gmsh(str(path))
    assert m.n_nodes == src.n_nodes and m.n_cells == src.n_cells
    assert set(np.asarray(m.cell_types)) == set(np.asarray(src.cell_types))
    lid = m.tag_nodes("lid")
    assert len(lid) == len(src.tag_nodes("top"))
    y = m.nodes[lid]
    assert np.allclose(y[:, 1], 1.0 + 0.1 * np.sin(2 * np.pi * y[:, 0]), atol=1e-12)


def test_cylinder_example_coarse():
    for kind in ("quad9", "tri6"):
        r = cylinder_re20.run(1, kind)
        print(kind, r["drag"], r["drag_error"], r["iterations"])
        # coarse (2 000 unknowns): measured 1.6e-2 (quad9) and 2.4e-2 (tri6)
        assert r["drag_error"] < 5e-2
        assert r["iterations"] <= 10


def test_cavity_example_coarse():
    for kind in ("quad9", "tri6"):
        r = cavity_re100.run(8, kind)
        print(kind, r["max_diff_ghia"], r["iterations"])
        # measured 6.9e-3 (quad9) and 7.5e-3 (tri6) on 8 x 8 cells
        assert r["max_diff_ghia"] < 2e-2
        assert r["iterations"] <= 10


@pytest.mark.slow
def test_cylinder_re20_meets_the_issue_targets():
    r = cylinder_re20.run(7, "quad9")
    print(r)
    assert r["drag_error"] < 1e-4 and r["lift_error"] < 1e-2 and r["dp_error"] < 1e-3
    assert r["iterations"] <= 10
