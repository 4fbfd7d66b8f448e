"""Boundary data beyond constants: parabolic profiles, smooth ramps, Python callables of
(x, y, t); and the general FSI simulation (voxrs.FsiSimulation) on a problem with an
exact answer (the fluid piston, examples/fluid_piston.py)."""

import math
import os
import sys

import numpy as np
import pytest
import voxrs
from voxrs import flow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def channel():
    return voxrs.Mesh.rectangle(8, 4, origin=(0.0, 0.0), size=(0.02, 0.01))


def inlet_velocity(conds, steps=1, dt=1e-3):
    mesh = channel()
    sim = voxrs.FlowSimulation(
        mesh,
        conds + [flow.no_slip("top"), flow.no_slip("bottom"), flow.pressure("right", 0.0)],
        model="incompressible",
        dt=dt,
        air={"density_kg_m3": 1000.0, "viscosity_pa_s": 1e-3},
    )
    sim.step(steps)
    xy = np.asarray(mesh.nodes)
    left = np.asarray(mesh.tag_nodes("left"))
    return sim, xy[left], np.asarray(sim.velocity)[left]


def test_parabolic_profile_along_the_tag():
    _, xy, v = inlet_velocity([flow.velocity("left", 0.2, 0.0, profile="parabolic")])
    s = xy[:, 1] / 0.01
    interior = (s > 0) & (s < 1)  # the corners belong to the no-slip walls too
    np.testing.assert_allclose(
        v[interior, 0], 0.2 * 4 * s[interior] * (1 - s[interior]), rtol=1e-12
    )
    np.testing.assert_allclose(v[interior, 1], 0.0, atol=1e-15)


def test_smooth_ramp():
    dt, ramp = 1e-3, 4e-3
    _, xy, v = inlet_velocity([flow.velocity("left", 0.1, 0.0, ramp_s=ramp)], steps=1, dt=dt)
    interior = (xy[:, 1] > 0) & (xy[:, 1] < 0.01)
    expect = 0.1 * 0.5 * (1 - math.cos(math.pi * dt / ramp))
    np.testing.assert_allclose(v[interior, 0], expect, rtol=1e-12)
    _, _, v = inlet_velocity([flow.velocity("left", 0.1, 0.0, ramp_s=ramp)], steps=5, dt=dt)
    np.testing.assert_allclose(v[interior, 0], 0.1, rtol=1e-12)


def test_callable_of_space_and_time():
    calls = []

    def f(x, y, t):
        calls.append(t)
        return (1e3 * y * t, -0.5 * x)

    sim, xy, v = inlet_velocity([flow.velocity("left", f)], steps=2, dt=1e-3)
    interior = (xy[:, 1] > 0) & (xy[:, 1] < 0.01)
    t = sim.time
    np.testing.assert_allclose(v[interior, 0], 1e3 * xy[interior, 1] * t, rtol=1e-12)
    np.testing.assert_allclose(v[interior, 1], -0.5 * xy[interior, 0], atol=1e-15)
    assert calls and max(calls) == pytest.approx(t)


def test_bad_boundary_data():
    with pytest.raises(voxrs.InputError, match="profile"):
        inlet_velocity([flow.velocity("left", 0.1, 0.0, profile="cubic")])
    with pytest.raises(voxrs.InputError, match="ramp_s"):
        inlet_velocity([flow.velocity("left", 0.1, 0.0, ramp_s=-1.0)])
    with pytest.raises(TypeError):
        flow.velocity("left", 0.1)


def test_a_raising_callable_fails_the_step_clearly():
    def bad(x, y, t):
        raise RuntimeError("boom")

    with pytest.raises(voxrs.VoxrsError):
        inlet_velocity([flow.velocity("left", bad)])


def test_fsi_fluid_piston_matches_the_exact_answers():
    sys.path.insert(0, os.path.join(ROOT, "examples"))
    try:
        import fluid_piston as fp
    finally:
        sys.path.pop(0)
    u_s, f_exact = fp.exact()
    t, u, sub = fp.run(300)
    f = fp.frequency(t, u, u_s)
    assert f == pytest.approx(f_exact, rel=0.01)
    assert sub < 6
    sim, _ = fp.build("implicit")
    sim.step(3)
    fx, fy = sim.interface_force()
    assert fx > 0.0 and abs(fy) < 1e-9 * abs(fx) + 1e-12
    assert set(sim.fields()) == {"nodes", "velocity", "pressure"}


def test_fsi_bad_interface_is_refused():
    fluid = voxrs.Mesh.rectangle(4, 2, origin=(0.0, 0.0), size=(0.05, 0.01))
    block = voxrs.Mesh.rectangle(2, 2, origin=(0.06, 0.0), size=(0.01, 0.01))
    solid = voxrs.SolidModel(block, {0: {"E": 1e5, "nu": 0.3, "rho": 1000.0}})
    solid.fix("right", [0, 1])
    with pytest.raises(voxrs.InputError, match="do not share"):
        voxrs.FsiSimulation(
            fluid,
            [flow.pressure("left", 1.0), flow.moving_wall("right")],
            solid,
            interface=("right", "left"),
        )
