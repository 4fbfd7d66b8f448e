"""voxrs.MeshMotion from Python: the pseudo-elastic fluid-mesh motion and its checks."""

import numpy as np
import pytest
import voxrs
from voxrs import flow


def channel():
    return voxrs.Mesh.rectangle(20, 6, size=(0.02, 0.004))


def squeeze(mesh, fraction):
    """Displacements that lower the top wall by ``fraction`` of the height, smoothly
    in x (zero at both ends)."""
    xy = np.asarray(mesh.nodes)
    u = np.zeros_like(xy)
    top = np.asarray(mesh.tag_nodes("top"))
    u[top, 1] = -fraction * 0.004 * np.sin(np.pi * xy[top, 0] / 0.02) ** 2
    return u


def test_boundary_follows_exactly_and_the_interior_smoothly():
    mesh = channel()
    motion = voxrs.MeshMotion(mesh)
    xy0 = np.asarray(mesh.nodes)
    u = squeeze(mesh, 0.3)
    xy = motion.positions(u)
    b = np.asarray(motion.constrained_nodes)
    assert np.allclose(xy[b], xy0[b] + u[b], atol=1e-15)
    # Interior nodes move down, less than the wall above them, none moves up.
    interior = np.setdiff1d(np.arange(mesh.n_nodes), b)
    dy = xy[interior, 1] - xy0[interior, 1]
    assert np.all(dy <= 1e-15) and dy.min() > -0.3 * 0.004
    cell, q = motion.worst_cell(xy)
    assert 0.02 < q < 1.0 and 0 <= cell < mesh.n_cells


def test_a_motion_that_inverts_cells_is_refused_naming_the_cell():
    mesh = channel()
    motion = voxrs.MeshMotion(mesh)
    with pytest.raises(voxrs.MeshError, match="cell .* quality"):
        motion.positions(squeeze(mesh, 1.2))
    with pytest.raises(voxrs.InputError, match=r"shape \(147, 2\)"):
        motion.positions(np.zeros((3, 2)))


def test_moved_mesh_steps_a_flow_with_moving_walls():
    mesh = channel()
    motion = voxrs.MeshMotion(mesh)
    conds = [
        flow.pressure("left", 1.0),
        flow.pressure("right", 0.0),
        flow.moving_wall("top"),
        flow.no_slip("bottom"),
    ]
    sim = voxrs.FlowSimulation(mesh, conds, model="incompressible")
    for k in range(1, 6):
        sim.set_next_coordinates(motion.positions(squeeze(mesh, 0.05 * k)))
        sim.step()
    top = np.asarray(mesh.tag_nodes("top"))
    # The wall nodes carry the mesh velocity (moving downwards while squeezed).
    assert np.all(np.asarray(sim.velocity)[top, 1] <= 1e-12)
    assert np.asarray(sim.velocity)[top, 1].min() < 0.0
