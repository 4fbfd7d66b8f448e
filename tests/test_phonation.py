"""The phonation domain from Python: cases, errors, meshes, modal CLI, figures."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import voxrs

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASE_I = ROOT / "cases" / "vowel_i.toml"


def test_load_case_builds_meshes_and_probes():
    case = voxrs.load_case(CASE_I)
    assert case.name == "vowel_i"
    assert case.config["geometry"]["fold"]["glottal_gap_mm"] == pytest.approx(0.2)
    assert case.config["air"]["sound_speed_m_s"] == pytest.approx(353.0)
    folds, air = case.fold_mesh(), case.air_mesh()
    assert isinstance(folds, voxrs.Mesh) and isinstance(air, voxrs.Mesh)
    assert set(folds.region_names.values()) == {"epithelium", "slp", "ligament", "muscle"}
    for tag in ["inlet", "outlet", "walls", "left_fold_interface", "right_fold_interface"]:
        assert tag in air.tag_names
    for tag in ["left_contact", "right_contact", "left_clamped", "fold_surface"]:
        assert tag in folds.tag_names
    assert len(folds.tags["left_contact"]) == 24
    # Fold surface nodes are air nodes.
    surf = folds.nodes[folds.tag_nodes("fold_surface")]
    d = np.min(np.linalg.norm(air.nodes[None, :, :] - surf[:, None, :], axis=2), axis=1)
    assert d.max() < 1e-12
    probes = case.probes
    assert set(probes) == {"s", "g", "e", "m"}
    assert probes["s"][1] == pytest.approx(-0.030) and probes["e"][1] == pytest.approx(0.030)


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("lung_pressure_pa = 270.0", 'lung_pressure_pa = "high"', "boundary.lung_pressure_pa"),
        ("glottal_gap_mm = 0.2", "glottal_gap_mm = -1.0", "geometry.fold.glottal_gap_mm"),
        ("step_s = 1e-4", "step_s = 1e-4\nstep_size = 2", "time.step_size"),
        ('model = "compressible"', 'model = "gas"', "flow.model"),
        ("duration_s = 0.2", "", "time.duration_s"),
    ],
)
def test_bad_cases_raise_case_error_naming_the_field(tmp_path, old, new, field):
    text = CASE_I.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(voxrs.CaseError) as e:
        voxrs.load_case(bad)
    assert field in str(e.value)
    assert isinstance(e.value, voxrs.InputError)


def test_missing_case_file_is_a_case_error(tmp_path):
    with pytest.raises(voxrs.CaseError):
        voxrs.load_case(tmp_path / "nope.toml")


def test_modal_cli_json_has_ascending_fold_and_tract_lists():
    out = subprocess.run(
        [sys.executable, "-m", "voxrs.cli", "modal", str(CASE_I), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(out.stdout)
    assert "fold_hz" in data and "tract_hz" in data
    for key in ("fold_hz", "tract_hz"):
        v = data[key]
        assert len(v) >= 2 and v == sorted(v)
    assert data["fold_hz"][0] == pytest.approx(70.65, rel=0.03)
    assert data["tract_hz"][0] == pytest.approx(318.0, rel=0.03)
    assert data["tract_hz"][1] == pytest.approx(1957.0, rel=0.03)


def test_modal_cli_bad_case_exits_with_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(CASE_I.read_text().replace("slp_mm = 1.0", "slp_mm = 0.0", 1))
    out = subprocess.run(
        [sys.executable, "-m", "voxrs.cli", "modal", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2
    assert "geometry.fold.slp_mm" in out.stderr


def test_model_figure_writes_a_png(tmp_path):
    from voxrs.figures import model_figure

    path = tmp_path / "model.png"
    model_figure(voxrs.load_case(CASE_I), str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tube_resonances_binding_is_the_quarter_wave():
    f = voxrs._core.tube_resonances([0.1, 0.1], [1.0, 1.0], 340.0, 2000.0)
    assert f[0] == pytest.approx(340.0 / 0.8, rel=1e-9)


def test_gmsh_mesh_replaces_the_builtin_geometry(tmp_path):
    meshio = pytest.importorskip("meshio")
    # A 2 x 1 quad channel: physical surface "supraglottal", curve "outlet" at x = 2.
    pts = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], float) * 0.05
    quads = np.array([[0, 1, 4, 3], [1, 2, 5, 4]])
    lines = np.array([[2, 5]])
    m = meshio.Mesh(
        pts,
        [("quad", quads), ("line", lines)],
        cell_data={
            "gmsh:physical": [np.array([7, 7]), np.array([3])],
            "gmsh:geometrical": [np.array([1, 1]), np.array([1])],
        },
        field_data={"supraglottal": np.array([7, 2]), "outlet": np.array([3, 1])},
    )
    path = tmp_path / "air.msh"
    meshio.write(path, m, file_format="gmsh22", binary=False)
    mesh = voxrs.read_gmsh(str(path), {"supraglottal": 12})
    assert mesh.n_cells == 2 and "outlet" in mesh.tag_names
    assert set(np.unique(mesh.regions)) == {12}
