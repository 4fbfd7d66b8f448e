"""Python-level checks of the solid bindings (the numerics are verified in Rust:
crates/fem/tests/solid_*.rs)."""

import numpy as np
import pytest
import voxrs

E, RHO, L, H = 1.0e7, 1000.0, 1.0, 0.02


def cantilever(nx=200, ny=4, model="svk", **extra):
    mesh = voxrs.Mesh.rectangle(nx, ny, origin=(0.0, 0.0), size=(L, H))
    mat = {"E": E, "nu": 0.0, "rho": RHO, "model": model, **extra}
    m = voxrs.SolidModel(mesh, {0: mat})
    m.fix("left", "xy")
    return m


def test_modal_cantilever_matches_euler_bernoulli():
    m = cantilever()
    freqs, shapes = m.modal(2)
    c = np.sqrt(E * H**2 / 12.0 / RHO) / (2 * np.pi * L**2)
    analytic = np.array([1.875104, 4.694091]) ** 2 * c
    # 200 x 4 quads: parasitic shear stiffens by a few percent (1% needs 400 x 8, see
    # crates/fem/tests/solid_modal.rs).
    assert np.all(np.abs(freqs - analytic) / analytic < 0.03), (freqs, analytic)
    assert shapes.shape == (2, m.mesh.n_nodes, 2)
    left = m.mesh.tag_nodes("left")
    assert np.all(shapes[:, left, :] == 0.0)


def test_static_solve_small_load_matches_beam_theory():
    m = cantilever(model="linear")
    p = 1e-3 * E * H**3 / 12.0  # total tip load [N/m]
    m.add_traction("right", (0.0, p / H))
    u = m.static_solve(load_steps=1)
    tip = np.argmin(np.hypot(m.mesh.nodes[:, 0] - L, m.mesh.nodes[:, 1] - H / 2))
    expected = p * L**3 / (3 * E * H**3 / 12.0)
    assert u.shape == (m.mesh.n_nodes, 2)
    assert abs(u[tip, 1] - expected) / expected < 0.03
    s = m.stresses()
    assert s["cauchy"].shape == (m.mesh.n_cells, 4)
    assert np.isfinite(s["pk2"]).all()


def test_transient_steps_and_restores():
    m = cantilever(nx=20, ny=2, rayleigh_alpha=1.0, rayleigh_beta=1e-4)
    m.add_pressure("top", 10.0)
    tr = m.transient(dt=1e-2, alpha=-0.1)
    st = tr.save_state()
    iters = tr.run(5)
    assert len(iters) == 5 and all(i >= 1 for i in iters)
    u5 = tr.displacement.copy()
    tr.restore_state(st)
    tr.run(5)
    np.testing.assert_array_equal(tr.displacement, u5)
    assert tr.velocity.shape == u5.shape and tr.acceleration.shape == u5.shape
    assert tr.time == pytest.approx(5e-2)


def test_negative_modulus_is_an_input_error():
    mesh = voxrs.Mesh.rectangle(2, 2)
    with pytest.raises(voxrs.InputError, match="Young"):
        voxrs.SolidModel(mesh, {0: {"E": -1.0, "nu": 0.3, "rho": 1.0}})
    with pytest.raises(voxrs.InputError, match="unknown key"):
        voxrs.SolidModel(mesh, {0: {"E": 1.0, "nu": 0.3, "rho": 1.0, "G": 2.0}})
    with pytest.raises(voxrs.InputError, match="no material"):
        voxrs.SolidModel(mesh, {7: {"E": 1.0, "nu": 0.3, "rho": 1.0}})


def test_rayleigh_coefficients_reproduce_the_paper():
    a, b = voxrs.rayleigh_coefficients(0.2, 70.65, 0.3, 142.54)
    assert a == pytest.approx(60.38, abs=0.01)
    assert b == pytest.approx(5.95e-4, abs=5e-7)
    assert voxrs.damping_ratio(a, b, 142.54) == pytest.approx(0.3)


def test_plots_write_pngs(tmp_path):
    m = cantilever(nx=20, ny=2)
    freqs, shapes = m.modal(3)
    p1 = tmp_path / "modes.png"
    voxrs.plot_modes(m.mesh, freqs, shapes, path=str(p1))
    p2 = tmp_path / "deformed.png"
    voxrs.plot_deformed(m.mesh, shapes[0], magnification=0.01, path=str(p2))
    assert p1.stat().st_size > 1000 and p2.stat().st_size > 1000


def test_static_iterations_and_transient_point_history():
    mesh = voxrs.Mesh.rectangle(8, 2, size=(0.04, 0.005))
    model = voxrs.SolidModel(mesh, {0: {"E": 1e5, "nu": 0.3, "rho": 1000.0, "model": "svk"}})
    model.fix("left")
    model.add_traction("right", (0.0, -50.0))
    model.static_solve(load_steps=3)
    its = model.last_static_iterations
    assert len(its) == 3 and all(1 <= k <= 25 for k in its)
    # The transient records the tip's displacement after every step, in Rust.
    tip = [int(i) for i in mesh.tag_nodes("right")]
    tr = model.transient(dt=1e-3)
    tr.record(tip)
    tr.step()
    tr.run(4)
    h = tr.history()
    assert list(h["nodes"]) == tip
    assert h["time"].shape == (5,) and np.allclose(h["time"], 1e-3 * np.arange(1, 6))
    assert h["displacement"].shape == (5, len(tip), 2)
    assert np.array_equal(h["displacement"][-1], tr.displacement_of(tip))
    assert np.array_equal(tr.displacement_of(tip), tr.displacement[tip])
    with pytest.raises(voxrs.InputError, match="node indices below"):
        tr.record([mesh.n_nodes])
