"""Flow solver from Python: Poiseuille flow, probes, fields, errors, the field plot."""

import numpy as np
import pytest
import voxrs
from voxrs import flow

L, H, DP = 4e-3, 1e-3, 0.01
MU = 1.81351e-5


def pressure_driven(dp):
    """Channel driven by dp [Pa] from left to right, no-slip top and bottom."""
    return [
        flow.pressure("left", dp),
        flow.pressure("right", 0.0),
        flow.no_slip("top"),
        flow.no_slip("bottom"),
    ]


def poiseuille(model="incompressible", dt=1.0):
    mesh = voxrs.Mesh.rectangle(16, 8, size=(L, H))
    conds = pressure_driven(DP)
    sim = voxrs.FlowSimulation(mesh, conds, model=model, dt=dt, rho_inf=0.0)
    return mesh, sim


def test_poiseuille_from_python_matches_the_parabola():
    mesh, sim = poiseuille()
    report = sim.step(12)
    assert report["iterations"] >= 0 and report["total_s"] > 0
    g = DP / L
    umax = g * H * H / (8 * MU)
    vx, vy, p = sim.probe(0.5 * L, 0.5 * H)
    # Stabilized Q1: second-order error, ~7% at the pressure ends on 16 x 8 cells,
    # smaller at mid-channel.
    assert abs(vx - umax) < 0.05 * umax
    assert abs(vy) < 1e-3 * umax
    assert abs(p - 0.5 * DP) < 0.05 * DP
    v = sim.velocity
    assert v.shape == (mesh.n_nodes, 2)
    assert sim.pressure.shape == (mesh.n_nodes,)
    assert np.all(np.isfinite(sim.vorticity))
    rho = sim.density
    assert np.allclose(rho, 1.205, rtol=1e-9)
    q_out = sim.flow_rate("right")
    q_in = sim.flow_rate("left")
    assert abs(q_out + q_in) < 1e-9 * q_out
    forces = sim.boundary_forces("top") + sim.boundary_forces("bottom")
    assert abs(forces[:, 0].sum() - DP * H) < 1e-3 * DP * H


def test_compressible_density_follows_the_pressure():
    _mesh, sim = poiseuille(model="compressible")
    sim.step(12)
    p = sim.pressure
    expected = 1.205 * (1 + p / (1.205 * 353.0**2))
    assert np.allclose(sim.density, expected, rtol=1e-12)


def test_stagnation_temperature_option_gives_the_temperature_field():
    mesh = voxrs.Mesh.rectangle(16, 8, size=(L, H))
    conds = pressure_driven(DP)
    sim = voxrs.FlowSimulation(mesh, conds, dt=1e-3, thermal="stagnation_temperature")
    sim.step(5)
    v = sim.velocity
    expected = 309.0 - (v**2).sum(axis=1) / (2 * 1004.0)
    assert np.allclose(sim.temperature, expected, rtol=0, atol=1e-12)
    baro = voxrs.FlowSimulation(mesh, conds, dt=1e-3)
    assert np.all(baro.temperature == 309.0)
    with pytest.raises(voxrs.InputError, match="thermal"):
        voxrs.FlowSimulation(mesh, conds, thermal="isothermal")
    with pytest.raises(voxrs.InputError, match="thermal"):
        voxrs.FlowSimulation(mesh, conds, model="incompressible", thermal="stagnation_temperature")


def test_bad_input_raises_clear_errors():
    mesh = voxrs.Mesh.rectangle(4, 2, size=(L, H))
    conds = [flow.no_slip("top")]
    with pytest.raises(voxrs.InputError, match="dt"):
        voxrs.FlowSimulation(mesh, conds, dt=0.0)
    with pytest.raises(voxrs.InputError, match="viscosity"):
        voxrs.FlowSimulation(mesh, conds, air={"viscosity_pa_s": -1.0})
    with pytest.raises(voxrs.InputError, match="model"):
        voxrs.FlowSimulation(mesh, conds, model="supersonic")
    with pytest.raises(voxrs.InputError, match="nope"):
        voxrs.FlowSimulation(mesh, [flow.no_slip("nope")])
    sim = voxrs.FlowSimulation(mesh, conds)
    with pytest.raises(voxrs.InputError, match="outside"):
        sim.probe(1.0, 1.0)


def test_field_plot_writes_png(tmp_path):
    mesh, sim = poiseuille()
    sim.step(3)
    out = tmp_path / "flow.png"
    flow.plot_flow_field(sim, mesh, str(out), field="speed")
    assert out.exists() and out.stat().st_size > 1000


def test_linear_solver_modes_agree_and_report_gmres_iterations():
    mesh = voxrs.Mesh.rectangle(20, 6, size=(0.02, 0.004))
    conds = pressure_driven(10.0)
    states, reports = {}, {}
    runs = [(ls, "single") for ls in ("direct", "modified_newton", "gmres_stale_lu", None)]
    runs.append(("gmres_stale_lu", "double"))
    for ls, prec in runs:
        sim = voxrs.FlowSimulation(
            mesh, conds, model="compressible", dt=1e-4, linear_solver=ls, factor_precision=prec
        )
        gm = 0
        for _ in range(6):
            gm += sim.step()["gmres_iterations"]
        key = ls if prec == "single" else (ls, prec)
        states[key], reports[key] = sim.velocity.copy(), gm
    scale = np.abs(states["direct"]).max()
    for key in states:
        assert np.abs(states[key] - states["direct"]).max() < 1e-7 * scale, key
    assert reports["direct"] == 0 and reports["modified_newton"] == 0
    # The default for compressible air (reuse on) is GMRES with stale LU factors.
    assert reports["gmres_stale_lu"] > 0 and reports[None] == reports["gmres_stale_lu"]
    with pytest.raises(voxrs.InputError, match="linear_solver"):
        voxrs.FlowSimulation(mesh, conds, linear_solver="cg")
    with pytest.raises(voxrs.InputError, match="gmres_rtol"):
        voxrs.FlowSimulation(mesh, conds, linear_solver="gmres_stale_lu", gmres_rtol=2.0)
    with pytest.raises(voxrs.InputError, match="factor_precision"):
        voxrs.FlowSimulation(mesh, conds, factor_precision="half")


def test_split_factorization_is_used_on_large_meshes_and_gives_the_same_steps():
    import os

    # 140 x 50 quads: 21 573 unknowns, above the 20 000 of the split.
    mesh = voxrs.Mesh.rectangle(140, 50, size=(0.1, 0.02))
    conds = pressure_driven(10.0)
    v = {}
    for split in (True, False):
        sim = voxrs.FlowSimulation(mesh, conds, split_factorization=split)
        sim.step(3)
        v[split] = sim.velocity.copy()
        expect = split and (os.cpu_count() or 1) > 1
        assert sim.factorization_is_split == expect
    scale = np.abs(v[False]).max()
    assert scale > 1e-3
    assert np.abs(v[True] - v[False]).max() < 1e-7 * scale
    # A small mesh is never split.
    small = voxrs.FlowSimulation(voxrs.Mesh.rectangle(20, 6, size=(0.02, 0.004)), conds)
    assert not small.factorization_is_split
