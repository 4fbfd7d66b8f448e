"""The Python face of the FE core: import, Mesh views, plots, error hierarchy."""

import numpy as np
import pytest
import voxrs


def test_import_and_version():
    assert isinstance(voxrs.__version__, str) and voxrs.__version__.count(".") == 2
    assert voxrs.num_threads() >= 1


def test_rectangle_mesh_arrays_are_readonly_views_with_tags():
    m = voxrs.Mesh.rectangle(4, 3, origin=(0.0, 0.0), size=(2.0, 1.0))
    assert m.n_nodes == 20 and m.n_cells == 12
    assert m.nodes.shape == (20, 2) and m.nodes.dtype == np.float64
    assert m.cells.shape == (12, 4)
    assert not m.nodes.flags.writeable
    # the same object each time: a view held by the mesh, not a fresh copy
    assert m.nodes is m.nodes
    assert set(m.tag_names) == {"left", "right", "bottom", "top"}
    assert m.tags["bottom"].shape == (4, 2)
    np.testing.assert_allclose(m.nodes[m.tag_nodes("left")][:, 0], 0.0)
    assert m.area() == pytest.approx(2.0)
    assert np.all(m.cell_types == 9)


def test_mixed_mesh_from_arrays_and_regions():
    nodes = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0.5]], dtype=float)
    cells = np.array([[0, 1, 2, 3], [1, 4, 2, -1]])
    m = voxrs.Mesh(nodes, cells, regions=np.array([0, 3]))
    assert list(m.cell_types) == [9, 5]
    assert list(m.regions) == [0, 3]
    m2 = m.with_boundary_tag("outer", lambda x, y: x > 1.0)
    assert m2.tags["outer"].shape == (2, 2)


@pytest.mark.parametrize(
    "nodes,cells,needle",
    [
        ([[0, 0], [1, 0], [0, 1]], [[0, 2, 1]], "cell 0 is inverted"),
        ([[0, 0], [1, 0], [2, 0]], [[0, 1, 2]], "degenerate"),
        ([[0, 0], [1, 0], [0, 1], [5, 5]], [[0, 1, 2]], "node 3 is used by no cell"),
        ([[0, 0], [1, 0], [0, 1]], [[0, 1, 7]], "refers to node 7"),
    ],
)
def test_bad_meshes_raise_mesh_error_with_the_index(nodes, cells, needle):
    with pytest.raises(voxrs.MeshError, match=needle):
        voxrs.Mesh(np.array(nodes, dtype=float), np.array(cells))


def test_exception_hierarchy():
    assert issubclass(voxrs.MeshError, voxrs.InputError)
    assert issubclass(voxrs.CaseError, voxrs.InputError)
    assert issubclass(voxrs.InputError, voxrs.VoxrsError)
    assert issubclass(voxrs.ConvergenceError, voxrs.SolverError)
    assert issubclass(voxrs.SolverError, voxrs.VoxrsError)
    with pytest.raises(voxrs.InputError, match="kind: got 'hex'; allowed: 'quad'"):
        voxrs.Mesh.rectangle(2, 2, kind="hex")
    with pytest.raises(voxrs.InputError, match="nx: got 0; allowed: an integer from 1"):
        voxrs.Mesh.rectangle(0, 2)


def test_plot_mesh_coloured_by_region(tmp_path):
    nodes = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0.5]], dtype=float)
    m = voxrs.Mesh(nodes, np.array([[0, 1, 2, 3], [1, 4, 2, -1]]), regions=np.array([0, 1]))
    out = tmp_path / "mesh.png"
    ax = voxrs.plot_mesh(m, path=str(out))
    assert out.stat().st_size > 1000
    assert len(ax.collections) >= 1


def test_core_benchmark_entry_point_small():
    timings, cp, ri, vals, rhs = voxrs._core.bench_fem_core(10, 4, 1)
    assert timings["n_cells"] == 40 and timings["n_dofs"] == 3 * 11 * 5
    assert len(cp) == timings["n_dofs"] + 1 and len(vals) == timings["nnz"]
    assert timings["relative_residual"] < 1e-10
