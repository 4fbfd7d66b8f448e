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


def annulus(nt=32, nr=8, r0=0.25, r1=1.0):
    """Quads between radii r0 and r1, graded towards the inner ring."""
    r = r0 * (r1 / r0) ** (np.arange(nr + 1) / nr)
    t = 2 * np.pi * np.arange(nt) / nt
    nodes = np.array([[ri * np.cos(ti), ri * np.sin(ti)] for ri in r for ti in t])
    cells = [
        [j * nt + i, (j + 1) * nt + i, (j + 1) * nt + (i + 1) % nt, j * nt + (i + 1) % nt]
        for j in range(nr)
        for i in range(nt)
    ]
    return voxrs.Mesh(nodes, np.array(cells))


def turned(mesh, angle):
    xy = np.asarray(mesh.nodes)
    u = np.zeros_like(xy)
    inner = np.isclose(np.hypot(xy[:, 0], xy[:, 1]), 0.25)
    c, s = np.cos(angle), np.sin(angle)
    u[inner, 0] = c * xy[inner, 0] - s * xy[inner, 1] - xy[inner, 0]
    u[inner, 1] = s * xy[inner, 0] + c * xy[inner, 1] - xy[inner, 1]
    return u


def test_rebasing_on_the_moved_mesh_follows_a_turn_the_reference_refuses():
    # The inner ring of an annulus turned in 5-degree steps: the operator on the
    # reference mesh sees the turn as a stretch and is refused on the way; linearized
    # about the last mesh whenever a cell has lost 30% of its shape, it follows.
    mesh = annulus()
    reached = {}
    for name, motion in (
        ("reference", voxrs.MeshMotion(mesh)),
        ("rebased", voxrs.MeshMotion(mesh, rebase_quality=0.7)),
    ):
        reached[name] = 0
        for deg in range(5, 181, 5):
            try:
                x = motion.positions(turned(mesh, np.radians(deg)))
            except voxrs.MeshError:
                break
            motion.rebase_if_distorted(x)
            reached[name] = deg
    assert reached["rebased"] >= 1.5 * reached["reference"], reached
    assert motion.rebases >= 1
    # The boundary still goes exactly where it is sent.
    b = np.asarray(motion.constrained_nodes)
    u = turned(mesh, np.radians(reached["rebased"]))
    xy = motion.positions(u)
    assert np.allclose(xy[b], np.asarray(mesh.nodes)[b] + u[b], atol=1e-15)
    # A rebase onto an inverted mesh is refused; a bad threshold names itself.
    with pytest.raises(voxrs.MeshError, match="cell"):
        motion.rebase(-np.asarray(mesh.nodes)[:, ::-1])
    with pytest.raises(voxrs.InputError, match="rebase_quality"):
        voxrs.MeshMotion(mesh, rebase_quality=1.5)


def test_a_rebased_motion_returns_to_the_reference_operator():
    # Turned to 140 degrees and back in 4-degree steps (the reference operator, chi =
    # 1, is refused at 100): rebased on the way out, back on the reference operator on
    # the way back, so the mesh returns exactly (a rebased motion alone depends on its
    # path).
    mesh = annulus()
    x0 = np.asarray(mesh.nodes)
    motion = voxrs.MeshMotion(mesh, stiffening_exponent=1.0, rebase_quality=0.7)
    x, changes = x0, 0
    for deg in list(range(4, 141, 4)) + list(range(136, -1, -4)):
        # A motion refused on the way is retried rebased onto the last mesh.
        x = motion.positions(turned(mesh, np.radians(deg)), last=x)
        changes += motion.rebase_if_distorted(x)
    assert motion.rebases >= 1 and changes >= 2
    assert np.array_equal(x, x0)
