"""Bad inputs a user can give, each refused the same way: a ``voxrs.VoxrsError``
subclass (Python) or one line on stderr and exit status 2 (CLI), naming the argument,
the value and what is allowed. Lossless conversions (int32 cells, float32 nodes,
lists) are accepted instead.

The tables below are also the table of ``docs/errors.md``;
``test_docs_table_lists_every_case`` keeps the two in step
(``python tests/test_bad_inputs.py`` prints the table).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import voxrs

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "vowel_i.toml"
SRC = CASE.read_text()


def _replace(key: str, new_line: str) -> str:
    line = next(ln for ln in SRC.splitlines() if ln.startswith(key))
    return SRC.replace(line, new_line, 1)


def _mesh():
    return voxrs.Mesh.rectangle(3, 2)


def _nodes_cells():
    m = _mesh()
    return np.array(m.nodes), np.array(m.cells)


def _solid():
    mat = {"E": 1e4, "nu": 0.3, "rho": 1000.0}
    model = voxrs.SolidModel(voxrs.Mesh.rectangle(4, 2, size=(0.02, 0.005)), {0: mat})
    model.fix("left")
    return model


def _flow():
    mesh = voxrs.Mesh.rectangle(4, 2, size=(4e-3, 1e-3))
    conds = [
        voxrs.flow.pressure("left", 0.01),
        voxrs.flow.pressure("right", 0.0),
        voxrs.flow.no_slip("top"),
        voxrs.flow.no_slip("bottom"),
    ]
    return voxrs.FlowSimulation(mesh, conds, dt=1.0), mesh


def _flow_args():
    mesh = voxrs.Mesh.rectangle(4, 2, size=(4e-3, 1e-3))
    return mesh, [voxrs.flow.pressure("left", 0.01), voxrs.flow.no_slip("top")]


def _case():
    return voxrs.load_case(str(CASE))


def _with_nan():
    n, c = _nodes_cells()
    n[1, 0] = np.nan
    return voxrs.Mesh(n, c)


def _with_cells(cells):
    n, _ = _nodes_cells()
    return voxrs.Mesh(n, np.asarray(cells))


# ---------------------------------------------------------------------------------------
# Case files: (id, file text, key words of the CaseError message)
CASE_FILES = [
    (
        "case-negative-gap",
        _replace("glottal_gap_mm", "glottal_gap_mm = -0.2"),
        ["geometry.fold.glottal_gap_mm", "got -0.2", "allowed"],
    ),
    (
        "case-huge-number",
        _replace("glottal_gap_mm", "glottal_gap_mm = 1e300"),
        ["geometry.fold.glottal_gap_mm", "got 1e300;"],
    ),
    (
        "case-mesh-density",
        _replace("mesh_density", "mesh_density = 100.0"),
        ["geometry.fold.mesh_density", "got 100", "allowed"],
    ),
    (
        "case-missing-key",
        _replace("glottal_gap_mm", ""),
        ["geometry.fold.glottal_gap_mm", "missing"],
    ),
    (
        "case-wrong-type",
        _replace("glottal_gap_mm", 'glottal_gap_mm = "wide"'),
        ["geometry.fold.glottal_gap_mm", "wrong type", "a number"],
    ),
    (
        "case-unknown-key",
        _replace("glottal_gap_mm", "glottal_gap_mm = 0.2\ncolour = 3"),
        ["geometry.fold.colour", "unknown key", "glottal_gap_mm"],
    ),
    (
        "case-unknown-area-name",
        _replace("area_function", 'area_function = "story2008_x"'),
        ["geometry.tract.area_function", "not a shipped area function", "story2008_i"],
    ),
    (
        "case-missing-table",
        _replace("area_function", 'area_function = "no/such/t.txt"'),
        ["geometry.tract.area_function", "no/such/t.txt", "readable file"],
    ),
    (
        "case-zero-modes",
        _replace("fold_modes", "fold_modes = 0"),
        ["output.fold_modes", "got 0", "from 1 to 50"],
    ),
    (
        "case-too-many-formants",
        _replace("formants", "formants = 999"),
        ["output.formants", "got 999", "from 1 to 50"],
    ),
    (
        "case-poisson",
        _replace("poisson_ratio", "poisson_ratio = 0.5"),
        ["materials.epithelium.poisson_ratio", "got 0.5", "0.4999"],
    ),
    (
        "case-model-choice",
        _replace("model =", 'model = "rubber"'),
        ["materials.model", "'rubber'", "svk"],
    ),
    ("case-not-toml", "not toml = = 3", ["TOML parse error", "line 1"]),
]


@pytest.mark.parametrize("cid,text,words", CASE_FILES, ids=[c[0] for c in CASE_FILES])
def test_bad_case_file(tmp_path, cid, text, words):
    path = tmp_path / "case.toml"
    path.write_text(text)
    with pytest.raises(voxrs.CaseError) as e:
        voxrs.load_case(str(path))
    for w in words:
        assert w in str(e.value), (w, str(e.value))


# ---------------------------------------------------------------------------------------
# Python API: (id, what the user calls, the call, exception class, key words)
PYTHON_API = [
    (
        "rectangle-huge",
        "Mesh.rectangle(100000, 100000)",
        lambda: voxrs.Mesh.rectangle(100000, 100000),
        voxrs.InputError,
        ["100000 x 100000", "too large", "at most"],
    ),
    (
        "rectangle-negative",
        "Mesh.rectangle(-1, 5)",
        lambda: voxrs.Mesh.rectangle(-1, 5),
        voxrs.InputError,
        ["nx: got -1", "an integer from 1"],
    ),
    (
        "rectangle-float",
        "Mesh.rectangle(2.5, 3)",
        lambda: voxrs.Mesh.rectangle(2.5, 3),
        voxrs.InputError,
        ["nx: got 2.5", "integer"],
    ),
    (
        "rectangle-kind",
        "Mesh.rectangle(2, 2, kind='hex')",
        lambda: voxrs.Mesh.rectangle(2, 2, kind="hex"),
        voxrs.InputError,
        ["kind: got 'hex'", "'quad'"],
    ),
    (
        "rectangle-size",
        "Mesh.rectangle(2, 2, size=(0, 1))",
        lambda: voxrs.Mesh.rectangle(2, 2, size=(0.0, 1.0)),
        voxrs.InputError,
        ["positive size", "0 x 1"],
    ),
    (
        "mesh-1d-nodes",
        "Mesh(nodes.ravel(), cells)",
        lambda: voxrs.Mesh(_nodes_cells()[0].ravel(), _nodes_cells()[1]),
        voxrs.InputError,
        ["nodes", "shape (24,)", "(n_nodes, 2)"],
    ),
    (
        "mesh-float-cells",
        "Mesh(nodes, cells.astype(float))",
        lambda: voxrs.Mesh(_nodes_cells()[0], _nodes_cells()[1].astype(float)),
        voxrs.InputError,
        ["cells", "float64", "integers"],
    ),
    (
        "mesh-complex-nodes",
        "Mesh(nodes.astype(complex), cells)",
        lambda: voxrs.Mesh(_nodes_cells()[0].astype(complex), _nodes_cells()[1]),
        voxrs.InputError,
        ["nodes", "complex128", "float64"],
    ),
    (
        "mesh-text-nodes",
        "Mesh('abc', cells)",
        lambda: voxrs.Mesh("abc", _nodes_cells()[1]),
        voxrs.InputError,
        ["nodes", "float64"],
    ),
    (
        "mesh-uint64-cells",
        "Mesh(nodes, cells.astype(uint64))",
        lambda: voxrs.Mesh(_nodes_cells()[0], _nodes_cells()[1].astype(np.uint64)),
        voxrs.InputError,
        ["cells", "uint64", "integers"],
    ),
    (
        "mesh-nan-node",
        "Mesh(nodes with a NaN, cells)",
        _with_nan,
        voxrs.InputError,
        ["node 1", "NaN", "finite"],
    ),
    (
        "mesh-five-columns",
        "Mesh(nodes, 5-column cells)",
        lambda: _with_cells([[0, 1, 5, 4, 2]]),
        voxrs.InputError,
        ["cells", "(1, 5)", "3, 4, 6 or 9"],
    ),
    (
        "mesh-bad-padding",
        "Mesh(nodes, [[0, -1, 5, 4]])",
        lambda: _with_cells([[0, -1, 5, 4]]),
        voxrs.InputError,
        ["row 0", "-1 only at the end"],
    ),
    (
        "mesh-index-range",
        "Mesh(nodes, cells with node 99)",
        lambda: _with_cells([[0, 1, 99, 4]]),
        voxrs.MeshError,
        ["99"],
    ),
    (
        "mesh-negative-region",
        "Mesh(nodes, cells, regions=[-1, ...])",
        lambda: voxrs.Mesh(*_nodes_cells(), regions=-np.ones(6, dtype=np.int64)),
        voxrs.InputError,
        ["regions: got -1", "from 0"],
    ),
    (
        "mesh-float-regions",
        "Mesh(nodes, cells, regions=[0.5, ...])",
        lambda: voxrs.Mesh(*_nodes_cells(), regions=np.full(6, 0.5)),
        voxrs.InputError,
        ["regions", "float64", "integers"],
    ),
    (
        "tags-unknown",
        "mesh.tags['nope']",
        lambda: _mesh().tags["nope"],
        voxrs.MeshError,
        ["'nope'", "known: 'left'"],
    ),
    (
        "node-sets-unknown",
        "mesh.node_sets['nope']",
        lambda: _mesh().node_sets["nope"],
        voxrs.MeshError,
        ["node set 'nope'"],
    ),
    (
        "tag-nodes-unknown",
        "mesh.tag_nodes('nope')",
        lambda: _mesh().tag_nodes("nope"),
        voxrs.InputError,
        ["nope"],
    ),
    (
        "threads-zero",
        "set_num_threads(0)",
        lambda: voxrs.set_num_threads(0),
        voxrs.InputError,
        ["n: got 0", "from 1"],
    ),
    (
        "threads-negative",
        "set_num_threads(-1)",
        lambda: voxrs.set_num_threads(-1),
        voxrs.InputError,
        ["n: got -1", "from 1"],
    ),
    (
        "solid-negative-modulus",
        "SolidModel(mesh, {0: {'E': -1, ...}})",
        lambda: voxrs.SolidModel(_mesh(), {0: {"E": -1.0, "nu": 0.3, "rho": 1.0}}),
        voxrs.InputError,
        ["-1"],
    ),
    (
        "solid-unknown-key",
        "SolidModel(mesh, {0: {'E': 1, 'colour': 2, ...}})",
        lambda: voxrs.SolidModel(_mesh(), {0: {"E": 1.0, "nu": 0.3, "rho": 1.0, "colour": 2}}),
        voxrs.InputError,
        ["unknown key 'colour'", "allowed: E, nu"],
    ),
    (
        "solid-formulation",
        "SolidModel(mesh, mats, formulation='x')",
        lambda: voxrs.SolidModel(_mesh(), {0: {"E": 1.0, "nu": 0.3, "rho": 1.0}}, "x"),
        voxrs.InputError,
        ["formulation 'x'", "'fbar' or 'standard'"],
    ),
    (
        "forces-shape",
        "model.set_nodal_forces(zeros((3, 3)))",
        lambda: _solid().set_nodal_forces(np.zeros((3, 3))),
        voxrs.InputError,
        ["forces", "shape (3, 3)", "(15, 2) or (30,)"],
    ),
    (
        "forces-complex",
        "model.set_nodal_forces(complex array)",
        lambda: _solid().set_nodal_forces(np.zeros((15, 2), dtype=complex)),
        voxrs.InputError,
        ["forces", "complex128", "float64"],
    ),
    (
        "forces-nan",
        "model.set_nodal_forces(array with NaN)",
        lambda: _solid().set_nodal_forces(np.full((15, 2), np.nan)),
        voxrs.InputError,
        ["forces", "entry 0 is NaN", "finite"],
    ),
    (
        "modal-zero",
        "model.modal(0)",
        lambda: _solid().modal(0),
        voxrs.InputError,
        ["n_modes: got 0", "from 1 to 30"],
    ),
    (
        "modal-negative",
        "model.modal(-1)",
        lambda: _solid().modal(-1),
        voxrs.InputError,
        ["n_modes: got -1"],
    ),
    (
        "static-load-steps",
        "model.static_solve(load_steps=0)",
        lambda: _solid().static_solve(load_steps=0),
        voxrs.InputError,
        ["load_steps: got 0", "from 1"],
    ),
    (
        "case-fold-modes-zero",
        "case.fold_frequencies(0)",
        lambda: _case().fold_frequencies(0),
        voxrs.InputError,
        ["fold modes", "got 0", "from 1 to 50"],
    ),
    (
        "case-formants-many",
        "case.formants(999)",
        lambda: _case().formants(999),
        voxrs.InputError,
        ["formants", "got 999", "1 to 50"],
    ),
    (
        "load-missing-case",
        "load_case('nope.toml')",
        lambda: voxrs.load_case("nope.toml"),
        voxrs.CaseError,
        ["nope.toml", "cannot read"],
    ),
    (
        "plot-flow-field",
        "plot_flow_field(sim, mesh, field='colour')",
        lambda: voxrs.plot_flow_field(*_flow(), field="colour"),
        voxrs.InputError,
        ["field: got 'colour'", "'pressure'"],
    ),
    (
        "flow-steps-zero",
        "sim.step(0)",
        lambda: _flow()[0].step(0),
        voxrs.InputError,
        ["step: n: got 0", "from 1"],
    ),
    (
        "flow-coordinates-shape",
        "sim.set_next_coordinates(zeros((4, 3)))",
        lambda: _flow()[0].set_next_coordinates(np.zeros((4, 3))),
        voxrs.InputError,
        ["coords", "shape (4, 3)", "(n_nodes, 2)"],
    ),
    (
        "flow-zero-velocity-float",
        "sim.set_zero_velocity_nodes([0.5])",
        lambda: _flow()[0].set_zero_velocity_nodes([0.5]),
        voxrs.InputError,
        ["nodes", "float64", "integers"],
    ),
    (
        "flow-iterations-float",
        "FlowSimulation(mesh, conds, max_iterations=2.5)",
        lambda: voxrs.FlowSimulation(*_flow_args(), max_iterations=2.5),
        voxrs.InputError,
        ["got 2.5 (float)", "an integer"],
    ),
    (
        "flow-iterations-negative",
        "FlowSimulation(mesh, conds, max_iterations=-1)",
        lambda: voxrs.FlowSimulation(*_flow_args(), max_iterations=-1),
        voxrs.InputError,
        ["got -1", "an integer >= 0"],
    ),
    (
        "flow-dt-string",
        "FlowSimulation(mesh, conds, dt='1e-4')",
        lambda: voxrs.FlowSimulation(*_flow_args(), dt="1e-4"),
        voxrs.InputError,
        ["got '1e-4' (str)", "a real number"],
    ),
    (
        "flow-model-int",
        "FlowSimulation(mesh, conds, model=1)",
        lambda: voxrs.FlowSimulation(*_flow_args(), model=1),
        voxrs.InputError,
        ["got 1 (int)", "a string"],
    ),
    (
        "flow-flag-string",
        "FlowSimulation(mesh, conds, split_factorization='no')",
        lambda: voxrs.FlowSimulation(*_flow_args(), split_factorization="no"),
        voxrs.InputError,
        ["got 'no' (str)", "True or False"],
    ),
    (
        "flow-probe-string",
        "sim.probe('0', 0)",
        lambda: _flow()[0].probe("0", 0.0),
        voxrs.InputError,
        ["got '0' (str)", "a real number"],
    ),
    (
        "solid-transient-dt-none",
        "model.transient(dt=None)",
        lambda: _solid().transient(dt=None),
        voxrs.InputError,
        ["got None (NoneType)", "a real number"],
    ),
    (
        "solid-traction-triple",
        "model.add_traction('right', (1, 2, 3))",
        lambda: _solid().add_traction("right", (1.0, 2.0, 3.0)),
        voxrs.InputError,
        ["(1.0, 2.0, 3.0)", "a pair of real numbers"],
    ),
    (
        "plot-color-by",
        "plot_mesh(mesh, color_by='x')",
        lambda: voxrs.plot_mesh(_mesh(), color_by="x"),
        voxrs.InputError,
        ["color_by: got 'x'", "'region'"],
    ),
]


@pytest.mark.parametrize("pid,call,fn,exc,words", PYTHON_API, ids=[p[0] for p in PYTHON_API])
def test_bad_python_argument(pid, call, fn, exc, words):
    with pytest.raises(exc) as e:
        fn()
    assert isinstance(e.value, voxrs.VoxrsError)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


@pytest.mark.skipif(sys.version_info < (3, 11), reason="exception notes need Python 3.11")
def test_wrong_argument_types_name_the_argument():
    # The message says what was given and what is allowed; the argument itself is named
    # by the note that pyo3 attaches (shown in the traceback).
    with pytest.raises(voxrs.InputError) as e:
        voxrs.FlowSimulation(*_flow_args(), gmres_refactor_iterations=1.5)
    assert any("gmres_refactor_iterations" in n for n in e.value.__notes__)
    with pytest.raises(voxrs.InputError) as e:
        _solid().transient(dt="x")
    assert any("'dt'" in n for n in e.value.__notes__)


def test_lossless_conversions_are_accepted():
    n, c = _nodes_cells()
    ref = voxrs.Mesh(n, c)
    for nodes, cells in [
        (n.astype(np.float32), c.astype(np.int32)),  # what meshio gives
        (n.tolist(), c.tolist()),  # plain lists (the stubs say ArrayLike)
        (np.round(n * [3, 2]).astype(np.int64), c.astype(np.int16)),  # integer nodes
    ]:
        m = voxrs.Mesh(nodes, cells)
        assert m.n_nodes == ref.n_nodes and m.n_cells == ref.n_cells
        assert m.nodes.dtype == np.float64 and m.cells.dtype == np.int64
    assert np.array_equal(voxrs.Mesh(n.astype(np.float32), c).nodes, n.astype(np.float32))
    model = _solid()
    model.set_nodal_forces(np.ones((15, 2), dtype=np.int32))  # integer forces convert
    model.set_nodal_forces([[0.0, 0.0]] * 15)
    # numpy scalars and ints where Python numbers are expected
    sim = voxrs.FlowSimulation(*_flow_args(), dt=np.float32(1e-4), max_iterations=np.int64(5))
    assert sim.dt == pytest.approx(1e-4, rel=1e-6)
    model.add_traction("right", [np.int32(1), 2.0])


# ---------------------------------------------------------------------------------------
# Command line: (id, arguments, exit status, key words of the one stderr line)
CLI = [
    (
        "cli-fold-modes-negative",
        ["modal", str(CASE), "--fold-modes", "-1"],
        2,
        ["--fold-modes: got -1", "from 1 to 50"],
    ),
    ("cli-fold-modes-zero", ["modal", str(CASE), "--fold-modes", "0"], 2, ["--fold-modes: got 0"]),
    (
        "cli-formants-many",
        ["modal", str(CASE), "--formants", "999"],
        2,
        ["--formants: got 999", "from 1 to 50"],
    ),
    (
        "cli-formants-text",
        ["modal", str(CASE), "--formants", "abc"],
        2,
        ["--formants", "invalid int value: 'abc'"],
    ),
    (
        "cli-out-no-dir",
        ["figure", str(CASE), "--out", "no/such/dir/x.png"],
        2,
        ["--out", "no/such/dir/x.png", "does not exist"],
    ),
    (
        "cli-out-format",
        ["figure", str(CASE), "--out", "x.xyz"],
        2,
        ["--out", "format 'xyz'", ".png"],
    ),
    (
        "cli-out-checked-first",
        ["figure", "missing.toml", "--out", "x.xyz"],
        2,
        ["--out", "format 'xyz'"],
    ),
    (
        "cli-out-directory",
        ["figure", str(CASE), "--out", "{tmp}.png"],
        2,
        ["--out", "is a directory"],
    ),
    ("cli-missing-case", ["modal", "missing.toml"], 2, ["missing.toml", "cannot read"]),
    ("cli-bad-case", ["modal", "{bad_case}"], 2, ["geometry.fold.glottal_gap_mm", "got -0.2"]),
    ("cli-unknown-command", ["nonsense"], 2, ["invalid choice: 'nonsense'"]),
    ("cli-no-command", [], 2, ["required: command"]),
]


def run_cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "voxrs.cli", *args], capture_output=True, text=True, **kw
    )


@pytest.mark.parametrize("cid,args,status,words", CLI, ids=[c[0] for c in CLI])
def test_bad_command_line(tmp_path, cid, args, status, words):
    bad = tmp_path / "bad.toml"
    bad.write_text(_replace("glottal_gap_mm", "glottal_gap_mm = -0.2"))
    (tmp_path / "d.png").mkdir()
    args = [a.replace("{bad_case}", str(bad)).replace("{tmp}", str(tmp_path / "d")) for a in args]
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == status, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    for w in words:
        assert w in last, (w, r.stderr)
    if not cid.startswith(("cli-formants-text", "cli-unknown", "cli-no-command")):
        # Our own messages are one line (argparse's add the usage line before theirs).
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert last.startswith("voxrs: error: ")


def test_version_option():
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"voxrs {voxrs.__version__}"


# ---------------------------------------------------------------------------------------
def markdown_table() -> str:
    rows = ["| id | input | refused with | message names |", "|---|---|---|---|"]
    for cid, text, words in CASE_FILES:
        changed = [ln for ln in text.splitlines() if ln not in SRC.splitlines()]
        what = "; ".join(changed) or "a line removed from `cases/vowel_i.toml`"
        rows.append(f"| {cid} | case file: `{what}` | `CaseError` | {', '.join(words)} |")
    for pid, call, _, exc, words in PYTHON_API:
        rows.append(f"| {pid} | `{call}` | `{exc.__name__}` | {', '.join(words)} |")
    for cid, args, status, words in CLI:
        cmd = " ".join(["voxrs", *args]).replace(str(CASE), "cases/vowel_i.toml")
        rows.append(f"| {cid} | `{cmd}` | exit {status} | {', '.join(words)} |")
    return "\n".join(r.replace("|`", "| `") for r in rows)


def test_docs_table_lists_every_case():
    doc = (ROOT / "docs" / "errors.md").read_text()
    ids = [c[0] for c in CASE_FILES] + [p[0] for p in PYTHON_API] + [c[0] for c in CLI]
    assert len(ids) >= 40 and len(set(ids)) == len(ids)
    missing = [i for i in ids if f"| {i} |" not in doc]
    assert not missing, f"docs/errors.md lacks {missing}; regenerate with python {__file__}"


if __name__ == "__main__":
    os.chdir(ROOT)
    print(markdown_table())
